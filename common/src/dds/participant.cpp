#include "ecoflight/dds/participant.hpp"

#include "ecoflight/dds/fault_transport.hpp"

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <limits>

#include <spdlog/spdlog.h>

#include "ecoflight/config.hpp"

namespace ecoflight::dds {

std::uint64_t instance_id(const eprosima::fastrtps::rtps::GuidPrefix_t& prefix) {
  std::uint64_t h = 1469598103934665603ULL;  // FNV-1a over the 12 bytes
  for (auto b : prefix.value) h = (h ^ static_cast<std::uint8_t>(b)) * 1099511628211ULL;
  return h;
}

namespace fdds = eprosima::fastdds::dds;

namespace {

/// An override that is set is used, so it must be valid: set but empty is an error too (it used to
/// mean "not set", e.g. domain 0 where the config said otherwise).
template <class Int>
std::optional<Int> env_integer(const char* name, Int lo, Int hi) {
  const char* text = std::getenv(name);
  if (!text) return std::nullopt;
  if (!*text)
    throw DdsError(std::string("environment variable ") + name + " is set but empty (unset it to use the config's value; an integer in [" +
                   std::to_string(lo) + ", " + std::to_string(hi) + "])");
  long long v = 0;
  const char* end = text + std::char_traits<char>::length(text);
  const auto res = std::from_chars(text, end, v);
  if (res.ec != std::errc() || res.ptr != end || v < static_cast<long long>(lo) || v > static_cast<long long>(hi))
    throw DdsError(std::string("environment variable ") + name + "='" + text + "' is not an integer in [" +
                   std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return static_cast<Int>(v);
}

struct Depths {
  int depth;
};

Depths depth_of(QosClass c) {
  switch (c) {
    case QosClass::Telemetry: return {8};
    case QosClass::Command: return {16};
    case QosClass::Latched: return {1};
  }
  return {1};
}

template <class Qos>
void apply(Qos& q, QosClass c, int max_vehicles, int instances_per_vehicle, int depth_override = 0) {
  const int depth = depth_override > 0 ? depth_override : depth_of(c).depth;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.reliability().kind = c == QosClass::Telemetry ? fdds::BEST_EFFORT_RELIABILITY_QOS : fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = c == QosClass::Latched ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  // Fast DDS' default of 10 instances would stall keyed topics with more vehicles (toolchain notes).
  const int instances = max_vehicles * instances_per_vehicle;
  q.resource_limits().max_instances = instances;
  q.resource_limits().max_samples_per_instance = depth;
  q.resource_limits().max_samples = instances * depth;
  q.resource_limits().allocated_samples = std::min(instances * depth, 64);
}

/// Seconds as an RTPS duration, rounded to the nanosecond.
eprosima::fastrtps::Duration_t rtps_duration(double s) {
  const long long ns = std::llround(s * 1e9);
  return eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(ns / 1'000'000'000), static_cast<std::uint32_t>(ns % 1'000'000'000));
}

}  // namespace

Settings resolve_settings(const DdsConfig& dds) {
  Settings s;
  s.domain_id = dds.domain_id;
  s.vehicle_id = static_cast<std::uint32_t>(dds.vehicle_id);
  s.topic_prefix = dds.topic_prefix;
  s.max_vehicles = dds.max_vehicles;
  if (auto v = env_integer<int>("ECOFLIGHT_DOMAIN_ID", 0, 232)) s.domain_id = *v;
  if (auto v = env_integer<long long>("ECOFLIGHT_VEHICLE_ID", 0, std::numeric_limits<std::uint32_t>::max()))
    s.vehicle_id = static_cast<std::uint32_t>(*v);
  if (const char* p = std::getenv("ECOFLIGHT_TOPIC_PREFIX")) s.topic_prefix = p;  // empty: no prefix
  s.log_level = dds.log_level;
  s.reliable = ReliableTimes{dds.reliable_heartbeat_period_s, dds.nack_response_delay_s, dds.heartbeat_response_delay_s};
  s.type_information = dds.type_information;
  if (auto v = env_integer<int>("ECOFLIGHT_DDS_TYPE_INFORMATION", 0, 1)) s.type_information = *v == 1;
  std::string sharing = dds.data_sharing;
  if (const char* e = std::getenv("ECOFLIGHT_DDS_DATA_SHARING")) {
    sharing = e;
    if (sharing != "auto" && sharing != "off")
      throw DdsError("environment variable ECOFLIGHT_DDS_DATA_SHARING='" + sharing + "' is not one of auto, off");
  }
  s.data_sharing = sharing == "auto";
  if (const char* l = std::getenv("ECOFLIGHT_LOG_LEVEL")) {
    const std::string level = l;
    // The levels of the dds.log_level key (its schema checks the config's value).
    static constexpr std::array<const char*, 6> kLevels{"trace", "debug", "info", "warn", "error", "off"};
    if (std::find(kLevels.begin(), kLevels.end(), level) == kLevels.end())
      throw DdsError("environment variable ECOFLIGHT_LOG_LEVEL='" + level + "' is not one of trace, debug, info, warn, error, off");
    s.log_level = level;
  }
  (void)network_faults_from_env();  // ECOFLIGHT_NET_*: checked here (exit 3), applied per participant
  return s;
}

fdds::DataWriterQos writer_qos(const fdds::DataWriterQos& base, QosClass c, int max_vehicles, int instances_per_vehicle,
                               const ReliableTimes& times) {
  fdds::DataWriterQos q = base;
  apply(q, c, max_vehicles, instances_per_vehicle);
  // Readers acknowledge only after a writer HEARTBEAT: with Fast DDS' 3 s default a late joiner got
  // the latched status, and Heartbeat::finish() the acks it waits for, only with the next sample.
  // In lockstep a lost sample is asked for only after the next HEARTBEAT too (nothing newer comes
  // to reveal the hole), so this period is what a loss costs (docs/reliability.md).
  if (c != QosClass::Telemetry) {
    auto& t = q.reliable_writer_qos().times;
    t.heartbeatPeriod = rtps_duration(times.heartbeat_period_s);
    t.nackResponseDelay = rtps_duration(times.nack_response_delay_s);
  }
  return q;
}

fdds::DataReaderQos reader_qos(const fdds::DataReaderQos& base, QosClass c, int max_vehicles, int instances_per_vehicle,
                               int depth, const ReliableTimes& times) {
  fdds::DataReaderQos q = base;
  apply(q, c, max_vehicles, instances_per_vehicle, depth);
  if (c != QosClass::Telemetry) q.reliable_reader_qos().times.heartbeatResponseDelay = rtps_duration(times.heartbeat_response_delay_s);
  return q;
}

std::string apply_security(fdds::DomainParticipantQos& qos, const std::string& participant_name) {
  const char* dir = std::getenv("ECOFLIGHT_SECURITY_DIR");
  if (!dir) return {};
  const std::string origin = "DDS-Security";
  if (!*dir) throw ConfigError("", "environment variable ECOFLIGHT_SECURITY_DIR is set but empty (unset it to run without DDS-Security)", origin);
  std::string identity = participant_name.rfind("ecoflight-", 0) == 0 ? participant_name.substr(10) : participant_name;
  if (const char* id = std::getenv("ECOFLIGHT_SECURITY_IDENTITY")) {
    if (!*id) throw ConfigError("", "environment variable ECOFLIGHT_SECURITY_IDENTITY is set but empty", origin);
    identity = id;
  }
  if (identity.empty() || identity.find('/') != std::string::npos || identity == "." || identity == "..")
    throw ConfigError("", "'" + identity + "' is not an identity name (a directory of ECOFLIGHT_SECURITY_DIR)", origin);
  const std::string base = std::string(dir) + "/" + identity + "/";
  // Checked here so that a missing file is named; Fast DDS itself only says that it failed.
  const auto file = [&](const char* leaf) {
    const std::string path = base + leaf;
    if (!std::ifstream(path).good())
      throw ConfigError("", "cannot read " + path + " (identity '" + identity + "' in ECOFLIGHT_SECURITY_DIR=" + dir +
                                "; deploy/security/make-pki.sh makes it)", origin);
    return "file://" + path;
  };
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file("identity_ca.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file("cert.pem"));
  props.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file("key.pem"));
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file("permissions_ca.pem"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file("governance.p7s"));
  props.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file("permissions.p7s"));
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  return base;
}

Participant::Participant(const Settings& settings, const std::string& name, fdds::DomainParticipantListener* discovery)
    : settings_(settings) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Honours FASTRTPS_DEFAULT_PROFILES_FILE (and DEFAULT_FASTRTPS_PROFILES.xml): the default
  // participant profile there becomes our base QoS.
  factory->load_profiles();
  fdds::DomainParticipantQos pq = factory->get_default_participant_qos();
  pq.name(name);
  apply_network_faults(pq, network_faults_from_env(), name);  // test faults: docs/reliability.md
  const std::string security = apply_security(pq, name);
  secured_ = !security.empty();
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(settings_.domain_id), pq, discovery,
                                             fdds::StatusMask::none());
  if (!participant_ && !security.empty())
    throw ConfigError("", "Fast DDS refused the credentials in " + security +
                              " (expired or foreign certificate, key not matching it, a document not signed by the "
                              "permissions CA, or no grant for this identity: its log above says which)",
                      "DDS-Security");
  if (!participant_) throw DdsError("cannot create a DDS participant on domain " + std::to_string(settings_.domain_id));
  if (!security.empty()) spdlog::info("DDS-Security on: PKI-DH, Access-Permissions, AES-GCM-GMAC with {}", security);
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!publisher_ || !subscriber_) {
    close();
    throw DdsError("cannot create a DDS publisher/subscriber");
  }
}

Participant::~Participant() { close(); }

void Participant::delete_reader(fdds::DataReader* reader) {
  const auto it = std::find_if(listeners_.begin(), listeners_.end(), [&](const auto& l) { return l.first == reader; });
  if (!subscriber_ || it == listeners_.end()) return;
  reader->set_listener(nullptr);
  subscriber_->delete_datareader(reader);
  listeners_.erase(it);
}

void Participant::delete_writer(fdds::DataWriter* writer) {
  if (publisher_ && writer) publisher_->delete_datawriter(writer);
}

void Participant::delete_readers() {
  if (!subscriber_) return;
  std::vector<fdds::DataReader*> readers;
  subscriber_->get_datareaders(readers);
  for (auto* r : readers) r->set_listener(nullptr);
  for (auto* r : readers) subscriber_->delete_datareader(r);
  listeners_.clear();
}

void Participant::close() {
  if (!participant_) return;
  // Readers first, so no listener runs while the rest goes away.
  if (subscriber_) {
    std::vector<fdds::DataReader*> readers;
    subscriber_->get_datareaders(readers);
    for (auto* r : readers) r->set_listener(nullptr);
  }
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
  publisher_ = nullptr;
  subscriber_ = nullptr;
  topics_.clear();
  listeners_.clear();
}

fdds::Topic* Participant::make_topic(const std::string& name, fdds::TypeSupport type) {
  if (type.register_type(participant_) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK &&
      participant_->find_type(type.get_type_name()).empty())
    throw DdsError("cannot register DDS type '" + type.get_type_name() + "'");
  auto* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw DdsError("cannot create DDS topic '" + name + "' of type '" + type.get_type_name() + "'");
  topics_.emplace(name, t);
  return t;
}

}  // namespace ecoflight::dds
