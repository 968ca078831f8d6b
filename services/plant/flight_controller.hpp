// The plant's onboard flight controller: a cascade from a desired acceleration to the motor
// accelerations u = a1..a4 of eq. (11).
//
//   desired acceleration  ->  thrust vector F = m (a + g e_z) + drag estimate
//   F, yaw set-point       ->  roll/pitch set-points (exact inversion of eqs. 15-17)
//   attitude PD            ->  angular accelerations -> rotor thrusts (inversion of eqs. 21-23)
//   rotor thrusts          ->  motor speed targets (+ feed-forward) -> u = (w* - w) / tau + u_ff
//
// The outer loops (cruise, hover, trajectory) only produce the desired acceleration.
#pragma once

#include <Eigen/Core>
#include <array>

#include "ecoflight/quadrotor.hpp"

namespace ecoflight {

struct ControllerGains {
  double airspeed_kp = 1.2;        // 1/s, along-track air-relative speed
  double airspeed_ki = 0.0;        // 1/s^2
  double position_kp = 1.0;        // 1/s^2, hover, lateral corridor and trajectory position
  double position_kd = 1.8;        // 1/s
  double altitude_kp = 1.5;        // 1/s^2
  double altitude_kd = 2.2;        // 1/s
  double altitude_ki = 0.2;        // 1/s^3
  double attitude_kp = 64.0;       // 1/s^2 (roll, pitch)
  double attitude_kd = 14.0;       // 1/s
  double yaw_kp = 16.0;
  double yaw_kd = 7.0;
  double motor_tau_s = 0.02;       // motor speed loop time constant
  double max_tilt_rad = 1.0;
  double max_accel_mps2 = 6.0;     // horizontal acceleration limit of the outer loops
  double max_motor_accel_radps2 = 4.0e4;
  double integral_limit_mps = 3.0; // bound of each integral term (as an acceleration, m/s^2)
};

struct ControlOutput {
  QuadInput<double> u = QuadInput<double>::Zero();  // a1..a4 [rad/s^2]
  std::array<double, 4> speed_target_radps{};      // w* per motor
  bool saturated = false;                          // a speed target was clamped to omega_max
};

class FlightController {
 public:
  FlightController(const QuadrotorModel& model, const DynamicsOptions& dyn, double max_speed_radps, bool clamp_speed,
                   double period_s, const ControllerGains& gains = {});

  const ControllerGains& gains() const { return g_; }
  double period_s() const { return dt_; }
  void reset_integrators();

  /// Cruise: air-relative speed `airspeed_mps` along `heading_rad`, altitude `altitude_m`, ground
  /// track on the corridor line through `corridor_point` (earth x, y) along the heading.
  ControlOutput cruise(const QuadState<double>& x, const Eigen::Vector3d& wind, double airspeed_mps, double heading_rad,
                       double altitude_m, const Eigen::Vector2d& corridor_point);
  /// Hold/hover at `position` with yaw `heading_rad`.
  ControlOutput hover(const QuadState<double>& x, const Eigen::Vector3d& wind, const Eigen::Vector3d& position,
                      double heading_rad);
  /// Track a reference state with reference acceleration and motor feed-forward.
  ControlOutput track(const QuadState<double>& x, const Eigen::Vector3d& wind, const QuadState<double>& ref,
                      const Eigen::Vector3d& ref_accel, const QuadInput<double>& u_ff);

  /// Trimmed state for steady level flight at `airspeed_mps` along `heading_rad` at `position`.
  QuadState<double> trim(double airspeed_mps, double heading_rad, const Eigen::Vector3d& position,
                         const Eigen::Vector3d& wind) const;

  /// The inner loops: from a desired kinematic acceleration (earth frame, gravity excluded).
  ControlOutput inner(const QuadState<double>& x, const Eigen::Vector3d& wind, Eigen::Vector3d accel,
                      double heading_rad, const QuadInput<double>& u_ff = QuadInput<double>::Zero());

 private:
  Eigen::Vector3d drag_accel(const Eigen::Vector3d& air_velocity) const;  // deceleration magnitude vector

  QuadrotorModel m_;
  DynamicsOptions dyn_;
  double w_max_;
  bool clamp_;
  double dt_;
  ControllerGains g_;
  double airspeed_integral_ = 0.0;  // m/s^2
  double altitude_integral_ = 0.0;  // m/s^2
};

}  // namespace ecoflight
