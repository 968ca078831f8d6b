#include "ecoflight/params.hpp"

#include <cmath>
#include <numbers>

namespace ecoflight {

Derived derive(const Params& p) {
  const auto& dr = p.drone;
  const double rho = p.environment.air_density_kgpm3;
  const double g = p.environment.gravity_mps2;
  const double r = dr.propeller_radius_m;
  Derived d{};
  d.mass_kg = dr.body.mass_kg + dr.battery.mass_kg + dr.payload.mass_kg;
  d.weight_N = d.mass_kg * g;
  d.sum_drag_area_m2 = dr.body.drag_coefficient * dr.body.area_m2 + dr.battery.drag_coefficient * dr.battery.area_m2 +
                       dr.payload.drag_coefficient * dr.payload.area_m2;
  d.propeller_area_m2 = std::numbers::pi * r * r;
  d.total_disk_area_m2 = dr.rotors * dr.rotor_disk_area_m2;
  d.thrust_factor_Ns2 = dr.thrust_coefficient * rho * d.propeller_area_m2 * r * r;
  d.drag_factor_Nms2 = dr.torque_coefficient * rho * d.propeller_area_m2 * r * r * r;
  const double arm = r - dr.blade_root_offset_m;
  d.load_inertia_kgm2 = dr.blades_per_rotor * dr.blade_mass_kg * arm * arm / 4.0;
  d.rotor_inertia_kgm2 = p.motor.rotor_inertia_kgm2 + d.load_inertia_kgm2;
  d.hover_speed_radps = std::sqrt(d.weight_N / (dr.rotors * d.thrust_factor_Ns2));
  d.usable_energy_J = p.battery.depth_of_discharge * dr.battery.mass_kg * p.battery.specific_energy_Jpkg / p.battery.safety_factor;
  return d;
}

}  // namespace ecoflight
