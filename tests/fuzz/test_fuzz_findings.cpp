// Regression tests of what the fuzz targets found (docs/reliability.md, "Bad input, fuzzed"),
// one per finding, each failing before its fix.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ecoflight/config.hpp"
#include "plant_core.hpp"
#include "problem_flags.hpp"

namespace ecoflight {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// fuzz_problem_flags: `custom --x0 free,...` (or nan, inf) gave a NaN initial state that
// ecoflight-plan handed to Ipopt; the service rejects it, the offline planner did not.
TEST(FuzzFindings, PlannerX0MustBeFiniteAndXfFiniteOrFree) {
  trajopt::ProblemFlags f;
  f.mode = "custom";
  const std::string zeros = "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
  trajopt::Problem p;
  std::string err;
  for (const char* bad : {"free", "nan", "inf", "-inf"}) {
    f.x0 = std::string(bad) + ",0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
    f.xf = zeros;
    EXPECT_FALSE(trajopt::make_problem(f, 50, p, err)) << "--x0 " << f.x0;
    EXPECT_NE(err.find("--x0 entry 1"), std::string::npos) << err;
  }
  f.x0 = zeros;
  f.xf = "inf,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0";
  EXPECT_FALSE(trajopt::make_problem(f, 50, p, err));
  EXPECT_NE(err.find("--xf entry 1"), std::string::npos) << err;
  f.xf = "free,0,0,0,0,0,0,0,0,0,0,0,0,0,0,nan";  // free final entries stay allowed
  ASSERT_TRUE(trajopt::make_problem(f, 50, p, err)) << err;
  EXPECT_TRUE(std::isnan(p.xf[0]) && std::isnan(p.xf[15]));
}

Config plant_config() {
  Config c = default_config();
  c.cosim.plant.initial_airspeed_mps = 10.0;
  return c;
}

// fuzz_plant_commands: an airspeed command of 1e300 m/s was taken as the set-point and the next
// step failed in CVODE (the plant would exit 12); the same through a cruise ModeCommand.
TEST(FuzzFindings, PlantRefusesAbsurdAirspeedsAndKeepsFlying) {
  const Config c = plant_config();
  PlantCore p(Vehicle::from(c.params), c.cosim);
  ASSERT_EQ(p.mode(), PlantMode::Cruise);
  p.on_airspeed_command(1e300, p.clock().time_ns());
  p.on_airspeed_command(PlantCore::kMaxAirspeedCommand_mps + 1.0, p.clock().time_ns());
  EXPECT_EQ(p.sample().airspeed_setpoint_mps, 10.0);
  ModeRequest cruise;
  cruise.mode = PlantMode::Cruise;
  cruise.phase = PlantPhase::Cruise;
  cruise.altitude_m = 200.0;
  cruise.airspeed_mps = 1e300;
  p.on_mode_command(cruise);
  EXPECT_EQ(p.sample().airspeed_setpoint_mps, 10.0);
  for (int i = 0; i < 100; ++i) {
    p.on_airspeed_command(10.0, p.clock().time_ns());
    ASSERT_NO_THROW(p.step()) << "step " << i;
  }
  EXPECT_NEAR(p.sample().airspeed_mps, 10.0, 0.05);
  p.on_airspeed_command(PlantCore::kMaxAirspeedCommand_mps, p.clock().time_ns());  // the bound itself is a command
  EXPECT_EQ(p.sample().airspeed_setpoint_mps, PlantCore::kMaxAirspeedCommand_mps);
}

// fuzz_plant_commands: a reference with a NaN (or inf) state, control or time was stored, and
// tracking it made the state non-finite at the next step (the plant would exit 12).
TEST(FuzzFindings, PlantRefusesReferencesWithNonFiniteNodes) {
  const Config c = plant_config();
  PlantCore p(Vehicle::from(c.params), c.cosim);
  auto reference = [&](std::uint64_t id) {
    TrajectoryReference r;
    r.request_id = id;
    for (int i = 0; i < 5; ++i) {
      r.times_s.push_back(0.1 * i);
      r.states.push_back(p.sample().x);
      r.controls.push_back({0.0, 0.0, 0.0, 0.0});
    }
    return r;
  };
  auto bad_state = reference(1);
  bad_state.states[2][sx::Z] = kNaN;
  EXPECT_THROW(p.on_trajectory(bad_state), std::invalid_argument);
  auto bad_control = reference(2);
  bad_control.controls[4][0] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(p.on_trajectory(bad_control), std::invalid_argument);
  auto bad_time = reference(3);
  bad_time.times_s[4] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(p.on_trajectory(bad_time), std::invalid_argument);
  ModeRequest track;
  track.mode = PlantMode::Trajectory;
  track.phase = PlantPhase::Landing;
  track.trajectory_request_id = 1;
  p.on_mode_command(track);
  EXPECT_NE(p.mode(), PlantMode::Trajectory) << "a refused reference is tracked";
  for (int i = 0; i < 50; ++i) ASSERT_NO_THROW(p.step()) << "step " << i;
  ASSERT_NO_THROW(p.on_trajectory(reference(4)));  // a finite one is still taken
}

// wire_fuzz: the plant's queue of mode commands was applied front to back while due, so one
// command for a far-future step (a hostile or corrupt ModeCommand) blocked every later one.
TEST(FuzzFindings, AModeCommandForAFarFutureStepDoesNotBlockTheOnesDueNow) {
  const Config c = plant_config();
  PlantCore p(Vehicle::from(c.params), c.cosim);
  ModeRequest hold;
  hold.mode = PlantMode::Hold;
  hold.altitude_m = 200.0;
  ModeRequest land = hold;
  land.mode = PlantMode::Land;
  land.phase = PlantPhase::Landing;
  p.queue_mode_command(std::numeric_limits<std::uint64_t>::max(), 1, land);
  p.queue_mode_command(p.clock().step() + 3, 2, hold);
  p.queue_mode_command(p.clock().step(), 3, hold);
  EXPECT_EQ(p.apply_due_commands(), 1);
  EXPECT_EQ(p.mode(), PlantMode::Hold);
  for (int i = 0; i < 3; ++i) p.step();
  EXPECT_EQ(p.apply_due_commands(), 1) << "the command for step 3 waits behind the far-future one";
  EXPECT_EQ(p.apply_due_commands(), 0);
  EXPECT_EQ(p.mode(), PlantMode::Hold);
}

// fuzz_plant_commands: the controller wrapped a heading error into [-pi, pi] by subtracting 2 pi
// in a loop, which never ended for a cruise heading of 1e300 rad: the plant hung in step().
TEST(FuzzFindings, AnAbsurdHeadingDoesNotHangTheController) {
  const Config c = plant_config();
  PlantCore p(Vehicle::from(c.params), c.cosim);
  ModeRequest cruise;
  cruise.mode = PlantMode::Cruise;
  cruise.phase = PlantPhase::Cruise;
  cruise.altitude_m = 200.0;
  cruise.airspeed_mps = 10.0;
  cruise.heading_rad = 1e300;
  p.on_mode_command(cruise);
  for (int i = 0; i < 20; ++i) {
    p.on_airspeed_command(10.0, p.clock().time_ns());
    ASSERT_NO_THROW(p.step());
  }
  for (double v : p.sample().x) EXPECT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace ecoflight
