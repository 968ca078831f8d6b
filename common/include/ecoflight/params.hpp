// Typed physical parameters of the paper's Tables 1-3, with the paper's values as defaults.
//
// Only independent quantities live here; everything Table 3 defines as a formula (total mass,
// sum of C_D*A, k_b, k_tau, J_l, J, ...) is computed by `derive()` so it can never disagree with
// its inputs. SI units throughout; the unit is in the name or in the comment.
#pragma once

namespace ecoflight {

/// Table 1, environment part.
struct EnvironmentParams {
  double air_density_kgpm3 = 1.225;  // rho
  double gravity_mps2 = 9.807;       // g
};

/// Table 1 efficiencies/up-scaling plus eq. (2)'s avionics term (not printed; NOTES item 9).
struct EnergyParams {
  double power_transfer_efficiency = 0.7;  // eta, battery -> propeller [-]
  double upscaling_factor = 1.15;          // kappa [-]
  double avionics_power_W = 0.0;           // P_avio
  double charging_efficiency = 1.0;        // eta_c [-]
};

/// Table 1, battery part.
struct BatteryParams {
  double specific_energy_Jpkg = 540000.0;  // S_batt
  double safety_factor = 1.2;              // f [-]
  double depth_of_discharge = 0.5;         // gamma [-]
};

/// One of the three drag/mass sections of eq. (1): body, battery, payload.
struct Section {
  double mass_kg = 0.0;
  double drag_coefficient = 0.0;  // C_D [-]
  double area_m2 = 0.0;           // projected area A
};

/// Table 2, airframe and rotors.
struct DroneParams {
  int rotors = 4;                       // n
  int blades_per_rotor = 4;             // N (n_B in Table 3)
  double blade_root_offset_m = 0.004;   // epsilon
  double blade_mass_kg = 0.0055;        // m_b (included in the body mass)
  double propeller_radius_m = 0.127;    // r
  double rotor_disk_area_m2 = 0.0507;   // varsigma, as printed (pi r^2 = 0.05067)
  double arm_length_m = 0.175;          // l
  Section body{1.07, 1.49, 0.0599};
  Section battery{1.0, 1.0, 0.0037};
  Section payload{0.5, 2.2, 0.0135};
  double thrust_coefficient = 0.0048;         // C_T [-]
  double torque_coefficient = 0.00023515;     // C_Q [-]
  double profile_power_factor = 0.790;        // kappa_2 [(m/kg)^(1/2)]
  double thrust_rotor_speed_factor = 0.0042;  // kappa_3 [(m/kg)^(-1/2)]
  double inertia_x_kgm2 = 0.081;              // I_x
  double inertia_y_kgm2 = 0.081;              // I_y
  double inertia_z_kgm2 = 0.142;              // I_z
};

/// Table 2, motor part (used by eq. 28 and the rotor dynamics).
struct MotorParams {
  double rotor_inertia_kgm2 = 4.9e-6;        // J_m
  double torque_constant_Vspr = 0.01038;     // K_T [V s/rad]
  double friction_torque_Nm = 4e-2;          // T_f
  double winding_resistance_ohm = 0.2;       // R
  double viscous_damping_Nmspr = 2e-4;       // D_f [N m s/rad]
  double max_speed_radps = 1200.0;           // omega_max
};

/// Table 2's landing-incentive decay rate (eq. 17).
struct LandingParams {
  double incentive_decay_rate_pm2 = 3.0;  // k [1/m^2]
};

/// Everything the physics needs, as read from config.
struct Params {
  EnvironmentParams environment;
  EnergyParams energy;
  BatteryParams battery;
  DroneParams drone;
  MotorParams motor;
  LandingParams landing;
};

/// Table 3's computed quantities.
struct Derived {
  double mass_kg;                // m = m1 + m2 + m3
  double weight_N;               // m g
  double sum_drag_area_m2;       // sum_k C_Dk A_k
  double propeller_area_m2;      // A = pi r^2
  double total_disk_area_m2;     // n * varsigma (the "A" of eqs. 6-7, NOTES item 2)
  double thrust_factor_Ns2;      // k_b = C_T rho A r^2
  double drag_factor_Nms2;       // k_tau = C_Q rho A r^3
  double load_inertia_kgm2;      // J_l = n_B m_b (r - eps)^2 / 4
  double rotor_inertia_kgm2;     // J = J_m + J_l
  double hover_speed_radps;      // sqrt(m g / (n k_b))
  double usable_energy_J;        // gamma m_batt S_batt / f
};

Derived derive(const Params& p);

/// Parameters together with their derived quantities; build with `Vehicle::from`.
struct Vehicle {
  Params p;
  Derived d;
  static Vehicle from(const Params& params) { return Vehicle{params, derive(params)}; }
};

}  // namespace ecoflight
