// The config schema: defaults, derived constants, and errors that name the key.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "ecoflight/config.hpp"

namespace ecoflight {
namespace {

std::string error_of(const std::string& yaml) {
  try {
    load_config_string(yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsAreThePapersTables) {
  const Config c = default_config();
  EXPECT_EQ(c.params.environment.air_density_kgpm3, 1.225);
  EXPECT_EQ(c.params.environment.gravity_mps2, 9.807);
  EXPECT_EQ(c.params.drone.body.mass_kg, 1.07);
  EXPECT_EQ(c.params.motor.max_speed_radps, 1200.0);
  EXPECT_EQ(c.params.landing.incentive_decay_rate_pm2, 3.0);
}

TEST(Config, DerivedConstantsMatchNotes) {
  const Derived d = derive(Params{});
  EXPECT_NEAR(d.mass_kg, 2.57, 1e-12);
  EXPECT_NEAR(d.weight_N, 25.204, 1e-3);
  EXPECT_NEAR(d.sum_drag_area_m2, 0.12265, 1e-5);
  EXPECT_NEAR(d.thrust_factor_Ns2, 4.8055e-6, 0.00005e-6);
  EXPECT_NEAR(d.drag_factor_Nms2, 2.9899e-8, 0.00005e-8);
  EXPECT_NEAR(d.load_inertia_kgm2, 8.321e-5, 0.0005e-5);
  EXPECT_NEAR(d.rotor_inertia_kgm2, 8.811e-5, 0.0005e-5);
  EXPECT_NEAR(d.hover_speed_radps, 1145.07, 0.005);
  EXPECT_NEAR(d.usable_energy_J, 225e3, 1e-6);
  EXPECT_NEAR(d.total_disk_area_m2, 4 * 0.0507, 1e-15);
}

TEST(Config, OverridesAndDerivedFollow) {
  const Config c = load_config_string("version: 1\ndrone:\n  payload:\n    mass_kg: 0.0\n");
  EXPECT_EQ(c.params.drone.payload.mass_kg, 0.0);
  EXPECT_NEAR(derive(c.params).mass_kg, 2.07, 1e-12);
}

TEST(Config, TypoedKeyIsRejectedNamingIt) {
  const std::string e = error_of("version: 1\ndrone:\n  body:\n    mas_kg: 1.2\n");
  EXPECT_NE(e.find("drone.body.mas_kg"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("drone.body.mass_kg"), std::string::npos) << "suggests the right key: " << e;
  EXPECT_NE(e.find("test.yaml"), std::string::npos) << "names the file: " << e;
}

TEST(Config, UnknownSectionIsRejected) {
  const std::string e = error_of("version: 1\nbaterry:\n  safety_factor: 1.5\n");
  EXPECT_NE(e.find("'baterry'"), std::string::npos) << e;
}

TEST(Config, MissingRequiredVersionIsRejected) {
  const std::string e = error_of("drone:\n  arm_length_m: 0.2\n");
  EXPECT_NE(e.find("'version'"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
}

TEST(Config, OutOfRangeValueIsRejectedNamingKeyAndRange) {
  const std::string e = error_of("version: 1\nenergy:\n  power_transfer_efficiency: 1.7\n");
  EXPECT_NE(e.find("energy.power_transfer_efficiency"), std::string::npos) << e;
  EXPECT_NE(e.find("(0, 1]"), std::string::npos) << e;
  EXPECT_NE(error_of("version: 1\ndrone:\n  propeller_radius_m: -0.1\n").find("drone.propeller_radius_m"), std::string::npos);
  EXPECT_NE(error_of("version: 2\n").find("'version'"), std::string::npos);
}

TEST(Config, WrongTypesAreRejectedNamingTheKey) {
  EXPECT_NE(error_of("version: 1\nmotor:\n  max_speed_radps: fast\n").find("motor.max_speed_radps"), std::string::npos);
  EXPECT_NE(error_of("version: 1\nmotor:\n  max_speed_radps: [1, 2]\n").find("motor.max_speed_radps"), std::string::npos);
  EXPECT_NE(error_of("version: 1\nmotor: 3\n").find("'motor'"), std::string::npos);
  EXPECT_NE(error_of("version: 1\ndrone:\n  rotors: 4.5\n").find("drone.rotors"), std::string::npos);
  EXPECT_NE(error_of("version: 1\nenvironment:\n  gravity_mps2: .nan\n").find("environment.gravity_mps2"), std::string::npos);
}

TEST(Config, SyntaxErrorAndMissingFileAreConfigErrors) {
  EXPECT_NE(error_of("version: [1\n").find("YAML"), std::string::npos);
  EXPECT_THROW(load_config_file("/nonexistent/ecoflight.yaml"), ConfigError);
}

/// The ConfigError loading `path` throws (a failure, and key "<none>", when it loads).
ConfigError load_error(const std::string& path) {
  try {
    load_config_file(path);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << path << " was accepted";
  return ConfigError("<none>", "accepted");
}

// A scenario as the keys it changes: `base:` is read first (relative to the file), then the file.
TEST(Config, ABaseFileIsReadFirstAndItsKeysAreOverriddenByTheFile) {
  const std::string dir = ::testing::TempDir() + "config_base_test";
  std::filesystem::create_directories(dir + "/wind");
  auto write = [&](const std::string& name, const std::string& text) { std::ofstream(dir + "/" + name) << text; };
  write("base.yaml", "version: 1\nmission:\n  rate_hz: 5\nplant:\n  wind:\n    steady_x_mps: -3\n");
  write("wind/head6.yaml", "base: ../base.yaml\nplant:\n  wind:\n    steady_x_mps: -6\n");
  const Config c = load_config_file(dir + "/wind/head6.yaml");
  EXPECT_EQ(c.cosim.plant.wind.steady_x_mps, -6.0);  // the file's
  EXPECT_EQ(c.mission.rate_hz, 5.0);                 // the base's (version too: it is required)
  // An error names the key and the file it is in: the overlay's, or the base's.
  write("wind/typo.yaml", "base: ../base.yaml\nplant:\n  wind:\n    stedy_x_mps: -6\n");
  const ConfigError typo = load_error(dir + "/wind/typo.yaml");
  EXPECT_EQ(typo.key(), "plant.wind.stedy_x_mps");
  EXPECT_NE(std::string(typo.what()).find("typo.yaml"), std::string::npos) << typo.what();
  write("wind/bad_in_base.yaml", "base: ../typo_base.yaml\n");
  write("typo_base.yaml", "version: 1\nmision:\n  rate_hz: 5\n");
  const ConfigError in_base = load_error(dir + "/wind/bad_in_base.yaml");
  EXPECT_EQ(in_base.key(), "mision");
  EXPECT_NE(std::string(in_base.what()).find("typo_base.yaml"), std::string::npos) << in_base.what();
  write("a.yaml", "base: b.yaml\nversion: 1\n");
  write("b.yaml", "base: a.yaml\n");
  const ConfigError cycle = load_error(dir + "/a.yaml");
  EXPECT_EQ(cycle.key(), "base");
  EXPECT_NE(std::string(cycle.what()).find("nested bases"), std::string::npos) << cycle.what();
  write("missing.yaml", "base: nowhere.yaml\n");
  EXPECT_NE(std::string(load_error(dir + "/missing.yaml").what()).find("cannot open"), std::string::npos);
}

TEST(Config, DumpRoundTripsExactly) {
  Config c = default_config();
  c.params.drone.inertia_z_kgm2 = 0.1234567890123;
  c.params.energy.avionics_power_W = 12.5;
  const Config back = load_config_string(dump_config(c));
  EXPECT_EQ(dump_config(back), dump_config(c));
  EXPECT_EQ(back.params.drone.inertia_z_kgm2, 0.1234567890123);
}

// CI's fuzzer (stop 16) found an accepted text value whose dump did not load: the dump wrote
// `"a"b"` without escaping. Quotes, backslashes, control characters and non-ASCII bytes must all
// come back byte for byte.
TEST(Config, TextValuesSurviveDumpAndLoadByteForByte) {
  for (const std::string& v : {std::string("a\"b"), std::string("a\\b"), std::string("tab\there"), std::string("nl\nx"),
                              std::string("\x01\x7f"), std::string("\xc3\xa9t\xc3\xa9"), std::string("ab\xff\xff"),
                              std::string("# not a comment"), std::string("k: v")}) {
    Config c = default_config();
    c.cosim.dds.topic_prefix = v;
    c.mission.report_dir = v;
    const Config back = load_config_string(dump_config(c), "<dump>");
    EXPECT_EQ(back.cosim.dds.topic_prefix, v);
    EXPECT_EQ(back.mission.report_dir, v);
    EXPECT_EQ(dump_config(back), dump_config(c));
  }
}

TEST(Config, ShippedDefaultFileEqualsBuiltInDefaults) {
  const Config shipped = load_config_file(std::string(ECOFLIGHT_SOURCE_DIR) + "/deploy/config/ecoflight.yaml");
  EXPECT_EQ(dump_config(shipped), dump_config(default_config()));
}

// Issue 9: a value that passed its own range but overflowed what is derived from it.
std::string key_of(const std::string& yaml) {
  try {
    load_config_string("version: 1\n" + yaml, "test.yaml");
  } catch (const ConfigError& e) {
    return e.key();
  }
  return "<no error>";
}

TEST(Config, HugeDurationIsRejectedNamingTheKeyAndTheStepLimit) {
  // 1e8 s at the default 10 ms step would be 1e10 steps: past the 1e9-step limit.
  EXPECT_EQ(key_of("sim: {duration_s: 1e8}"), "sim.duration_s");
  EXPECT_NE(error_of("version: 1\nsim: {duration_s: 1e8}\n").find("1000000000 steps"), std::string::npos)
      << error_of("version: 1\nsim: {duration_s: 1e8}\n");
  // The same duration is fine with a step 100x longer (1e8 steps), and 1e7 s at 10 ms is the limit itself.
  EXPECT_EQ(key_of("sim: {duration_s: 1e8, step_ns: 1000000000}"), "<no error>");
  EXPECT_EQ(key_of("sim: {duration_s: 1e7}"), "<no error>");
  EXPECT_EQ(key_of("sim: {duration_s: 1.00001e7}"), "sim.duration_s");
}

TEST(Config, ARecorderWaitedForEveryFewStepsNeedsReliableStatesWithinTheirHistory) {
  EXPECT_EQ(key_of("sim: {recorder_wait_period_steps: 5}"), "sim.recorder_wait_period_steps");
  EXPECT_NE(error_of("version: 1\nsim: {recorder_wait_period_steps: 5}\n").find("sim.plant_state_reliable"), std::string::npos);
  EXPECT_EQ(key_of("sim: {recorder_wait_period_steps: 5, plant_state_reliable: true}"), "<no error>");
  EXPECT_EQ(key_of("sim: {recorder_wait_period_steps: 17, plant_state_reliable: true}"), "sim.recorder_wait_period_steps");
  EXPECT_EQ(key_of("sim: {recorder_wait_period_steps: 0}"), "sim.recorder_wait_period_steps");
  EXPECT_EQ(key_of("sim: {recorder_wait_period_steps: 1}"), "<no error>");
}

TEST(Config, RatesWhosePeriodOverflowsAreRejected) {
  EXPECT_EQ(key_of("plant: {controller_rate_hz: 1e-12}"), "plant.controller_rate_hz");
  EXPECT_EQ(key_of("cruise_regulator: {rate_hz: 1e-12}"), "cruise_regulator.rate_hz");
  EXPECT_EQ(key_of("mission: {rate_hz: 1e-12}"), "mission.rate_hz");
}

TEST(Config, TimesInSecondsAreBounded) {
  // Converted to integer nanoseconds (std::int64_t) by the services: 1e300 s would overflow.
  EXPECT_EQ(key_of("plant: {command_timeout_s: 1e300}"), "plant.command_timeout_s");
  EXPECT_EQ(key_of("cruise_regulator: {trigger_time_s: 1e12}"), "cruise_regulator.trigger_time_s");
  EXPECT_EQ(key_of("mission: {post_landing_s: 1e12}"), "mission.post_landing_s");
  EXPECT_EQ(key_of("sim: {lockstep_timeout_s: 1e300}"), "sim.lockstep_timeout_s");
  EXPECT_EQ(key_of("mission: {post_landing_s: 1e9}"), "<no error>");  // the limit itself
}

TEST(Config, DuplicateKeyIsRejectedNamingKeyPathAndLines) {
  const std::string yaml = "version: 1\nsim:\n  duration_s: 10\n  step_ns: 1000000\n  duration_s: 20\n";
  try {
    load_config_string(yaml, "dup.yaml");
    FAIL() << "duplicate key accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "sim.duration_s");
    const std::string what = e.what();
    EXPECT_NE(what.find("duplicate key"), std::string::npos) << what;
    EXPECT_NE(what.find("line 5"), std::string::npos) << what;
    EXPECT_NE(what.find("line 3"), std::string::npos) << what;
  }
  // A repeated section and a flow mapping too.
  EXPECT_EQ(key_of("sim: {duration_s: 1}\nsim: {duration_s: 2}"), "sim");
  EXPECT_EQ(key_of("dds: {domain_id: 1, domain_id: 2}"), "dds.domain_id");
  EXPECT_EQ(key_of("version: 1"), "version");
  // The same name under different parents is not a duplicate.
  EXPECT_EQ(key_of("plant: {ground_contact: true}\noptimizer: {ground_contact: true}"), "<no error>");
}

TEST(Config, EveryKeyIsDocumented) {
  for (const KeyInfo& k : describe_schema()) {
    EXPECT_FALSE(k.unit.empty()) << k.key;
    EXPECT_FALSE(k.description.empty()) << k.key;
    EXPECT_TRUE(k.required || !k.default_value.empty()) << k.key;
  }
}

}  // namespace
}  // namespace ecoflight
