#include "flight_controller.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ecoflight {

namespace {
constexpr double kDirectionThrust = 0.3;  // fraction of the weight (see allocate)
// In [-pi, pi]. Subtracting 2 pi in a loop never ended for a heading of 1e300 rad: one such
// ModeCommand hung the plant (found by tests/fuzz/fuzz_plant_commands).
double wrap_pi(double a) { return std::remainder(a, 2.0 * std::numbers::pi); }
}  // namespace

FlightController::FlightController(const QuadrotorModel& model, const DynamicsOptions& dyn, double max_speed_radps,
                                   bool clamp_speed, double period_s, const ControllerGains& gains)
    : m_(model), dyn_(dyn), w_max_(max_speed_radps), clamp_(clamp_speed), dt_(period_s), g_(gains) {
  // The discrete motor loop w += dt/tau (w* - w) must not overshoot.
  g_.motor_tau_s = std::max(g_.motor_tau_s, 1.5 * dt_);
}

void FlightController::reset_integrators() { airspeed_integral_ = altitude_integral_ = 0.0; }

Eigen::Vector3d FlightController::drag_accel(const Eigen::Vector3d& u) const { return drag_deceleration(m_, dyn_.drag, u); }

QuadState<double> FlightController::trim(double airspeed_mps, double heading_rad, const Eigen::Vector3d& position,
                                         const Eigen::Vector3d& wind) const {
  return level_flight_trim(m_, dyn_.drag, airspeed_mps, heading_rad, position, wind);
}

ControlOutput FlightController::inner(const QuadState<double>& x, const Eigen::Vector3d& wind, Eigen::Vector3d a,
                                      double psi_d, const QuadInput<double>& u_ff) {
  // Horizontal acceleration limit.
  const double ah = std::hypot(a.x(), a.y());
  if (ah > g_.max_accel_mps2) a.head<2>() *= g_.max_accel_mps2 / ah;
  const Eigen::Vector3d air = x.segment<3>(sx::VX) - wind;
  const Eigen::Vector3d F = m_.mass_kg * (a + Eigen::Vector3d(0, 0, m_.gravity_mps2) + drag_accel(air));
  return allocate(x, F, psi_d, AttitudeFeedForward{}, u_ff, 0.1 * m_.mass_kg * m_.gravity_mps2, Eigen::Vector2d::Zero(), true);
}

ControlOutput FlightController::allocate(const QuadState<double>& x, Eigen::Vector3d F, double psi_d, const AttitudeFeedForward& ff,
                                         const QuadInput<double>& u_ff, double min_thrust_N, const Eigen::Vector2d& fallback,
                                         bool vertical_priority) {
  F.z() = std::max(F.z(), min_thrust_N);
  // Tilt limit: keep the vertical component, shorten the horizontal one.
  const double fh = std::hypot(F.x(), F.y());
  const double fh_max = F.z() * std::tan(g_.max_tilt_rad);
  if (fh > fh_max) F.head<2>() *= fh_max / fh;
  // Thrust limit (clamped motors): the vertical component first, then what is left sideways
  // (hold, cruise); or the direction kept and the magnitude limited (tracking a plan, which is
  // feasible for this thrust, so the direction is what matters).
  const double T_max = 4.0 * m_.thrust_factor_Ns2 * w_max_ * w_max_;
  if (clamp_ && F.norm() > T_max) {
    if (vertical_priority) {
      F.z() = std::min(F.z(), T_max);
      const double fh_left = std::sqrt(std::max(T_max * T_max - F.z() * F.z(), 0.0));
      const double fh_now = std::hypot(F.x(), F.y());
      if (fh_now > fh_left) F.head<2>() *= fh_left / fh_now;
    } else {
      F *= T_max / F.norm();
    }
  }
  const double T = F.norm();
  const double cpsi = std::cos(x[sx::PSI]), spsi = std::sin(x[sx::PSI]);
  double phi_d = fallback.x(), theta_d = fallback.y();
  if (T > 1e-3 * m_.mass_kg * m_.gravity_mps2) {
    const double f1 = F.x() * cpsi + F.y() * spsi;  // = T cos(phi) sin(theta)
    const double f2 = F.x() * spsi - F.y() * cpsi;  // = T sin(phi)
    const double phi_F = std::asin(std::clamp(f2 / T, -1.0, 1.0));
    const double theta_F = std::atan2(f1, F.z());
    // A small thrust vector (a planned free fall and the spin-up after it) points wherever the
    // feedback pushes it: below kDirectionThrust of the weight blend towards the fallback attitude.
    const double lambda = std::min(T / (kDirectionThrust * m_.mass_kg * m_.gravity_mps2), 1.0);
    phi_d = lambda < 1.0 ? lambda * phi_F + (1.0 - lambda) * phi_d : phi_F;
    theta_d = lambda < 1.0 ? lambda * theta_F + (1.0 - lambda) * theta_d : theta_F;
  }

  const double phi = x[sx::PHI], theta = x[sx::THETA], psi = x[sx::PSI];
  const double p = x[sx::P], q = x[sx::Q], r = x[sx::R];
  const double phi_dd = ff.accels.x() + g_.attitude_kp * (phi_d - phi) + g_.attitude_kd * (ff.rates.x() - p);
  const double theta_dd = ff.accels.y() + g_.attitude_kp * (theta_d - theta) + g_.attitude_kd * (ff.rates.y() - q);
  const double psi_dd = ff.accels.z() + g_.yaw_kp * wrap_pi(psi_d - psi) + g_.yaw_kd * (ff.rates.z() - r);

  // Invert eqs. (21)-(23) for the rotor thrust differences and the yaw torque.
  const double wbar = x[sx::W1] - x[sx::W2] + x[sx::W3] - x[sx::W4];
  const double J = m_.rotor_inertia_kgm2, l = m_.arm_m;
  const double L = m_.Ix / l * (phi_dd - (m_.Iy - m_.Iz) / m_.Ix * q * r + J / m_.Ix * q * wbar);    // F2 - F4
  const double M = m_.Iy / l * (theta_dd - (m_.Iz - m_.Ix) / m_.Iy * p * r - J / m_.Iy * p * wbar);  // F3 - F1
  const double N = m_.Iz * (psi_dd - (m_.Ix - m_.Iy) / m_.Iz * p * q);                               // yaw torque
  // Thrust per rotor as tilt: T = sum F_i; with the attitude at its set-point T is exact.
  const double kb = m_.thrust_factor_Ns2, kt = m_.drag_factor_Nms2;
  const double S = T / kb, D = N / kt;  // sum and (1 - 2 + 3 - 4) of w_i^2
  const double A = 0.5 * (S + D), B = 0.5 * (S - D);  // w1^2 + w3^2, w2^2 + w4^2
  std::array<double, 4> s{0.5 * (A - M / kb), 0.5 * (B + L / kb), 0.5 * (A + M / kb), 0.5 * (B - L / kb)};
  const double w_max2 = w_max_ * w_max_;
  ControlOutput out;
  if (clamp_ && *std::max_element(s.begin(), s.end()) > w_max2) {
    // The collective gives way to the torques: w_i^2 = S/4 + d_i with the differential parts d_i
    // fixed by the torques; lower S until the busiest motor fits.
    out.saturated = true;
    const double d_max = *std::max_element(s.begin(), s.end()) - 0.25 * S;
    const double S_fit = std::max(4.0 * (w_max2 - d_max), 0.0);
    for (auto& si : s) si += 0.25 * (S_fit - S);
  }
  for (int i = 0; i < 4; ++i) {
    double si = std::max(s[static_cast<std::size_t>(i)], 0.0);
    if (clamp_ && si > w_max2) si = w_max2, out.saturated = true;
    out.speed_target_radps[i] = std::sqrt(si);
    const double ui = (out.speed_target_radps[i] - x[sx::W1 + i]) / g_.motor_tau_s + u_ff[i];
    out.u[i] = std::clamp(ui, -g_.max_motor_accel_radps2, g_.max_motor_accel_radps2);
  }
  return out;
}

ControlOutput FlightController::cruise(const QuadState<double>& x, const Eigen::Vector3d& wind, double airspeed_mps,
                                       double heading_rad, double altitude_m, const Eigen::Vector2d& corridor_point) {
  const Eigen::Vector2d h(std::cos(heading_rad), std::sin(heading_rad));
  const Eigen::Vector2d n(-h.y(), h.x());
  const Eigen::Vector2d pos(x[sx::X], x[sx::Y]);
  const Eigen::Vector2d vel(x[sx::VX], x[sx::VY]);
  const Eigen::Vector2d air = vel - wind.head<2>();
  // Lateral: stay on the corridor line (ground track).
  const double cross = (pos - corridor_point).dot(n);
  const double a_lat = -g_.position_kp * cross - g_.position_kd * vel.dot(n);
  // Along track: the air-relative speed that makes the total airspeed the commanded one.
  const double air_lat = air.dot(n), air_z = x[sx::VZ] - wind.z();
  const double target_along = std::sqrt(std::max(airspeed_mps * airspeed_mps - air_lat * air_lat - air_z * air_z, 0.0));
  const double e_v = target_along - air.dot(h);
  airspeed_integral_ = std::clamp(airspeed_integral_ + g_.airspeed_ki * e_v * dt_, -g_.integral_limit_mps, g_.integral_limit_mps);
  const double a_along = g_.airspeed_kp * e_v + airspeed_integral_;
  // Altitude.
  const double e_z = altitude_m - x[sx::Z];
  altitude_integral_ = std::clamp(altitude_integral_ + g_.altitude_ki * e_z * dt_, -g_.integral_limit_mps, g_.integral_limit_mps);
  const double a_z = g_.altitude_kp * e_z - g_.altitude_kd * x[sx::VZ] + altitude_integral_;
  Eigen::Vector3d a;
  a.head<2>() = a_along * h + a_lat * n;
  a.z() = a_z;
  return inner(x, wind, a, heading_rad);
}

ControlOutput FlightController::hover(const QuadState<double>& x, const Eigen::Vector3d& wind,
                                      const Eigen::Vector3d& position, double heading_rad) {
  const Eigen::Vector3d e = position - x.segment<3>(sx::X);
  const Eigen::Vector3d v = x.segment<3>(sx::VX);
  altitude_integral_ = std::clamp(altitude_integral_ + g_.altitude_ki * e.z() * dt_, -g_.integral_limit_mps, g_.integral_limit_mps);
  Eigen::Vector3d a;
  a.head<2>() = g_.position_kp * e.head<2>() - g_.position_kd * v.head<2>();
  a.z() = g_.altitude_kp * e.z() - g_.altitude_kd * v.z() + altitude_integral_;
  return inner(x, wind, a, heading_rad);
}

ControlOutput FlightController::track(const QuadState<double>& x, const Eigen::Vector3d& wind, const QuadState<double>& ref,
                                      const QuadState<double>& ref_dot, const QuadInput<double>& u_ff) {
  // Feed-forward: the reference's own thrust vector, T_ref b3(phi, theta, psi) (eqs. 15-17), and the
  // drag difference between the air the vehicle meets and the calm air of the plan.
  double T_ref = 0.0;
  for (int i = 0; i < 4; ++i) T_ref += m_.thrust_factor_Ns2 * ref[sx::W1 + i] * ref[sx::W1 + i];
  const double cphi = std::cos(ref[sx::PHI]), sphi = std::sin(ref[sx::PHI]), cth = std::cos(ref[sx::THETA]),
               sth = std::sin(ref[sx::THETA]), cpsi = std::cos(ref[sx::PSI]), spsi = std::sin(ref[sx::PSI]);
  const Eigen::Vector3d b3(cphi * sth * cpsi + sphi * spsi, cphi * sth * spsi - sphi * cpsi, cphi * cth);
  const Eigen::Vector3d v = x.segment<3>(sx::VX), v_ref = ref.segment<3>(sx::VX);
  Eigen::Vector3d F = T_ref * b3 + m_.mass_kg * (drag_accel(v - wind) - drag_accel(v_ref));
  // Feedback on the position and velocity errors.
  const Eigen::Vector3d e = ref.segment<3>(sx::X) - x.segment<3>(sx::X);
  const Eigen::Vector3d ev = v_ref - v;
  F += m_.mass_kg * (g_.position_kp * e + g_.position_kd * ev);
  AttitudeFeedForward ff;
  ff.rates = ref.segment<3>(sx::P);
  ff.accels = ref_dot.segment<3>(sx::P);
  return allocate(x, F, ref[sx::PSI], ff, u_ff, 0.0, Eigen::Vector2d(ref[sx::PHI], ref[sx::THETA]), false);
}

ControlOutput FlightController::land(const QuadState<double>& x, const Eigen::Vector3d& wind, const Eigen::Vector2d& position,
                                     double heading_rad, double touchdown_speed_mps, double tau_s, double max_descent_mps) {
  const Eigen::Vector2d e = position - x.segment<2>(sx::X);
  Eigen::Vector3d a;
  a.head<2>() = g_.position_kp * e - g_.position_kd * x.segment<2>(sx::VX);
  const double z = std::max(x[sx::Z], 0.0), vz = x[sx::VZ];
  const double descent = touchdown_speed_mps + z / tau_s;
  // On the unsaturated part of the profile the set-point itself changes at -z'/tau: feed it forward.
  const double vz_cmd = -std::min(descent, max_descent_mps);
  const double ff = descent < max_descent_mps ? -vz / tau_s : 0.0;
  a.z() = ff + g_.altitude_kd * (vz_cmd - vz);
  return inner(x, wind, a, heading_rad);
}

ControlOutput FlightController::spin_down(const QuadState<double>& x) const {
  ControlOutput out;
  for (int i = 0; i < 4; ++i) out.u[i] = std::clamp(-x[sx::W1 + i] / g_.motor_tau_s, -g_.max_motor_accel_radps2, g_.max_motor_accel_radps2);
  return out;
}

}  // namespace ecoflight
