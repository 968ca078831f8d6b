// Schema section: the paper's Tables 1-3.
#include "schema.hpp"

namespace ecoflight::schema {

void add_physics(SchemaBuilder& b) {
  // Table 1
  b.number("environment.air_density_kgpm3", EF_FIELD(params.environment.air_density_kgpm3), positive, "kg/m^3", "Air density rho (Table 1)");
  b.number("environment.gravity_mps2", EF_FIELD(params.environment.gravity_mps2), positive, "m/s^2", "Gravitational acceleration g (Table 1)");
  b.number("energy.power_transfer_efficiency", EF_FIELD(params.energy.power_transfer_efficiency), fraction, "-", "Battery-to-propeller power transfer efficiency eta (Table 1)");
  b.number("energy.upscaling_factor", EF_FIELD(params.energy.upscaling_factor), positive, "-", "Induced-power up-scaling factor kappa (Table 1)");
  b.number("energy.avionics_power_W", EF_FIELD(params.energy.avionics_power_W), non_negative, "W", "Avionics power P_avio of eq. (2); not printed, 0 reproduces the paper");
  b.number("energy.charging_efficiency", EF_FIELD(params.energy.charging_efficiency), fraction, "-", "Battery charging efficiency eta_c of eq. (2); not printed");
  b.number("battery.specific_energy_Jpkg", EF_FIELD(params.battery.specific_energy_Jpkg), positive, "J/kg", "Battery specific energy S_batt (Table 1)");
  b.number("battery.safety_factor", EF_FIELD(params.battery.safety_factor), Range{1.0, kInf}, "-", "Battery safety factor f (Table 1)");
  b.number("battery.depth_of_discharge", EF_FIELD(params.battery.depth_of_discharge), fraction, "-", "Usable depth of discharge gamma (Table 1)");
  // Table 2
  b.integer("drone.rotors", EF_FIELD(params.drone.rotors), 4, 4, "-", "Number of rotors n (the 16-state model is a quadrotor)");
  b.integer("drone.blades_per_rotor", EF_FIELD(params.drone.blades_per_rotor), 1, 12, "-", "Blades per rotor N");
  b.number("drone.blade_root_offset_m", EF_FIELD(params.drone.blade_root_offset_m), non_negative, "m", "Offset between blade root and motor hub epsilon");
  b.number("drone.blade_mass_kg", EF_FIELD(params.drone.blade_mass_kg), non_negative, "kg", "Mass of one blade m_b (included in the body mass)");
  b.number("drone.propeller_radius_m", EF_FIELD(params.drone.propeller_radius_m), positive, "m", "Propeller radius r");
  b.number("drone.rotor_disk_area_m2", EF_FIELD(params.drone.rotor_disk_area_m2), positive, "m^2", "Spinning area of one rotor varsigma");
  b.number("drone.arm_length_m", EF_FIELD(params.drone.arm_length_m), positive, "m", "Distance rotor to centre of mass l");
  for (auto [name, label] : {std::pair{"body", "drone body (k=1)"}, std::pair{"battery", "battery (k=2)"}, std::pair{"payload", "payload (k=3)"}}) {
    const std::string n = name;
    auto section = [n](Config& c) -> Section& {
      return n == "body" ? c.params.drone.body : n == "battery" ? c.params.drone.battery : c.params.drone.payload;
    };
    b.number("drone." + n + ".mass_kg", [section](Config& c) -> double& { return section(c).mass_kg; },
             n == "body" ? positive : non_negative, "kg", std::string("Mass of the ") + label);
    b.number("drone." + n + ".drag_coefficient", [section](Config& c) -> double& { return section(c).drag_coefficient; },
             non_negative, "-", std::string("Drag coefficient of the ") + label);
    b.number("drone." + n + ".area_m2", [section](Config& c) -> double& { return section(c).area_m2; },
             non_negative, "m^2", std::string("Projected area of the ") + label);
  }
  b.number("drone.thrust_coefficient", EF_FIELD(params.drone.thrust_coefficient), positive, "-", "Propeller thrust coefficient C_T");
  b.number("drone.torque_coefficient", EF_FIELD(params.drone.torque_coefficient), positive, "-", "Propeller torque coefficient C_Q");
  b.number("drone.profile_power_factor", EF_FIELD(params.drone.profile_power_factor), non_negative, "(m/kg)^0.5", "Profile power factor kappa_2");
  b.number("drone.thrust_rotor_speed_factor", EF_FIELD(params.drone.thrust_rotor_speed_factor), non_negative, "(m/kg)^-0.5", "Thrust-rotor speed scaling factor kappa_3");
  b.number("drone.inertia_x_kgm2", EF_FIELD(params.drone.inertia_x_kgm2), positive, "kg m^2", "Body inertia I_x");
  b.number("drone.inertia_y_kgm2", EF_FIELD(params.drone.inertia_y_kgm2), positive, "kg m^2", "Body inertia I_y");
  b.number("drone.inertia_z_kgm2", EF_FIELD(params.drone.inertia_z_kgm2), positive, "kg m^2", "Body inertia I_z");
  b.number("motor.rotor_inertia_kgm2", EF_FIELD(params.motor.rotor_inertia_kgm2), non_negative, "kg m^2", "Motor moment of inertia J_m");
  b.number("motor.torque_constant_Vspr", EF_FIELD(params.motor.torque_constant_Vspr), positive, "V s/rad", "Motor torque constant K_T");
  b.number("motor.friction_torque_Nm", EF_FIELD(params.motor.friction_torque_Nm), non_negative, "N m", "Motor friction torque T_f");
  b.number("motor.winding_resistance_ohm", EF_FIELD(params.motor.winding_resistance_ohm), non_negative, "ohm", "Phase winding resistance R");
  b.number("motor.viscous_damping_Nmspr", EF_FIELD(params.motor.viscous_damping_Nmspr), non_negative, "N m s/rad", "Motor viscous damping D_f");
  b.number("motor.max_speed_radps", EF_FIELD(params.motor.max_speed_radps), positive, "rad/s", "Maximum motor angular velocity omega_max");
  b.number("landing.incentive_decay_rate_pm2", EF_FIELD(params.landing.incentive_decay_rate_pm2), positive, "1/m^2", "Landing-incentive decay rate k of eq. (17)");
}


}  // namespace ecoflight::schema
