// Cruise model (eqs. 1-7): Root solver accuracy, the EPM optimum and Fig. 3's relations.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ecoflight/cruise.hpp"

namespace ecoflight {
namespace {

const Vehicle kPaper = Vehicle::from(Params{});

double quartic_scale(double thrust_N) {
  return thrust_N / (2.0 * kPaper.d.total_disk_area_m2 * kPaper.p.environment.air_density_kgpm3);
}

TEST(RootDownwash, ResidualBelow1e12Over0To60mps) {
  double worst = 0.0;
  for (int i = 0; i <= 60000; ++i) {
    const double v = i * 1e-3;
    const double T = cruise_thrust_N(kPaper, v);
    const double a = angle_of_attack_rad(kPaper, v);
    const RootSolve s = solve_root_downwash(v, std::sin(a), quartic_scale(T));
    ASSERT_GT(s.downwash_mps, 0.0) << "v=" << v;
    // Residual recomputed here, independent of the solver's own figure, in long double.
    const long double w = s.downwash_mps, V = v, sa = std::sin(a), c = quartic_scale(T);
    const long double f = w * w * w * w + 2 * V * sa * w * w * w + V * V * w * w - c * c;
    const double rel = static_cast<double>(std::fabs(f) / (c * c));
    worst = std::max(worst, rel);
    ASSERT_LT(rel, 1e-12) << "v=" << v;
    ASSERT_LT(s.relative_residual, 1e-12) << "v=" << v;
  }
  RecordProperty("worst_relative_residual", std::to_string(worst));
}

TEST(RootDownwash, RootIsThePositiveRealRootOfEq3) {
  // w = c / sqrt((v cos a)^2 + (v sin a + w)^2) must hold at the solution (eq. 3).
  for (double v : {0.5, 5.0, 11.93, 25.0, 60.0}) {
    const double T = cruise_thrust_N(kPaper, v), a = angle_of_attack_rad(kPaper, v);
    const double w = downwash_mps(kPaper, Downwash::Root, v, T, a);
    const double rhs = quartic_scale(T) / std::hypot(v * std::cos(a), v * std::sin(a) + w);
    EXPECT_NEAR(w, rhs, 1e-12 * w) << "v=" << v;
  }
}

TEST(RootDownwash, ZeroAirspeedReducesToHover) {
  const double T = cruise_thrust_N(kPaper, 0.0);
  EXPECT_DOUBLE_EQ(T, kPaper.d.weight_N);
  const double w_root = downwash_mps(kPaper, Downwash::Root, 0.0, T, 0.0);
  const double w_hover = downwash_mps(kPaper, Downwash::Hover, 0.0, T, 0.0);
  EXPECT_NEAR(w_root, w_hover, 1e-14 * w_hover);
  // sqrt(T / (2 rho n s)) for the paper's drone
  EXPECT_NEAR(w_hover, std::sqrt(25.20399 / (2 * 1.225 * 4 * 0.0507)), 1e-4);
}

TEST(RootDownwash, DegenerateInputs) {
  EXPECT_EQ(solve_root_downwash(10.0, 0.3, 0.0).downwash_mps, 0.0);
  const RootSolve s = solve_root_downwash(0.0, 0.0, 4.0);
  EXPECT_DOUBLE_EQ(s.downwash_mps, 2.0);
}

// Tolerance as stated in the issue: +-0.05 m/s and +-0.05 J/m around NOTES' 11.93 m/s, 42.49 J/m.
TEST(EpmOptimum, RootMatchesReferenceWithin0p05) {
  const EpmOptimum opt = epm_minimum(kPaper, Downwash::Root);
  EXPECT_NEAR(opt.airspeed_mps, 11.93, 0.05);
  EXPECT_NEAR(opt.epm_Jpm, 42.49, 0.05);
  // Range at the optimum (NOTES: about 5.30 km, shorter than the route's 5.67 km cruise).
  EXPECT_NEAR(range_m(kPaper, opt.epm_Jpm), 5300.0, 10.0);
}

// Issue 12: energy per ground metre in an along-track wind. Without wind it is EPM; its optimum is
// where the tangent from (-w, 0) touches the power curve P(V) = EPM(V) V, i.e. P'(V)(V + w) = P(V),
// checked here by central differences of P, independently of the minimiser.
TEST(Epgm, IsEpmInCalmAirAndItsOptimumMovesUpInHeadwindAndDownInTailwind) {
  for (double v : {3.0, 11.93, 20.0}) EXPECT_DOUBLE_EQ(epgm_Jpm(kPaper, v, 0.0, Downwash::Root), epm_Jpm(kPaper, v, Downwash::Root));
  const EpmOptimum calm = epgm_minimum(kPaper, Downwash::Root, 0.0);
  const EpmOptimum ref = epm_minimum(kPaper, Downwash::Root);
  EXPECT_NEAR(calm.airspeed_mps, ref.airspeed_mps, 1e-6);
  EXPECT_NEAR(calm.epm_Jpm, ref.epm_Jpm, 1e-9);
  EXPECT_EQ(epgm_Jpm(kPaper, 5.0, -5.0, Downwash::Root), std::numeric_limits<double>::infinity());  // hovering over one spot
  double previous_v = 1e9, previous_e = 0.0;
  for (double w : {-9.0, -6.0, -3.0, 0.0, 3.0, 6.0}) {
    const EpmOptimum o = epgm_minimum(kPaper, Downwash::Root, w);
    EXPECT_LT(o.airspeed_mps, previous_v) << "w = " << w;  // tailwind up: optimum airspeed down
    if (w > -9.0) {
      EXPECT_LT(o.epm_Jpm, previous_e) << "w = " << w;  // and cheaper per ground metre
    }
    previous_v = o.airspeed_mps, previous_e = o.epm_Jpm;
    auto P = [](double v) { return epm_Jpm(kPaper, v, Downwash::Root) * v; };
    const double V = o.airspeed_mps, h = 1e-4;
    const double dP = (P(V + h) - P(V - h)) / (2 * h);
    EXPECT_NEAR(dP * (V + w), P(V), 1e-5 * P(V)) << "w = " << w;
    // Nothing on a grid around it is cheaper.
    for (double dv = -2.0; dv <= 2.0; dv += 0.25) EXPECT_GE(epgm_Jpm(kPaper, V + dv, w, Downwash::Root), o.epm_Jpm - 1e-9);
  }
  EXPECT_THROW(epgm_minimum(kPaper, Downwash::Root, std::nan("")), std::invalid_argument);
}

// NOTES reference table, quoted to 0.1 J/m: agree within 0.1 J/m + 0.1 %.
TEST(Epm, MatchesNotesReferenceTable) {
  struct Row { double v, root, hover, glauert; };
  const Row rows[] = {{1, 436.3, 437.8, 2243.4}, {2, 216.2, 219.4, 597.1}, {5, 82.7, 90.6, 115.9}, {10, 44.3, 56.7, 48.2},
                      {15, 45.9, 60.1, 47.7},   {20, 61.8, 79.3, 63.4},    {25, 86.8, 109.8, 88.6}};
  for (const Row& r : rows) {
    auto tol = [](double ref) { return 0.1 + 1e-3 * ref; };
    EXPECT_NEAR(epm_Jpm(kPaper, r.v, Downwash::Root), r.root, tol(r.root)) << "v=" << r.v;
    EXPECT_NEAR(epm_Jpm(kPaper, r.v, Downwash::Hover), r.hover, tol(r.hover)) << "v=" << r.v;
    EXPECT_NEAR(epm_Jpm(kPaper, r.v, Downwash::Glauert), r.glauert, tol(r.glauert)) << "v=" << r.v;
  }
}

// Fig. 3's qualitative statements, on a 0.25 m/s grid.
TEST(Fig3, RootAndHoverWithin10PercentBelow5mps) {
  for (double v = 0.25; v < 5.0; v += 0.25) {
    const double root = epm_Jpm(kPaper, v, Downwash::Root), hover = epm_Jpm(kPaper, v, Downwash::Hover);
    EXPECT_LT(std::abs(hover - root) / root, 0.10) << "v=" << v;
  }
}

TEST(Fig3, HoverAboveRootByMoreThan25PercentAbove15mps) {
  for (double v = 15.25; v <= 25.0; v += 0.25) {
    const double root = epm_Jpm(kPaper, v, Downwash::Root), hover = epm_Jpm(kPaper, v, Downwash::Hover);
    EXPECT_GT((hover - root) / root, 0.25) << "v=" << v;
  }
}

TEST(Fig3, RootAndGlauertWithin10PercentAbove10mps) {
  for (double v = 10.25; v <= 25.0; v += 0.25) {
    const double root = epm_Jpm(kPaper, v, Downwash::Root), glauert = epm_Jpm(kPaper, v, Downwash::Glauert);
    EXPECT_LT(std::abs(glauert - root) / root, 0.10) << "v=" << v;
  }
}

TEST(Epm, ZeroAirspeedIsInfiniteAndRangeZero) {
  const CruisePoint p = cruise_point(kPaper, 0.0, Downwash::Root);
  EXPECT_TRUE(std::isinf(p.epm_Jpm));
  EXPECT_EQ(p.range_m, 0.0);
}

TEST(Epm, AvionicsPowerAddsPOverEtaCV) {
  Params p;
  p.energy.avionics_power_W = 20.0;
  p.energy.charging_efficiency = 0.9;
  const Vehicle with = Vehicle::from(p);
  EXPECT_NEAR(epm_Jpm(with, 10.0, Downwash::Root) - epm_Jpm(kPaper, 10.0, Downwash::Root), 20.0 / (0.9 * 10.0), 1e-12);
}

TEST(Thrust, FlightPathAngleAddsClimbTerm) {
  const double v = 12.0, gamma = 0.1;
  const double W = kPaper.d.weight_N, D = parasite_drag_N(kPaper, v);
  EXPECT_NEAR(cruise_thrust_N(kPaper, v, gamma), std::sqrt(W * W + D * D + 2 * D * W * std::sin(gamma)), 1e-12);
  EXPECT_GT(epm_Jpm(kPaper, v, Downwash::Root, gamma), epm_Jpm(kPaper, v, Downwash::Root));
}

TEST(Downwash, ParsesNames) {
  EXPECT_EQ(downwash_from_string("Root"), Downwash::Root);
  EXPECT_EQ(downwash_from_string("hover"), Downwash::Hover);
  EXPECT_EQ(downwash_from_string("GLAUERT"), Downwash::Glauert);
  EXPECT_THROW(downwash_from_string("roots"), std::invalid_argument);
}

}  // namespace
}  // namespace ecoflight
