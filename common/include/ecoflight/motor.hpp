// Motor electrical power, paper eq. (28) (a power in W per motor, NOTES item 4).
//
// Eq. (28) is R I^2 + K_T omega I with the motor current I = (T_f + D_f w + k_tau w^2 + J a) / K_T,
// expanded, keeping the rotor-acceleration contribution only as the R J^2 a^2 / K_T^2 term (the
// paper's, and Morbidi et al.'s, form). Templated so collocation can differentiate it.
#pragma once

#include <array>

#include "ecoflight/params.hpp"

namespace ecoflight {

/// Polynomial coefficients of eq. (28): P(w, a) = c0 + c1 w + c2 w^2 + c3 w^3 + c4 w^4 + ca a^2.
struct MotorPowerModel {
  double c0_W;        // R T_f^2 / K_T^2
  double c1_Wspr;     // T_f / K_T (2 R D_f / K_T + K_T)
  double c2_Ws2pr2;   // D_f / K_T (R D_f / K_T + K_T) + 2 R T_f k_tau / K_T^2
  double c3_Ws3pr3;   // k_tau / K_T (2 R D_f / K_T + K_T)
  double c4_Ws4pr4;   // R k_tau^2 / K_T^2
  double ca_Ws4pr2;   // R J^2 / K_T^2 (multiplies the squared angular acceleration)

  static MotorPowerModel from(const Vehicle& v) {
    const auto& m = v.p.motor;
    const double R = m.winding_resistance_ohm, K = m.torque_constant_Vspr, Tf = m.friction_torque_Nm,
                 Df = m.viscous_damping_Nmspr, kt = v.d.drag_factor_Nms2, J = v.d.rotor_inertia_kgm2;
    MotorPowerModel c{};
    c.c0_W = R * Tf * Tf / (K * K);
    c.c1_Wspr = Tf / K * (2.0 * R * Df / K + K);
    c.c2_Ws2pr2 = Df / K * (R * Df / K + K) + 2.0 * R * Tf * kt / (K * K);
    c.c3_Ws3pr3 = kt / K * (2.0 * R * Df / K + K);
    c.c4_Ws4pr4 = R * kt * kt / (K * K);
    c.ca_Ws4pr2 = R * J * J / (K * K);
    return c;
  }

  /// Electrical power of one motor at speed omega [rad/s] and acceleration alpha [rad/s^2], in W.
  template <class S>
  S power_W(const S& omega, const S& alpha) const {
    return c0_W + omega * (c1_Wspr + omega * (c2_Ws2pr2 + omega * (c3_Ws3pr3 + omega * c4_Ws4pr4))) +
           ca_Ws4pr2 * alpha * alpha;
  }

  /// Sum over the four motors, in W.
  template <class S>
  S total_power_W(const std::array<S, 4>& omega, const std::array<S, 4>& alpha) const {
    S sum = power_W(omega[0], alpha[0]);
    for (int i = 1; i < 4; ++i) sum += power_W(omega[i], alpha[i]);
    return sum;
  }
};

}  // namespace ecoflight
