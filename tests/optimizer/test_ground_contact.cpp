// Ground contact option of the 16-state dynamics (DynamicsOptions::ground_contact).
#include <gtest/gtest.h>

#include "ecoflight/integrator.hpp"
#include "ecoflight/quadrotor.hpp"

#include <unsupported/Eigen/AutoDiff>

namespace ecoflight {
namespace {

const Vehicle kPaper = Vehicle::from(Params{});
const QuadrotorModel kModel = QuadrotorModel::from(kPaper);

QuadState<double> on_ground(double omega) {
  QuadState<double> x = QuadState<double>::Zero();
  for (int i = 0; i < 4; ++i) x[sx::W1 + i] = omega;
  return x;
}

DynamicsOptions with_ground() {
  DynamicsOptions o;
  o.ground_contact = true;
  return o;
}

TEST(GroundContact, OffByDefaultAndLeavesFlightUnchanged) {
  EXPECT_FALSE(DynamicsOptions{}.ground_contact);
  QuadState<double> x = on_ground(900.0);
  x[sx::Z] = 10.0;  // well above the contact height
  x[sx::VZ] = -1.0, x[sx::PHI] = 0.1, x[sx::THETA] = -0.2;
  const auto a = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {});
  const auto b = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, with_ground());
  for (int i = 0; i < sx::kSize; ++i) EXPECT_EQ(a[i], b[i]) << i;
}

TEST(GroundContact, CarriesTheWeightTheRotorsDoNot) {
  // At rest on the ground with the paper's x0 motor speed (thrust < weight for 2.57 kg):
  // without contact it falls at (T/m - g); with contact the vertical acceleration vanishes.
  const auto x = on_ground(912.32);
  const double net = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::VZ];
  EXPECT_LT(net, -3.0);
  const DynamicsOptions o = with_ground();
  const double az = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, o)[sx::VZ];
  EXPECT_NEAR(az, 0.0, 1e-12);
  // Motors off: the ground carries all the weight.
  const double az0 = quadrotor_dynamics<double>(on_ground(0.0), QuadInput<double>::Zero(), kModel, o)[sx::VZ];
  EXPECT_NEAR(az0, 0.0, 1e-12);
}

TEST(GroundContact, NoForceWhenNothingElseActs) {
  // Net acceleration zero (e.g. motors off at the landing-incentive destination): no push.
  EXPECT_EQ(ground_normal_acceleration(0.0, 0.0, 0.05, 0.05), 0.0);
  EXPECT_EQ(smooth_positive_part(0.0, 0.05), 0.0);
}

TEST(GroundContact, LetsTheDroneLiftOffHeldBackByAtMostEpsOver7) {
  const DynamicsOptions o = with_ground();
  const double eps = o.ground_force_smoothing_mps2;
  const auto x = on_ground(1200.0);  // thrust 27.7 N > weight 25.2 N
  const double free_az = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, {})[sx::VZ];
  const double az = quadrotor_dynamics<double>(x, QuadInput<double>::Zero(), kModel, o)[sx::VZ];
  ASSERT_GT(free_az, 0.5);
  EXPECT_NEAR(az, free_az, free_az * std::exp(-2.0 * free_az / eps));  // exponentially close to free
  EXPECT_LT(free_az - az, 1e-4);
  // The largest hold-back over all upward nets is 0.14 eps (at net = 0.65 eps).
  double worst = 0.0;
  for (int i = 1; i <= 1000; ++i) {
    const double net = eps * 0.01 * i;
    worst = std::min(worst, ground_normal_acceleration(0.0, net, 0.05, eps));  // net up to 10 eps
  }
  EXPECT_LT(worst, 0.0);
  EXPECT_GT(worst, -0.14 * eps);
}

TEST(GroundContact, SupportFadesOutSmoothlyOverTheContactHeight) {
  const double d = 0.05;
  EXPECT_EQ(ground_support_weight(-0.01, d), 1.0);
  EXPECT_EQ(ground_support_weight(0.0, d), 1.0);
  EXPECT_DOUBLE_EQ(ground_support_weight(0.5 * d, d), 0.5);
  EXPECT_EQ(ground_support_weight(d, d), 0.0);
  EXPECT_EQ(ground_support_weight(1.0, d), 0.0);
  // Monotone, and C1 at both ends (slopes by differences vanish there).
  double prev = 1.0;
  for (int i = 0; i <= 100; ++i) {
    const double w = ground_support_weight(d * i / 100.0, d);
    EXPECT_LE(w, prev + 1e-15);
    prev = w;
  }
  const double hstep = 1e-7;
  EXPECT_NEAR((ground_support_weight(hstep, d) - 1.0) / hstep, 0.0, 1e-6);
  EXPECT_NEAR((ground_support_weight(d - hstep, d) - 0.0) / hstep, 0.0, 1e-6);
}

TEST(GroundContact, DifferentiableThroughTheTemplatedDynamics) {
  // The templated rhs with the contact compiles with AutoDiff and matches central differences.
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, sx::kSize, 1>>;
  const DynamicsOptions o = with_ground();
  QuadState<double> x = on_ground(1000.0);
  x[sx::Z] = 0.02, x[sx::VZ] = -0.3, x[sx::PHI] = 0.05, x[sx::THETA] = 0.1;
  QuadState<AD> xa;
  for (int i = 0; i < sx::kSize; ++i) xa[i] = AD(x[i], sx::kSize, i);
  QuadInput<AD> ua;
  for (int i = 0; i < 4; ++i) ua[i] = AD(0.0);
  const auto fa = quadrotor_dynamics<AD>(xa, ua, kModel, o);
  for (int j : {sx::Z, sx::VZ, sx::PHI, sx::THETA, sx::W1}) {
    QuadState<double> xp = x, xm = x;
    const double h = 1e-6;
    xp[j] += h, xm[j] -= h;
    const double fd = (quadrotor_dynamics<double>(xp, QuadInput<double>::Zero(), kModel, o)[sx::VZ] -
                       quadrotor_dynamics<double>(xm, QuadInput<double>::Zero(), kModel, o)[sx::VZ]) / (2 * h);
    EXPECT_NEAR(fa[sx::VZ].derivatives()[j], fd, 1e-5 * (1.0 + std::abs(fd))) << "d a_z / d x[" << j << "]";
  }
}

TEST(GroundContact, PlantRestsOnTheGroundWithMotorsBelowHover) {
  // CVODE through the same option: 5 s at the paper's x0 speed, the drone stays on the ground
  // (z within the contact layer, never below -1 mm) instead of falling through it.
  const MotorPowerModel pm = MotorPowerModel::from(kPaper);
  QuadrotorIntegrator integ(kModel, pm, with_ground());
  integ.reset(0.0, on_ground(912.32));
  double zmin = 0.0, zmax = 0.0;
  for (int k = 1; k <= 50; ++k) {
    integ.advance(0.1 * k, QuadInput<double>::Zero());
    zmin = std::min(zmin, integ.state()[sx::Z]);
    zmax = std::max(zmax, integ.state()[sx::Z]);
  }
  EXPECT_GT(zmin, -1e-3);
  EXPECT_LT(zmax, 0.05);
  // Without contact it falls by about (g - T/m) t^2 / 2.
  QuadrotorIntegrator fall(kModel, pm, DynamicsOptions{});
  fall.reset(0.0, on_ground(912.32));
  fall.advance(5.0, QuadInput<double>::Zero());
  EXPECT_LT(fall.state()[sx::Z], -10.0);
}

}  // namespace
}  // namespace ecoflight
