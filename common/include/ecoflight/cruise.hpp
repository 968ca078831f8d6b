// Kirschstein's cruise energy-per-metre model (paper eqs. 1-7).
//
// Pure functions of a `Vehicle` and the airspeed. EPM is J per metre of air path; the regulator
// and the monitor both use these functions, so the model exists once.
#pragma once

#include <string_view>

#include "ecoflight/params.hpp"

namespace ecoflight {

/// How the induced velocity (downwash) w of eq. (2) is computed.
enum class Downwash {
  Root,     // positive real root of the quartic (eq. 4 as corrected in NOTES item 1)
  Hover,    // eq. (6) with A = n * varsigma (NOTES item 2)
  Glauert,  // eq. (7) with A = n * varsigma
};

std::string_view to_string(Downwash method);
/// Parses "root", "hover" or "glauert" (case-insensitive); throws std::invalid_argument otherwise.
Downwash downwash_from_string(std::string_view name);

/// Parasite drag of all three sections, 0.5 rho sum(C_D A) v^2 [N].
double parasite_drag_N(const Vehicle& v, double airspeed_mps);

/// Eq. (1): required thrust at airspeed and flight-path angle [N].
double cruise_thrust_N(const Vehicle& v, double airspeed_mps, double flight_path_angle_rad = 0.0);

/// Eq. (5): angle of attack [rad].
double angle_of_attack_rad(const Vehicle& v, double airspeed_mps);

/// Result of the Root downwash solve, with its own quality measure.
struct RootSolve {
  double downwash_mps;      // positive real root w
  double relative_residual; // |f(w)| / (T / (2 n rho s))^2
  int iterations;           // Newton steps taken
};

/// Solves w^4 + 2 v sin(a) w^3 + v^2 w^2 - c^2 = 0 for its positive real root, where
/// c = T / (2 n rho s) [m^2/s^2]. Newton from an upper bound that is exact for sin(a) = 0, so the
/// iteration descends monotonically (the polynomial is increasing and convex for w > 0).
/// Handles airspeed 0 (then w = sqrt(c), the Hover value).
RootSolve solve_root_downwash(double airspeed_mps, double sin_alpha, double c_m2ps2);

/// Induced velocity for a given thrust, airspeed and angle of attack [m/s].
double downwash_mps(const Vehicle& v, Downwash method, double airspeed_mps, double thrust_N, double alpha_rad);

/// Everything eq. (2) needs at one airspeed, plus the range it gives.
struct CruisePoint {
  double airspeed_mps;
  double thrust_N;
  double alpha_rad;
  double downwash_mps;
  double epm_Jpm;   // energy per metre, eq. (2)
  double range_m;   // usable battery energy / EPM (NOTES item 8)
};

/// Eq. (2) at one airspeed. Airspeed 0 gives EPM = +inf and range 0.
CruisePoint cruise_point(const Vehicle& v, double airspeed_mps, Downwash method, double flight_path_angle_rad = 0.0);

/// Eq. (2) energy per metre [J/m]; the hot path (no trigonometry, one Newton solve for Root).
double epm_Jpm(const Vehicle& v, double airspeed_mps, Downwash method, double flight_path_angle_rad = 0.0);

/// gamma m_batt S_batt / (f EPM) [m].
double range_m(const Vehicle& v, double epm_Jpm);

/// Airspeed that minimises EPM on [lo, hi] (grid scan, then golden-section refinement).
struct EpmOptimum {
  double airspeed_mps;
  double epm_Jpm;
};
EpmOptimum epm_minimum(const Vehicle& v, Downwash method, double lo_mps = 0.5, double hi_mps = 40.0);

/// Energy per metre of ground travelled in a wind along the track (issue 12, beyond the paper):
/// EPGM = P(V_a) / (V_a + w), with P(V_a) = EPM(V_a) V_a the model's cruise power and w the wind
/// component along the track [m/s] (tailwind > 0, headwind < 0). +inf where V_a + w <= 0 (no
/// progress over the ground). w = 0 gives EPM.
double epgm_Jpm(const Vehicle& v, double airspeed_mps, double tailwind_mps, Downwash method);

/// Airspeed that minimises EPGM on [lo, hi] for a steady along-track wind (the offline optimum a
/// wind-aware regulator should settle to). `epm_Jpm` of the result is the EPGM there.
EpmOptimum epgm_minimum(const Vehicle& v, Downwash method, double tailwind_mps, double lo_mps = 0.5, double hi_mps = 40.0);

}  // namespace ecoflight
