// The mission report: Markdown (phase table, touchdown, energy by model, plans, policies) and the
// CSV files the plotting script (scripts/plot_mission.py) reads. Pure formatting of a Report.
#pragma once

#include <string>

#include "ecoflight/config.hpp"
#include "mission_core.hpp"

namespace ecoflight::mission {

/// The phase table as Markdown (also what ecoflight-mission prints at the end).
std::string phase_table(const Report& r, const Config& cfg);
/// The whole report as Markdown. `time_mode` is "lockstep" or "realtime".
std::string report_markdown(const Report& r, const Config& cfg, const std::string& time_mode);
/// Writes report.md, summary.csv, phases.csv, timeline.csv, plans.csv and the flown plans
/// (takeoff_plan.csv, landing_plan.csv: t_s, 16 states, 4 controls, power_W) into `dir`.
/// Throws std::runtime_error when a file cannot be written.
void write_report(const std::string& dir, const Report& r, const Config& cfg, const std::string& time_mode);

}  // namespace ecoflight::mission
