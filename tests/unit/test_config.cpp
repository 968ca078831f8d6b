// The config schema: defaults, derived constants, and errors that name the key.
#include <gtest/gtest.h>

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

TEST(Config, DumpRoundTripsExactly) {
  Config c = default_config();
  c.params.drone.inertia_z_kgm2 = 0.1234567890123;
  c.params.energy.avionics_power_W = 12.5;
  const Config back = load_config_string(dump_config(c));
  EXPECT_EQ(dump_config(back), dump_config(c));
  EXPECT_EQ(back.params.drone.inertia_z_kgm2, 0.1234567890123);
}

TEST(Config, ShippedDefaultFileEqualsBuiltInDefaults) {
  const Config shipped = load_config_file(std::string(ECOFLIGHT_SOURCE_DIR) + "/deploy/config/ecoflight.yaml");
  EXPECT_EQ(dump_config(shipped), dump_config(default_config()));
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
