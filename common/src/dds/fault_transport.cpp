#include "ecoflight/dds/fault_transport.hpp"

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/rtps/transport/TransportReceiverInterface.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <spdlog/spdlog.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "ecoflight/dds/participant.hpp"

namespace ecoflight::dds {

namespace rtps = eprosima::fastdds::rtps;
namespace frtps = eprosima::fastrtps::rtps;
using Clock = std::chrono::steady_clock;

namespace {

const char* env_value(const char* name, const char* what) {
  const char* text = std::getenv(name);
  if (text && !*text)
    throw DdsError(std::string("environment variable ") + name + " is set but empty (unset it for no fault; " + what + ")");
  return text;
}

std::optional<double> env_real(const char* name, double lo, double hi) {
  const std::string what = "a number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  const char* text = env_value(name, what.c_str());
  if (!text) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text, &end);
  if (errno != 0 || end == text || *end != '\0' || !std::isfinite(v) || v < lo || v > hi)
    throw DdsError(std::string("environment variable ") + name + "='" + text + "' is not " + what);
  return v;
}

// RTPS 2.x: a 20-byte header ("RTPS", version, vendor, GUID prefix), then submessages of a 4-byte
// header (id, flags with the endianness in bit 0, octetsToNextHeader) each.
constexpr std::uint32_t kHeaderSize = 20;
bool is_user_entity(const std::uint8_t* id) {
  // EntityId: 3 key octets and the kind; builtin kinds have the top two bits 11, vendor-specific
  // 01; ENTITYID_UNKNOWN (all zero) addresses every reader.
  const bool unknown = id[0] == 0 && id[1] == 0 && id[2] == 0 && id[3] == 0;
  return !unknown && (id[3] & 0xC0) == 0;
}

}  // namespace

bool carries_user_traffic(const std::uint8_t* data, std::uint32_t size) {
  if (size < kHeaderSize || std::memcmp(data, "RTPS", 4) != 0) return false;
  std::uint32_t pos = kHeaderSize;
  while (pos + 4 <= size) {
    const std::uint8_t id = data[pos], flags = data[pos + 1];
    const std::uint16_t len = (flags & 0x01) ? static_cast<std::uint16_t>(data[pos + 2] | (data[pos + 3] << 8))
                                             : static_cast<std::uint16_t>((data[pos + 2] << 8) | data[pos + 3]);
    const std::uint32_t body = pos + 4;
    // Where reader and writer ids start in the submessages that carry them.
    std::optional<std::uint32_t> ids;
    switch (id) {
      case 0x06:  // ACKNACK
      case 0x07:  // HEARTBEAT
      case 0x08:  // GAP
      case 0x12:  // NACK_FRAG
      case 0x13:  // HEARTBEAT_FRAG
        ids = body;
        break;
      case 0x15:  // DATA
      case 0x16:  // DATA_FRAG: extraFlags and octetsToInlineQos first
        ids = body + 4;
        break;
      default: break;
    }
    if (ids && *ids + 8 <= size && (is_user_entity(data + *ids) || is_user_entity(data + *ids + 4))) return true;
    if (len == 0) break;  // the last submessage runs to the end of the message
    pos = body + len;
  }
  return false;
}

std::string NetworkFaults::describe() const {
  return fmt::format("drop {} % and delay {} ms + uniform [0, {}] ms of {} received datagrams (seed {})", drop_percent, delay_ms, jitter_ms,
                     all_traffic ? "all" : "user-traffic", seed);
}

NetworkFaults network_faults_from_env() {
  NetworkFaults f;
  if (auto v = env_real("ECOFLIGHT_NET_DROP_PERCENT", 0, 100)) f.drop_percent = *v;
  if (auto v = env_real("ECOFLIGHT_NET_DELAY_MS", 0, 10000)) f.delay_ms = *v;
  if (auto v = env_real("ECOFLIGHT_NET_JITTER_MS", 0, 10000)) f.jitter_ms = *v;
  constexpr const char* kSeedWhat = "an integer in [0, 9223372036854775807]";
  if (const char* text = env_value("ECOFLIGHT_NET_SEED", kSeedWhat)) {
    char* end = nullptr;
    errno = 0;
    const long long v = std::strtoll(text, &end, 10);
    if (errno != 0 || end == text || *end != '\0' || v < 0)
      throw DdsError(std::string("environment variable ECOFLIGHT_NET_SEED='") + text + "' is not " + kSeedWhat);
    f.seed = static_cast<std::uint64_t>(v);
  }
  if (const char* text = env_value("ECOFLIGHT_NET_TRAFFIC", "user or all")) {
    const std::string t = text;
    if (t != "user" && t != "all")
      throw DdsError("environment variable ECOFLIGHT_NET_TRAFFIC='" + t + "' is not one of user, all");
    f.all_traffic = t == "all";
  }
  return f;
}

namespace {

struct FaultTransportDescriptor : public rtps::ChainingTransportDescriptor {
  FaultTransportDescriptor(std::shared_ptr<rtps::TransportDescriptorInterface> low, const NetworkFaults& f, std::string n)
      : rtps::ChainingTransportDescriptor(std::move(low)), faults(f), name(std::move(n)) {}
  rtps::TransportInterface* create_transport() const override {
    return new FaultTransport(std::make_shared<FaultTransportDescriptor>(*this), faults, name);
  }
  NetworkFaults faults;
  std::string name;
};

}  // namespace

void apply_network_faults(eprosima::fastdds::dds::DomainParticipantQos& qos, const NetworkFaults& faults,
                          const std::string& participant_name) {
  if (!faults.active()) return;
  std::shared_ptr<rtps::UDPv4TransportDescriptor> udp;
  for (const auto& t : qos.transport().user_transports)
    if (auto u = std::dynamic_pointer_cast<rtps::UDPv4TransportDescriptor>(t)) {
      udp = std::make_shared<rtps::UDPv4TransportDescriptor>(*u);
      break;
    }
  if (!udp) udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  qos.transport().use_builtin_transports = false;
  qos.transport().user_transports.clear();
  qos.transport().user_transports.push_back(std::make_shared<FaultTransportDescriptor>(udp, faults, participant_name));
  spdlog::warn("network faults injected ({}): {}; UDPv4 only", participant_name, faults.describe());
}

FaultTransport::FaultTransport(std::shared_ptr<rtps::ChainingTransportDescriptor> config, const NetworkFaults& faults,
                               std::string participant_name)
    : rtps::ChainingTransport(*config), config_(std::move(config)), faults_(faults), name_(std::move(participant_name)) {
  // Each process draws its own sequence from the common seed.
  rng_.seed(faults_.seed ^ std::hash<std::string>{}(name_));
  if (faults_.delay_ms > 0 || faults_.jitter_ms > 0) thread_ = std::thread([this] { deliver_loop(); });
}

FaultTransport::~FaultTransport() {
  {
    std::lock_guard lock(queue_);
    stop_ = true;
    counts_.discarded += held_.size();
    held_.clear();
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  const FaultCounts c = counts();
  const auto pct = [&](std::uint64_t n) { return c.selected ? 100.0 * static_cast<double>(n) / static_cast<double>(c.selected) : 0.0; };
  spdlog::info("network faults ({}): {} datagrams received, {} of them {}; dropped {} ({:.2f} %), delayed {} ({:.2f} %, mean {:.1f} ms, "
               "max {:.1f} ms), {} held back at close",
               name_, c.received, c.selected, faults_.all_traffic ? "faulted (all traffic)" : "user traffic", c.dropped, pct(c.dropped),
               c.delayed, pct(c.delayed), c.delayed ? c.delay_sum_ms / static_cast<double>(c.delayed) : 0.0, c.delay_max_ms,
               c.discarded);
}

FaultCounts FaultTransport::counts() const {
  std::lock_guard lock(queue_);
  return counts_;
}

bool FaultTransport::send(frtps::SenderResource* low_sender_resource, const frtps::octet* send_buffer, std::uint32_t send_buffer_size,
                          frtps::LocatorsIterator* destination_locators_begin, frtps::LocatorsIterator* destination_locators_end,
                          const Clock::time_point& timeout) {
  // Faults are applied where datagrams arrive: each receiver loses and delays its own copy.
  return low_sender_resource->send(send_buffer, send_buffer_size, destination_locators_begin, destination_locators_end, timeout);
}

void FaultTransport::receive(rtps::TransportReceiverInterface* next_receiver, const frtps::octet* receive_buffer,
                             std::uint32_t receive_buffer_size, const frtps::Locator_t& local_locator,
                             const frtps::Locator_t& remote_locator) {
  const bool selected = faults_.all_traffic || carries_user_traffic(receive_buffer, receive_buffer_size);
  double delay_ms = 0;
  {
    std::lock_guard lock(queue_);
    ++counts_.received;
    if (selected && !stop_) {
      ++counts_.selected;
      if (faults_.drop_percent > 0 && std::uniform_real_distribution<double>(0, 100)(rng_) < faults_.drop_percent) {
        ++counts_.dropped;
        return;
      }
      delay_ms = faults_.delay_ms + (faults_.jitter_ms > 0 ? std::uniform_real_distribution<double>(0, faults_.jitter_ms)(rng_) : 0.0);
      if (delay_ms > 0) {
        ++counts_.delayed;
        counts_.delay_sum_ms += delay_ms;
        counts_.delay_max_ms = std::max(counts_.delay_max_ms, delay_ms);
        const auto due = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(delay_ms));
        const bool earliest = held_.empty() || due < held_.begin()->first;
        held_.emplace(due, Held{next_receiver, std::vector<std::uint8_t>(receive_buffer, receive_buffer + receive_buffer_size),
                                local_locator, remote_locator});
        if (earliest) wake_.notify_one();
        return;
      }
    }
  }
  next_receiver->OnDataReceived(receive_buffer, receive_buffer_size, local_locator, remote_locator);
}

void FaultTransport::deliver_loop() {
  for (;;) {
    std::unique_lock deliver(deliver_, std::defer_lock);
    std::unique_lock q(queue_);
    wake_.wait(q, [&] { return stop_ || !held_.empty(); });
    if (stop_) return;
    const auto due = held_.begin()->first;
    if (due > Clock::now()) {
      wake_.wait_until(q, due);  // woken early by an earlier datagram or the end: look again
      continue;
    }
    // Take deliver_ first (the lock order), then make sure the datagram is still there.
    q.unlock();
    deliver.lock();
    q.lock();
    if (stop_) return;
    if (held_.empty() || held_.begin()->first > Clock::now()) continue;
    Held h = std::move(held_.begin()->second);
    held_.erase(held_.begin());
    q.unlock();
    h.receiver->OnDataReceived(h.data.data(), static_cast<std::uint32_t>(h.data.size()), h.local, h.remote);
  }
}

bool FaultTransport::CloseInputChannel(const frtps::Locator_t& loc) {
  // No more receive() for this channel once the transport below has closed it (its thread joined);
  // then no datagram held for it may reach its receiver, which Fast DDS deletes after this.
  const bool closed = low_level_transport_->CloseInputChannel(loc);
  std::lock_guard deliver(deliver_);
  std::lock_guard q(queue_);
  for (auto it = held_.begin(); it != held_.end();) {
    if (it->second.local.port == loc.port) {
      ++counts_.discarded;
      it = held_.erase(it);
    } else {
      ++it;
    }
  }
  return closed;
}

}  // namespace ecoflight::dds
