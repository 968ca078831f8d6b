// Config section of the trajectory optimizer (collocation, Ipopt options, initial guess).
// Registered in common/src/config_optimizer.cpp; keys live under `optimizer.`.
#pragma once

#include <string>

namespace ecoflight {

/// User scaling handed to Ipopt (nlp_scaling_method = user-scaling): each variable is multiplied
/// by its factor, each defect row by the factor of the state it integrates (issue 4, fact 4).
struct OptimizerScaling {
  bool enabled = true;
  double position = 1e-2;      // x, y, z
  double velocity = 1e-1;      // x', y', z'
  double angle = 1.0;          // phi, theta, psi
  double rate = 1.0;           // phi', theta', psi'
  double motor_speed = 1e-3;   // w1..w4
  double motor_accel = 1e-3;   // a1..a4
  double objective = 1e-3;     // energy [J]
};

/// Ipopt 3.11 options. The named ones are the paper's set-up and the tuned MUMPS settings; any
/// other option goes into `options` as "name=value;name=value" (applied last, so it overrides).
struct OptimizerIpopt {
  double tol = 1e-4;                 // paper: tolerance 1e-4
  int max_iter = 5000;               // paper: at most 5000 iterations
  std::string linear_solver = "stagewise";  // stagewise: stage-ordered LDL^T (stagewise_ldl.hpp); mumps
  int mumps_mem_percent = 5;         // Ipopt default 1000: over-allocation costs system time
  int mumps_pivot_order = 0;         // 0 = AMD (Ipopt default 7 = automatic, picks AMF here: slower)
  std::string hessian_approximation = "exact";
  std::string mu_strategy = "monotone";
  double mu_linear_decrease_factor = 0.1;  // Ipopt default 0.2: the landing takes 142 iterations, with 0.1 119
  int min_refinement_steps = 0;            // Ipopt default 1: one back-solve more per step, not needed here
  int print_level = 0;               // Ipopt's own console output; progress comes from the callback
  bool print_timing_statistics = false;
  std::string options;               // extra "name=value;..." pairs
  std::string warm_options;          // the same, for warm re-solves only (applied after `options`)
};

struct OptimizerConfig {
  int nodes = 500;                             // N, collocation nodes (paper: 500)
  int coarse_nodes = 125;                      // > 0: solve on this many nodes first (when N > 2x this) and
                                               // start the N-node solve from it; 0: off
  std::string tilt_constraint = "euler_box";   // euler_box: |phi|,|theta| <= max_tilt (eq. 29);
                                               // total_tilt: acos(cos phi cos theta) <= max_tilt
  double max_tilt_rad = 0.31415926535897931;   // pi / 10
  std::string drag = "body";                   // body | all_sections | none (see BodyDrag)
  bool ground_contact = true;                  // ground normal force in the collocated dynamics
  double ground_contact_height_m = 0.05;
  double ground_force_smoothing_mps2 = 0.2;
  std::string initial_guess = "hover";         // hover: states linear x0 -> xf, motors at hover speed;
                                               // linear: motor speeds linear too
  OptimizerScaling scaling;
  OptimizerIpopt ipopt;
};

}  // namespace ecoflight
