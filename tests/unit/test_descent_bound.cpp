// The minimum-time landing bound (common/include/ecoflight/descent_bound.hpp, issue 13).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "ecoflight/descent_bound.hpp"

namespace ecoflight {
namespace {

QuadrotorModel model_of_mass(double total_kg) {
  Params p;
  p.drone.body.mass_kg = total_kg - p.drone.battery.mass_kg - p.drone.payload.mass_kg;
  return QuadrotorModel::from(Vehicle::from(p));
}

double omega_max() { return Params{}.motor.max_speed_radps; }

LandingBound vertical_only(const QuadrotorModel& m, BodyDrag drag, bool incentive) {
  LandingBoundInput in;
  in.incentive = incentive;
  return landing_time_bound(m, drag, omega_max(), in);
}

/// Integrates z'' = a - k z'|z'| (z up) with a = -g until t_switch, then a_max - g, by RK4 at dt.
struct Flight {
  double t_s, z_m, vz_mps;
};
Flight fly_bang_bang(double z0, double g, double a_max, double k, double t_switch, double dt = 1e-5) {
  double t = 0.0, z = z0, v = 0.0;
  auto acc = [&](double tt, double vv) { return (tt < t_switch ? -g : a_max - g) - k * vv * std::abs(vv); };
  // Until the vehicle stops (v back to >= 0 after the switch) or reaches the ground.
  while (t < 100.0) {
    const double k1v = acc(t, v), k1z = v;
    const double k2v = acc(t + dt / 2, v + dt / 2 * k1v), k2z = v + dt / 2 * k1v;
    const double k3v = acc(t + dt / 2, v + dt / 2 * k2v), k3z = v + dt / 2 * k2v;
    const double k4v = acc(t + dt, v + dt * k3v), k4z = v + dt * k3v;
    const double vn = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    const double zn = z + dt / 6 * (k1z + 2 * k2z + 2 * k3z + k4z);
    if (t > t_switch && vn >= 0.0) return {t, z, v};  // stopped
    t += dt, z = zn, v = vn;
    if (z <= 0.0) return {t, z, v};                      // reached the ground (v: impact speed)
  }
  return {t, z, v};
}

TEST(DescentBound, TheNumericTransferMatchesTheClosedFormBangBang) {
  for (double mass : {2.57, 1.631})
    for (BodyDrag drag : {BodyDrag::Body, BodyDrag::AllSections, BodyDrag::None}) {
      const QuadrotorModel m = model_of_mass(mass);
      const LandingBound b = vertical_only(m, drag, false);
      ASSERT_TRUE(b.vertical.feasible);
      const double closed = closed_form_descent_time_s(200.0, m.gravity_mps2, b.max_thrust_accel_mps2, b.drag_per_m);
      EXPECT_NEAR(b.vertical.rest_time_s, closed, 1e-4) << "mass " << mass << " drag " << static_cast<int>(drag);
    }
}

TEST(DescentBound, TheBangBangFlownInTimeStopsAtTheGroundAndNoOtherSwitchDoes) {
  // The time-domain flight with the bound's switch time lands at rest; switching 0.05 s earlier
  // stops in the air, 0.05 s later hits the ground. That is the bound's optimality in miniature.
  const QuadrotorModel m = model_of_mass(2.57);
  const LandingBound b = vertical_only(m, BodyDrag::Body, false);
  const double g = m.gravity_mps2, a = b.max_thrust_accel_mps2, k = b.drag_per_m;
  const Flight on_time = fly_bang_bang(200.0, g, a, k, b.vertical.switch_time_s);
  EXPECT_NEAR(on_time.z_m, 0.0, 0.01);
  EXPECT_NEAR(on_time.vz_mps, 0.0, 0.05);
  EXPECT_NEAR(on_time.t_s, b.vertical.rest_time_s, 0.01);
  const Flight early = fly_bang_bang(200.0, g, a, k, b.vertical.switch_time_s - 0.05);
  EXPECT_GT(early.z_m, 0.5);           // stopped above the ground
  const Flight late = fly_bang_bang(200.0, g, a, k, b.vertical.switch_time_s + 0.05);
  EXPECT_LE(late.z_m, 0.0);
  EXPECT_LT(late.vz_mps, -0.5);        // hits the ground
  // The switch speed of the closed form: k v^2 = (e^{2kh} - 1) / (1/A + e^{2kh}/g).
  const double e = std::exp(2.0 * k * 200.0);
  EXPECT_NEAR(b.vertical.peak_speed_mps, std::sqrt((e - 1.0) / (1.0 / (a - g) + e / g) / k), 1e-3);
}

TEST(DescentBound, ThePaperDronesBoundsAgreeWithTheIssuesIndependentNumbers) {
  // Issue 13 measured, outside the project: 0.96 m/s^2 of margin and 17.0 s (body drag) / 17.5 s
  // (all-section drag) for the vertical 200 m at 2.57 kg; 7.2 m/s^2 and about 13.9 s at 1.631 kg.
  const LandingBound heavy = vertical_only(model_of_mass(2.57), BodyDrag::Body, false);
  EXPECT_NEAR(heavy.thrust_margin_mps2, 0.96, 0.01);
  EXPECT_NEAR(heavy.vertical.rest_time_s, 17.0, 0.1);
  EXPECT_NEAR(vertical_only(model_of_mass(2.57), BodyDrag::AllSections, false).vertical.rest_time_s, 17.5, 0.1);
  const LandingBound light = vertical_only(model_of_mass(1.631), BodyDrag::Body, false);
  EXPECT_NEAR(light.thrust_margin_mps2, 7.2, 0.05);
  EXPECT_NEAR(light.vertical.rest_time_s, 13.9, 0.1);
  // The paper's ~16 s arrival is below the heavy drone's bound, so no landing of this model has it.
  EXPECT_GT(heavy.arrival_time_s(), 16.0);
}

TEST(DescentBound, TheIncentiveAndTheArrivalRadiusOnlyLowerTheBound) {
  const QuadrotorModel m = model_of_mass(2.57);
  const LandingBound plain = vertical_only(m, BodyDrag::Body, false);
  const LandingBound inc = vertical_only(m, BodyDrag::Body, true);
  // Eq. (17) takes gravity away in the last metre or two, where the drone can then brake at the
  // full 10.8 m/s^2; the quadratic drag carries that extra speed up the braking curve
  // (w grows like e^{2 k_d z}), so the bound drops by seconds, not by a few milliseconds.
  EXPECT_LT(inc.vertical.rest_time_s, plain.vertical.rest_time_s - 1.0);
  // ... and stays above a descent whose braking has no gravity at all.
  AxisTransfer no_gravity_braking;
  no_gravity_braking.distance_m = 200.0;
  const double g = m.gravity_mps2, a = inc.max_thrust_accel_mps2, k = inc.drag_per_m;
  no_gravity_braking.go = [g, k](double, double w) { return g - k * w; };
  no_gravity_braking.stop = [a, k](double, double w) { return a + k * w; };
  EXPECT_GT(inc.vertical.rest_time_s, min_time_transfer(no_gravity_braking).rest_time_s);
  EXPECT_LT(inc.vertical.arrival_time_s, inc.vertical.rest_time_s);
  EXPECT_GT(inc.vertical.arrival_time_s, inc.vertical.switch_time_s);
}

TEST(DescentBound, TheCoupledImpulseBoundIsTheRootOfItsInequalityAndBindsForTheLightDrone) {
  // Where no excursion pays (V T <= 2 D on both axes) the bound is the positive root of
  // tan(tilt) g T^2 + (tan(tilt) s0 + v_h0) T - k_d (D_h^2 + tan(tilt) D_z^2) = 0.
  const double g = 9.81, a = 10.77, k = 0.02127, tilt = largest_total_tilt_rad(true, 0.31415926535897931);
  const double T = coupled_impulse_time_s(200.0, 200.0, 11.0, 0.0, g, a, k, tilt);
  const double t = std::tan(tilt);
  ASSERT_LE(std::sqrt(a / k) * T, 400.0);
  EXPECT_NEAR(t * g * T * T + 11.0 * T - k * (200.0 * 200.0 + t * 200.0 * 200.0), 0.0, 1e-6);
  EXPECT_GT(coupled_impulse_time_s(200.0, 200.0, 11.0, 0.0, g, a, k, 0.31415926535897931), T);  // less tilt: slower
  EXPECT_LT(coupled_impulse_time_s(200.0, 200.0, 12.0, 0.0, g, a, k, tilt), T);                 // more speed: faster
  EXPECT_EQ(coupled_impulse_time_s(0.0, 0.0, 0.0, 0.0, g, a, k, tilt), 0.0);
  // Where a climb could pay (V T > 2 D), allowing it only lowers the bound.
  const double short_climb = coupled_impulse_time_s(200.0, 100.0, 11.0, 0.0, g, a, k, tilt);
  const double root = (-11.0 + std::sqrt(121.0 + 4.0 * t * g * k * (40000.0 + t * 10000.0))) / (2.0 * t * g);
  EXPECT_LE(short_climb, root + 1e-9);
  // Measured (ecoflight-plan landing --bound-only): 15.27 s at 2.57 kg, where the axes give 14.98 s;
  // 19.45 s at 1.631 kg, whose drag per kilogram is 58 % higher (the drag area does not shrink with
  // the mass), where the axes give 14.40 s.
  LandingBoundInput in;
  in.max_tilt_rad = tilt;
  const LandingBound heavy = landing_time_bound(model_of_mass(2.57), BodyDrag::Body, omega_max(), in);
  const LandingBound light = landing_time_bound(model_of_mass(1.631), BodyDrag::Body, omega_max(), in);
  EXPECT_NEAR(heavy.arrival_time_s(), 15.268, 0.002);
  EXPECT_EQ(heavy.arrival_time_s(), heavy.coupled_arrival_time_s);
  EXPECT_NEAR(light.arrival_time_s(), 19.4, 0.1);
  EXPECT_NEAR(light.drag_per_m / heavy.drag_per_m, 2.57 / 1.631, 1e-12);
  EXPECT_LT(light.coupled_arrival_time_s, light.coupled_rest_time_s);
}

TEST(DescentBound, TheHorizontalAxisAndFeasibility) {
  const QuadrotorModel m = model_of_mass(2.57);
  LandingBoundInput in;
  in.max_tilt_rad = largest_total_tilt_rad(true, 0.31415926535897931);
  EXPECT_NEAR(in.max_tilt_rad, 0.4405, 1e-4);  // acos(cos^2(pi/10)): roll and pitch both at pi/10
  const LandingBound b = landing_time_bound(m, BodyDrag::Body, omega_max(), in);
  ASSERT_TRUE(b.feasible());
  // 200 m at 11 m/s would take 18.2 s at constant speed; the thrust lets it go faster and brake.
  EXPECT_LT(b.horizontal.rest_time_s, 200.0 / 11.0);
  EXPECT_GT(b.horizontal.peak_speed_mps, 11.0);
  // Alone it arrives at 14.98 s (`ecoflight-plan landing --bound-only`), before the coupled bound.
  EXPECT_NEAR(b.horizontal.arrival_time_s, 14.978, 0.002);
  EXPECT_LT(b.horizontal.arrival_time_s, b.arrival_time_s());
  // A drone that cannot carry its weight cannot stop a descent.
  QuadrotorModel heavy = m;
  heavy.mass_kg = 4.0;
  EXPECT_FALSE(vertical_only(heavy, BodyDrag::Body, false).vertical.feasible);
  EXPECT_TRUE(std::isinf(closed_form_descent_time_s(200.0, 9.81, 9.0, 0.02)));
}

}  // namespace
}  // namespace ecoflight
