// Motor electrical power, eq. (28), against NOTES' independent figures.
#include <gtest/gtest.h>

#include "ecoflight/motor.hpp"

namespace ecoflight {
namespace {

const Vehicle kPaper = Vehicle::from(Params{});

TEST(MotorPower, MatchesNotesAtReferenceSpeeds) {
  const MotorPowerModel m = MotorPowerModel::from(kPaper);
  EXPECT_NEAR(m.power_W(1200.0, 0.0), 581.4, 0.05);
  EXPECT_NEAR(m.power_W(912.32, 0.0), 339.2, 0.05);
  EXPECT_NEAR(m.power_W(1145.0, 0.0), 529.2, 0.05);
  // Four motors at 1200 rad/s for 22 s (NOTES: 51.2 kJ)
  EXPECT_NEAR(4 * m.power_W(1200.0, 0.0) * 22.0, 51.2e3, 50.0);
}

TEST(MotorPower, TermByTermAgainstEq28) {
  const auto& mp = kPaper.p.motor;
  const double R = mp.winding_resistance_ohm, K = mp.torque_constant_Vspr, Tf = mp.friction_torque_Nm,
               Df = mp.viscous_damping_Nmspr, kt = kPaper.d.drag_factor_Nms2, J = kPaper.d.rotor_inertia_kgm2;
  const double w = 700.0, a = 350.0;
  const double eq28 = R * Tf * Tf / (K * K) + Tf / K * (2 * R * Df / K + K) * w +
                      (Df / K * (R * Df / K + K) + 2 * R * Tf * kt / (K * K)) * w * w + kt / K * (2 * R * Df / K + K) * w * w * w +
                      R * kt * kt / (K * K) * w * w * w * w + R * J * J / (K * K) * a * a;
  EXPECT_NEAR(MotorPowerModel::from(kPaper).power_W(w, a), eq28, 1e-12 * eq28);
}

TEST(MotorPower, IsRIsquaredPlusBackEmfWithoutAccelerationCrossTerms) {
  // With zero acceleration eq. (28) equals R I^2 + K_T w I for I = (T_f + D_f w + k_tau w^2) / K_T.
  const auto& mp = kPaper.p.motor;
  const double w = 1000.0;
  const double I = (mp.friction_torque_Nm + mp.viscous_damping_Nmspr * w + kPaper.d.drag_factor_Nms2 * w * w) / mp.torque_constant_Vspr;
  const double P = mp.winding_resistance_ohm * I * I + mp.torque_constant_Vspr * w * I;
  EXPECT_NEAR(MotorPowerModel::from(kPaper).power_W(w, 0.0), P, 1e-9 * P);
}

TEST(MotorPower, SumsOverFourMotors) {
  const MotorPowerModel m = MotorPowerModel::from(kPaper);
  const std::array<double, 4> w{1000, 1100, 1200, 900}, a{0, 10, -20, 30};
  double sum = 0;
  for (int i = 0; i < 4; ++i) sum += m.power_W(w[i], a[i]);
  EXPECT_DOUBLE_EQ(m.total_power_W(w, a), sum);
}

}  // namespace
}  // namespace ecoflight
