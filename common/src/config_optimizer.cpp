// Schema section: see ecoflight/optimizer_config.hpp.
#include "schema.hpp"

namespace ecoflight::schema {

void add_optimizer(SchemaBuilder& b) {
  b.integer("optimizer.nodes", EF_FIELD(optimizer.nodes), 3, 20000, "-", "Collocation nodes N (paper: 500)");
  b.integer("optimizer.coarse_nodes", EF_FIELD(optimizer.coarse_nodes), 0, 20000, "-",
            "0: off; else, when N > 2x this, solve on this many nodes first and start the N-node solve from it (primal and multipliers)");
  b.choice("optimizer.tilt_constraint", EF_FIELD(optimizer.tilt_constraint), {"euler_box", "total_tilt"},
           "euler_box bounds |phi| and |theta| separately (eq. 29); total_tilt bounds acos(cos phi cos theta)");
  b.number("optimizer.max_tilt_rad", EF_FIELD(optimizer.max_tilt_rad), Range{0.0, 1.5, true, false}, "rad",
           "Bound of the tilt constraint (paper: pi/10)");
  b.choice("optimizer.drag", EF_FIELD(optimizer.drag), {"body", "all_sections", "none"},
           "Drag of eqs. (15)-(17): body C_D1 A_1 (literal), all three sections, or none");
  b.boolean("optimizer.ground_contact", EF_FIELD(optimizer.ground_contact),
            "Ground normal force in the collocated dynamics (needed to start at rest on the ground)");
  b.number("optimizer.ground_contact_height_m", EF_FIELD(optimizer.ground_contact_height_m), positive, "m",
           "Height over which the ground's support fades out");
  b.number("optimizer.ground_force_smoothing_mps2", EF_FIELD(optimizer.ground_force_smoothing_mps2), positive, "m/s^2",
           "Smoothing of the normal force's max(0, .)");
  b.choice("optimizer.initial_guess", EF_FIELD(optimizer.initial_guess), {"hover", "linear"},
           "hover: states linear x0->xf, motors at hover speed; linear: motor speeds linear too");
  b.boolean("optimizer.scaling.enabled", EF_FIELD(optimizer.scaling.enabled), "Hand the scaling factors below to Ipopt (user-scaling)");
  b.number("optimizer.scaling.position", EF_FIELD(optimizer.scaling.position), positive, "1/m", "Scale of x, y, z and their defect rows");
  b.number("optimizer.scaling.velocity", EF_FIELD(optimizer.scaling.velocity), positive, "s/m", "Scale of the velocities and their defect rows");
  b.number("optimizer.scaling.angle", EF_FIELD(optimizer.scaling.angle), positive, "1/rad", "Scale of the Euler angles and their defect rows");
  b.number("optimizer.scaling.rate", EF_FIELD(optimizer.scaling.rate), positive, "s/rad", "Scale of the Euler rates and their defect rows");
  b.number("optimizer.scaling.motor_speed", EF_FIELD(optimizer.scaling.motor_speed), positive, "s/rad", "Scale of the motor speeds and their defect rows");
  b.number("optimizer.scaling.motor_accel", EF_FIELD(optimizer.scaling.motor_accel), positive, "s^2/rad", "Scale of the motor accelerations");
  b.number("optimizer.scaling.objective", EF_FIELD(optimizer.scaling.objective), positive, "1/J", "Scale of the objective (energy)");
  b.number("optimizer.ipopt.tol", EF_FIELD(optimizer.ipopt.tol), positive, "-", "Ipopt tol (paper: 1e-4)");
  b.integer("optimizer.ipopt.max_iter", EF_FIELD(optimizer.ipopt.max_iter), 0, 1000000, "-", "Ipopt max_iter (paper: 5000)");
  b.choice("optimizer.ipopt.linear_solver", EF_FIELD(optimizer.ipopt.linear_solver), {"stagewise", "mumps"},
           "KKT solver: stagewise (ours: stage-ordered sparse LDL^T, through Ipopt's MA27 slot) or mumps");
  b.integer("optimizer.ipopt.mumps_mem_percent", EF_FIELD(optimizer.ipopt.mumps_mem_percent), 0, 100000, "%",
            "Ipopt mumps_mem_percent (Ipopt's default 1000)");
  b.integer("optimizer.ipopt.mumps_pivot_order", EF_FIELD(optimizer.ipopt.mumps_pivot_order), 0, 7, "-",
            "Ipopt mumps_pivot_order: 0 AMD, 2 AMF, 3 SCOTCH, 4 PORD, 5 METIS, 6 QAMD, 7 automatic");
  b.choice("optimizer.ipopt.hessian_approximation", EF_FIELD(optimizer.ipopt.hessian_approximation), {"exact", "limited-memory"},
           "Exact Hessian of the Lagrangian or L-BFGS");
  b.choice("optimizer.ipopt.mu_strategy", EF_FIELD(optimizer.ipopt.mu_strategy), {"monotone", "adaptive"}, "Ipopt mu_strategy");
  b.number("optimizer.ipopt.mu_linear_decrease_factor", EF_FIELD(optimizer.ipopt.mu_linear_decrease_factor), Range{0.0, 1.0, true, true},
           "-", "Ipopt mu_linear_decrease_factor (Ipopt's default 0.2; 0.1 saves 16 % of the landing's iterations)");
  b.integer("optimizer.ipopt.min_refinement_steps", EF_FIELD(optimizer.ipopt.min_refinement_steps), 0, 100, "-",
            "Ipopt min_refinement_steps (Ipopt's default 1; 0: refine only when the residual asks for it)");
  b.integer("optimizer.ipopt.print_level", EF_FIELD(optimizer.ipopt.print_level), 0, 12, "-", "Ipopt print_level (its own console output)");
  b.boolean("optimizer.ipopt.print_timing_statistics", EF_FIELD(optimizer.ipopt.print_timing_statistics),
            "Ipopt print_timing_statistics: where the solve time went (kept in the Solution, printed by ecoflight-plan --timing)");
  b.text("optimizer.ipopt.options", EF_FIELD(optimizer.ipopt.options),
         "Any further Ipopt options as \"name=value;name=value\" (integer, number or string; applied last)");
  b.text("optimizer.ipopt.warm_options", EF_FIELD(optimizer.ipopt.warm_options),
         "Ipopt options for warm re-solves only (a warm start with multipliers), same syntax, applied after optimizer.ipopt.options");
}

}  // namespace ecoflight::schema
