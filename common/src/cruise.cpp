#include "ecoflight/cruise.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ecoflight {

std::string_view to_string(Downwash method) {
  switch (method) {
    case Downwash::Root: return "root";
    case Downwash::Hover: return "hover";
    case Downwash::Glauert: return "glauert";
  }
  return "unknown";
}

Downwash downwash_from_string(std::string_view name) {
  std::string lower(name);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (lower == "root") return Downwash::Root;
  if (lower == "hover") return Downwash::Hover;
  if (lower == "glauert") return Downwash::Glauert;
  throw std::invalid_argument("unknown downwash method '" + std::string(name) + "' (expected root, hover or glauert)");
}

double parasite_drag_N(const Vehicle& v, double airspeed_mps) {
  return 0.5 * v.p.environment.air_density_kgpm3 * v.d.sum_drag_area_m2 * airspeed_mps * airspeed_mps;
}

namespace {
/// Eq. (1) from weight and drag: rho sum(CdA) v^2 m g sin(theta) = 2 D W sin(theta).
double thrust_from_drag(double W, double D, double flight_path_angle_rad) {
  const double climb = flight_path_angle_rad == 0.0 ? 0.0 : 2.0 * D * W * std::sin(flight_path_angle_rad);
  return std::sqrt(W * W + D * D + climb);
}
}  // namespace

double cruise_thrust_N(const Vehicle& v, double airspeed_mps, double flight_path_angle_rad) {
  return thrust_from_drag(v.d.weight_N, parasite_drag_N(v, airspeed_mps), flight_path_angle_rad);
}

double angle_of_attack_rad(const Vehicle& v, double airspeed_mps) {
  return std::atan2(parasite_drag_N(v, airspeed_mps), v.d.weight_N);
}

RootSolve solve_root_downwash(double airspeed_mps, double sin_alpha, double c_m2ps2) {
  const double V = airspeed_mps;
  const double V2 = V * V;
  const double b2 = 2.0 * V * sin_alpha;  // coefficient of w^3
  const double c2 = c_m2ps2 * c_m2ps2;    // constant term
  if (!(c_m2ps2 > 0.0)) return RootSolve{0.0, 0.0, 0};
  // Root of w^4 + V^2 w^2 = c^2 (the quartic with sin(alpha) = 0), in a cancellation-free form.
  // It bounds the true root from above whenever b2 >= 0.
  double w = std::sqrt(2.0 * c2 / (V2 + std::sqrt(V2 * V2 + 4.0 * c2)));
  int it = 0;
  if (b2 > 0.0) {
    for (; it < 40; ++it) {
      const double w2 = w * w;
      const double f = w2 * (w2 + b2 * w + V2) - c2;
      const double df = w * (4.0 * w2 + 3.0 * b2 * w + 2.0 * V2);
      const double step = f / df;
      w -= step;
      // Quadratic convergence: once a step is below 1e-8 w the remaining error is ~1e-16 w.
      if (std::abs(step) <= 1e-8 * w) {
        ++it;
        break;
      }
    }
  } else if (b2 < 0.0) {
    // Not reached by eq. (5) (alpha >= 0) but kept correct: Newton from the bound below is not
    // monotone, so polish a few safeguarded steps.
    for (; it < 60; ++it) {
      const double w2 = w * w;
      const double f = w2 * (w2 + b2 * w + V2) - c2;
      const double df = w * (4.0 * w2 + 3.0 * b2 * w + 2.0 * V2);
      double next = w - f / df;
      if (!(next > 0.0)) next = 0.5 * w;
      const bool done = std::abs(next - w) <= 4e-16 * w;
      w = next;
      if (done) break;
    }
  }
  const double w2 = w * w;
  const double residual = std::abs(w2 * (w2 + b2 * w + V2) - c2) / c2;
  return RootSolve{w, residual, it};
}

namespace {

/// c = T / (2 n rho s) [m^2/s^2], the right-hand side scale of eqs. (3)-(4).
double momentum_scale(const Vehicle& v, double thrust_N) {
  return thrust_N / (2.0 * v.d.total_disk_area_m2 * v.p.environment.air_density_kgpm3);
}

/// Induced velocity from c = T/(2 n rho s) and sin(alpha); the one switch over the methods.
double downwash_core(Downwash method, double airspeed_mps, double c, double sin_alpha) {
  switch (method) {
    case Downwash::Root: return solve_root_downwash(airspeed_mps, sin_alpha, c).downwash_mps;
    case Downwash::Hover: return std::sqrt(c);  // sqrt(T / (2 rho A)), A = n s
    case Downwash::Glauert: return airspeed_mps > 0.0 ? c / airspeed_mps : std::numeric_limits<double>::infinity();
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

double downwash_mps(const Vehicle& v, Downwash method, double airspeed_mps, double thrust_N, double alpha_rad) {
  return downwash_core(method, airspeed_mps, momentum_scale(v, thrust_N), std::sin(alpha_rad));
}

double epm_Jpm(const Vehicle& v, double airspeed_mps, Downwash method, double flight_path_angle_rad) {
  if (!(airspeed_mps > 0.0)) return std::numeric_limits<double>::infinity();
  const double V = airspeed_mps;
  const double W = v.d.weight_N;
  const double D = parasite_drag_N(v, V);
  const double T = thrust_from_drag(W, D, flight_path_angle_rad);
  // sin(alpha) with alpha = atan(D / W) from eq. (5), without trigonometry.
  const double w = downwash_core(method, V, momentum_scale(v, T), D / std::sqrt(W * W + D * D));
  const auto& e = v.p.energy;
  const auto& dr = v.p.drone;
  const double induced = e.upscaling_factor * T * w / V;
  const double profile = dr.profile_power_factor * W * std::sqrt(W) / V;
  const double rotor = dr.thrust_rotor_speed_factor * std::sqrt(W) * V;
  return (induced + D + profile + rotor) / e.power_transfer_efficiency + e.avionics_power_W / (e.charging_efficiency * V);
}

double range_m(const Vehicle& v, double epm) {
  if (!(epm > 0.0) || std::isinf(epm)) return 0.0;
  return v.d.usable_energy_J / epm;
}

CruisePoint cruise_point(const Vehicle& v, double airspeed_mps, Downwash method, double flight_path_angle_rad) {
  CruisePoint p{};
  p.airspeed_mps = airspeed_mps;
  p.thrust_N = cruise_thrust_N(v, airspeed_mps, flight_path_angle_rad);
  p.alpha_rad = angle_of_attack_rad(v, airspeed_mps);
  p.downwash_mps = downwash_mps(v, method, airspeed_mps, p.thrust_N, p.alpha_rad);
  p.epm_Jpm = epm_Jpm(v, airspeed_mps, method, flight_path_angle_rad);
  p.range_m = range_m(v, p.epm_Jpm);
  return p;
}

namespace {
// Global minimum of f on [lo, hi]: a coarse scan brackets it, golden-section search refines it.
template <class F>
EpmOptimum minimize_on(double lo_mps, double hi_mps, const F& f) {
  constexpr int kGrid = 200;
  const double h = (hi_mps - lo_mps) / kGrid;
  int best = 0;
  double best_e = std::numeric_limits<double>::infinity();
  for (int i = 0; i <= kGrid; ++i) {
    const double e = f(lo_mps + i * h);
    if (e < best_e) best_e = e, best = i;
  }
  double a = lo_mps + std::max(0, best - 1) * h;
  double b = lo_mps + std::min(kGrid, best + 1) * h;
  const double inv_phi = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = b - inv_phi * (b - a), x2 = a + inv_phi * (b - a);
  double f1 = f(x1), f2 = f(x2);
  while (b - a > 1e-9 * std::max(1.0, a)) {
    if (f1 < f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - inv_phi * (b - a), f1 = f(x1);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + inv_phi * (b - a), f2 = f(x2);
    }
  }
  const double x = 0.5 * (a + b);
  return EpmOptimum{x, f(x)};
}
}  // namespace

EpmOptimum epm_minimum(const Vehicle& v, Downwash method, double lo_mps, double hi_mps) {
  if (!(lo_mps > 0.0) || !(hi_mps > lo_mps)) throw std::invalid_argument("epm_minimum: need 0 < lo < hi");
  return minimize_on(lo_mps, hi_mps, [&](double va) { return epm_Jpm(v, va, method); });
}

double epgm_Jpm(const Vehicle& v, double airspeed_mps, double tailwind_mps, Downwash method) {
  const double ground_mps = airspeed_mps + tailwind_mps;
  if (!(ground_mps > 0.0)) return std::numeric_limits<double>::infinity();
  return epm_Jpm(v, airspeed_mps, method) * airspeed_mps / ground_mps;
}

EpmOptimum epgm_minimum(const Vehicle& v, Downwash method, double tailwind_mps, double lo_mps, double hi_mps) {
  if (!(lo_mps > 0.0) || !(hi_mps > lo_mps)) throw std::invalid_argument("epgm_minimum: need 0 < lo < hi");
  if (!std::isfinite(tailwind_mps)) throw std::invalid_argument("epgm_minimum: the wind must be finite");
  return minimize_on(lo_mps, hi_mps, [&](double va) { return epgm_Jpm(v, va, tailwind_mps, method); });
}

}  // namespace ecoflight
