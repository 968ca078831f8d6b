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
  /// Track a reference state `ref` with its time derivative `ref_dot` and the motor accelerations
  /// `u_ff` (an optimizer plan, whose dynamics are the plant's). The reference's own thrust (its
  /// motor speeds along its attitude) and angular accelerations are the feed-forward, so a vehicle
  /// on the reference reproduces it exactly; position and velocity errors add a force, attitude
  /// errors a torque. Unlike the other modes the thrust may drop to zero (a planned free fall),
  /// and a saturating collective gives way to the attitude torques.
  ControlOutput track(const QuadState<double>& x, const Eigen::Vector3d& wind, const QuadState<double>& ref,
                      const QuadState<double>& ref_dot, const QuadInput<double>& u_ff);
  /// Land: hold the horizontal `position` and descend at |z'| = min(max_descent, touchdown + z / tau)
  /// (m/s), so the descent slows towards the ground and meets it at `touchdown_speed_mps`.
  ControlOutput land(const QuadState<double>& x, const Eigen::Vector3d& wind, const Eigen::Vector2d& position, double heading_rad,
                     double touchdown_speed_mps, double time_constant_s, double max_descent_mps);
  /// Idle on the ground: the motors spin down to rest at the motor loop's rate.
  ControlOutput spin_down(const QuadState<double>& x) const;

  /// Trimmed state for steady level flight at `airspeed_mps` along `heading_rad` at `position`.
  QuadState<double> trim(double airspeed_mps, double heading_rad, const Eigen::Vector3d& position,
                         const Eigen::Vector3d& wind) const;

  /// The inner loops: from a desired kinematic acceleration (earth frame, gravity excluded).
  ControlOutput inner(const QuadState<double>& x, const Eigen::Vector3d& wind, Eigen::Vector3d accel,
                      double heading_rad, const QuadInput<double>& u_ff = QuadInput<double>::Zero());

  /// Feed-forward of the attitude loop: reference body rates and their derivatives (eqs. 18-20's
  /// phi', theta', psi' and phi'', theta'', psi''), zero outside trajectory tracking.
  struct AttitudeFeedForward {
    Eigen::Vector3d rates = Eigen::Vector3d::Zero();
    Eigen::Vector3d accels = Eigen::Vector3d::Zero();
  };
  /// From a desired thrust vector F (earth frame, N) and yaw: attitude set-points, attitude PD
  /// (plus feed-forward), inversion of eqs. (21)-(23) into motor speed targets, motor loop.
  /// `min_thrust_N` is the floor of F's vertical component; `attitude_fallback` (roll, pitch) is
  /// used when F is too small to define a direction. Beyond the motors' thrust, `vertical_priority`
  /// keeps F's vertical component and shortens the horizontal one, else F keeps its direction.
  ControlOutput allocate(const QuadState<double>& x, Eigen::Vector3d F, double psi_d, const AttitudeFeedForward& ff,
                         const QuadInput<double>& u_ff, double min_thrust_N, const Eigen::Vector2d& attitude_fallback,
                         bool vertical_priority);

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
