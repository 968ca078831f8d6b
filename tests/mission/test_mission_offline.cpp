// The whole delivery flight in one process (offline_mission.hpp): the paper's route with the
// default mission config, against the targets.
#include <gtest/gtest.h>

#include <iostream>

#include "ecoflight/config.hpp"
#include "mission_report.hpp"
#include "offline_mission.hpp"

namespace ecoflight {
namespace {

TEST(MissionOffline, PaperRouteLandsOnThePad) {
  const Config cfg = load_config_file(ECOFLIGHT_MISSION_CONFIG);
  const auto r = test_support::run_offline_mission(cfg);
  std::cout << mission::phase_table(r.report, cfg) << std::endl;
  for (const auto& p : r.report.plans)
    std::cout << p.request.request_id << " " << mission::to_string(p.request.purpose) << (p.request.probe ? " probe" : "") << " tf "
              << p.request.tf_s << " N " << p.request.nodes << " " << mission::to_string(p.status) << " " << p.energy_J << " J, "
              << p.iterations << " it, " << p.solve_time_s << " s" << std::endl;
  std::cout << "touchdown " << r.report.touchdown_position_error_m << " m, " << r.report.touchdown_vertical_speed_mps << " m/s; steps "
            << r.steps << ", wall " << r.wall_s << " s; plant E " << r.plant.energy_cvode_eq28_J << " monitor " << r.energy.energy_eq28_J
            << std::endl;
  ASSERT_EQ(r.phase, mission::Phase::Landed) << r.report.end_reason;
  EXPECT_LE(r.report.touchdown_position_error_m, 0.5);
  EXPECT_LE(r.report.touchdown_vertical_speed_mps, 0.5);
}

}  // namespace
}  // namespace ecoflight

namespace ecoflight {
namespace {

/// Flies an optimizer plan in the plant (trajectory mode from its x0), then hands over to land mode
/// at its end; returns the plant's touchdown record.
Touchdown fly_plan(const Config& cfg, const trajopt::Solution& sol) {
  Config c = cfg;
  c.cosim.plant.initial_mode = "hold";
  PlantCore p(Vehicle::from(c.params), c.cosim);
  p.reset_state(sol.x.front());
  TrajectoryReference ref;
  ref.request_id = 1;
  ref.start_time_ns = 0;
  ref.times_s = sol.t_s;
  for (const auto& x : sol.x) {
    std::array<double, 16> a{};
    for (int i = 0; i < 16; ++i) a[static_cast<std::size_t>(i)] = x[i];
    ref.states.push_back(a);
  }
  for (const auto& u : sol.u) ref.controls.push_back({u[0], u[1], u[2], u[3]});
  p.on_trajectory(ref);
  ModeRequest m{PlantMode::Trajectory, PlantPhase::Landing, 0.0, 0.0, 0.0};
  m.trajectory_request_id = 1;
  p.on_mode_command(m);
  for (int k = 0; k < 3000 && p.touchdown().count == 0; ++k) p.step();
  return p.touchdown();
}

TEST(MissionOffline, ThePaperFormLandingPlansCannotBeFlownToASoftTouchdown) {
  // Why the mission plans to a gate above the pad (docs/mission.md): the paper's landing (eqs.
  // 32-33, tf 22 s) ends at rest on the pad, and the plant flies it closely, but
  //  - with the eq. (17) incentive, gravity fades within ~1.5 m of the pad (tanh(k |dp|^2 / 2)),
  //    and the plan relies on it: the real vehicle, braking at full thrust, hits the pad at ~3 m/s;
  //  - without it, the plan skims the frictionless ground support and reaches it moving sideways.
  const Config cfg = load_config_file(ECOFLIGHT_MISSION_CONFIG);
  const trajopt::TrajectoryOptimizer opt(Vehicle::from(cfg.params), cfg.optimizer);
  const auto with = opt.solve(trajopt::paper_landing(22.0, true));
  ASSERT_TRUE(with.success) << with.status_text;
  const Touchdown a = fly_plan(cfg, with);
  ASSERT_EQ(a.count, 1u);
  std::cout << "incentive plan: touchdown " << a.vertical_speed_mps << " m/s down, " << a.horizontal_speed_mps << " m/s sideways, "
            << std::hypot(a.position_m[0] - 6070.21, a.position_m[1]) << " m from the pad" << std::endl;
  EXPECT_GT(a.vertical_speed_mps, 2.0);
  const auto without = opt.solve(trajopt::paper_landing(22.0, false));
  ASSERT_TRUE(without.success) << without.status_text;
  const Touchdown b = fly_plan(cfg, without);
  ASSERT_EQ(b.count, 1u);
  std::cout << "no-incentive plan: touchdown " << b.vertical_speed_mps << " m/s down, " << b.horizontal_speed_mps << " m/s sideways, "
            << std::hypot(b.position_m[0] - 6070.21, b.position_m[1]) << " m from the pad" << std::endl;
  EXPECT_GT(b.horizontal_speed_mps, 1.0);  // an inelastic skid stop: no landing gear takes that
}

TEST(MissionOffline, TwoRunsAreBitIdentical) {
  const Config cfg = load_config_file(ECOFLIGHT_MISSION_CONFIG);
  const auto a = test_support::run_offline_mission(cfg), b = test_support::run_offline_mission(cfg);
  EXPECT_EQ(a.plant.energy_cvode_eq28_J, b.plant.energy_cvode_eq28_J);
  EXPECT_EQ(a.plant.x, b.plant.x);
  EXPECT_EQ(a.energy.energy_eq28_J, b.energy.energy_eq28_J);
  EXPECT_EQ(a.report.final_step, b.report.final_step);
}

}  // namespace
}  // namespace ecoflight
