// The collocation core: derivative checker, the paper's cases (Figs. 8-10), the independent
// CVODE check and warm starts. Each paper claim states its tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "ecoflight/config.hpp"
#include "ecoflight/trajopt/trajectory_optimizer.hpp"
#include "trajopt_cases.hpp"

namespace ecoflight::trajopt {
namespace {

using namespace cases;
const Vehicle kLight = vehicle_with_mass(1.631);  // 912.32 rad/s hovers it (issue 4, fact 2)

double paper_relative_gap(double ours, double paper) { return (ours - paper) / paper; }

// ---------------------------------------------------------------- derivatives

/// The paper's boundary values put fixed variables exactly where the model is only C1 (the drag
/// term v|v| at v = 0, whose second derivative jumps) or where a forward difference with
/// Ipopt's relative step is inaccurate (the incentive's minimum at the destination, the edge
/// z = 0 of the ground layer). The checker cannot perturb fixed variables, so these checks nudge
/// the boundary values off those points; the ground layer has its own check below.
Problem nudged(Problem p) {
  for (QuadState<double>* x : {&p.x0, &p.xf}) {
    for (int i = sx::VX; i <= sx::VZ; ++i)
      if ((*x)[i] == 0.0) (*x)[i] = 0.05 * (i - sx::VX + 1);
    if ((*x)[sx::Z] == 0.0) (*x)[sx::Z] = 0.06;  // above the 0.05 m layer
  }
  if (p.landing_incentive) p.destination_m = Eigen::Vector3d(p.xf[sx::X] + 0.7, 0.3, p.xf[sx::Z] + 0.2);
  return p;
}

TEST(TrajoptDerivatives, IpoptCheckerFindsNoErrorsOnTakeoffAndLanding) {
  const TrajectoryOptimizer light(kLight, config());
  Problem t = nudged(paper_takeoff(22.0));
  t.nodes = 6;
  std::string report;
  EXPECT_EQ(light.check_derivatives(t, &report), 0) << report;
  const TrajectoryOptimizer paper(kPaper, config());
  Problem l = nudged(paper_landing(22.0, true));
  l.nodes = 6;
  // Positions near 6000 m: Ipopt's relative step 1e-7 gives 6e-4 m, too coarse for the
  // incentive's curvature (k = 3 /m^2) near the destination. The dynamics are invariant under
  // a horizontal translation, so check the landing moved to end near x = 0.
  const double shift = l.xf[sx::X];
  l.x0[sx::X] -= shift, l.xf[sx::X] -= shift, l.destination_m.x() -= shift;
  EXPECT_EQ(paper.check_derivatives(l, &report), 0) << report;
  Problem l2 = nudged(paper_landing(22.0, false));
  l2.nodes = 5;
  OptimizerConfig tilt = config();
  tilt.tilt_constraint = "total_tilt";
  EXPECT_EQ(TrajectoryOptimizer(kPaper, tilt).check_derivatives(l2, &report), 0) << report;
}

TEST(TrajoptDerivatives, IpoptCheckerFindsNoErrorsInsideTheGroundContactLayer) {
  // Every interior node inside 0 < z < delta where the normal force varies; no random
  // perturbation of the point so it stays there.
  OptimizerConfig c = config();
  c.ipopt.options = "point_perturbation_radius=0";
  const TrajectoryOptimizer opt(kPaper, c);
  Problem p;
  p.x0.setZero();
  p.x0[sx::Z] = 0.01;
  p.x0[sx::VX] = 0.4, p.x0[sx::VY] = -0.3, p.x0[sx::VZ] = 0.02, p.x0[sx::THETA] = 0.05;
  for (int i = 0; i < 4; ++i) p.x0[sx::W1 + i] = 900.0 + 10.0 * i;
  p.xf = p.x0;
  p.xf[sx::Z] = 0.04, p.xf[sx::X] = 0.5;
  p.tf_s = 1.0;
  p.nodes = 5;
  std::string report;
  EXPECT_EQ(opt.check_derivatives(p, &report), 0) << report;
}

// ---------------------------------------------------------------- take-off

TEST(TrajoptTakeoff, AsPrintedIsReportedInfeasibleCleanly) {
  // Issue 4 fact 1: 2.57 kg, tf = 22 s cannot climb 200 m. Ipopt must say so (no exception,
  // no false success). N = 100 suffices for this claim.
  const TrajectoryOptimizer opt(kPaper, config());
  Problem p = paper_takeoff(22.0);
  p.nodes = 100;
  const Solution s = opt.solve(p);
  EXPECT_FALSE(s.success);
  EXPECT_EQ(s.status_text, "Infeasible_Problem_Detected");
  EXPECT_GT(s.max_defect, 1e-2);  // the returned point really violates the dynamics
}

TEST(TrajoptTakeoff, Fig8LightDroneConvergesNearPaperEnergy) {
  // Fig. 8 with m = 1.631 kg: paper 45.12 kJ. Tolerance 5 % (measured -3.3 %; see
  // docs/results.md). Motors at their maximum for most of the horizon (paper's description):
  // asserted as mean motor speed >= 0.95 omega_max over at least half of the nodes.
  const TrajectoryOptimizer opt(kLight, config());
  const Problem p = paper_takeoff(22.0);
  const Solution s = opt.solve(p);
  ASSERT_TRUE(s.success) << s.status_text;
  EXPECT_NEAR(paper_relative_gap(s.energy_J, 45120.0), 0.0, 0.05) << s.energy_J;
  EXPECT_LT(s.max_defect, 1e-6);
  int high = 0;
  for (const auto& x : s.x) high += x.segment<4>(sx::W1).mean() >= 0.95 * 1200.0;
  EXPECT_GT(high, static_cast<int>(s.x.size()) / 2);
  for (const auto& x : s.x) EXPECT_GE(x[sx::Z], -1e-6);
  // Independent check: energy of the CVODE integration of the controls within 1 %.
  const auto c = check_by_integration(s, opt.model(), opt.power(), opt.dynamics_options(p));
  EXPECT_LT(c.energy_rel_error, 0.01) << c.energy_J << " vs " << s.energy_J;
}

// ---------------------------------------------------------------- landing

TEST(TrajoptLanding, Fig9ConvergesArrivesAndRests) {
  // Fig. 9: paper 36.47 kJ, arrival ~16 s, ~2 s free fall, rest afterwards. Our local optimum is
  // lower (issue 4 fact 6; measured 32.27 kJ, -11.5 %; the multi-start's best is 32.22 kJ, in
  // test_fig9_fidelity.cpp): asserted energy within [-15 %, +1 %] of the paper, arrival (within
  // 0.5 m) before tf, and at rest (|v| < 0.05 m/s) from 1 s after arrival. The paper's 2 s free
  // fall is not a local optimum of this model (forced, it costs 32.70 kJ, and released the solve
  // leaves it: TrajoptMultiStart, TrajoptWindows), and its ~16 s arrival lies below the
  // minimum-time bound without the incentive (TrajoptBound, docs/results.md).
  const TrajectoryOptimizer opt(kPaper, config());
  const Problem p = paper_landing(22.0, true);
  const Solution s = opt.solve(p);
  ASSERT_TRUE(s.success) << s.status_text;
  const double gap = paper_relative_gap(s.energy_J, 36470.0);
  EXPECT_GT(gap, -0.15) << s.energy_J;
  EXPECT_LT(gap, 0.01) << s.energy_J;
  const Eigen::Vector3d dest(p.xf[sx::X], p.xf[sx::Y], p.xf[sx::Z]);
  const double ta = arrival_time_s(s, dest, 0.5);
  ASSERT_TRUE(std::isfinite(ta));
  EXPECT_LT(ta, 22.0);
  const double h = s.t_s[1] - s.t_s[0];
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    EXPECT_GE(s.x[k][sx::Z], -1e-6);
    if (s.t_s[k] > ta + 1.0) {
      EXPECT_LT(s.x[k].segment<3>(sx::VX).norm(), 0.05) << "t = " << s.t_s[k];
    }
  }
  // Independent check: the CVODE energy of the interpolated controls within 1 %.
  const auto c = check_by_integration(s, opt.model(), opt.power(), opt.dynamics_options(p));
  EXPECT_LT(c.energy_rel_error, 0.01) << c.energy_J << " vs " << s.energy_J;

  // Warm start: re-solve from the node nearest 1 s along the solution over the remaining
  // horizon, starting from the solution and its multipliers: far fewer iterations, same plan.
  Problem w = p;
  const std::size_t k1 = static_cast<std::size_t>(std::lround(1.0 / h));
  w.x0 = s.x[k1];
  w.tf_s = p.tf_s - s.t_s[k1];
  const Solution ws = opt.solve(w, WarmStart{&s, s.t_s[k1], true});
  ASSERT_TRUE(ws.success) << ws.status_text;
  EXPECT_LT(ws.iterations, s.iterations / 3) << "warm " << ws.iterations << " cold " << s.iterations;
  double rest = 0.0;
  for (std::size_t k = k1; k + 1 < s.x.size(); ++k)
    rest += 0.5 * h * (s.power_W(k, opt.power()) + s.power_W(k + 1, opt.power()));
  EXPECT_NEAR(ws.energy_J / rest, 1.0, 0.02) << ws.energy_J << " vs remaining " << rest;
}

TEST(TrajoptLanding, Fig10IncentiveMakesEnergyIndependentOfTf) {
  // Fig. 10 at N = 200 (the claim is about the trend, not the last joule). Reproduced: with the
  // incentive the energy does not depend on tf, asserted as a spread below 3 % over
  // tf in {20, 22, 25} s (measured at N = 500: 32.41, 32.27, 32.04 kJ), and at tf = 22 s the
  // incentive saves energy against the same tf without it. Not reproduced (see
  // docs/results.md): the paper's rise of the energy with tf without the incentive (with ground
  // contact a drone that lands early rests on the ground; the multi-start's best falls from
  // 34.0 kJ at 22 s to 28.0 kJ at 30 s), and feasibility at tf = 17-18 s (no start converges
  // there); neither is asserted.
  OptimizerConfig c = config();
  c.nodes = 200;
  const TrajectoryOptimizer opt(kPaper, c);
  std::vector<double> with;
  for (double tf : {20.0, 22.0, 25.0}) {
    const Solution a = opt.solve(paper_landing(tf, true));
    ASSERT_TRUE(a.success) << tf << " " << a.status_text;
    with.push_back(a.energy_J);
  }
  const auto [mn, mx] = std::minmax_element(with.begin(), with.end());
  EXPECT_LT((*mx - *mn) / *mn, 0.03) << *mn << " .. " << *mx;
  const Solution b = opt.solve(paper_landing(22.0, false));
  ASSERT_TRUE(b.success) << b.status_text;
  EXPECT_LT(with[1], b.energy_J);
}

// ---------------------------------------------------------------- interface

TEST(TrajoptCoarseStart, StartsTheFineSolveFromACoarseOneAndFindsTheSameLanding) {
  // optimizer.coarse_nodes: 30 coarse nodes for an 80-node landing. Same local optimum as the
  // cold 80-node solve (0.5 %), iterations counted over both solves, fewer fine ones than cold.
  OptimizerConfig coarse = config(), cold = config();
  coarse.coarse_nodes = 30;
  cold.coarse_nodes = 0;
  Problem p = paper_landing(22.0, true);
  p.nodes = 80;
  const Solution a = TrajectoryOptimizer(kPaper, coarse).solve(p);
  const Solution b = TrajectoryOptimizer(kPaper, cold).solve(p);
  ASSERT_TRUE(a.success) << a.status_text;
  ASSERT_TRUE(b.success) << b.status_text;
  EXPECT_FALSE(a.coarse_fallback);
  EXPECT_GT(a.coarse_iterations, 0);
  EXPECT_EQ(b.coarse_iterations, 0);
  EXPECT_LT(a.iterations - a.coarse_iterations, b.iterations) << "fine " << a.iterations - a.coarse_iterations << " cold " << b.iterations;
  EXPECT_NEAR(a.energy_J, b.energy_J, 5e-3 * b.energy_J);
  EXPECT_EQ(a.t_s.size(), 80u);
}

TEST(TrajoptCoarseStart, AnInfeasibleCoarseProblemFallsBackToTheColdSolve) {
  // The take-off as printed is infeasible on any grid: the coarse solve fails, the fine one runs
  // cold, and the result counts both (status of the fine solve).
  OptimizerConfig c = config();
  c.coarse_nodes = 20;
  Problem p = paper_takeoff(22.0);
  p.nodes = 60;
  const Solution s = TrajectoryOptimizer(kPaper, c).solve(p);
  EXPECT_FALSE(s.success);
  EXPECT_EQ(s.status_text, "Infeasible_Problem_Detected");
  EXPECT_TRUE(s.coarse_fallback);
  EXPECT_GT(s.coarse_iterations, 0);
  EXPECT_GT(s.iterations, s.coarse_iterations);
  EXPECT_GT(s.solve_time_s, s.coarse_solve_time_s);
}

TEST(TrajoptInterface, RejectsMalformedProblems) {
  const TrajectoryOptimizer opt(kPaper, config());
  Problem p = paper_landing();
  p.tf_s = 0.0;
  EXPECT_THROW(opt.solve(p), std::invalid_argument);
  p = paper_landing();
  p.nodes = 2;
  EXPECT_THROW(opt.solve(p), std::invalid_argument);
  p = paper_landing();
  p.x0[sx::Z] = std::nan("");
  EXPECT_THROW(opt.solve(p), std::invalid_argument);
  p = paper_landing();
  p.x0[sx::W1] = 1300.0;  // above omega_max
  EXPECT_THROW(opt.solve(p), std::invalid_argument);
  p = paper_landing();
  p.xf[sx::THETA] = 0.5;  // outside the tilt box
  EXPECT_THROW(opt.solve(p), std::invalid_argument);
}

TEST(TrajoptInterface, IpoptOptionsStringIsValidated) {
  OptimizerConfig c = config();
  c.ipopt.options = "max_cpu_time=100; mu_init=0.01 ;acceptable_iter=10";
  EXPECT_NO_THROW(TrajectoryOptimizer(kPaper, c));
  c.ipopt.options = "no_such_option=3";
  EXPECT_THROW(TrajectoryOptimizer(kPaper, c), ConfigError);
  c.ipopt.options = "tol";
  EXPECT_THROW(TrajectoryOptimizer(kPaper, c), ConfigError);
  c.ipopt.options = "max_iter=abc";
  EXPECT_THROW(TrajectoryOptimizer(kPaper, c), ConfigError);
}

TEST(TrajoptInterface, WarmOptionsAreValidatedUnderTheirOwnKeyAndReachOnlyWarmReSolves) {
  OptimizerConfig c = config();
  c.ipopt.warm_options = "mu_init=1e-7";
  EXPECT_NO_THROW(TrajectoryOptimizer(kPaper, c));
  for (const char* bad : {"no_such_option=3", "tol", "max_iter=abc"}) {
    c.ipopt.warm_options = bad;
    try {
      TrajectoryOptimizer opt(kPaper, c);
      ADD_FAILURE() << "warm_options '" << bad << "' accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("optimizer.ipopt.warm_options"), std::string::npos) << e.what();
    }
  }
  // A cold solve ignores them (max_iter=1 would stop it at once), a warm re-solve obeys them.
  c.nodes = 60;
  c.ipopt.warm_options = "max_iter=1";
  const TrajectoryOptimizer opt(kPaper, c);
  const Problem p = paper_landing(22.0, true);
  const Solution s = opt.solve(p);
  ASSERT_TRUE(s.success) << s.status_text;
  EXPECT_GT(s.iterations, 1);
  Problem w = p;
  const std::size_t k1 = 3;
  w.x0 = s.x[k1];
  w.tf_s = p.tf_s - s.t_s[k1];
  const Solution ws = opt.solve(w, WarmStart{&s, s.t_s[k1], true});
  EXPECT_LE(ws.iterations, 1) << ws.status_text;
}

TEST(TrajoptInterface, FreeFinalStatesAndCsvRoundTrip) {
  // A short custom hop with free final attitude and motor speeds, small N; CSV has the exact
  // header and reads back to 17 significant digits.
  OptimizerConfig c = config();
  c.nodes = 40;
  const TrajectoryOptimizer opt(kPaper, c);
  Problem p;
  p.x0.setZero();
  p.x0[sx::Z] = 10.0;
  for (int i = 0; i < 4; ++i) p.x0[sx::W1 + i] = kPaper.d.hover_speed_radps;
  p.xf = p.x0;
  p.xf[sx::X] = 5.0;
  for (int i = sx::PHI; i <= sx::W4; ++i) p.xf[i] = std::nan("");
  p.tf_s = 5.0;
  const Solution s = opt.solve(p);
  ASSERT_TRUE(s.success) << s.status_text;
  EXPECT_NEAR(s.x.back()[sx::X], 5.0, 1e-9);
  const std::string path = (std::filesystem::temp_directory_path() / "ecoflight_trajopt_test.csv").string();
  write_csv(path, s, opt.power());
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, "t_s,x,y,z,vx,vy,vz,phi,theta,psi,phi_dot,theta_dot,psi_dot,w1,w2,w3,w4,a1,a2,a3,a4,power_W");
  const Solution back = read_csv(path);
  ASSERT_EQ(back.x.size(), s.x.size());
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    EXPECT_EQ(back.t_s[k], s.t_s[k]);
    for (int i = 0; i < sx::kSize; ++i) EXPECT_EQ(back.x[k][i], s.x[k][i]);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(back.u[k][i], s.u[k][i]);
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ecoflight::trajopt
