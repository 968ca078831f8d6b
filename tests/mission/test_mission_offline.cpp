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
