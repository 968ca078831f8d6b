// Minimum-energy take-off and landing: paper eq. (29) by trapezoidal collocation, solved with Ipopt.
//
// Decision variables, node-major (node k = 0..N-1 at t_k = k tf / (N-1)):
//     [x_k (16 states, sx:: order), u_k (4 motor accelerations)]
// Objective: sum over the motors of the time integral of eq. (28), by the trapezoid rule.
// Constraints:
//     defects  x_{k+1} - x_k - h/2 (f(x_k, u_k) + f(x_{k+1}, u_{k+1})) = 0     (16 (N-1) rows)
//     total tilt (option)  cos(phi_k) cos(theta_k) >= cos(max_tilt)           (N rows)
//     bounds   x_0 = x0, x_{N-1} = xf (entries of xf that are NaN are free), 0 <= w_i <= w_max,
//              z >= 0, |phi|, |theta| <= max_tilt (euler_box option).
// Derivatives are exact: hand-derived first and second derivatives of eqs. (12)-(27) (with the
// optional landing incentive and ground contact), checked against automatic differentiation of
// the templated `quadrotor_rhs` and by Ipopt's derivative checker in the tests.
#pragma once

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ecoflight/descent_bound.hpp"
#include "ecoflight/motor.hpp"
#include "ecoflight/optimizer_config.hpp"
#include "ecoflight/params.hpp"
#include "ecoflight/quadrotor.hpp"

namespace ecoflight::trajopt {

/// An upper bound on all four motor speeds over a time window (issue 13): every node with
/// start_s <= t_k <= end_s gets omega_i <= max_speed_radps. The paper's free fall is a window
/// with a bound near zero.
struct MotorSpeedWindow {
  double start_s = 0.0;
  double end_s = 0.0;
  double max_speed_radps = 0.0;
};

/// One boundary-value problem.
struct Problem {
  QuadState<double> x0 = QuadState<double>::Zero();  // all entries fixed
  QuadState<double> xf = QuadState<double>::Zero();  // NaN entries are left free
  double tf_s = 22.0;
  int nodes = 0;                   // 0: the config's optimizer.nodes
  bool landing_incentive = false;  // eq. (17) factor (destination = xf's position) or eq. (34)
  /// Destination of the incentive if not xf's position (NaN = xf's position).
  Eigen::Vector3d destination_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// Steady wind the dynamics assume (earth frame) [m/s]; drag acts on the air-relative velocity.
  /// Zero is the paper's calm air.
  Eigen::Vector3d wind_mps = Eigen::Vector3d::Zero();
  /// Bounds on the motor speeds over time windows (none: the paper's 0 <= omega <= omega_max).
  std::vector<MotorSpeedWindow> motor_windows;
};

/// The window multi-start forces for its free-fall start: motors at most 5 rad/s on 0.3-2.0 s
/// (the paper's Fig. 9 shows them at zero for about 2 s; 0.3 s lets them spin down from x0's
/// speed first). The free fall is requested explicitly as such a window.
inline constexpr MotorSpeedWindow kForcedFreeFall{0.3, 2.0, 5.0};

/// What is wrong with `w` as a motor window of `p` (nullopt: nothing): an entry that is not finite,
/// not 0 <= start <= end, a bound below 0, or a window over t = 0 (t = tf) whose bound is below
/// x0's (a fixed xf's) motor speed. The one rule for the optimizer, the service and the CLIs.
std::optional<std::string> motor_window_error(const MotorSpeedWindow& w, const Problem& p);

/// The paper's cases (eqs. 30-33), built for a vehicle. `takeoff_x0_motor_speed` defaults to the
/// paper's printed 912.32 rad/s.
Problem paper_takeoff(double tf_s = 22.0, double takeoff_x0_motor_speed = 912.32);
Problem paper_landing(double tf_s = 22.0, bool incentive = true);

/// One row of Ipopt's progress.
struct Progress {
  int iteration;
  double objective;        // unscaled energy [J]
  double inf_pr;           // primal infeasibility (Ipopt's, scaled problem)
  double inf_du;           // dual infeasibility
  double mu;               // barrier parameter
};
using ProgressCallback = std::function<void(const Progress&)>;

struct Solution {
  int status = -100;           // Ipopt::ApplicationReturnStatus
  std::string status_text;     // e.g. "Solve_Succeeded", "Infeasible_Problem_Detected"
  bool success = false;        // Solve_Succeeded or Solved_To_Acceptable_Level
  int iterations = 0;          // Ipopt iterations, all solves (a coarse start and a cold fallback included)
  double energy_J = 0.0;       // objective at the returned point (trapezoid of eq. 28, all motors)
  double solve_time_s = 0.0;   // wall time of Ipopt's OptimizeTNLP call (both solves with a coarse start)
  int coarse_iterations = 0;   // of `iterations`, those before the N-node solve (coarse start; 0: none)
  double coarse_solve_time_s = 0.0;
  bool coarse_fallback = false;  // the coarse start failed; this is a cold solve (its cost counted above)
  double max_defect = 0.0;     // max |defect| (unscaled) at the returned point
  std::vector<double> t_s;
  std::vector<QuadState<double>> x;
  std::vector<QuadInput<double>> u;
  // Ipopt's multipliers at the returned point (for warm starts): lambda per constraint row,
  // z_L and z_U per variable, in the NLP's order.
  std::vector<double> lambda, z_L, z_U;
  std::string timing_report;   // Ipopt's timing statistics when print_timing_statistics is on

  /// Power of eq. (28) summed over the motors at node k [W].
  double power_W(std::size_t k, const MotorPowerModel& pm) const;
};

/// Warm start: the previous solution, shifted so that its time `time_offset_s` is the new t = 0.
/// Nodes beyond its end repeat its last node.
/// Barrier parameter for a solve started from a solution on another grid (the coarse start, a
/// probe): 1e-6 (the re-solve's) left the take-off 57 iterations, 1e-4 34, 1e-2 42 (and the
/// landing 184 instead of 32).
inline constexpr double kCoarseStartMuInit = 1e-4;

struct WarmStart {
  const Solution* previous = nullptr;
  double time_offset_s = 0.0;
  bool multipliers = true;  // also pass its multipliers (Ipopt warm_start_init_point)
  double mu_init = 1e-6;    // barrier parameter to restart from (with multipliers; Ipopt's 0.1 would undo
                            // the warm start). The coarse start uses 1e-4: its point is not optimal on N nodes.
};

/// One start of a multi-start solve and where it ended.
struct StartOutcome {
  std::string name;            // coarse, hover, linear, free_fall_forced, free_fall, free_fall_mult, warm
  bool candidate = true;       // a local optimum of the problem asked (free_fall_forced: of the bounded one)
  bool success = false;
  std::string status_text;
  double energy_J = 0.0;
  int iterations = 0;
  double solve_time_s = 0.0;
  double arrival_s = std::numeric_limits<double>::quiet_NaN();  // within 0.5 m of the destination (landings)
};

struct MultiStartResult {
  Solution best;               // the lowest-energy successful candidate (or the first start's result if none)
  int best_index = -1;         // into `starts`; -1: no start succeeded
  std::vector<StartOutcome> starts;
};

class TrajectoryOptimizer {
 public:
  /// Throws ConfigError for an invalid `optimizer.ipopt.options` string.
  TrajectoryOptimizer(const Vehicle& vehicle, const OptimizerConfig& config);

  /// Solves `problem`. Throws std::invalid_argument if the problem is malformed (tf <= 0, N out
  /// of range, non-finite x0, x0/xf outside the bounds); an infeasible problem is a Solution with
  /// success == false and Ipopt's status.
  /// With optimizer.coarse_nodes > 0 (and no warm start given) the problem is first solved on
  /// that many nodes and the fine solve starts from it (primal and multipliers).
  Solution solve(const Problem& problem, const WarmStart& warm = {}, const ProgressCallback& progress = {}) const;

  /// Solves `problem` from several starts and keeps the best local optimum (issue 13):
  ///   coarse    the configured solve (a coarse start on optimizer.coarse_nodes, 125 if that is 0);
  ///   hover     cold on N nodes, the hover guess;
  ///   linear    cold on N nodes, motor speeds linear from x0 to xf;
  ///   free_fall (descents only) the problem with kForcedFreeFall added (reported as
  ///             free_fall_forced), then released: the same problem started from that solution,
  ///             primal only (free_fall) and with its multipliers (free_fall_mult);
  ///   warm      from `warm.previous`, when given.
  /// Windows of the problem itself stay on in every start.
  MultiStartResult solve_multi_start(const Problem& problem, const WarmStart& warm = {},
                                     const ProgressCallback& progress = {}) const;

  /// Runs Ipopt's derivative checker (second order) at the initial guess and returns the number
  /// of entries it flags (parsed from its output); `report` receives the checker's output.
  int check_derivatives(const Problem& problem, std::string* report = nullptr, double perturbation = 1e-7,
                        double tolerance = 1e-4) const;

  const QuadrotorModel& model() const { return model_; }
  const MotorPowerModel& power() const { return power_; }
  const OptimizerConfig& config() const { return config_; }
  double max_motor_speed() const { return max_speed_; }
  double hover_speed() const { return hover_speed_; }
  /// The dynamics options the collocation uses for `problem` (drag, incentive, ground contact).
  DynamicsOptions dynamics_options(const Problem& problem) const;
  /// The minimum-time bound (descent_bound.hpp) of `problem` for this drone, drag reading, tilt
  /// bound and incentive: no solution of it arrives within 0.5 m of its destination earlier than
  /// `arrival_time_s()`. Initial speeds away from the destination are dropped (that only lowers it);
  /// so is the horizontal axis when the destination is not along an earth axis from x0 (the drag is
  /// per axis).
  LandingBound landing_bound(const Problem& problem) const;

 private:
  Solution solve_with(const OptimizerConfig& c, const Problem& problem, const WarmStart& warm,
                      const ProgressCallback& progress) const;
  Solution solve_once(const OptimizerConfig& c, const Problem& problem, const WarmStart& warm,
                      const ProgressCallback& progress) const;

  QuadrotorModel model_;
  MotorPowerModel power_;
  OptimizerConfig config_;
  double max_speed_;
  double hover_speed_;
  double incentive_k_;
};

/// Writes the trajectory as CSV: header
/// t_s,x,y,z,vx,vy,vz,phi,theta,psi,phi_dot,theta_dot,psi_dot,w1,w2,w3,w4,a1,a2,a3,a4,power_W
/// then one row per node, 17 significant digits.
void write_csv(const std::string& path, const Solution& s, const MotorPowerModel& pm);
/// Reads a CSV written by write_csv back (states, controls, times) for warm starts.
Solution read_csv(const std::string& path);

/// Independent check: integrates the solution's controls (linearly interpolated between nodes)
/// through the plant's CVODE model from x0, and compares.
struct IndependentCheck {
  double energy_J = 0.0;              // eq. (28) integrated along the CVODE trajectory
  double energy_rel_error = 0.0;      // |energy_J - collocated| / collocated
  double max_position_error_m = 0.0;  // max over nodes of |p_cvode - p_colloc|
  double max_velocity_error_mps = 0.0;
  double max_angle_error_rad = 0.0;
  double max_motor_speed_error_radps = 0.0;
  double final_position_error_m = 0.0;
};
IndependentCheck check_by_integration(const Solution& s, const QuadrotorModel& model, const MotorPowerModel& pm,
                                      const DynamicsOptions& options);

/// First time the position is within `radius_m` of `destination` (linear interpolation between
/// nodes), or NaN if never.
double arrival_time_s(const Solution& s, const Eigen::Vector3d& destination, double radius_m = 0.5);

/// The destination a landing arrives at: the incentive's, else xf's position (NaN if free).
Eigen::Vector3d destination_of(const Problem& p);

/// Process-wide: keeps the memory of one solve for the next instead of returning it to the
/// kernel and faulting it in again (glibc: no mmap below 32 MiB, no trim below 256 MiB). For a
/// process that solves repeatedly (the service, --resolve-from); measured in docs/performance.md:
/// a warm re-solve at N = 500 17-20 % faster, peak RSS +1.5 MB. Call once, before the first solve.
void keep_memory_between_solves();

}  // namespace ecoflight::trajopt
