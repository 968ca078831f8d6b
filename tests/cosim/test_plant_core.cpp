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

TEST(PlantCore, CommandsThatReturnAfterTheFallbackHandBackToCruiseALongerSilenceLands) {
  Config c = cruise_config(10.0);
  c.cosim.plant.command_timeout_s = 2.0;
  c.cosim.plant.command_loss_descent_s = 20.0;
  c.cosim.plant.ground_contact = true;
  {
    PlantCore p(Vehicle::from(c.params), c.cosim);
    run(p, 5.0);  // silent: hover
    ASSERT_EQ(p.mode(), PlantMode::Hold);
    p.on_airspeed_command(11.0, p.clock().time_ns());  // back
    EXPECT_EQ(p.mode(), PlantMode::Cruise);
    EXPECT_EQ(p.sample().phase, PlantPhase::Cruise);
    for (int i = 0; i < 40; ++i) {  // 20 s of commands at 2 Hz: it flies at the commanded speed
      run(p, 0.5);
      p.on_airspeed_command(11.0, p.clock().time_ns());
    }
    EXPECT_EQ(p.mode(), PlantMode::Cruise);
    EXPECT_NEAR(p.sample().airspeed_mps, 11.0, 0.1);
    EXPECT_EQ(p.timeout_fallbacks(), 1);
  }
  {
    PlantCore p(Vehicle::from(c.params), c.cosim);
    run(p, 2.0 + 20.0 + 0.1);  // silent past the timeout and the descent delay: land mode
    EXPECT_EQ(p.mode(), PlantMode::Land);
    run(p, 200.0);  // from 200 m: down, on the ground, motors idle
    EXPECT_TRUE(p.sample().on_ground);
    EXPECT_LT(p.sample().touchdown.vertical_speed_mps, 0.5);
  }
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

TEST(PlantCore, MotorCommandsBeyondTheMotorsAreRefusedAndAStoppedMotorDoesNotReverse) {
  // Found by tests/fuzz: -1e300 rad/s^2 held for one step made CVODE fail.
  Config c = default_config();
  c.cosim.plant.initial_mode = "motor";
  PlantCore p(Vehicle::from(c.params), c.cosim);
  const double w0 = p.sample().x[sx::W1];
  p.on_motor_command({-1e300, 0.0, 0.0, 0.0}, 0);  // refused: the flight controller's 4e4 rad/s^2 limit
  p.on_motor_command({0.0, 4.1e4, 0.0, 0.0}, 0);   // refused
  ASSERT_NO_THROW(run(p, 0.5));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(p.sample().x[sx::W1 + i], w0) << "motor " << i;
  // The fastest allowed deceleration stops motor 1 within 0.03 s; it then stays at rest instead of
  // spinning backwards, and the plant says the motors are saturated.
  p.on_motor_command({-4e4, 0.0, 0.0, 0.0}, 0);
  ASSERT_NO_THROW(run(p, 0.5));
  const auto s = p.sample();
  EXPECT_GE(s.x[sx::W1], -4e4 * 0.01) << "reversed by more than one step's deceleration";
  EXPECT_LE(s.x[sx::W1], 0.0);
  EXPECT_TRUE(s.motor_speed_saturated);
  EXPECT_EQ(s.last_input_radps2[0], 0.0);
  for (int i = 1; i < 4; ++i) EXPECT_EQ(s.x[sx::W1 + i], w0) << "motor " << i;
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

namespace ecoflight {
namespace {

Config ground_config(const std::string& mode, double altitude_m = 200.0) {
  Config c = default_config();
  c.cosim.plant.initial_mode = mode;
  c.cosim.plant.altitude_m = altitude_m;
  c.cosim.plant.ground_contact = true;
  return c;
}

TEST(PlantCoreGround, IdleStartsOnThePadWithTheMotorsAtRestAndStaysThere) {
  Config c = ground_config("idle");
  c.cosim.plant.initial_x_m = 12.0;
  PlantCore p(Vehicle::from(c.params), c.cosim);
  EXPECT_EQ(p.mode(), PlantMode::Idle);
  EXPECT_TRUE(p.on_ground());
  run(p, 2.0);
  const auto s = p.sample();
  EXPECT_EQ(s.x[sx::X], 12.0);
  EXPECT_EQ(s.x[sx::Z], 0.0);
  EXPECT_TRUE(s.on_ground);
  EXPECT_EQ(s.touchdown.count, 0u);  // resting is not an impact
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s.x[sx::W1 + i], 0.0);
  // Eq. (28) at rest: the friction torque's R (T_f / K_T)^2 per motor, about 3 W.
  EXPECT_NEAR(s.energy_cvode_eq28_J, 2.0 * 4 * MotorPowerModel::from(Vehicle::from(c.params)).c0_W, 0.5);
  Config bad = c;
  bad.cosim.plant.ground_contact = false;
  EXPECT_THROW(PlantCore(Vehicle::from(bad.params), bad.cosim), std::invalid_argument);
}

TEST(PlantCoreGround, AnImpactIsInelasticAndRecordedAsATouchdown) {
  // Hovering at 1.5 m, motors stopped: a free fall of 1.5 m, sqrt(2 g h) = 5.4 m/s at impact.
  PlantCore p(Vehicle::from(ground_config("hold", 1.5).params), ground_config("hold", 1.5).cosim);
  p.on_mode_command(ModeRequest{PlantMode::Idle, PlantPhase::Landing, 0.0, 0.0, 0.0});
  run(p, 2.0);
  const auto s = p.sample();
  EXPECT_EQ(s.touchdown.count, 1u);
  EXPECT_NEAR(s.touchdown.vertical_speed_mps, std::sqrt(2 * 9.807 * 1.5), 0.4);  // the motors spin down over ~0.1 s
  EXPECT_TRUE(s.on_ground);
  EXPECT_EQ(s.x[sx::Z], 0.0);
  EXPECT_EQ(s.x[sx::VZ], 0.0);
  EXPECT_EQ(s.x[sx::PHI], 0.0);
  EXPECT_EQ(s.x[sx::THETA], 0.0);
  run(p, 1.0);
  EXPECT_EQ(p.sample().touchdown.count, 1u);
}

TEST(PlantCoreGround, LandModeSlowsTowardsTheGroundTouchesDownAtItsProfileSpeedAndStops) {
  Config c = ground_config("hold", 10.0);
  PlantCore p(Vehicle::from(c.params), c.cosim);
  ModeRequest land{PlantMode::Land, PlantPhase::Landing, 0.0, 0.0, 0.0};
  land.target_x_m = 0.4, land.target_y_m = -0.3;
  p.on_mode_command(land);
  double min_vz_above_5m = 0.0;
  for (int i = 0; i < 3000 && p.mode() != PlantMode::Idle; ++i) {
    p.step();
    if (p.sample().x[sx::Z] > 5.0) min_vz_above_5m = std::min(min_vz_above_5m, p.sample().x[sx::VZ]);
  }
  const auto s = p.sample();
  ASSERT_EQ(p.mode(), PlantMode::Idle) << "land mode did not reach the ground in 30 s";
  EXPECT_EQ(s.touchdown.count, 1u);
  EXPECT_NEAR(s.touchdown.vertical_speed_mps, c.cosim.plant.land_touchdown_speed_mps, 0.05);
  EXPECT_LT(std::hypot(s.x[sx::X] - 0.4, s.x[sx::Y] + 0.3), 0.05);
  EXPECT_LT(min_vz_above_5m, -1.0);  // faster higher up (cap 1.5 m/s)
  EXPECT_GE(min_vz_above_5m, -c.cosim.plant.land_max_descent_mps - 0.1);
}

TEST(PlantCoreCommands, QueuedModeCommandsApplyAtTheirStepAndRepeatsAreIgnored) {
  const Config c = cruise_config(10.0);
  PlantCore p(Vehicle::from(c.params), c.cosim);
  ModeRequest hold{PlantMode::Hold, PlantPhase::Hover, 200.0, 0.0, 0.0};
  p.queue_mode_command(20, 1, hold);
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ(p.apply_due_commands(), 0);
    EXPECT_EQ(p.mode(), PlantMode::Cruise);
    p.step();
  }
  EXPECT_EQ(p.apply_due_commands(), 1);  // step 20
  EXPECT_EQ(p.mode(), PlantMode::Hold);
  ModeRequest cruise{PlantMode::Cruise, PlantPhase::Cruise, 200.0, 0.0, 9.0};
  p.queue_mode_command(21, 2, cruise);
  p.queue_mode_command(21, 2, cruise);  // the same desired mode again (the mission repeats it every tick)
  p.step();
  EXPECT_EQ(p.apply_due_commands(), 1);
  EXPECT_EQ(p.last_command_id(), 2u);
  p.queue_mode_command(5, 3, hold);  // a command for a past step applies at once
  EXPECT_EQ(p.apply_due_commands(), 1);
  EXPECT_EQ(p.mode(), PlantMode::Hold);
}

/// A reference the plant can fly exactly: its own open-loop response to constant motor
/// accelerations (motor mode), sampled every 0.1 s.
TrajectoryReference own_response(const Config& c, std::uint64_t id) {
  Config m = c;
  m.cosim.plant.initial_mode = "motor";
  PlantCore p(Vehicle::from(m.params), m.cosim);
  TrajectoryReference ref;
  ref.request_id = id;
  const std::array<double, 4> a{12.0, 12.0, 12.0, 12.0};  // a gentle climb
  p.on_motor_command(a, 0);
  for (int i = 0; i <= 30; ++i) {
    ref.times_s.push_back(0.1 * i);
    ref.states.push_back(p.sample().x);
    ref.controls.push_back(a);
    run(p, 0.1);
  }
  return ref;
}

TEST(PlantCoreTracking, ANamedReferenceStartsAtItsOwnTimeWaitsUntilItArrivesAndIsFlownExactly) {
  Config c = default_config();
  c.cosim.plant.initial_mode = "hold";
  TrajectoryReference ref = own_response(c, 42);
  ref.start_time_ns = 500'000'000;  // its t = 0 is the plant's t = 0.5 s
  PlantCore p(Vehicle::from(c.params), c.cosim);
  ModeRequest track{PlantMode::Trajectory, PlantPhase::Takeoff, 0.0, 0.0, 0.0};
  track.trajectory_request_id = 42;
  p.on_mode_command(track);
  EXPECT_EQ(p.mode(), PlantMode::Hold);  // not there yet
  ASSERT_TRUE(p.awaited_trajectory().has_value());
  EXPECT_EQ(*p.awaited_trajectory(), 42u);
  TrajectoryReference other = ref;
  other.request_id = 41;
  p.on_trajectory(other);  // another reply is not the one asked for
  EXPECT_EQ(p.mode(), PlantMode::Hold);
  run(p, 0.5);
  p.on_trajectory(ref);
  EXPECT_EQ(p.mode(), PlantMode::Trajectory);
  EXPECT_FALSE(p.awaited_trajectory().has_value());
  EXPECT_EQ(p.sample().trajectory_request_id, 42u);
  double max_err = 0.0;
  for (int i = 0; i < 300; ++i) {
    p.step();
    const auto s = p.sample();
    const double tau = ns_to_s(s.sim_time_ns) - 0.5;
    const auto j = static_cast<std::size_t>(std::lround(tau / 0.1));
    if (std::abs(tau - 0.1 * static_cast<double>(j)) < 1e-9 && j < ref.states.size())
      max_err = std::max(max_err, std::abs(s.x[sx::Z] - ref.states[j][sx::Z]));
  }
  // The feed-forward (the reference's thrust, attitude and motor accelerations) reproduces it;
  // the feedback has almost nothing to do.
  EXPECT_LT(max_err, 0.01);
  EXPECT_GT(ref.states.back()[sx::Z] - ref.states.front()[sx::Z], 0.2);
}

}  // namespace
}  // namespace ecoflight
