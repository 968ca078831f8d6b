// Lower bounds on how fast the quadrotor of eqs. (12)-(27) can land (issue 13).
//
// Each axis of eqs. (15)-(17) is a double integrator with per-axis quadratic drag,
//     s'' = a(t) - k_d s' |s'|,
// where the thrust's share a(t) along the axis is bounded by the motors (omega <= omega_max) and
// the tilt bound. Dropping every coupling between the axes (the thrust vector is shared, the
// attitude has inertia, the motor speeds cannot jump) only enlarges the set of reachable
// motions, so the minimum time of one axis alone is a lower bound on the minimum time of the
// whole model.
//
// Along one axis, from speed v0 at distance D to rest at the target, the earliest motion is
// "go" (full acceleration towards the target) then "stop" (full braking):
//   - any admissible motion that has covered s metres moves at most as fast as the go curve
//     w_go(s) = v^2 does, because d(v^2)/ds = 2 a_go(s, v^2) is the largest rate of change
//     the axis allows (ODE comparison);
//   - any motion that can still stop before the target is at most as fast as the stop curve
//     w_stop (the braking curve integrated backwards from rest at the target), or it overshoots;
// so at every distance v <= sqrt(min(w_go, w_stop)), and the time
//     T >= integral ds / sqrt(min(w_go, w_stop)),
// which the go-then-stop motion attains. That is Pontryagin's bang-bang with one switch.
//
// Vertical axis of the landing (descent of height h from rest to rest):
//   go  : free fall, motors off:          a_go   = g - k_d v^2 (the incentive's g factor <= 1,
//                                                   so full gravity is the fastest fall);
//   stop: full thrust straight up:        a_stop = 4 k_b omega_max^2 / m - g f(z) + k_d v^2,
//         with f(z) = tanh(k z^2 / 2) the smallest incentive factor at height z (|dp| >= z);
//         f = 1 without the incentive. Ground contact only ever pulls down while the net
//         acceleration is upward and cancels a downward one, so leaving it out keeps a bound.
// Horizontal axis (distance d, initial speed v0 towards the pad, to rest; the drag is per earth
// axis, so this is the model's drag for a pad along x or y, as in the paper):
//   go/stop: a = +-4 k_b omega_max^2 / m sin(tilt) -+ k_d v^2, tilt the largest total tilt
//         (pi/10 for the total-tilt bound, acos(cos^2(pi/10)) for the Euler box).
// Coupled (impulse) bound: the axes share one thrust vector, whose horizontal part is at most
// tan(tilt) times its vertical part. Over [0, T] (arrival or rest), with D_h, D_z the distances to
// cover, v_h0 the initial speed towards the pad and s0 the initial sink speed:
//   horizontal impulse: int a_h dt = v_h(T) - v_h0 + k_d int v_h |v_h| dt
//   vertical impulse:   int a_z dt = vz(T) - vz0 + int g f dt + k_d int vz |vz| dt,  f <= 1
// and int a_h <= tan(tilt) int a_z. By Cauchy-Schwarz the drag impulse of a motion that covers
// D + B metres forwards while going B metres backwards is at least k_d (D + B)^2 / T - k_d V B,
// V being the largest backward speed the axis allows (its terminal speed under full thrust,
// sqrt(a / k_d)). Its minimum over B >= 0 is at B = 0 whenever V T / 2 <= D, and otherwise at
// B = V T / 2 - D; so climbing or flying away from the pad is allowed, not assumed away:
//   tan(tilt) (s0 + g T - Phi(D_z, V_z, T)) >= Phi(D_h, V_h, T) - v_h0,
//   Phi(D, V, T) = k_d D^2 / T            if V T <= 2 D,
//                  k_d (V D - V^2 T / 4)  otherwise.
// Both sides are monotone in T; the smallest T that satisfies it is found by bisection.
// At rest on the pad (v(T) = 0) this is a bound on every landing, so on the horizon tf itself.
// Within the arrival radius it holds for a landing that arrives heading for the pad
// (v_h(T) >= 0, vz(T) <= 0 at the first arrival; every landing the optimizer finds does,
// checked in tests/optimizer/test_fig9_fidelity.cpp).
// Calm air only (the steady wind of issue 12 is not part of the bound).
#pragma once

#include <functional>

#include "ecoflight/quadrotor.hpp"

namespace ecoflight {

/// Earliest motion along one axis: go, then stop. Accelerations are per unit mass [m/s^2] as
/// functions of the distance still to go [m] and the speed squared [m^2/s^2].
struct AxisTransfer {
  double distance_m = 0.0;        // D > 0
  double initial_speed_mps = 0.0; // towards the target, >= 0
  std::function<double(double to_go_m, double speed2)> go;    // d(v^2/2)/ds while speeding up
  std::function<double(double to_go_m, double speed2)> stop;  // deceleration while braking (> 0 to be able to stop)
};

struct AxisBound {
  bool feasible = false;        // false: the axis cannot stop at the target (stop <= 0 somewhere, or
                                // the initial speed is above the stop curve)
  double rest_time_s = 0.0;     // earliest time at rest on the target
  double arrival_time_s = 0.0;  // earliest time within `arrival_radius_m` of it (and still able to stop)
  double switch_time_s = 0.0;   // go -> stop
  double switch_to_go_m = 0.0;  // distance left at the switch
  double peak_speed_mps = 0.0;  // speed at the switch
};

/// The go-then-stop bound of one axis, by RK4 on a uniform grid of `cells` cells in the distance
/// (speed squared is integrated; the time of a cell is exact for v^2 linear in it).
AxisBound min_time_transfer(const AxisTransfer& axis, double arrival_radius_m = 0.5, int cells = 200000);

/// The same for a vertical rest-to-rest descent of `height_m` with constant gravity, in closed
/// form: with A = a_max - g > 0, the switch speed is
///     k v^2 = (e^{2 k h} - 1) / (1/A + e^{2 k h}/g),
/// the fall takes atanh(v sqrt(k/g)) / sqrt(g k) and the braking atan(v sqrt(k/A)) / sqrt(A k)
/// (k = 0: the drag-free limits). Returns the rest time; infinity when a_max <= g.
double closed_form_descent_time_s(double height_m, double gravity_mps2, double max_thrust_accel_mps2, double drag_per_m);

struct LandingBoundInput {
  double height_m = 200.0;              // z0 - z_pad
  double vertical_speed_mps = 0.0;      // initial downward speed
  double horizontal_distance_m = 200.0; // |p0 - p_pad| in the horizontal plane
  double horizontal_speed_mps = 11.0;   // initial speed towards the pad (paper eq. 32: 11 m/s)
  double max_tilt_rad = 0.31415926535897931;  // largest total tilt the constraint allows
  bool incentive = true;                // eq. (17) factor (relaxed as described above)
  double incentive_decay_rate_pm2 = 3.0;
  double arrival_radius_m = 0.5;
};

struct LandingBound {
  double max_thrust_accel_mps2 = 0.0;  // 4 k_b omega_max^2 / m
  double thrust_margin_mps2 = 0.0;     // minus g
  double drag_per_m = 0.0;             // k_d = C_D A rho / (2 m)
  AxisBound vertical, horizontal;
  double coupled_rest_time_s = 0.0;     // the impulse bound at rest on the pad
  double coupled_arrival_time_s = 0.0;  // the impulse bound within the arrival radius
  /// max of the axes' and the coupled arrival times: no landing of the model that arrives heading
  /// for the pad arrives earlier (the axes' alone hold for every landing).
  double arrival_time_s() const;
  /// max of the axes' and the coupled rest times: no landing comes to rest on the pad earlier, so a
  /// landing problem with a horizon below it is infeasible.
  double rest_time_s() const;
  bool feasible() const { return vertical.feasible && horizontal.feasible; }
};

LandingBound landing_time_bound(const QuadrotorModel& m, BodyDrag drag, double max_motor_speed_radps,
                                const LandingBoundInput& in);

/// Smallest T of the coupled impulse bound above (D_h, D_z the distances to cover, a_max the
/// largest thrust per mass, tilt the largest total tilt).
double coupled_impulse_time_s(double horizontal_m, double vertical_m, double horizontal_speed_mps, double sink_speed_mps,
                              double gravity_mps2, double max_thrust_accel_mps2, double drag_per_m, double max_tilt_rad);

/// Largest total tilt acos(cos phi cos theta) the optimizer's tilt constraint allows: `max_tilt`
/// for total_tilt, acos(cos^2 max_tilt) for the Euler box.
double largest_total_tilt_rad(bool euler_box, double max_tilt_rad);

}  // namespace ecoflight
