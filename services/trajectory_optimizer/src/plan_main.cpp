// ecoflight-plan: minimum-energy take-off / landing / custom trajectory (paper eq. 29), offline.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <sstream>

#include "ecoflight/config.hpp"
#include "ecoflight/exit_codes.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"
#include "problem_flags.hpp"

int main(int argc, char** argv) {
  using namespace ecoflight;
  using namespace ecoflight::trajopt;
  CLI::App app{"Plan a minimum-energy take-off, landing or custom trajectory (paper eq. 29, Ipopt)."};
  app.set_version_flag("--version", std::string("ecoflight-plan ") + ECOFLIGHT_VERSION);
  ProblemFlags flags;
  std::string config_file, out_csv, warm_csv;
  double warm_offset = 0.0, resolve_from = -1.0;
  int print_level = -1;
  bool quiet = false, timing = false, check = false, multi_start = false, bound_only = false;
  std::string tilt, ipopt_opts, ipopt_warm_opts, guess, linear_solver;
  int coarse_nodes = -1;
  add_problem_flags(app, flags);
  app.add_option("-c,--config", config_file, "ecoflight YAML config file (optimizer.* and vehicle keys)");
  app.add_option("--tilt", tilt, "euler_box or total_tilt (default: optimizer.tilt_constraint)")
      ->check(CLI::IsMember({"euler_box", "total_tilt"}));
  app.add_option("--linear-solver", linear_solver, "KKT solver: stagewise or mumps (default: optimizer.ipopt.linear_solver)")
      ->check(CLI::IsMember({"stagewise", "mumps"}));
  app.add_option("--coarse-nodes", coarse_nodes, "Coarse start on this many nodes, 0 = off (default: optimizer.coarse_nodes)")
      ->check(CLI::Range(0, 20000));
  app.add_option("--initial-guess", guess, "hover or linear (default: optimizer.initial_guess)")
      ->check(CLI::IsMember({"hover", "linear"}));
  app.add_option("--ipopt", ipopt_opts, "Extra Ipopt options 'name=value;name=value' (appended to the config's)");
  app.add_option("--ipopt-warm", ipopt_warm_opts,
                 "Extra Ipopt options for warm re-solves only (--resolve-from, --warm-start with multipliers; appended to optimizer.ipopt.warm_options)");
  app.add_option("--print-level", print_level, "Ipopt print_level (default: optimizer.ipopt.print_level)")->check(CLI::Range(0, 12));
  app.add_option("-o,--output", out_csv, "Write the trajectory CSV here (after a failed solve: Ipopt's last iterate)");
  app.add_option("--warm-start", warm_csv, "Warm start from a trajectory CSV written by this tool");
  app.add_option("--warm-offset", warm_offset, "Time of the warm-start CSV that becomes t = 0 [s]");
  app.add_option("--resolve-from", resolve_from,
                 "After solving, re-solve from the state this many seconds along the solution (to the same xf, "
                 "remaining horizon), warm-started from it with its multipliers, and report both")
      ->check(finite_at_least(0.0, true));
  app.add_flag("--multi-start", multi_start,
               "Solve from several starts (coarse, hover, linear, forced free fall then released, the --warm-start CSV) "
               "and keep the best; prints every start");
  app.add_flag("--bound-only", bound_only, "Print the minimum-time landing bound of the problem and exit without solving");
  app.add_flag("-q,--quiet", quiet, "No per-iteration progress");
  app.add_flag("--timing", timing, "Print Ipopt's timing statistics");
  app.add_flag("--check", check, "Integrate the controls through CVODE and report the differences");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? exit_code::kOk : exit_code::kUsage;
  }

  Config cfg;
  try {
    cfg = config_file.empty() ? default_config() : load_config_file(config_file);
    if (flags.mass_kg > 0.0) {
      auto& d = cfg.params.drone;
      d.body.mass_kg = flags.mass_kg - d.battery.mass_kg - d.payload.mass_kg;
      if (!(d.body.mass_kg > 0.0)) throw ConfigError("drone.body.mass_kg", "--mass leaves no positive body mass");
    }
    if (!tilt.empty()) cfg.optimizer.tilt_constraint = tilt;
    if (!guess.empty()) cfg.optimizer.initial_guess = guess;
    if (!linear_solver.empty()) cfg.optimizer.ipopt.linear_solver = linear_solver;
    if (coarse_nodes >= 0) cfg.optimizer.coarse_nodes = coarse_nodes;
    if (print_level >= 0) cfg.optimizer.ipopt.print_level = print_level;
    if (timing) {
      cfg.optimizer.ipopt.print_timing_statistics = true;
    }
    if (!ipopt_opts.empty()) cfg.optimizer.ipopt.options += ";" + ipopt_opts;
    if (!ipopt_warm_opts.empty()) cfg.optimizer.ipopt.warm_options += ";" + ipopt_warm_opts;
    validate(cfg);
  } catch (const ConfigError& e) {
    std::cerr << "ecoflight-plan: " << e.what() << "\n";
    return exit_code::kConfig;
  }

  Problem problem;
  // nodes stays 0 without -N: the optimizer then uses optimizer.nodes.
  if (std::string err; !make_problem(flags, 0, problem, err)) {
    std::cerr << "ecoflight-plan: " << err << "\n";
    return exit_code::kUsage;
  }

  try {
    if (resolve_from > 0.0) keep_memory_between_solves();  // a second solve follows (docs/performance.md)
    const Vehicle vehicle = Vehicle::from(cfg.params);
    const TrajectoryOptimizer opt(vehicle, cfg.optimizer);
    Solution warm_sol;
    WarmStart warm;
    if (!warm_csv.empty()) {
      warm_sol = read_csv(warm_csv);
      warm.previous = &warm_sol;
      warm.time_offset_s = warm_offset;
      warm.multipliers = false;  // a CSV carries no multipliers
    }
    std::printf("# %s: tf = %g s, N = %d, incentive %s, mass %.4f kg (hover %.2f rad/s), tilt %s, guess %s, KKT %s%s\n",
                flags.mode.c_str(), flags.tf_s, flags.nodes > 0 ? flags.nodes : cfg.optimizer.nodes, problem.landing_incentive ? "on" : "off",
                vehicle.d.mass_kg, vehicle.d.hover_speed_radps, cfg.optimizer.tilt_constraint.c_str(),
                cfg.optimizer.initial_guess.c_str(), cfg.optimizer.ipopt.linear_solver.c_str(), warm_csv.empty() ? "" : " (warm start from CSV)");
    ProgressCallback progress;
    if (!quiet) {
      std::printf("%5s %16s %10s %10s %9s\n", "iter", "objective_J", "inf_pr", "inf_du", "lg(mu)");
      progress = [](const Progress& p) {
        std::printf("%5d %16.6f %10.3e %10.3e %9.2f\n", p.iteration, p.objective, p.inf_pr, p.inf_du,
                    p.mu > 0 ? std::log10(p.mu) : -99.0);
        std::fflush(stdout);
      };
    }
    const bool landing = flags.mode == "landing" || problem.landing_incentive;
    if (landing || bound_only) {
      const LandingBound b = opt.landing_bound(problem);
      std::printf("bound: arrival >= %.3f s, at rest (so tf) >= %.3f s (vertical: at rest %.3f s, within 0.5 m %.3f s, switch %.3f s at %.1f m, %.2f m/s; "
                  "horizontal: within 0.5 m %.3f s, peak %.2f m/s; coupled: within 0.5 m %.3f s, at rest %.3f s; thrust margin %.3f m/s^2, k_d %.5f 1/m, incentive %s)\n",
                  b.arrival_time_s(), b.rest_time_s(), b.vertical.rest_time_s, b.vertical.arrival_time_s, b.vertical.switch_time_s,
                  b.vertical.switch_to_go_m, b.vertical.peak_speed_mps, b.horizontal.arrival_time_s, b.horizontal.peak_speed_mps,
                  b.coupled_arrival_time_s, b.coupled_rest_time_s, b.thrust_margin_mps2, b.drag_per_m, problem.landing_incentive ? "relaxed" : "off");
      if (bound_only) return exit_code::kOk;
    }
    Solution s;
    if (multi_start) {
      MultiStartResult ms = opt.solve_multi_start(problem, warm, quiet ? ProgressCallback{} : progress);
      std::printf("%-17s %-28s %14s %10s %8s %9s\n", "start", "status", "energy_J", "arrival_s", "iter", "time_s");
      for (std::size_t i = 0; i < ms.starts.size(); ++i) {
        const StartOutcome& o = ms.starts[i];
        std::printf("%-17s %-28s %14.3f %10.3f %8d %9.3f%s%s\n", o.name.c_str(), o.status_text.c_str(), o.energy_J, o.arrival_s,
                    o.iterations, o.solve_time_s, o.candidate ? "" : "  (bounded problem)",
                    static_cast<int>(i) == ms.best_index ? "  <- best" : "");
      }
      double lo = 0.0, hi = 0.0;
      int n_ok = 0;
      for (const StartOutcome& o : ms.starts)
        if (o.candidate && o.success) {
          lo = n_ok == 0 ? o.energy_J : std::min(lo, o.energy_J);
          hi = n_ok == 0 ? o.energy_J : std::max(hi, o.energy_J);
          ++n_ok;
        }
      std::printf("multi-start: %d of the candidate starts converged, energy %.3f .. %.3f J (spread %.2f %%), best %s\n", n_ok, lo, hi,
                  n_ok > 0 ? 100.0 * (hi - lo) / lo : 0.0, ms.best_index >= 0 ? ms.starts[static_cast<std::size_t>(ms.best_index)].name.c_str() : "none");
      s = std::move(ms.best);
    } else {
      s = opt.solve(problem, warm, progress);
    }
    std::printf("status: %s\niterations: %d\nenergy_J: %.6f\nsolve_time_s: %.3f\nmax_defect: %.3e\n",
                s.status_text.c_str(), s.iterations, s.energy_J, s.solve_time_s, s.max_defect);
    if (s.coarse_iterations > 0)
      std::printf("coarse start%s: N = %d, %d iterations, %.3f s; then N = %d%s: %d iterations, %.3f s\n",
                  s.coarse_fallback ? " (failed)" : "", cfg.optimizer.coarse_nodes, s.coarse_iterations, s.coarse_solve_time_s,
                  flags.nodes > 0 ? flags.nodes : cfg.optimizer.nodes, s.coarse_fallback ? " cold" : "", s.iterations - s.coarse_iterations,
                  s.solve_time_s - s.coarse_solve_time_s);
    if (landing) std::printf("arrival_time_s (within 0.5 m): %.3f\n", arrival_time_s(s, destination_of(problem), 0.5));
    if (check && s.success) {
      const auto c = check_by_integration(s, opt.model(), opt.power(), opt.dynamics_options(problem));
      std::printf("check: cvode_energy_J %.6f (rel. diff %.3e), max position error %.4f m, final %.4f m, "
                  "max velocity error %.4f m/s, max angle error %.4f rad, max motor speed error %.4f rad/s\n",
                  c.energy_J, c.energy_rel_error, c.max_position_error_m, c.final_position_error_m,
                  c.max_velocity_error_mps, c.max_angle_error_rad, c.max_motor_speed_error_radps);
    }
    if (!s.timing_report.empty()) std::printf("%s\n", s.timing_report.c_str());
    if (resolve_from > 0.0 && s.success) {
      std::size_t k = 0;
      while (k + 1 < s.t_s.size() && s.t_s[k] < resolve_from - 1e-9) ++k;
      Problem again = problem;
      again.x0 = s.x[k];
      again.tf_s = problem.tf_s - s.t_s[k];
      const Solution w = opt.solve(again, WarmStart{&s, s.t_s[k], true}, {});
      std::printf("warm re-solve from t = %.4f s: status: %s iterations: %d energy_J: %.6f solve_time_s: %.3f\n",
                  s.t_s[k], w.status_text.c_str(), w.iterations, w.energy_J, w.solve_time_s);
      if (!w.timing_report.empty()) std::printf("%s\n", w.timing_report.c_str());
    }
    if (!out_csv.empty() && !s.t_s.empty()) {
      write_csv(out_csv, s, opt.power());
      std::printf("wrote %s\n", out_csv.c_str());
    }
    return s.success ? exit_code::kOk : exit_code::kFailure;
  } catch (const ConfigError& e) {
    std::cerr << "ecoflight-plan: " << e.what() << "\n";
    return exit_code::kConfig;
  } catch (const std::invalid_argument& e) {
    std::cerr << "ecoflight-plan: " << e.what() << "\n";
    return exit_code::kUsage;
  } catch (const std::exception& e) {
    std::cerr << "ecoflight-plan: " << e.what() << "\n";
    return exit_code::kFailure;
  }
}
