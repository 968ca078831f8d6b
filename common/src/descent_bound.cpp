#include "ecoflight/descent_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace ecoflight {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

/// One RK4 step of dw/ds = 2 a(to_go, w) over ds, to_go moving by `dir` * ds.
double rk4(const std::function<double(double, double)>& a, double to_go, double dir, double w, double ds) {
  auto f = [&](double tg, double ww) { return 2.0 * a(tg, std::max(ww, 0.0)); };
  const double k1 = f(to_go, w);
  const double k2 = f(to_go + dir * 0.5 * ds, w + 0.5 * ds * k1);
  const double k3 = f(to_go + dir * 0.5 * ds, w + 0.5 * ds * k2);
  const double k4 = f(to_go + dir * ds, w + ds * k3);
  return std::max(0.0, w + ds / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4));
}

/// Time to cross a cell of length ds with v^2 linear from wa to wb.
double cell_time(double wa, double wb, double ds) {
  const double d = std::sqrt(std::max(wa, 0.0)) + std::sqrt(std::max(wb, 0.0));
  return d > 0.0 ? 2.0 * ds / d : kInf;
}
}  // namespace

AxisBound min_time_transfer(const AxisTransfer& axis, double arrival_radius_m, int cells) {
  AxisBound b;
  const double D = axis.distance_m;
  if (!(D > 0.0) || cells < 2) {
    b.feasible = D == 0.0 && axis.initial_speed_mps == 0.0;
    return b;
  }
  const auto n = static_cast<std::size_t>(cells);
  const double ds = D / cells;
  // Index i is travelled distance i ds, to go D - i ds.
  std::vector<double> w_go(n + 1), w_stop(n + 1);
  w_go[0] = axis.initial_speed_mps * axis.initial_speed_mps;
  for (std::size_t i = 0; i < n; ++i) w_go[i + 1] = rk4(axis.go, D - static_cast<double>(i) * ds, -1.0, w_go[i], ds);
  w_stop[n] = 0.0;
  bool can_stop = true;
  for (std::size_t i = n; i > 0; --i) {
    const double to_go = D - static_cast<double>(i) * ds;
    if (axis.stop(to_go, w_stop[i]) <= 0.0 && w_stop[i] == 0.0) can_stop = false;
    w_stop[i - 1] = rk4(axis.stop, to_go, +1.0, w_stop[i], ds);
  }
  b.feasible = can_stop && w_go[0] <= w_stop[0] * (1.0 + 1e-12);
  if (!b.feasible) {
    b.rest_time_s = b.arrival_time_s = kInf;
    return b;
  }
  const double arrive_at = std::clamp(D - arrival_radius_m, 0.0, D);  // travelled distance at arrival
  double t = 0.0;
  bool switched = false;
  b.arrival_time_s = arrival_radius_m >= D ? 0.0 : kInf;
  for (std::size_t i = 0; i < n; ++i) {
    const double wa = std::min(w_go[i], w_stop[i]), wb = std::min(w_go[i + 1], w_stop[i + 1]);
    const double dt = cell_time(wa, wb, ds);
    if (!switched && w_stop[i + 1] < w_go[i + 1]) {
      // The curves cross in this cell: w_go - w_stop changes sign, linearly interpolated.
      const double da = w_go[i] - w_stop[i], db = w_go[i + 1] - w_stop[i + 1];
      const double a = da < db ? std::clamp(-da / (db - da), 0.0, 1.0) : 0.0;
      switched = true;
      b.switch_time_s = t + a * dt;
      b.switch_to_go_m = D - (static_cast<double>(i) + a) * ds;
      b.peak_speed_mps = std::sqrt(std::max(0.0, w_go[i] + a * (w_go[i + 1] - w_go[i])));
    }
    const double s_a = static_cast<double>(i) * ds;
    if (s_a <= arrive_at && arrive_at < s_a + ds) b.arrival_time_s = t + dt * (arrive_at - s_a) / ds;
    t += dt;
  }
  b.rest_time_s = t;
  if (!switched) b.switch_time_s = t, b.switch_to_go_m = 0.0;
  return b;
}

double closed_form_descent_time_s(double h, double g, double a_max, double k) {
  const double A = a_max - g;
  if (!(A > 0.0)) return kInf;
  if (k <= 0.0) {
    const double v = std::sqrt(2.0 * h / (1.0 / g + 1.0 / A));
    return v / g + v / A;
  }
  const double e = std::exp(2.0 * k * h);
  const double kv2 = (e - 1.0) / (1.0 / A + e / g);
  const double v = std::sqrt(kv2 / k);
  return std::atanh(v * std::sqrt(k / g)) / std::sqrt(g * k) + std::atan(v * std::sqrt(k / A)) / std::sqrt(A * k);
}

double largest_total_tilt_rad(bool euler_box, double max_tilt_rad) {
  return euler_box ? std::acos(std::cos(max_tilt_rad) * std::cos(max_tilt_rad)) : max_tilt_rad;
}

double LandingBound::arrival_time_s() const {
  return std::max({vertical.arrival_time_s, horizontal.arrival_time_s, coupled_arrival_time_s});
}

double LandingBound::rest_time_s() const { return std::max({vertical.rest_time_s, horizontal.rest_time_s, coupled_rest_time_s}); }

double coupled_impulse_time_s(double Dh, double Dz, double vh0, double s0, double g, double a_max, double k, double tilt) {
  const double t = std::tan(tilt);
  if (!(k > 0.0)) return 0.0;  // no drag: the impulses alone do not bound the time
  const double Vz = std::sqrt(a_max / k), Vh = std::sqrt(a_max * std::sin(tilt) / k);
  auto phi = [k](double D, double V, double T) { return V * T <= 2.0 * D ? k * D * D / T : k * (V * D - 0.25 * V * V * T); };
  auto ok = [&](double T) { return t * (s0 + g * T - phi(Dz, Vz, T)) >= phi(Dh, Vh, T) - vh0; };
  double lo = 1e-9, hi = 1.0;
  if (ok(lo)) return 0.0;
  while (!ok(hi)) {
    hi *= 2.0;
    if (hi > 1e7) return kInf;
  }
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) (ok(0.5 * (lo + hi)) ? hi : lo) = 0.5 * (lo + hi);
  return hi;
}

LandingBound landing_time_bound(const QuadrotorModel& m, BodyDrag drag, double max_motor_speed_radps,
                                const LandingBoundInput& in) {
  LandingBound r;
  const double g = m.gravity_mps2;
  const double a_max = 4.0 * m.thrust_factor_Ns2 * max_motor_speed_radps * max_motor_speed_radps / m.mass_kg;
  const double k = drag_per_m(m, drag);
  r.max_thrust_accel_mps2 = a_max;
  r.thrust_margin_mps2 = a_max - g;
  r.drag_per_m = k;
  const bool inc = in.incentive;
  const double kinc = in.incentive_decay_rate_pm2;
  AxisTransfer v;
  v.distance_m = in.height_m;
  v.initial_speed_mps = in.vertical_speed_mps;
  v.go = [g, k](double, double w) { return g - k * w; };
  v.stop = [g, k, a_max, inc, kinc](double z, double w) {
    const double f = inc ? std::tanh(0.5 * kinc * z * z) : 1.0;
    return a_max - g * f + k * w;
  };
  r.vertical = min_time_transfer(v, in.arrival_radius_m);
  const double a_h = a_max * std::sin(in.max_tilt_rad);
  AxisTransfer h;
  h.distance_m = in.horizontal_distance_m;
  h.initial_speed_mps = in.horizontal_speed_mps;
  h.go = [a_h, k](double, double w) { return a_h - k * w; };
  h.stop = [a_h, k](double, double w) { return a_h + k * w; };
  r.horizontal = min_time_transfer(h, in.arrival_radius_m);
  const double rr = in.arrival_radius_m;
  r.coupled_rest_time_s = coupled_impulse_time_s(in.horizontal_distance_m, in.height_m, in.horizontal_speed_mps, in.vertical_speed_mps,
                                                 g, a_max, k, in.max_tilt_rad);
  r.coupled_arrival_time_s = coupled_impulse_time_s(std::max(0.0, in.horizontal_distance_m - rr), std::max(0.0, in.height_m - rr),
                                                    in.horizontal_speed_mps, in.vertical_speed_mps, g, a_max, k, in.max_tilt_rad);
  return r;
}

}  // namespace ecoflight
