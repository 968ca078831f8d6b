// CVODE integration of the quadrotor against closed-form motions.
#include <gtest/gtest.h>

#include "ecoflight/integrator.hpp"

namespace ecoflight {
namespace {

const Vehicle kPaper = Vehicle::from(Params{});

TEST(Integrator, HoverStaysPutAndIntegratesHoverPower) {
  QuadrotorIntegrator integ(QuadrotorModel::from(kPaper), MotorPowerModel::from(kPaper), {});
  QuadState<double> x = QuadState<double>::Zero();
  x[sx::Z] = 50.0;
  for (int i = 0; i < 4; ++i) x[sx::W1 + i] = kPaper.d.hover_speed_radps;
  integ.reset(0.0, x);
  integ.advance(10.0, QuadInput<double>::Zero());
  EXPECT_NEAR(integ.time_s(), 10.0, 1e-12);
  EXPECT_NEAR(integ.state()[sx::Z], 50.0, 1e-6);
  const double p = 4 * MotorPowerModel::from(kPaper).power_W(kPaper.d.hover_speed_radps, 0.0);
  EXPECT_NEAR(integ.energy_J(), 10.0 * p, 1e-6 * p * 10.0);
}

TEST(Integrator, MotorsOffIsFreeFallWithoutDrag) {
  DynamicsOptions o;
  o.drag = BodyDrag::None;
  QuadrotorIntegrator integ(QuadrotorModel::from(kPaper), MotorPowerModel::from(kPaper), o);
  QuadState<double> x = QuadState<double>::Zero();
  x[sx::Z] = 200.0;
  integ.reset(0.0, x);
  integ.advance(2.0, QuadInput<double>::Zero());
  // Global error of BDF at the default 1e-8 local tolerances: a few 1e-6 here; assert 2e-5.
  EXPECT_NEAR(integ.state()[sx::Z], 200.0 - 0.5 * 9.807 * 4.0, 2e-5);
  EXPECT_NEAR(integ.state()[sx::VZ], -9.807 * 2.0, 2e-5);
}

TEST(Integrator, ConstantAndTimeVaryingMotorAcceleration) {
  QuadrotorIntegrator integ(QuadrotorModel::from(kPaper), MotorPowerModel::from(kPaper), {});
  QuadState<double> x = QuadState<double>::Zero();
  x[sx::Z] = 100.0;
  integ.reset(0.0, x);
  integ.advance(1.0, QuadInput<double>(100, 100, 100, 100));  // w = 100 t
  EXPECT_NEAR(integ.state()[sx::W1], 100.0, 1e-8);
  integ.advance_with(2.0, [](double t) { return QuadInput<double>::Constant(200.0 * (t - 1.0)); });  // w = 100 + 100 (t-1)^2
  EXPECT_NEAR(integ.state()[sx::W3], 200.0, 2e-5);
}

}  // namespace
}  // namespace ecoflight
