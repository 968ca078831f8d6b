// Fig. 9 fidelity (issue 13): motor-speed windows (the forced free fall), multi-start, and the
// minimum-time bound that every landing the optimizer finds must respect.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ecoflight/config.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"
#include "trajopt_cases.hpp"

namespace ecoflight::trajopt {
namespace {

using namespace cases;

/// Lowest total thrust over weight, sum w_i^2 / (4 w_hover^2), over the nodes with t0 <= t <= t1.
double min_thrust_to_weight(const Solution& s, double hover_radps, double t0, double t1) {
  double lo = 1e9;
  for (std::size_t k = 0; k < s.t_s.size(); ++k)
    if (s.t_s[k] >= t0 && s.t_s[k] <= t1)
      lo = std::min(lo, s.x[k].segment<4>(sx::W1).squaredNorm() / (4.0 * hover_radps * hover_radps));
  return lo;
}
double max_motor_speed(const Solution& s, double t0, double t1) {
  double hi = 0.0;
  for (std::size_t k = 0; k < s.t_s.size(); ++k)
    if (s.t_s[k] >= t0 && s.t_s[k] <= t1)
      for (int i = 0; i < 4; ++i) hi = std::max(hi, s.x[k][sx::W1 + i]);
  return hi;
}

TEST(TrajoptWindows, TheForcedFreeFallHoldsTheMotorsInItsWindowAndCostsMore) {
  // The paper's 2 s free fall, requested explicitly (motors <= 5 rad/s on 0.3-2.0 s). Measured at
  // N = 500: 32,701.9 J against the unforced 32,271.0 J. Asserted: the bound holds on every node
  // of the window, the drone falls there (vz at 2 s below -10 m/s: about g t), and the free fall
  // costs more than the landing without it (+0.5 % to +3 %).
  const TrajectoryOptimizer opt(kPaper, config());
  Problem p = paper_landing(22.0, true);
  const Solution free = opt.solve(p);
  ASSERT_TRUE(free.success) << free.status_text;
  p.motor_windows.push_back(kForcedFreeFall);
  const Solution forced = opt.solve(p);
  ASSERT_TRUE(forced.success) << forced.status_text;
  EXPECT_LE(max_motor_speed(forced, 0.3, 2.0), 5.0 + 1e-6);
  EXPECT_LT(min_thrust_to_weight(forced, opt.hover_speed(), 0.3, 2.0), 1e-4);
  EXPECT_GT(min_thrust_to_weight(free, opt.hover_speed(), 0.3, 2.0), 0.25);
  std::size_t k2 = 0;
  while (forced.t_s[k2] < 2.0) ++k2;
  EXPECT_LT(forced.x[k2][sx::VZ], -10.0);
  const double extra = forced.energy_J / free.energy_J - 1.0;
  EXPECT_GT(extra, 0.005) << forced.energy_J << " vs " << free.energy_J;
  EXPECT_LT(extra, 0.03) << forced.energy_J << " vs " << free.energy_J;
  // A window that covers t = 0, where x0's motors spin at 1172.3 rad/s, is a malformed problem.
  Problem bad = paper_landing(22.0, true);
  bad.motor_windows.push_back({0.0, 1.0, 5.0});
  EXPECT_THROW(opt.solve(bad), std::invalid_argument);
  bad.motor_windows = {{1.0, 0.5, 5.0}};
  EXPECT_THROW(opt.solve(bad), std::invalid_argument);
}

TEST(TrajoptMultiStart, KeepsTheBestLocalOptimumReportsEveryStartAndLeavesTheFreeFall) {
  // Measured at N = 500: coarse 32,271.0 J (arrival 19.33 s), hover 32,271.0, linear 32,303.2,
  // free fall forced 32,701.9 (bounded problem), released 32,224.9 J (arrival 19.18 s), the best,
  // and released with the forced solution's multipliers 32,271.0 J.
  // The paper's 36.47 kJ and ~2 s free fall are not a local optimum of this model: released
  // from the window the solve leaves the free fall: on 0.3-2.0 s the thrust stays above a quarter
  // of the weight (measured 0.32; the forced solution's is 0.000).
  const TrajectoryOptimizer opt(kPaper, config());
  const Problem p = paper_landing(22.0, true);
  const MultiStartResult r = opt.solve_multi_start(p);
  std::vector<std::string> names;
  for (const StartOutcome& o : r.starts) names.push_back(o.name);
  EXPECT_EQ(names, (std::vector<std::string>{"coarse", "hover", "linear", "free_fall_forced", "free_fall", "free_fall_mult"}));
  ASSERT_GE(r.best_index, 0);
  const StartOutcome& best = r.starts[static_cast<std::size_t>(r.best_index)];
  EXPECT_TRUE(best.candidate && best.success);
  for (const StartOutcome& o : r.starts) {
    EXPECT_TRUE(o.success) << o.name << " " << o.status_text;
    if (o.candidate && o.success) {
      EXPECT_LE(best.energy_J, o.energy_J) << o.name;
    }
    EXPECT_TRUE(std::isfinite(o.arrival_s)) << o.name;
  }
  EXPECT_FALSE(r.starts[3].candidate);
  EXPECT_EQ(best.energy_J, r.best.energy_J);
  EXPECT_LE(r.best.energy_J, r.starts[0].energy_J);  // never worse than the single configured solve
  EXPECT_NEAR(r.best.energy_J, 32224.9, 0.001 * 32224.9);
  EXPECT_EQ(best.name, "free_fall");
  EXPECT_GT(min_thrust_to_weight(r.best, opt.hover_speed(), 0.3, 2.0), 0.25);
  // The spread of the converged candidates is a fraction of a percent: one family of optima.
  double lo = 1e18, hi = 0.0;
  for (const StartOutcome& o : r.starts)
    if (o.candidate && o.success) lo = std::min(lo, o.energy_J), hi = std::max(hi, o.energy_J);
  EXPECT_LT((hi - lo) / lo, 0.01);
}

TEST(TrajoptBound, NoLandingTheOptimizerFindsArrivesBeforeTheMinimumTimeBound) {
  // The bound (descent_bound.hpp) is a proof, not a fit: every converged start of every landing
  // here must arrive (within 0.5 m) no earlier than it. Cases: the paper's drone at tf 20, 22
  // and 25 s, without the incentive, with the total-tilt bound, with all-section drag, and the
  // light drone at tf 25 s. N = 150 keeps the 8 multi-starts near a minute.
  struct Case {
    const char* name;
    double mass_kg, tf_s;
    bool incentive;
    std::string tilt, drag;
  };
  const Case cases[] = {{"paper tf 20", 2.57, 20.0, true, "euler_box", "body"},
                        {"paper tf 22", 2.57, 22.0, true, "euler_box", "body"},
                        {"paper tf 25", 2.57, 25.0, true, "euler_box", "body"},
                        {"no incentive tf 25", 2.57, 25.0, false, "euler_box", "body"},
                        {"total tilt", 2.57, 22.0, true, "total_tilt", "body"},
                        {"all sections", 2.57, 22.0, true, "euler_box", "all_sections"},
                        {"light tf 25", 1.631, 25.0, true, "euler_box", "body"}};
  int checked = 0;
  for (const Case& c : cases) {
    OptimizerConfig cfg = config();
    cfg.nodes = 150;
    cfg.coarse_nodes = 50;
    cfg.tilt_constraint = c.tilt;
    cfg.drag = c.drag;
    const TrajectoryOptimizer opt(vehicle_with_mass(c.mass_kg), cfg);
    const Problem p = paper_landing(c.tf_s, c.incentive);
    const LandingBound b = opt.landing_bound(p);
    ASSERT_TRUE(b.feasible()) << c.name;
    const MultiStartResult r = opt.solve_multi_start(p);
    for (const StartOutcome& o : r.starts) {
      if (!o.success) continue;
      ++checked;
      EXPECT_GE(o.arrival_s, b.arrival_time_s()) << c.name << ", start " << o.name;
    }
    // The coupled arrival bound's condition: the landing arrives heading for the pad (to 1 mm/s: a
    // landing at rest on the ground has |vz| ~ 1e-6 m/s, which moves the bound by microseconds).
    ASSERT_GE(r.best_index, 0) << c.name;
    const double ta = arrival_time_s(r.best, destination_of(p), 0.5);
    std::size_t k = 0;
    while (k + 1 < r.best.t_s.size() && r.best.t_s[k] < ta) ++k;
    EXPECT_GE(r.best.x[k][sx::VX], -1e-3) << c.name;
    EXPECT_LE(r.best.x[k][sx::VZ], 1e-3) << c.name;
    EXPECT_LE(b.arrival_time_s(), b.rest_time_s()) << c.name;
    EXPECT_LE(b.rest_time_s(), c.tf_s) << c.name;
  }
  EXPECT_GE(checked, 20);  // most starts converge; a bound checked against nothing proves nothing
}

TEST(TrajoptLightDrone, At1631kgTheLandingNeedsMoreThan22sBecauseItsDragPerKilogramIsHigher) {
  // Why the light drone's landing does not converge at tf = 22 s (issue 13): it cannot be done.
  // `--mass` lowers the body mass, not the drag area, so k_d = C_D1 A_1 rho / (2 m) is 58 % higher
  // at 1.631 kg. Its landing glides at the tilt bound, brakes with all motors at omega_max, and
  // must then level out (phi, theta, psi back to 0) with no spare thrust; the shortest feasible
  // horizon measured is 22.2 s at N = 125 (22.07 s at N = 500, 22.05 s at N = 1000). Asserted at
  // N = 125: tf = 22 fails from every start; tf = 22.5 s converges, arriving after the bound; and
  // with the drag coefficient scaled so that k_d is the 2.57 kg drone's, tf = 22 s converges.
  OptimizerConfig cfg = config();
  cfg.nodes = 125;
  cfg.coarse_nodes = 0;
  const TrajectoryOptimizer light(vehicle_with_mass(1.631), cfg);
  const MultiStartResult at22 = light.solve_multi_start(paper_landing(22.0, true));
  for (const StartOutcome& o : at22.starts) EXPECT_FALSE(o.success) << o.name << " " << o.status_text;
  const Problem p225 = paper_landing(22.5, true);
  const Solution s225 = light.solve(p225);
  ASSERT_TRUE(s225.success) << s225.status_text;
  const double ta = arrival_time_s(s225, destination_of(p225), 0.5);
  EXPECT_GE(ta, light.landing_bound(p225).arrival_time_s());
  EXPECT_GT(ta, 21.5);  // measured 22.01 s: the light drone arrives later than the 2.57 kg one (19.3 s)
  Params scaled;
  scaled.drone.body.mass_kg = 1.631 - scaled.drone.battery.mass_kg - scaled.drone.payload.mass_kg;
  scaled.drone.body.drag_coefficient *= 1.631 / 2.57;
  const TrajectoryOptimizer same_drag(Vehicle::from(scaled), cfg);
  const QuadrotorModel heavy = TrajectoryOptimizer(kPaper, cfg).model();
  EXPECT_NEAR(drag_per_m(same_drag.model(), BodyDrag::Body) / drag_per_m(heavy, BodyDrag::Body), 1.0, 1e-9);
  EXPECT_NEAR(drag_per_m(light.model(), BodyDrag::Body) / drag_per_m(heavy, BodyDrag::Body), 2.57 / 1.631, 1e-9);
  const Solution s22 = same_drag.solve(paper_landing(22.0, true));
  EXPECT_TRUE(s22.success) << s22.status_text;
}

TEST(TrajoptBound, AHorizonBelowTheRestBoundIsNeverReportedSolved) {
  // No landing comes to rest on the pad before LandingBound::rest_time_s() (15.44 s for the
  // paper's drone: the horizontal axis at rest), so a landing problem with tf below it must fail,
  // from every start.
  OptimizerConfig cfg = config();
  cfg.nodes = 150;
  cfg.coarse_nodes = 50;
  const TrajectoryOptimizer opt(kPaper, cfg);
  const double rest = opt.landing_bound(paper_landing(22.0, true)).rest_time_s();
  EXPECT_NEAR(rest, 15.444, 0.002);
  const MultiStartResult r = opt.solve_multi_start(paper_landing(rest - 0.3, true));
  for (const StartOutcome& o : r.starts) EXPECT_FALSE(o.success) << o.name << " " << o.status_text;
  EXPECT_EQ(r.best_index, -1);
  // A pad off the earth axes keeps only the vertical axis and the vertical part of the coupled bound.
  Problem diagonal = paper_landing(22.0, true);
  diagonal.xf[sx::Y] = 150.0;
  const LandingBound d = opt.landing_bound(diagonal);
  EXPECT_EQ(d.horizontal.arrival_time_s, 0.0);
  EXPECT_LE(d.arrival_time_s(), opt.landing_bound(paper_landing(22.0, true)).arrival_time_s());
  EXPECT_GE(d.arrival_time_s(), d.vertical.arrival_time_s);
}

}  // namespace
}  // namespace ecoflight::trajopt
