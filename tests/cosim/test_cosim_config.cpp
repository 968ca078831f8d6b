#include <gtest/gtest.h>
#include <stdlib.h>

#include "ecoflight/config.hpp"
#include "ecoflight/dds/participant.hpp"

namespace ecoflight {
namespace {

TEST(CosimConfig, DefaultsAreTheDocumentedOnes) {
  const Config c = default_config();
  EXPECT_EQ(c.cosim.sim.time_mode, "lockstep");
  EXPECT_EQ(c.cosim.sim.step_ns, 10'000'000);
  EXPECT_EQ(c.cosim.cruise_regulator.trigger_time_s, 4.0);
  EXPECT_EQ(c.cosim.energy_monitor.downwash, "root");
  EXPECT_EQ(c.cosim.plant.initial_mode, "cruise");
}

TEST(CosimConfig, KeysLoadAndValidate) {
  const Config c = load_config_string(R"(version: 1
sim: {time_mode: realtime, step_ns: 5000000, speed_factor: 4, lockstep_wait_for: "energy_monitor"}
dds: {domain_id: 42, vehicle_id: 7, topic_prefix: "fleetA/"}
plant: {initial_airspeed_mps: 20, drag_model: all_sections, wind: {steady_x_mps: -3, gust_model: one_cosine, gust_seed: 9}}
energy_monitor: {downwash: glauert, epm_dv_mps: 0.05}
cruise_regulator: {kp: 0.5, trigger_time_s: 2})");
  EXPECT_EQ(c.cosim.sim.time_mode, "realtime");
  EXPECT_EQ(c.cosim.sim.step_ns, 5'000'000);
  EXPECT_EQ(c.cosim.dds.domain_id, 42);
  EXPECT_EQ(c.cosim.dds.vehicle_id, 7);
  EXPECT_EQ(c.cosim.dds.topic_prefix, "fleetA/");
  EXPECT_EQ(c.cosim.plant.drag_model, "all_sections");
  EXPECT_EQ(c.cosim.plant.wind.steady_x_mps, -3.0);
  EXPECT_EQ(c.cosim.plant.wind.gust_seed, 9);
  EXPECT_EQ(c.cosim.energy_monitor.downwash, "glauert");
  EXPECT_EQ(c.cosim.cruise_regulator.kp, 0.5);
}

TEST(CosimConfig, BadValuesNameTheirKey) {
  auto key_of = [](const std::string& yaml) {
    try {
      load_config_string("version: 1\n" + yaml);
    } catch (const ConfigError& e) {
      return e.key();
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(key_of("sim: {time_mode: fast}"), "sim.time_mode");
  EXPECT_EQ(key_of("sim: {step_ns: 0}"), "sim.step_ns");
  EXPECT_EQ(key_of("dds: {domain_id: 300}"), "dds.domain_id");
  EXPECT_EQ(key_of("energy_monitor: {downwash: exact}"), "energy_monitor.downwash");
  EXPECT_EQ(key_of("energy_monitor: {epm_dv_mps: 0}"), "energy_monitor.epm_dv_mps");
  EXPECT_EQ(key_of("cruise_regulator: {kp: -1}"), "cruise_regulator.kp");
  EXPECT_EQ(key_of("plant: {wind: {gust_model: dryden}}"), "plant.wind.gust_model");
}

TEST(DdsSettings, EnvironmentOverridesConfig) {
  DdsConfig d;
  d.domain_id = 3;
  d.vehicle_id = 4;
  d.topic_prefix = "cfg/";
  ::setenv("ECOFLIGHT_DOMAIN_ID", "17", 1);
  ::setenv("ECOFLIGHT_VEHICLE_ID", "4000000000", 1);
  ::setenv("ECOFLIGHT_TOPIC_PREFIX", "env/", 1);
  const auto s = dds::resolve_settings(d);
  EXPECT_EQ(s.domain_id, 17);
  EXPECT_EQ(s.vehicle_id, 4'000'000'000u);
  EXPECT_EQ(s.topic_prefix, "env/");
  ::setenv("ECOFLIGHT_DOMAIN_ID", "17x", 1);
  EXPECT_THROW(dds::resolve_settings(d), dds::DdsError);
  ::setenv("ECOFLIGHT_DOMAIN_ID", "233", 1);
  EXPECT_THROW(dds::resolve_settings(d), dds::DdsError);
  ::unsetenv("ECOFLIGHT_DOMAIN_ID");
  ::unsetenv("ECOFLIGHT_VEHICLE_ID");
  ::unsetenv("ECOFLIGHT_TOPIC_PREFIX");
  const auto plain = dds::resolve_settings(d);
  EXPECT_EQ(plain.domain_id, 3);
  EXPECT_EQ(plain.vehicle_id, 4u);
  EXPECT_EQ(plain.topic_prefix, "cfg/");
}

// Each value of environment variable `name` is a DdsError that names it; the variable is unset after.
void expect_rejected(const DdsConfig& d, const char* name, std::initializer_list<const char*> bad_values) {
  for (const char* bad : bad_values) {
    ::setenv(name, bad, 1);
    try {
      dds::resolve_settings(d);
      ADD_FAILURE() << name << "='" << bad << "' accepted";
    } catch (const dds::DdsError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  ::unsetenv(name);
}

// Issue 10: XTypes type information is a deployment setting (off by default, for Cyclone DDS).
TEST(DdsSettings, TypeInformationIsOffByDefaultAndSetByConfigOrEnvironment) {
  DdsConfig d;
  EXPECT_FALSE(dds::resolve_settings(d).type_information);
  d.type_information = true;
  EXPECT_TRUE(dds::resolve_settings(d).type_information);
  EXPECT_TRUE(load_config_string("version: 1\ndds: {type_information: true}\n").cosim.dds.type_information);
  ::setenv("ECOFLIGHT_DDS_TYPE_INFORMATION", "0", 1);
  EXPECT_FALSE(dds::resolve_settings(d).type_information);
  ::setenv("ECOFLIGHT_DDS_TYPE_INFORMATION", "1", 1);
  d.type_information = false;
  EXPECT_TRUE(dds::resolve_settings(d).type_information);
  expect_rejected(d, "ECOFLIGHT_DDS_TYPE_INFORMATION", {"", "2", "yes", "true"});
}

// Issue 11: data-sharing delivery is a deployment setting (auto by default, off measured faster).
TEST(DdsSettings, DataSharingIsAutoByDefaultAndSetByConfigOrEnvironment) {
  DdsConfig d;
  EXPECT_TRUE(dds::resolve_settings(d).data_sharing);
  EXPECT_EQ(load_config_string("version: 1\ndds: {data_sharing: off}\n").cosim.dds.data_sharing, "off");
  d.data_sharing = "off";
  EXPECT_FALSE(dds::resolve_settings(d).data_sharing);
  ::setenv("ECOFLIGHT_DDS_DATA_SHARING", "auto", 1);
  EXPECT_TRUE(dds::resolve_settings(d).data_sharing);
  d.data_sharing = "auto";
  ::setenv("ECOFLIGHT_DDS_DATA_SHARING", "off", 1);
  EXPECT_FALSE(dds::resolve_settings(d).data_sharing);
  expect_rejected(d, "ECOFLIGHT_DDS_DATA_SHARING", {"", "on", "OFF", "0"});
  try {
    load_config_string("version: 1\ndds: {data_sharing: on}\n");
    ADD_FAILURE() << "data_sharing: on accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dds.data_sharing"), std::string::npos) << e.what();
  }
}

// Issue 9: an ECOFLIGHT_* override that is set must be valid, empty included; the error names it.
TEST(DdsSettings, EmptyOrMalformedEnvironmentValuesAreErrorsNamingTheVariable) {
  const DdsConfig d;
  const auto error_for = [&](const char* name, const char* value) -> std::string {
    ::setenv(name, value, 1);
    std::string what = "<no error>";
    try {
      dds::resolve_settings(d);
    } catch (const dds::DdsError& e) {
      what = e.what();
    }
    ::unsetenv(name);
    return what;
  };
  for (const char* value : {"", "-1", "233", "1e3", " 7", "7 ", "+7", "0x10", "99999999999999999999"}) {
    const std::string what = error_for("ECOFLIGHT_DOMAIN_ID", value);
    EXPECT_NE(what.find("ECOFLIGHT_DOMAIN_ID"), std::string::npos) << "'" << value << "': " << what;
  }
  EXPECT_NE(error_for("ECOFLIGHT_DOMAIN_ID", "").find("empty"), std::string::npos);
  for (const char* value : {"", "-1", "4294967296", "one"}) {
    const std::string what = error_for("ECOFLIGHT_VEHICLE_ID", value);
    EXPECT_NE(what.find("ECOFLIGHT_VEHICLE_ID"), std::string::npos) << "'" << value << "': " << what;
  }
  EXPECT_EQ(error_for("ECOFLIGHT_DOMAIN_ID", "232"), "<no error>");
  EXPECT_EQ(error_for("ECOFLIGHT_VEHICLE_ID", "0"), "<no error>");
  // An empty prefix is a valid prefix (none): it overrides dds.topic_prefix.
  EXPECT_EQ(error_for("ECOFLIGHT_TOPIC_PREFIX", ""), "<no error>");
  for (const char* value : {"", "loud", "INFO"}) {
    const std::string what = error_for("ECOFLIGHT_LOG_LEVEL", value);
    EXPECT_NE(what.find("ECOFLIGHT_LOG_LEVEL"), std::string::npos) << "'" << value << "': " << what;
  }
  EXPECT_EQ(error_for("ECOFLIGHT_LOG_LEVEL", "debug"), "<no error>");
}

TEST(DdsQos, ClassesFollowTheTopicMap) {
  namespace f = eprosima::fastdds::dds;
  const f::DataWriterQos base;
  const auto t = dds::writer_qos(base, dds::QosClass::Telemetry, 32);
  EXPECT_EQ(t.reliability().kind, f::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(t.durability().kind, f::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(t.history().kind, f::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(t.resource_limits().max_instances, 32);
  const auto c = dds::writer_qos(base, dds::QosClass::Command, 32);
  EXPECT_EQ(c.reliability().kind, f::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(c.durability().kind, f::VOLATILE_DURABILITY_QOS);
  const auto l = dds::reader_qos(f::DataReaderQos(), dds::QosClass::Latched, 32, 16);
  EXPECT_EQ(l.reliability().kind, f::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(l.durability().kind, f::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(l.history().depth, 1);
  EXPECT_EQ(l.resource_limits().max_instances, 32 * 16);  // well above Fast DDS' default of 10
}

TEST(DdsQos, ReliableRepairTimesComeFromTheDdsKeys) {
  namespace f = eprosima::fastdds::dds;
  DdsConfig d;
  const auto defaults = dds::resolve_settings(d).reliable;
  EXPECT_EQ(defaults.heartbeat_period_s, d.reliable_heartbeat_period_s);
  EXPECT_EQ(defaults.nack_response_delay_s, d.nack_response_delay_s);
  EXPECT_EQ(defaults.heartbeat_response_delay_s, d.heartbeat_response_delay_s);
  EXPECT_EQ(dds::ReliableTimes{}.heartbeat_period_s, d.reliable_heartbeat_period_s);  // one default, two structs
  d.reliable_heartbeat_period_s = 0.02;
  d.nack_response_delay_s = 0.0;
  d.heartbeat_response_delay_s = 0.001;
  const auto times = dds::resolve_settings(d).reliable;
  const auto c = dds::writer_qos(f::DataWriterQos(), dds::QosClass::Command, 32, 1, times);
  EXPECT_EQ(c.reliable_writer_qos().times.heartbeatPeriod, eprosima::fastrtps::Duration_t(0, 20'000'000));
  EXPECT_EQ(c.reliable_writer_qos().times.nackResponseDelay, eprosima::fastrtps::Duration_t(0, 0));
  const auto l = dds::writer_qos(f::DataWriterQos(), dds::QosClass::Latched, 32, 1, times);
  EXPECT_EQ(l.reliable_writer_qos().times.heartbeatPeriod, eprosima::fastrtps::Duration_t(0, 20'000'000));
  const auto r = dds::reader_qos(f::DataReaderQos(), dds::QosClass::Command, 32, 1, 0, times);
  EXPECT_EQ(r.reliable_reader_qos().times.heartbeatResponseDelay, eprosima::fastrtps::Duration_t(0, 1'000'000));
  // Best effort has no repair: its QoS keeps the base's times.
  const auto t = dds::writer_qos(f::DataWriterQos(), dds::QosClass::Telemetry, 32, 1, times);
  EXPECT_EQ(t.reliable_writer_qos().times.heartbeatPeriod, f::DataWriterQos().reliable_writer_qos().times.heartbeatPeriod);
}

}  // namespace
}  // namespace ecoflight
