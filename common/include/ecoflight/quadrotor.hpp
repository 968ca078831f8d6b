// The 16-state quadrotor of paper eqs. (12)-(27).
//
// State (NOTES item 3):  x y z [m], x' y' z' [m/s], phi theta psi [rad], phi' theta' psi' [rad/s],
//                        w1..w4 [rad/s] (motor speeds);  z is up, gravity acts along -z.
// Input:                 a1..a4 [rad/s^2], the motor angular accelerations (eq. 11).
//
// `quadrotor_rhs` is templated on the scalar so the same code serves doubles (SUNDIALS),
// automatic-differentiation scalars (the trajectory optimizer) and anything else with the usual
// arithmetic and sin/cos/tanh/abs found by argument-dependent lookup.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

#include "ecoflight/params.hpp"

namespace ecoflight {

/// Indices into the state vector.
namespace sx {
enum : int { X = 0, Y, Z, VX, VY, VZ, PHI, THETA, PSI, P, Q, R, W1, W2, W3, W4 };
inline constexpr int kSize = 16;
inline constexpr int kInputs = 4;
}  // namespace sx

template <class S>
using QuadState = Eigen::Matrix<S, sx::kSize, 1>;
template <class S>
using QuadInput = Eigen::Matrix<S, sx::kInputs, 1>;

/// Which aerodynamic drag eqs. (15)-(17) apply.
enum class BodyDrag {
  Body,         // C_D1 rho A_1, the literal reading of eqs. (15)-(17) (NOTES item 5)
  AllSections,  // sum_k C_Dk A_k, consistent with the cruise model
  None,
};

/// The drag reading a config names (plant.drag_model, optimizer.drag: body, all_sections, none;
/// their schema admits nothing else). Throws std::invalid_argument for any other name.
inline BodyDrag body_drag_from_name(const std::string& name) {
  if (name == "body") return BodyDrag::Body;
  if (name == "all_sections") return BodyDrag::AllSections;
  if (name == "none") return BodyDrag::None;
  throw std::invalid_argument("unknown drag model '" + name + "'");
}

/// Everything eqs. (12)-(27) need, precomputed from a Vehicle.
struct QuadrotorModel {
  double mass_kg;
  double gravity_mps2;
  double thrust_factor_Ns2;  // k_b
  double drag_factor_Nms2;   // k_tau
  double arm_m;              // l
  double Ix, Iy, Iz;         // kg m^2
  double rotor_inertia_kgm2; // J
  double body_drag_area_m2;  // C_D1 A_1
  double all_drag_area_m2;   // sum C_Dk A_k
  double air_density_kgpm3;

  static QuadrotorModel from(const Vehicle& v) {
    const auto& dr = v.p.drone;
    return QuadrotorModel{v.d.mass_kg,
                          v.p.environment.gravity_mps2,
                          v.d.thrust_factor_Ns2,
                          v.d.drag_factor_Nms2,
                          dr.arm_length_m,
                          dr.inertia_x_kgm2,
                          dr.inertia_y_kgm2,
                          dr.inertia_z_kgm2,
                          v.d.rotor_inertia_kgm2,
                          dr.body.drag_coefficient * dr.body.area_m2,
                          v.d.sum_drag_area_m2,
                          v.p.environment.air_density_kgpm3};
  }
};

/// Drag per unit mass of a drag reading, k_d = C_D A rho / (2 m) [1/m]: eqs. (15)-(17) are
/// x'' = ... - k_d u |u| per axis (u the air-relative velocity).
inline double drag_per_m(const QuadrotorModel& m, BodyDrag drag) {
  double area = 0.0;
  if (drag == BodyDrag::Body) area = m.body_drag_area_m2;
  if (drag == BodyDrag::AllSections) area = m.all_drag_area_m2;
  return 0.5 * area * m.air_density_kgpm3 / m.mass_kg;
}

/// Options of the dynamics that are not vehicle parameters.
struct DynamicsOptions {
  bool landing_incentive = false;          // eq. (17) sigmoid factor on g; off = factor 1 (eq. 34)
  double incentive_decay_rate_pm2 = 3.0;   // k [1/m^2]
  Eigen::Vector3d destination_m = Eigen::Vector3d::Zero();  // x_f, y_f, z_f
  BodyDrag drag = BodyDrag::Body;
  Eigen::Vector3d wind_mps = Eigen::Vector3d::Zero();  // air velocity in the earth frame; drag acts on
                                                       // the air-relative velocity (0 = the paper)
  // Ground contact (not in the paper; off by default). See `ground_normal_acceleration` below.
  bool ground_contact = false;
  double ground_contact_height_m = 0.05;       // delta: the support fades out over 0 <= z <= delta
  double ground_force_smoothing_mps2 = 0.2;    // epsilon of the smooth max(0, .) of the normal force
};

/// Smooth max(0, s): s (1 + tanh(s / eps)) / 2. Exact at s = 0 and, to within s e^(-2|s|/eps),
/// everywhere else; slightly negative (at least -0.14 eps, at s = -0.65 eps) just below zero.
/// Unlike (s + sqrt(s^2 + eps^2)) / 2 it has no eps/2 offset at s = 0, which would push a drone
/// resting where nothing else acts on it (motors off at the landing-incentive destination).
template <class S>
S smooth_positive_part(const S& s, double eps) {
  using std::tanh;
  return 0.5 * s * (1.0 + tanh(s / eps));
}

/// Weight of the ground's support at height z: 1 for z <= 0, 0 for z >= delta, and the quintic
/// smoothstep 1 - (10 s^3 - 15 s^4 + 6 s^5), s = z / delta, in between (C2 at both ends).
template <class S>
S ground_support_weight(const S& z, double delta) {
  if (z <= 0.0) return S(1.0);
  if (z >= delta) return S(0.0);
  const S s = z / delta;
  return 1.0 - s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

/// Ground contact: the normal force per unit mass that the ground (the plane z = 0) adds to the
/// vertical acceleration `net` (everything else of eq. 17 / 34):
///     a_N = w(z) * smooth_positive_part(-net, eps).
/// On the ground (z <= 0) the ground cancels a net downward acceleration (exactly, to within
/// |net| e^(-2|net|/eps)); a net upward acceleration lifts off freely (held back by at most
/// 0.14 eps, when it is 0.65 eps, and by |net| e^(-2|net|/eps) in general). Above delta it has no effect. It models a rigid,
/// frictionless support that carries the weight the rotors do not: it does not brake a falling
/// drone (no impact model), and horizontal forces are not resisted. Smooth (C2) in z and in net
/// so interior-point solvers can use it.
template <class S>
S ground_normal_acceleration(const S& z, const S& net, double delta, double eps) {
  return ground_support_weight<S>(z, delta) * smooth_positive_part<S>(-net, eps);
}

/// Landing-incentive factor of eq. (17): 2 / (1 + exp(-k |dp|^2)) - 1 = tanh(k |dp|^2 / 2).
/// 0 at the destination, -> 1 far from it.
template <class S>
S landing_incentive_factor(const S& dx, const S& dy, const S& dz, double k) {
  using std::tanh;
  return tanh(0.5 * k * (dx * dx + dy * dy + dz * dz));
}

/// xdot = f(x, u) for raw arrays of 16 states and 4 inputs. `xdot` must not alias `x`.
template <class S>
void quadrotor_rhs(const S* x, const S* u, const QuadrotorModel& m, const DynamicsOptions& o, S* xdot) {
  using std::abs;
  using std::cos;
  using std::sin;
  const S& phi = x[sx::PHI];
  const S& theta = x[sx::THETA];
  const S& psi = x[sx::PSI];
  const S& p = x[sx::P];
  const S& q = x[sx::Q];
  const S& r = x[sx::R];
  const S F1 = m.thrust_factor_Ns2 * x[sx::W1] * x[sx::W1];
  const S F2 = m.thrust_factor_Ns2 * x[sx::W2] * x[sx::W2];
  const S F3 = m.thrust_factor_Ns2 * x[sx::W3] * x[sx::W3];
  const S F4 = m.thrust_factor_Ns2 * x[sx::W4] * x[sx::W4];
  const S T_over_m = (F1 + F2 + F3 + F4) / m.mass_kg;

  const S cphi = cos(phi), sphi = sin(phi), cth = cos(theta), sth = sin(theta), cpsi = cos(psi), spsi = sin(psi);

  const double kd = drag_per_m(m, o.drag);  // 1/m
  const S ux = x[sx::VX] - o.wind_mps.x();
  const S uy = x[sx::VY] - o.wind_mps.y();
  const S uz = x[sx::VZ] - o.wind_mps.z();

  S g_factor = S(1.0);
  if (o.landing_incentive)
    g_factor = landing_incentive_factor<S>(o.destination_m.x() - x[sx::X], o.destination_m.y() - x[sx::Y],
                                           o.destination_m.z() - x[sx::Z], o.incentive_decay_rate_pm2);

  // Eqs. (12)-(17)
  xdot[sx::X] = x[sx::VX];
  xdot[sx::Y] = x[sx::VY];
  xdot[sx::Z] = x[sx::VZ];
  xdot[sx::VX] = T_over_m * (cphi * sth * cpsi + sphi * spsi) - kd * ux * abs(ux);
  xdot[sx::VY] = T_over_m * (cphi * sth * spsi - sphi * cpsi) - kd * uy * abs(uy);
  xdot[sx::VZ] = T_over_m * (cphi * cth) - m.gravity_mps2 * g_factor - kd * uz * abs(uz);
  if (o.ground_contact)
    xdot[sx::VZ] += ground_normal_acceleration<S>(x[sx::Z], xdot[sx::VZ], o.ground_contact_height_m,
                                                  o.ground_force_smoothing_mps2);
  // Eqs. (18)-(23)
  xdot[sx::PHI] = p;
  xdot[sx::THETA] = q;
  xdot[sx::PSI] = r;
  const S wbar = x[sx::W1] - x[sx::W2] + x[sx::W3] - x[sx::W4];
  const double J = m.rotor_inertia_kgm2;
  xdot[sx::P] = (m.Iy - m.Iz) / m.Ix * q * r + (F2 - F4) * (m.arm_m / m.Ix) - (J / m.Ix) * q * wbar;
  xdot[sx::Q] = (m.Iz - m.Ix) / m.Iy * p * r + (F3 - F1) * (m.arm_m / m.Iy) + (J / m.Iy) * p * wbar;
  const S yaw_torque = m.drag_factor_Nms2 * (x[sx::W1] * x[sx::W1] - x[sx::W2] * x[sx::W2] + x[sx::W3] * x[sx::W3] -
                                             x[sx::W4] * x[sx::W4]);
  xdot[sx::R] = (m.Ix - m.Iy) / m.Iz * p * q + yaw_torque / m.Iz;
  // Eqs. (24)-(27)
  for (int i = 0; i < 4; ++i) xdot[sx::W1 + i] = u[i];
}

/// Convenience form on Eigen vectors: xdot = f(x, u, model, options).
template <class S>
QuadState<S> quadrotor_dynamics(const QuadState<S>& x, const QuadInput<S>& u, const QuadrotorModel& m,
                                const DynamicsOptions& o) {
  QuadState<S> xdot;
  quadrotor_rhs<S>(x.data(), u.data(), m, o, xdot.data());
  return xdot;
}

/// Drag deceleration of eqs. (15)-(17) at air-relative velocity u [m/s^2] (per axis, u |u| form).
inline Eigen::Vector3d drag_deceleration(const QuadrotorModel& m, BodyDrag drag, const Eigen::Vector3d& u) {
  const double kd = drag_per_m(m, drag);
  return Eigen::Vector3d(kd * u.x() * std::abs(u.x()), kd * u.y() * std::abs(u.y()), kd * u.z() * std::abs(u.z()));
}

/// Steady level flight of eqs. (12)-(27) at `airspeed_mps` along `heading_rad` through `position`,
/// in the steady `wind`: the thrust balances weight and drag, all four motors equal, no rates.
inline QuadState<double> level_flight_trim(const QuadrotorModel& m, BodyDrag drag, double airspeed_mps, double heading_rad,
                                           const Eigen::Vector3d& position, const Eigen::Vector3d& wind) {
  const Eigen::Vector3d h(std::cos(heading_rad), std::sin(heading_rad), 0.0);
  const Eigen::Vector3d air = airspeed_mps * h;
  const Eigen::Vector3d v = air + Eigen::Vector3d(wind.x(), wind.y(), 0.0);
  const Eigen::Vector3d F = m.mass_kg * (Eigen::Vector3d(0, 0, m.gravity_mps2) + drag_deceleration(m, drag, air));
  const double T = F.norm();
  const double f1 = F.x() * std::cos(heading_rad) + F.y() * std::sin(heading_rad);
  const double f2 = F.x() * std::sin(heading_rad) - F.y() * std::cos(heading_rad);
  QuadState<double> x = QuadState<double>::Zero();
  x.segment<3>(sx::X) = position;
  x.segment<3>(sx::VX) = v;
  x[sx::PHI] = std::asin(std::max(-1.0, std::min(1.0, f2 / T)));
  x[sx::THETA] = std::atan2(f1, F.z());
  x[sx::PSI] = heading_rad;
  const double w = std::sqrt(T / (4.0 * m.thrust_factor_Ns2));
  for (int i = 0; i < 4; ++i) x[sx::W1 + i] = w;
  return x;
}

}  // namespace ecoflight
