// The problem flags that both planners take (ecoflight-plan offline, ecoflight-plan-client over
// DDS), declared and turned into a Problem in one place.
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "ecoflight/trajopt/trajectory_optimizer.hpp"
#include "ecoflight/trajopt/trajectory_service.hpp"

namespace ecoflight::trajopt {

struct ProblemFlags {
  std::string mode = "landing";             // takeoff (eqs. 30-31), landing (eqs. 32-33) or custom
  double tf_s = 22.0;                       // horizon
  int nodes = 0;                            // 0 = the default the caller passes to make_problem
  std::string incentive = "default";        // on, off or default (on for landing)
  double mass_kg = 0.0;                     // total mass; 0 = config
  double takeoff_motor_speed_radps = 912.32;
  std::string x0, xf;                       // custom: 16 comma-separated values each
  std::vector<double> wind_mps;             // steady wind the plan assumes, earth x y z [m/s] (empty: calm)
  std::vector<std::string> motor_windows;   // "START,END,MAX" each [s, s, rad/s]
  bool free_fall = false;                   // add kForcedFreeFall
};

/// A CLI11 check for a number flag: finite and >= lo (> lo when `strict`). A value outside is a
/// usage error naming the flag (CLI11 prefixes its name), never replaced by a default.
inline CLI::Validator finite_at_least(double lo, bool strict) {
  const std::string bound = (strict ? "> " : ">= ") + CLI::detail::to_string(lo);
  return CLI::Validator(
      [lo, strict, bound](std::string& text) -> std::string {
        double v = 0.0;
        if (!CLI::detail::lexical_cast(text, v) || !std::isfinite(v) || (strict ? !(v > lo) : !(v >= lo)))
          return "got '" + text + "', expected a finite number " + bound;
        return {};
      },
      "NUMBER " + bound);
}

inline void add_problem_flags(CLI::App& app, ProblemFlags& f) {
  app.add_option("mode", f.mode, "takeoff (eqs. 30-31), landing (eqs. 32-33) or custom (--x0/--xf)")
      ->check(CLI::IsMember({"takeoff", "landing", "custom"}));
  app.add_option("--tf", f.tf_s, "Horizon tf [s]")->check(finite_at_least(0.0, true));
  app.add_option("-N,--nodes", f.nodes, "Collocation nodes (default: optimizer.nodes)")
      ->check(CLI::Range(static_cast<int>(TrajectoryService::kMinNodes), static_cast<int>(TrajectoryService::kMaxNodes)));
  app.add_option("--incentive", f.incentive, "Landing incentive of eq. (17): on, off or default (on for landing)")
      ->check(CLI::IsMember({"on", "off", "default"}));
  app.add_option("--mass", f.mass_kg, "Total mass [kg]; sets the body mass m1 = mass - m2 - m3 (0 = config)")
      ->check(finite_at_least(0.0, false));
  app.add_option("--takeoff-motor-speed", f.takeoff_motor_speed_radps, "Take-off x0 motor speed [rad/s] (paper: 912.32)")
      ->check(finite_at_least(0.0, false));
  app.add_option("--x0", f.x0, "custom: 16 comma-separated initial states");
  app.add_option("--xf", f.xf, "custom: 16 comma-separated final states ('free' leaves one free)");
  app.add_option("--wind", f.wind_mps, "Steady wind the plan assumes, earth frame: X,Y,Z [m/s] (default: calm air, the paper)")
      ->delimiter(',')
      ->expected(3);
  app.add_option("--motor-window", f.motor_windows,
                 "Bound all motor speeds on a time window: START,END,MAX [s,s,rad/s] (repeatable), e.g. 0.3,2,5 forces a free fall")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_flag("--free-fall", f.free_fall, "Force the paper's free fall: --motor-window 0.3,2,5");
}

/// "START,END,MAX" -> a window (three finite numbers); false with `err` naming the flag otherwise.
/// Its range is checked against the problem (motor_window_error) in make_problem.
inline bool parse_motor_window(const std::string& text, MotorSpeedWindow& w, std::string& err) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    double d = 0.0;
    if (!CLI::detail::lexical_cast(cell, d) || !std::isfinite(d)) {
      err = "--motor-window '" + text + "': '" + cell + "' is not a finite number";
      return false;
    }
    v.push_back(d);
  }
  if (v.size() != 3) {
    err = "--motor-window '" + text + "': expected START,END,MAX";
    return false;
  }
  w = MotorSpeedWindow{v[0], v[1], v[2]};
  return true;
}

/// The Problem the flags describe; false with `err` set on a usage error. nodes = flags.nodes,
/// or `default_nodes` when the flag was not given (its check rejects a given value below 3).
inline bool make_problem(const ProblemFlags& f, int default_nodes, Problem& problem, std::string& err) {
  problem = Problem{};
  if (f.mode == "takeoff") problem = paper_takeoff(f.tf_s, f.takeoff_motor_speed_radps);
  if (f.mode == "landing") problem = paper_landing(f.tf_s, true);
  if (f.mode == "custom") {
    if (f.x0.empty() || f.xf.empty()) {
      err = "custom needs --x0 and --xf";
      return false;
    }
    if (!parse_state_list(f.x0, problem.x0, err) || !parse_state_list(f.xf, problem.xf, err)) return false;
    // parse_state_list reads "free"/"nan" as NaN and std::stod reads "inf": the initial state is
    // fixed and finite, a final entry finite or free (found by tests/fuzz/fuzz_problem_flags).
    for (int i = 0; i < sx::kSize; ++i) {
      if (!std::isfinite(problem.x0[i])) {
        err = "--x0 entry " + std::to_string(i + 1) + " is not a finite number (only --xf entries may be 'free')";
        return false;
      }
      if (std::isinf(problem.xf[i])) {
        err = "--xf entry " + std::to_string(i + 1) + " is infinite (a number, or 'free')";
        return false;
      }
    }
    problem.landing_incentive = false;
  }
  problem.tf_s = f.tf_s;
  problem.nodes = f.nodes > 0 ? f.nodes : default_nodes;
  if (f.incentive == "on") problem.landing_incentive = true;
  if (f.incentive == "off") problem.landing_incentive = false;
  if (!f.wind_mps.empty()) {
    for (double w : f.wind_mps)
      if (!std::isfinite(w) || std::abs(w) > kMaxAirspeed_mps) {
        err = "--wind entries must be finite and within +-" + std::to_string(static_cast<int>(kMaxAirspeed_mps)) + " m/s";
        return false;
      }
    problem.wind_mps = Eigen::Vector3d(f.wind_mps[0], f.wind_mps[1], f.wind_mps[2]);
  }
  for (const std::string& text : f.motor_windows) {
    MotorSpeedWindow w;
    if (!parse_motor_window(text, w, err)) return false;
    if (const auto e = motor_window_error(w, problem)) {
      err = "--motor-window '" + text + "': " + *e;
      return false;
    }
    problem.motor_windows.push_back(w);
  }
  if (f.free_fall) problem.motor_windows.push_back(kForcedFreeFall);
  return true;
}

}  // namespace ecoflight::trajopt
