// The 16-state dynamics, eqs. (12)-(27).
#include <gtest/gtest.h>

#include "ecoflight/quadrotor.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace ecoflight {
namespace {

const Vehicle kPaper = Vehicle::from(Params{});
const QuadrotorModel kModel = QuadrotorModel::from(kPaper);

QuadState<double> hover_state(double omega) {
  QuadState<double> x = QuadState<double>::Zero();
  x[sx::Z] = 100.0;
  for (int i = 0; i < 4; ++i) x[sx::W1 + i] = omega;
  return x;
}

TEST(Quadrotor, HoverAtNotesSpeedHasZeroAcceleration) {
  EXPECT_NEAR(kPaper.d.hover_speed_radps, 1145.07, 0.01);
  const auto xdot = quadrotor_dynamics<double>(hover_state(1145.07), QuadInput<double>::Zero(), kModel, {});
  EXPECT_NEAR(xdot[sx::VZ], 0.0, 1e-4);  // the exact hover is 1145.074 rad/s: 0.004 rad/s off is 7e-5 m/s^2
  EXPECT_NEAR(xdot[sx::VX], 0.0, 1e-12);
  EXPECT_NEAR(xdot[sx::VY], 0.0, 1e-12);
  for (int i = sx::P; i <= sx::R; ++i) EXPECT_NEAR(xdot[i], 0.0, 1e-12) << "index " << i;
  // Exactly at the derived hover speed the vertical acceleration vanishes to rounding.
  const auto exact = quadrotor_dynamics<double>(hover_state(kPaper.d.hover_speed_radps), QuadInput<double>::Zero(), kModel, {});
  EXPECT_NEAR(exact[sx::VZ], 0.0, 1e-12);
}

TEST(Quadrotor, KinematicRowsCopyVelocitiesAndInputs) {
  QuadState<double> x = hover_state(1000.0);
  x[sx::VX] = 1, x[sx::VY] = 2, x[sx::VZ] = 3, x[sx::P] = 0.1, x[sx::Q] = 0.2, x[sx::R] = 0.3;
  QuadInput<double> u(10, 20, 30, 40);
  const auto xdot = quadrotor_dynamics<double>(x, u, kModel, {});
  EXPECT_EQ(xdot[sx::X], 1); EXPECT_EQ(xdot[sx::Y], 2); EXPECT_EQ(xdot[sx::Z], 3);
  EXPECT_EQ(xdot[sx::PHI], 0.1); EXPECT_EQ(xdot[sx::THETA], 0.2); EXPECT_EQ(xdot[sx::PSI], 0.3);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(xdot[sx::W1 + i], u[i]);
}

TEST(Quadrotor, PurePitchAcceleratesAlongPlusX) {
  QuadState<double> x = hover_state(1145.07);
  x[sx::THETA] = 0.2;
  const auto xdot = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {});
  const double T_over_m = 4 * kPaper.d.thrust_factor_Ns2 * 1145.07 * 1145.07 / kPaper.d.mass_kg;
  EXPECT_NEAR(xdot[sx::VX], T_over_m * std::sin(0.2), 1e-12);
  EXPECT_GT(xdot[sx::VX], 0.0);
  EXPECT_NEAR(xdot[sx::VY], 0.0, 1e-12);
  EXPECT_LT(xdot[sx::VZ], 0.0);  // cos(theta) < 1 loses lift
}

TEST(Quadrotor, PositiveRollAcceleratesAlongMinusY) {
  QuadState<double> x = hover_state(1145.07);
  x[sx::PHI] = 0.2;
  const auto xdot = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {});
  EXPECT_LT(xdot[sx::VY], 0.0);  // eq. (16): -sin(phi) cos(psi)
}

TEST(Quadrotor, LandingIncentiveFactor) {
  const double k = kPaper.p.landing.incentive_decay_rate_pm2;
  EXPECT_DOUBLE_EQ(landing_incentive_factor(0.0, 0.0, 0.0, k), 0.0);
  EXPECT_NEAR(landing_incentive_factor(5.0, 0.0, 0.0, k), 1.0, 1e-15);
  // Matches the printed form 2 / (1 + exp(-k d^2)) - 1
  for (double d : {0.1, 0.3, 0.5, 1.0}) EXPECT_NEAR(landing_incentive_factor(d, 0.0, 0.0, k), 2.0 / (1.0 + std::exp(-k * d * d)) - 1.0, 1e-15);

  DynamicsOptions o;
  o.landing_incentive = true;
  o.incentive_decay_rate_pm2 = k;
  o.destination_m = Eigen::Vector3d(6070.21, 0.0, 0.0);
  QuadState<double> x = QuadState<double>::Zero();  // motors off
  x[sx::X] = 6070.21;
  EXPECT_NEAR(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, o)[sx::VZ], 0.0, 1e-15);
  x[sx::X] = 5870.21, x[sx::Z] = 200.0;
  EXPECT_NEAR(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, o)[sx::VZ], -kPaper.p.environment.gravity_mps2, 1e-12);
}

TEST(Quadrotor, YawTorqueFollowsSpinDirections) {
  // Motors 1 and 3 spin anti-clockwise, 2 and 4 clockwise (Fig. 6); eq. (23) gives the body a
  // yaw acceleration of k_tau (w1^2 - w2^2 + w3^2 - w4^2) / I_z.
  QuadState<double> x = hover_state(1100.0);
  x[sx::W1] = x[sx::W3] = 1150.0;
  const double expected = kPaper.d.drag_factor_Nms2 * 2 * (1150.0 * 1150.0 - 1100.0 * 1100.0) / kPaper.p.drone.inertia_z_kgm2;
  EXPECT_NEAR(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::R], expected, 1e-12);
  EXPECT_GT(expected, 0.0);
  x = hover_state(1100.0);
  x[sx::W2] = x[sx::W4] = 1150.0;
  EXPECT_NEAR(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::R], -expected, 1e-12);
  // Equal speeds on all four: no yaw, no roll, no pitch.
  const auto balanced = quadrotor_dynamics<double>(hover_state(1100.0), QuadInput<double>::Zero(), kModel, {});
  EXPECT_EQ(balanced[sx::R], 0.0);
}

TEST(Quadrotor, RollAndPitchTorquesFromOpposingMotors) {
  QuadState<double> x = hover_state(1100.0);
  x[sx::W2] = 1150.0;  // eq. (21): (F2 - F4) l / I_x
  EXPECT_GT(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::P], 0.0);
  x = hover_state(1100.0);
  x[sx::W3] = 1150.0;  // eq. (22): (F3 - F1) l / I_y
  EXPECT_GT(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::Q], 0.0);
}

TEST(Quadrotor, GyroscopicCouplingOfEq21And22) {
  QuadState<double> x = hover_state(1100.0);
  x[sx::W1] = 1200.0;  // wbar = 100 rad/s
  x[sx::W3] = 1100.0;
  x[sx::W2] = x[sx::W4] = 1100.0;
  x[sx::Q] = 0.5;  // theta' drives phi'' = -J theta' wbar / I_x (plus zero F2 - F4)
  const double J = kPaper.d.rotor_inertia_kgm2, Ix = kPaper.p.drone.inertia_x_kgm2;
  EXPECT_NEAR(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::P], -J * 0.5 * 100.0 / Ix, 1e-12);
}

TEST(Quadrotor, DragOpposesAirRelativeVelocity) {
  QuadState<double> x = hover_state(kPaper.d.hover_speed_radps);
  x[sx::VX] = 10.0;
  const double kd = 0.5 * 1.49 * 0.0599 * 1.225 / kPaper.d.mass_kg;
  EXPECT_NEAR(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::VX], -kd * 100.0, 1e-12);
  DynamicsOptions o;
  o.wind_mps = Eigen::Vector3d(10.0, 0.0, 0.0);  // moving with the air: no drag
  EXPECT_NEAR(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, o)[sx::VX], 0.0, 1e-12);
  o = {};
  o.drag = BodyDrag::None;
  EXPECT_EQ(quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, o)[sx::VX], 0.0);
}

TEST(Quadrotor, TemplatedOnScalarAutoDiffMatchesFiniteDifferences) {
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 20, 1>>;
  QuadState<double> x0 = hover_state(1100.0);
  x0 << 5, -3, 40, 2, -1, 0.5, 0.1, -0.2, 0.3, 0.05, -0.04, 0.02, 1100, 1150, 1080, 1120;
  QuadInput<double> u0(5, -3, 2, 1);
  DynamicsOptions o;
  o.landing_incentive = true;
  o.destination_m = Eigen::Vector3d(5.5, -3.2, 39.8);
  QuadState<AD> x;
  QuadInput<AD> u;
  for (int i = 0; i < 16; ++i) x[i] = AD(x0[i], 20, i);
  for (int i = 0; i < 4; ++i) u[i] = AD(u0[i], 20, 16 + i);
  const QuadState<AD> f = quadrotor_dynamics<AD>(x, u, kModel, o);
  for (int j = 0; j < 20; ++j) {
    const double h = j >= 12 && j < 16 ? 1e-3 : 1e-6;
    QuadState<double> xp = x0, xm = x0;
    QuadInput<double> up = u0, um = u0;
    if (j < 16) xp[j] += h, xm[j] -= h; else up[j - 16] += h, um[j - 16] -= h;
    const QuadState<double> fd = (quadrotor_dynamics<double>(xp, up, kModel, o) - quadrotor_dynamics<double>(xm, um, kModel, o)) / (2 * h);
    for (int i = 0; i < 16; ++i) EXPECT_NEAR(f[i].derivatives()[j], fd[i], 1e-6 * (1 + std::abs(fd[i]))) << "df" << i << "/dx" << j;
  }
}

}  // namespace
}  // namespace ecoflight
