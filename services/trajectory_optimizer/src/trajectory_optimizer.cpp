#include "ecoflight/trajopt/trajectory_optimizer.hpp"

#include <IpIpoptApplication.hpp>
#include <IpRegOptions.hpp>
#include <IpSolveStatistics.hpp>
#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "collocation_nlp.hpp"
#include "stagewise_ldl.hpp"
#include "ecoflight/config.hpp"
#include "ecoflight/integrator.hpp"

namespace ecoflight::trajopt {

namespace {

struct OptionPair {
  std::string name, value;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

/// Parses "name=value;name=value" (empty entries ignored). Throws ConfigError on bad syntax.
std::vector<OptionPair> parse_options(const std::string& text, const char* key) {
  std::vector<OptionPair> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ';')) {
    item = trim(item);
    if (item.empty()) continue;
    const auto eq = item.find('=');
    if (eq == std::string::npos || trim(item.substr(0, eq)).empty() || trim(item.substr(eq + 1)).empty())
      throw ConfigError(key, "expected name=value, got '" + item + "'");
    out.push_back({trim(item.substr(0, eq)), trim(item.substr(eq + 1))});
  }
  return out;
}

bool parse_long(const std::string& s, long& v) {
  char* end = nullptr;
  errno = 0;
  v = std::strtol(s.c_str(), &end, 10);
  return errno == 0 && end && *end == '\0' && end != s.c_str();
}
bool parse_double(const std::string& s, double& v) {
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  return errno == 0 && end && *end == '\0' && end != s.c_str();
}

/// Sets one option with the type Ipopt registered for it. Returns false if the option is unknown,
/// the value does not parse as that type, or Ipopt rejects it (out of range, not a valid choice).
bool set_option(Ipopt::IpoptApplication& app, const std::string& name, const std::string& value) {
  const Ipopt::SmartPtr<const Ipopt::RegisteredOption> reg = app.RegOptions()->GetOption(name);
  if (!Ipopt::IsValid(reg)) return false;
  auto& o = *app.Options();
  long iv = 0;
  double dv = 0.0;
  switch (reg->Type()) {
    case Ipopt::OT_Integer:
      return parse_long(value, iv) && o.SetIntegerValue(name, static_cast<Ipopt::Index>(iv));
    case Ipopt::OT_Number:
      return parse_double(value, dv) && o.SetNumericValue(name, dv);
    case Ipopt::OT_String:
      return o.SetStringValue(name, value);
    default:
      return false;
  }
}

std::string status_name(Ipopt::ApplicationReturnStatus s) {
  using namespace Ipopt;
  switch (s) {
    case Solve_Succeeded: return "Solve_Succeeded";
    case Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Diverging_Iterates: return "Diverging_Iterates";
    case User_Requested_Stop: return "User_Requested_Stop";
    case Feasible_Point_Found: return "Feasible_Point_Found";
    case Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Restoration_Failed: return "Restoration_Failed";
    case Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Invalid_Option: return "Invalid_Option";
    case Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Unrecoverable_Exception: return "Unrecoverable_Exception";
    case NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Insufficient_Memory: return "Insufficient_Memory";
    case Internal_Error: return "Internal_Error";
  }
  return "Unknown_Status";
}

std::filesystem::path temp_file(const char* tag) {
  static std::atomic<int> counter{0};
  return std::filesystem::temp_directory_path() /
         ("ecoflight_ipopt_" + std::string(tag) + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".txt");
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// `warm`: the starting point is a previous solution with its multipliers. Ipopt's defaults
/// would push it 1e-2 into the interior and restart the barrier at mu = 0.1, undoing the warm
/// start, so keep it where it is and start with a small barrier parameter (the config's
/// optimizer.ipopt.options still override these).
Ipopt::SmartPtr<Ipopt::IpoptApplication> make_app(const OptimizerConfig& c, bool warm = false, double warm_mu_init = 1e-6) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto o = app->Options();
  o->SetStringValue("sb", "yes");  // no banner
  o->SetIntegerValue("print_level", c.ipopt.print_level);
  o->SetNumericValue("tol", c.ipopt.tol);
  o->SetIntegerValue("max_iter", c.ipopt.max_iter);
  if (c.ipopt.linear_solver == "stagewise") {
    // Our stage-ordered LDL^T, handed to Ipopt through its MA27 entry points (stagewise_ldl.hpp).
    kkt::install_as_ma27();
    o->SetStringValue("linear_solver", "ma27");
    o->SetStringValue("linear_system_scaling", "none");  // no MC19 here; the user scaling applies
    o->SetNumericValue("ma27_la_init_factor", 1.0);       // the analysis reports exact sizes
    o->SetNumericValue("ma27_liw_init_factor", 1.0);
  } else {
    o->SetStringValue("linear_solver", c.ipopt.linear_solver);
  }
  o->SetIntegerValue("mumps_mem_percent", c.ipopt.mumps_mem_percent);
  o->SetIntegerValue("mumps_pivot_order", c.ipopt.mumps_pivot_order);
  o->SetStringValue("hessian_approximation", c.ipopt.hessian_approximation);
  o->SetStringValue("mu_strategy", c.ipopt.mu_strategy);
  o->SetNumericValue("mu_linear_decrease_factor", c.ipopt.mu_linear_decrease_factor);
  o->SetIntegerValue("min_refinement_steps", c.ipopt.min_refinement_steps);
  if (c.scaling.enabled) o->SetStringValue("nlp_scaling_method", "user-scaling");
  if (c.ipopt.print_timing_statistics) o->SetStringValue("print_timing_statistics", "yes");
  if (warm) {
    o->SetStringValue("warm_start_init_point", "yes");
    for (const char* name : {"warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
                             "warm_start_slack_bound_frac", "warm_start_mult_bound_push"})
      o->SetNumericValue(name, 1e-9);
    o->SetNumericValue("mu_init", warm_mu_init);
  }
  auto apply = [&](const std::string& text, const char* key) {
    for (const auto& [name, value] : parse_options(text, key))
      if (!set_option(*app, name, value)) throw ConfigError(key, "Ipopt rejected option '" + name + "=" + value + "'");
  };
  apply(c.ipopt.options, "optimizer.ipopt.options");
  if (warm) apply(c.ipopt.warm_options, "optimizer.ipopt.warm_options");
  return app;
}

}  // namespace

double Solution::power_W(std::size_t k, const MotorPowerModel& pm) const {
  double p = 0.0;
  for (int i = 0; i < 4; ++i) p += pm.power_W(x[k][sx::W1 + i], u[k][i]);
  return p;
}

Problem paper_takeoff(double tf_s, double takeoff_x0_motor_speed) {
  Problem p;
  p.x0.setZero();
  for (int i = 0; i < 4; ++i) p.x0[sx::W1 + i] = takeoff_x0_motor_speed;
  p.xf.setZero();
  p.xf[sx::X] = 200.0, p.xf[sx::Z] = 200.0, p.xf[sx::VX] = 11.0, p.xf[sx::THETA] = 0.3;
  for (int i = 0; i < 4; ++i) p.xf[sx::W1 + i] = 1172.3;
  p.tf_s = tf_s;
  p.landing_incentive = false;
  return p;
}

Problem paper_landing(double tf_s, bool incentive) {
  Problem p;
  p.x0.setZero();
  p.x0[sx::X] = 5870.21, p.x0[sx::Z] = 200.0, p.x0[sx::VX] = 11.0, p.x0[sx::THETA] = 0.3;
  for (int i = 0; i < 4; ++i) p.x0[sx::W1 + i] = 1172.3;
  p.xf.setZero();
  p.xf[sx::X] = 6070.21;
  p.tf_s = tf_s;
  p.landing_incentive = incentive;
  return p;
}

TrajectoryOptimizer::TrajectoryOptimizer(const Vehicle& vehicle, const OptimizerConfig& config)
    : model_(QuadrotorModel::from(vehicle)),
      power_(MotorPowerModel::from(vehicle)),
      config_(config),
      max_speed_(vehicle.p.motor.max_speed_radps),
      hover_speed_(vehicle.d.hover_speed_radps),
      incentive_k_(vehicle.p.landing.incentive_decay_rate_pm2) {
  make_app(config_);        // validates optimizer.ipopt.options now rather than at the first solve
  make_app(config_, true);  // and optimizer.ipopt.warm_options
}

DynamicsOptions TrajectoryOptimizer::dynamics_options(const Problem& p) const {
  DynamicsOptions o;
  o.drag = body_drag_from_name(config_.drag);
  o.ground_contact = config_.ground_contact;
  o.ground_contact_height_m = config_.ground_contact_height_m;
  o.ground_force_smoothing_mps2 = config_.ground_force_smoothing_mps2;
  o.landing_incentive = p.landing_incentive;
  o.incentive_decay_rate_pm2 = incentive_k_;
  o.destination_m = p.destination_m.allFinite() ? p.destination_m : Eigen::Vector3d(p.xf[sx::X], p.xf[sx::Y], p.xf[sx::Z]);
  o.wind_mps = p.wind_mps;
  return o;
}

LandingBound TrajectoryOptimizer::landing_bound(const Problem& p) const {
  const Eigen::Vector3d dest = destination_of(p);
  LandingBoundInput in;
  const Eigen::Vector3d d = dest - p.x0.segment<3>(sx::X);
  const Eigen::Vector3d v = p.x0.segment<3>(sx::VX);
  in.height_m = std::max(0.0, -d.z());
  in.vertical_speed_mps = std::max(0.0, -v.z());
  const Eigen::Vector2d dh(d.x(), d.y());
  // The drag is per earth axis (v_x |v_x|, v_y |v_y|): along x or y it is the 1-D drag of the
  // bound; along a diagonal it is not, and the horizontal axis is left out (the bound stays valid,
  // only weaker). The paper's landings run along x.
  const bool along_an_axis = std::abs(dh.x()) <= 1e-9 * dh.norm() || std::abs(dh.y()) <= 1e-9 * dh.norm();
  in.horizontal_distance_m = along_an_axis ? dh.norm() : 0.0;
  in.horizontal_speed_mps = in.horizontal_distance_m > 0.0 ? std::max(0.0, v.head<2>().dot(dh) / dh.norm()) : 0.0;
  in.max_tilt_rad = largest_total_tilt_rad(config_.tilt_constraint != "total_tilt", config_.max_tilt_rad);
  in.incentive = p.landing_incentive;
  in.incentive_decay_rate_pm2 = incentive_k_;
  return landing_time_bound(model_, body_drag_from_name(config_.drag), max_speed_, in);
}

std::optional<std::string> motor_window_error(const MotorSpeedWindow& w, const Problem& p) {
  const auto num = [](double v) {
    std::ostringstream o;
    o.precision(10);
    o << v;
    return o.str();
  };
  if (!std::isfinite(w.start_s) || !std::isfinite(w.end_s) || !std::isfinite(w.max_speed_radps))
    return "start, end and bound must be finite, got " + num(w.start_s) + ", " + num(w.end_s) + ", " + num(w.max_speed_radps);
  if (w.start_s < 0.0 || w.end_s < w.start_s) return "needs 0 <= start <= end, got " + num(w.start_s) + " .. " + num(w.end_s);
  if (w.max_speed_radps < 0.0) return "the bound must be >= 0 rad/s, got " + num(w.max_speed_radps);
  for (int m = 0; m < 4; ++m) {
    const std::string motor = "w" + std::to_string(m + 1);
    const double at_start = p.x0[sx::W1 + m], at_end = p.xf[sx::W1 + m];
    if (w.start_s <= 0.0 && at_start > w.max_speed_radps)
      return "covers t = 0, where x0's motor speed " + motor + " = " + num(at_start) + " rad/s is above its bound " + num(w.max_speed_radps);
    if (w.end_s >= p.tf_s && !std::isnan(at_end) && at_end > w.max_speed_radps)
      return "covers t = tf, where xf's motor speed " + motor + " = " + num(at_end) + " rad/s is above its bound " + num(w.max_speed_radps);
  }
  return std::nullopt;
}

namespace {

void validate(const Problem& p, int N, double max_speed, const OptimizerConfig& c) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("trajectory problem: " + what); };
  if (!std::isfinite(p.tf_s) || p.tf_s <= 0.0) bad("tf must be finite and > 0");
  if (N < 3 || N > 20000) bad("nodes must be in [3, 20000], got " + std::to_string(N));
  const bool box = c.tilt_constraint != "total_tilt";
  auto check = [&](const QuadState<double>& x, const char* name, bool allow_nan) {
    for (int i = 0; i < sx::kSize; ++i) {
      if (std::isnan(x[i]) && allow_nan) continue;
      if (!std::isfinite(x[i])) bad(std::string(name) + "[" + std::to_string(i) + "] is not finite");
    }
    auto fixed = [&](int i) { return !std::isnan(x[i]); };
    if (fixed(sx::Z) && x[sx::Z] < 0.0) bad(std::string(name) + ": z < 0");
    for (int i = 0; i < 4; ++i)
      if (fixed(sx::W1 + i) && (x[sx::W1 + i] < 0.0 || x[sx::W1 + i] > max_speed))
        bad(std::string(name) + ": motor speed outside [0, omega_max]");
    const double tol = 1e-12;
    if (box) {
      for (int i : {sx::PHI, sx::THETA})
        if (fixed(i) && std::abs(x[i]) > c.max_tilt_rad + tol) bad(std::string(name) + ": |phi| or |theta| > max_tilt");
    } else if (fixed(sx::PHI) && fixed(sx::THETA) &&
               std::cos(x[sx::PHI]) * std::cos(x[sx::THETA]) < std::cos(c.max_tilt_rad) - tol) {
      bad(std::string(name) + ": total tilt > max_tilt");
    }
  };
  check(p.x0, "x0", false);
  check(p.xf, "xf", true);
  for (std::size_t i = 0; i < p.motor_windows.size(); ++i)
    if (const auto e = motor_window_error(p.motor_windows[i], p)) bad("motor window " + std::to_string(i + 1) + ": " + *e);
  if (p.landing_incentive && !p.destination_m.allFinite() &&
      (std::isnan(p.xf[sx::X]) || std::isnan(p.xf[sx::Y]) || std::isnan(p.xf[sx::Z])))
    bad("the landing incentive needs a fixed final position");
}

}  // namespace

Solution TrajectoryOptimizer::solve(const Problem& problem, const WarmStart& warm, const ProgressCallback& progress) const {
  return solve_with(config_, problem, warm, progress);
}

Solution TrajectoryOptimizer::solve_with(const OptimizerConfig& cfg, const Problem& problem, const WarmStart& warm,
                                         const ProgressCallback& progress) const {
  const int N = problem.nodes > 0 ? problem.nodes : cfg.nodes;
  const int Nc = cfg.coarse_nodes;
  if (Nc >= 3 && N > 2 * Nc && !warm.previous) {
    validate(problem, N, max_speed_, cfg);
    Problem coarse = problem;
    coarse.nodes = Nc;
    const Solution c = solve_once(cfg, coarse, {}, progress);
    double spent_s = c.solve_time_s;
    int spent_it = c.iterations;
    if (c.success) {
      Solution fine = solve_once(cfg, problem, WarmStart{&c, 0.0, true, kCoarseStartMuInit}, progress);
      fine.coarse_iterations = c.iterations;
      fine.coarse_solve_time_s = c.solve_time_s;
      fine.solve_time_s += c.solve_time_s;
      fine.iterations += c.iterations;
      if (fine.success) return fine;
      spent_s = fine.solve_time_s;
      spent_it = fine.iterations;
    }
    // The coarse problem failed (e.g. infeasible), or the fine one from it: solve the fine one
    // cold. The time and iterations spent before count in the result.
    Solution cold = solve_once(cfg, problem, warm, progress);
    cold.coarse_fallback = true;
    cold.coarse_iterations = spent_it;
    cold.coarse_solve_time_s = spent_s;
    cold.solve_time_s += spent_s;
    cold.iterations += spent_it;
    return cold;
  }
  return solve_once(cfg, problem, warm, progress);
}

Solution TrajectoryOptimizer::solve_once(const OptimizerConfig& cfg, const Problem& problem, const WarmStart& warm,
                                         const ProgressCallback& progress) const {
  const int N = problem.nodes > 0 ? problem.nodes : cfg.nodes;
  validate(problem, N, max_speed_, cfg);
  NlpSetup s{model_, power_, dynamics_options(problem), cfg, problem, N, max_speed_, hover_speed_, &warm, &progress};
  Ipopt::SmartPtr<CollocationNlp> nlp = new CollocationNlp(s);
  const bool warm_mult = warm.previous && warm.multipliers && !warm.previous->lambda.empty();
  auto app = make_app(cfg, warm_mult, warm.mu_init);
  std::filesystem::path timing_file;
  if (cfg.ipopt.print_timing_statistics) {
    timing_file = temp_file("timing");
    app->Options()->SetStringValue("output_file", timing_file.string());
    app->Options()->SetIntegerValue("file_print_level", 3);
  }
  if (app->Initialize("") != Ipopt::Solve_Succeeded) throw std::runtime_error("Ipopt initialisation failed");
  const kkt::OrderingHint hint = nlp->ordering_hint();
  const kkt::ScopedHint scoped_hint(&hint);
  const auto t0 = std::chrono::steady_clock::now();
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  const auto t1 = std::chrono::steady_clock::now();
  Solution r = nlp->result;
  r.status = static_cast<int>(st);
  r.status_text = status_name(st);
  r.success = st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level;
  r.solve_time_s = std::chrono::duration<double>(t1 - t0).count();
  if (Ipopt::IsValid(app->Statistics())) r.iterations = app->Statistics()->IterationCount();
  if (!timing_file.empty()) {
    app = nullptr;  // closes the journal file
    const std::string text = slurp(timing_file);
    const auto pos = text.find("Timing Statistics");
    r.timing_report = pos == std::string::npos ? text : text.substr(pos);
    std::filesystem::remove(timing_file);
  }
  return r;
}

MultiStartResult TrajectoryOptimizer::solve_multi_start(const Problem& problem, const WarmStart& warm,
                                                       const ProgressCallback& progress) const {
  const int N = problem.nodes > 0 ? problem.nodes : config_.nodes;
  validate(problem, N, max_speed_, config_);
  const Eigen::Vector3d dest = destination_of(problem);
  MultiStartResult r;
  auto record = [&](const std::string& name, Solution s, bool candidate) {
    StartOutcome o;
    o.name = name;
    o.candidate = candidate;
    o.success = s.success;
    o.status_text = s.status_text;
    o.energy_J = s.energy_J;
    o.iterations = s.iterations;
    o.solve_time_s = s.solve_time_s;
    if (dest.allFinite() && !s.t_s.empty()) o.arrival_s = arrival_time_s(s, dest, 0.5);
    r.starts.push_back(o);
    const bool better = candidate && s.success && (r.best_index < 0 || s.energy_J < r.best.energy_J);
    if (better) r.best_index = static_cast<int>(r.starts.size()) - 1;
    if (better || (r.best_index < 0 && r.starts.size() == 1)) r.best = std::move(s);
  };
  OptimizerConfig coarse = config_;
  if (coarse.coarse_nodes < 3) coarse.coarse_nodes = 125;
  record("coarse", solve_with(coarse, problem, {}, progress), true);
  OptimizerConfig cold = config_;
  cold.coarse_nodes = 0;
  cold.initial_guess = "hover";
  record("hover", solve_with(cold, problem, {}, progress), true);
  cold.initial_guess = "linear";
  record("linear", solve_with(cold, problem, {}, progress), true);
  const bool descends = !std::isnan(problem.xf[sx::Z]) && problem.xf[sx::Z] < problem.x0[sx::Z] - 1.0;
  if (descends && problem.tf_s > kForcedFreeFall.end_s) {
    Problem forced = problem;
    forced.motor_windows.push_back(kForcedFreeFall);
    Solution f = solve_with(coarse, forced, {}, progress);
    const bool ok = f.success;
    // Released twice: the problem asked, started from the forced solution (1) primal only, (2)
    // with its multipliers and the barrier at 1e-4. They find different optima (tf = 22 s: 32,224.9
    // against 32,271.0 J; tf = 30 s without the incentive: 29,053.7 against 27,497.1 J), so both run.
    Solution released, released_mult;
    if (ok) {
      released = solve_with(config_, problem, WarmStart{&f, 0.0, false}, progress);
      released_mult = solve_with(config_, problem, WarmStart{&f, 0.0, true, kCoarseStartMuInit}, progress);
    }
    record("free_fall_forced", std::move(f), false);
    if (ok) {
      record("free_fall", std::move(released), true);
      record("free_fall_mult", std::move(released_mult), true);
    }
  }
  if (warm.previous) record("warm", solve_with(config_, problem, warm, progress), true);
  return r;
}

int TrajectoryOptimizer::check_derivatives(const Problem& problem, std::string* report, double perturbation,
                                           double tolerance) const {
  const int N = problem.nodes > 0 ? problem.nodes : config_.nodes;
  validate(problem, N, max_speed_, config_);
  const WarmStart warm{};
  const ProgressCallback progress{};
  NlpSetup s{model_, power_, dynamics_options(problem), config_, problem, N, max_speed_, hover_speed_, &warm, &progress};
  Ipopt::SmartPtr<CollocationNlp> nlp = new CollocationNlp(s);
  auto app = make_app(config_);
  const auto file = temp_file("derivcheck");
  auto o = app->Options();
  o->SetStringValue("derivative_test", "second-order");
  o->SetNumericValue("derivative_test_perturbation", perturbation);
  o->SetNumericValue("derivative_test_tol", tolerance);
  o->SetIntegerValue("max_iter", 0);
  o->SetIntegerValue("print_level", 0);
  o->SetStringValue("output_file", file.string());
  o->SetIntegerValue("file_print_level", 5);
  if (app->Initialize("") != Ipopt::Solve_Succeeded) throw std::runtime_error("Ipopt initialisation failed");
  app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  app = nullptr;
  const std::string text = slurp(file);
  std::filesystem::remove(file);
  if (report) *report = text;
  if (text.find("No errors detected by derivative checker") != std::string::npos) return 0;
  std::smatch m;
  if (std::regex_search(text, m, std::regex("Derivative checker detected ([0-9]+) error"))) return std::stoi(m[1]);
  return -1;  // the checker did not run or its output was not recognised
}

void write_csv(const std::string& path, const Solution& s, const MotorPowerModel& pm) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  std::fputs("t_s,x,y,z,vx,vy,vz,phi,theta,psi,phi_dot,theta_dot,psi_dot,w1,w2,w3,w4,a1,a2,a3,a4,power_W\n", f);
  for (std::size_t k = 0; k < s.t_s.size(); ++k) {
    std::fprintf(f, "%.17g", s.t_s[k]);
    for (int i = 0; i < sx::kSize; ++i) std::fprintf(f, ",%.17g", s.x[k][i]);
    for (int i = 0; i < 4; ++i) std::fprintf(f, ",%.17g", s.u[k][i]);
    std::fprintf(f, ",%.17g\n", s.power_W(k, pm));
  }
  if (std::fclose(f) != 0) throw std::runtime_error("error writing " + path);
}

Solution read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::string line;
  std::getline(in, line);
  if (line.rfind("t_s,x,y,z", 0) != 0) throw std::runtime_error(path + ": not a trajectory CSV");
  Solution s;
  while (std::getline(in, line)) {
    if (trim(line).empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    if (v.size() != 22) throw std::runtime_error(path + ": expected 22 columns");
    s.t_s.push_back(v[0]);
    QuadState<double> x;
    QuadInput<double> u;
    for (int i = 0; i < sx::kSize; ++i) x[i] = v[static_cast<std::size_t>(1 + i)];
    for (int i = 0; i < 4; ++i) u[i] = v[static_cast<std::size_t>(17 + i)];
    s.x.push_back(x);
    s.u.push_back(u);
  }
  s.success = !s.t_s.empty();
  return s;
}

IndependentCheck check_by_integration(const Solution& s, const QuadrotorModel& model, const MotorPowerModel& pm,
                                      const DynamicsOptions& options) {
  IndependentCheck c;
  if (s.t_s.size() < 2) return c;
  IntegratorTolerances tol;
  tol.relative = 1e-9;
  tol.absolute = 1e-9;
  QuadrotorIntegrator integ(model, pm, options, tol);
  integ.reset(s.t_s.front(), s.x.front(), 0.0);
  for (std::size_t k = 0; k + 1 < s.t_s.size(); ++k) {
    const double ta = s.t_s[k], tb = s.t_s[k + 1];
    const QuadInput<double> ua = s.u[k], ub = s.u[k + 1];
    integ.advance_with(tb, [=](double t) {
      const double a = std::clamp((t - ta) / (tb - ta), 0.0, 1.0);
      return QuadInput<double>((1.0 - a) * ua + a * ub);
    });
    const QuadState<double>& xi = integ.state();
    const QuadState<double>& xc = s.x[k + 1];
    c.max_position_error_m = std::max(c.max_position_error_m, (xi.segment<3>(sx::X) - xc.segment<3>(sx::X)).norm());
    c.max_velocity_error_mps = std::max(c.max_velocity_error_mps, (xi.segment<3>(sx::VX) - xc.segment<3>(sx::VX)).norm());
    c.max_angle_error_rad =
        std::max(c.max_angle_error_rad, (xi.segment<3>(sx::PHI) - xc.segment<3>(sx::PHI)).cwiseAbs().maxCoeff());
    c.max_motor_speed_error_radps =
        std::max(c.max_motor_speed_error_radps, (xi.segment<4>(sx::W1) - xc.segment<4>(sx::W1)).cwiseAbs().maxCoeff());
  }
  c.final_position_error_m = (integ.state().segment<3>(sx::X) - s.x.back().segment<3>(sx::X)).norm();
  c.energy_J = integ.energy_J();
  c.energy_rel_error = std::abs(c.energy_J - s.energy_J) / std::max(std::abs(s.energy_J), 1e-12);
  return c;
}

double arrival_time_s(const Solution& s, const Eigen::Vector3d& destination, double radius_m) {
  for (std::size_t k = 0; k < s.t_s.size(); ++k) {
    const double d = (s.x[k].segment<3>(sx::X) - destination).norm();
    if (d <= radius_m) {
      if (k == 0) return s.t_s[0];
      const double dp = (s.x[k - 1].segment<3>(sx::X) - destination).norm();
      const double a = (dp - radius_m) / (dp - d);
      return s.t_s[k - 1] + a * (s.t_s[k] - s.t_s[k - 1]);
    }
  }
  return std::numeric_limits<double>::quiet_NaN();
}

Eigen::Vector3d destination_of(const Problem& p) {
  if (p.destination_m.allFinite()) return p.destination_m;
  return Eigen::Vector3d(p.xf[sx::X], p.xf[sx::Y], p.xf[sx::Z]);
}

void keep_memory_between_solves() {
  // Both, or neither helps: a trim threshold alone switches glibc's dynamic mmap threshold off,
  // and every Ipopt vector above 128 KiB is then mapped and unmapped (slower than the default).
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
}

}  // namespace ecoflight::trajopt
