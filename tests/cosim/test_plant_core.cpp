#include <gtest/gtest.h>

#include <cmath>

#include "ecoflight/config.hpp"
#include "plant_core.hpp"

namespace ecoflight {
namespace {

Config cruise_config(double v0) {
  Config c = default_config();
  c.cosim.plant.initial_airspeed_mps = v0;
  c.cosim.plant.clamp_motor_speed = false;
  return c;
}

void run(PlantCore& p, double seconds, double airspeed_cmd = -1.0) {
  const auto steps = static_cast<int>(std::lround(seconds / ns_to_s(p.clock().step_ns())));
  for (int i = 0; i < steps; ++i) {
    if (airspeed_cmd >= 0.0) p.on_airspeed_command(airspeed_cmd, p.clock().time_ns());
    p.step();
  }
}

TEST(PlantCore, StartsTrimmedAndHoldsCruise) {
  const Config c = cruise_config(12.0);
  PlantCore p(Vehicle::from(c.params), c.cosim);
  EXPECT_EQ(p.mode(), PlantMode::Cruise);
  EXPECT_NEAR(p.sample().airspeed_mps, 12.0, 1e-12);
  run(p, 5.0, 12.0);
  const auto s = p.sample();
  EXPECT_EQ(s.step, 500u);
  EXPECT_EQ(s.sim_time_ns, 5'000'000'000);
  EXPECT_NEAR(s.airspeed_mps, 12.0, 1e-3);
  EXPECT_NEAR(s.x[sx::Z], 200.0, 1e-3);
  EXPECT_NEAR(s.x[sx::Y], 0.0, 1e-3);
  EXPECT_NEAR(s.x[sx::PSI], 0.0, 1e-6);
  EXPECT_NEAR(s.x[sx::X], 60.0, 0.05);
  EXPECT_GT(s.energy_cvode_eq28_J, 0.0);
}

TEST(PlantCore, TracksAnAirspeedStepAtConstantAltitude) {
  const Config c = cruise_config(8.0);
  PlantCore p(Vehicle::from(c.params), c.cosim);
  run(p, 10.0, 12.0);
  const auto s = p.sample();
  EXPECT_NEAR(s.airspeed_mps, 12.0, 0.02);
  EXPECT_NEAR(s.x[sx::Z], 200.0, 0.1);
  EXPECT_NEAR(s.x[sx::Y], 0.0, 0.05);
  EXPECT_EQ(s.airspeed_setpoint_mps, 12.0);
}

TEST(PlantCore, WithoutCommandsHoldsLastAirspeedThenHovers) {
  Config c = cruise_config(10.0);
  c.cosim.plant.command_timeout_s = 2.0;
  PlantCore p(Vehicle::from(c.params), c.cosim);
  run(p, 1.9);  // no commands, inside the timeout: keeps cruising
  EXPECT_EQ(p.mode(), PlantMode::Cruise);
  EXPECT_NEAR(p.sample().airspeed_mps, 10.0, 1e-3);
  run(p, 0.2);
  EXPECT_EQ(p.mode(), PlantMode::Hold);
  EXPECT_EQ(p.timeout_fallbacks(), 1);
  EXPECT_EQ(p.sample().phase, PlantPhase::Hover);
  run(p, 25.0);
  const auto s = p.sample();
  EXPECT_LT(std::hypot(s.x[sx::VX], s.x[sx::VY]), 0.05);  // came to rest
  EXPECT_NEAR(s.x[sx::Z], 200.0, 0.5);
}

TEST(PlantCore, HoldModeHovers) {
  Config c = default_config();
  c.cosim.plant.initial_mode = "hold";
  PlantCore p(Vehicle::from(c.params), c.cosim);
  const Vehicle v = Vehicle::from(c.params);
  EXPECT_NEAR(p.sample().x[sx::W1], v.d.hover_speed_radps, 1e-9);
  run(p, 3.0);
  const auto s = p.sample();
  EXPECT_NEAR(s.x[sx::Z], 200.0, 1e-6);
  EXPECT_NEAR(s.airspeed_mps, 0.0, 1e-6);
  // Eq. (28) at the hover speed, four motors (NOTES: ~529.2 W each): ~2.12 kW for 3 s.
  EXPECT_NEAR(s.energy_cvode_eq28_J, 3.0 * 4 * 529.2, 3.0 * 4 * 0.5);
}

TEST(PlantCore, MotorModeAppliesCommandedAccelerations) {
  Config c = default_config();
  c.cosim.plant.initial_mode = "motor";
  PlantCore p(Vehicle::from(c.params), c.cosim);
  const double w0 = p.sample().x[sx::W1];
  p.on_motor_command({10.0, 10.0, 10.0, 10.0}, 0);
  run(p, 1.0);
  const auto s = p.sample();
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(s.x[sx::W1 + i], w0 + 10.0, 1e-6);
  EXPECT_EQ(s.last_input_radps2[0], 10.0);
}

TEST(PlantCore, TrajectoryModeTracksAReference) {
  Config c = default_config();
  c.cosim.plant.initial_mode = "trajectory";  // holds until the reference arrives
  const Vehicle v = Vehicle::from(c.params);
  PlantCore p(v, c.cosim);
  // Reference: climb 2 m in 4 s at constant speed 0.5 m/s, hover motor speeds, then rest.
  TrajectoryReference ref;
  for (int i = 0; i <= 40; ++i) {
    const double t = 0.1 * i;
    std::array<double, 16> x{};
    x[sx::Z] = 200.0 + 0.5 * t;
    x[sx::VZ] = 0.5;
    for (int k = 0; k < 4; ++k) x[sx::W1 + k] = v.d.hover_speed_radps;
    ref.times_s.push_back(t);
    ref.states.push_back(x);
    ref.controls.push_back({0, 0, 0, 0});
  }
  EXPECT_EQ(p.mode(), PlantMode::Hold);
  p.on_trajectory(ref);
  EXPECT_EQ(p.mode(), PlantMode::Trajectory);
  run(p, 4.0);
  EXPECT_NEAR(p.sample().x[sx::Z], 202.0, 0.25);
  EXPECT_THROW(p.on_trajectory(TrajectoryReference{}), std::invalid_argument);
  ref.times_s[3] = ref.times_s[2];
  EXPECT_THROW(p.on_trajectory(ref), std::invalid_argument);
}

TEST(PlantCore, RejectsNonFiniteCommandsAndInconsistentConfig) {
  Config c = cruise_config(10.0);
  PlantCore p(Vehicle::from(c.params), c.cosim);
  p.on_airspeed_command(std::nan(""), 0);
  p.on_airspeed_command(-3.0, 0);
  EXPECT_EQ(p.sample().airspeed_setpoint_mps, 10.0);
  c.cosim.plant.controller_rate_hz = 300.0;  // 3.33 ms is not a multiple of the 10 ms step
  EXPECT_THROW(PlantCore(Vehicle::from(c.params), c.cosim), std::invalid_argument);
}

TEST(PlantCore, GustDisturbsAndControllerRecovers) {
  Config c = cruise_config(12.0);
  c.cosim.plant.wind.gust_model = "one_cosine";
  c.cosim.plant.wind.gust_amplitude_mps = 3.0;
  c.cosim.plant.wind.gust_start_s = 1.0;
  c.cosim.plant.wind.gust_length_s = 2.0;
  PlantCore p(Vehicle::from(c.params), c.cosim);
  run(p, 2.0, 12.0);
  EXPECT_NEAR(p.sample().wind_mps[0], 3.0, 1e-9);
  EXPECT_GT(std::abs(p.sample().airspeed_mps - 12.0), 0.05);
  run(p, 10.0, 12.0);
  EXPECT_NEAR(p.sample().airspeed_mps, 12.0, 0.02);
  EXPECT_NEAR(p.sample().x[sx::Z], 200.0, 0.2);
}

TEST(PlantCore, IdenticalRunsAreBitIdentical) {
  const Config c = cruise_config(5.0);
  PlantCore a(Vehicle::from(c.params), c.cosim), b(Vehicle::from(c.params), c.cosim);
  for (int i = 0; i < 300; ++i) {
    const double cmd = 5.0 + 0.02 * i;
    a.on_airspeed_command(cmd, a.clock().time_ns());
    b.on_airspeed_command(cmd, b.clock().time_ns());
    a.step();
    b.step();
  }
  EXPECT_EQ(a.sample().energy_cvode_eq28_J, b.sample().energy_cvode_eq28_J);
  EXPECT_EQ(a.sample().x, b.sample().x);
}

}  // namespace
}  // namespace ecoflight

namespace ecoflight {
namespace {

TEST(PlantCore, CrosswindKeepsTheCorridorAndTheAirspeed) {
  Config c = cruise_config(12.0);
  c.cosim.plant.wind.steady_y_mps = 3.0;  // from the side
  PlantCore p(Vehicle::from(c.params), c.cosim);
  run(p, 15.0, 12.0);
  const auto s = p.sample();
  EXPECT_NEAR(s.airspeed_mps, 12.0, 0.02);  // total airspeed, not only its along-track part
  EXPECT_NEAR(s.x[sx::Y], 0.0, 0.05);       // ground track on the corridor line
  EXPECT_NEAR(s.x[sx::VY], 0.0, 0.01);
  EXPECT_NEAR(s.x[sx::Z], 200.0, 0.05);
  EXPECT_NEAR(s.x[sx::PSI], 0.0, 1e-3);     // constant heading
  EXPECT_LT(s.ground_speed_mps, 12.0);      // part of the airspeed goes into the crab
}

}  // namespace
}  // namespace ecoflight

namespace ecoflight {
namespace {

TEST(PlantCore, AReferenceAloneDoesNotLeaveCruiseButAModeRequestUsesIt) {
  const Config c = cruise_config(10.0);
  const Vehicle v = Vehicle::from(c.params);
  PlantCore p(v, c.cosim);
  TrajectoryReference ref;
  for (int i = 0; i < 3; ++i) {
    std::array<double, 16> x{};
    x[sx::Z] = 200.0;
    for (int k = 0; k < 4; ++k) x[sx::W1 + k] = v.d.hover_speed_radps;
    ref.times_s.push_back(i);
    ref.states.push_back(x);
    ref.controls.push_back({0, 0, 0, 0});
  }
  p.on_trajectory(ref);  // e.g. a latched reply from an earlier request
  EXPECT_EQ(p.mode(), PlantMode::Cruise);
  p.on_mode_command(ModeRequest{PlantMode::Trajectory, PlantPhase::Landing, 200.0, 0.0, 0.0});
  EXPECT_EQ(p.mode(), PlantMode::Trajectory);
  EXPECT_EQ(p.sample().phase, PlantPhase::Landing);
  p.on_mode_command(ModeRequest{PlantMode::Cruise, PlantPhase::Cruise, 210.0, 0.0, 8.0});
  EXPECT_EQ(p.mode(), PlantMode::Cruise);
  EXPECT_EQ(p.sample().airspeed_setpoint_mps, 8.0);
}

}  // namespace
}  // namespace ecoflight
