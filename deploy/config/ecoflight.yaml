# ecoflight configuration (every key; values as loaded)
version: 1  # [-] Config schema version
environment:
  air_density_kgpm3: 1.225  # [kg/m^3] Air density rho (Table 1)
  gravity_mps2: 9.807  # [m/s^2] Gravitational acceleration g (Table 1)
energy:
  power_transfer_efficiency: 0.7  # [-] Battery-to-propeller power transfer efficiency eta (Table 1)
  upscaling_factor: 1.15  # [-] Induced-power up-scaling factor kappa (Table 1)
  avionics_power_W: 0  # [W] Avionics power P_avio of eq. (2); not printed, 0 reproduces the paper
  charging_efficiency: 1  # [-] Battery charging efficiency eta_c of eq. (2); not printed
battery:
  specific_energy_Jpkg: 540000  # [J/kg] Battery specific energy S_batt (Table 1)
  safety_factor: 1.2  # [-] Battery safety factor f (Table 1)
  depth_of_discharge: 0.5  # [-] Usable depth of discharge gamma (Table 1)
drone:
  rotors: 4  # [-] Number of rotors n (the 16-state model is a quadrotor)
  blades_per_rotor: 4  # [-] Blades per rotor N
  blade_root_offset_m: 0.004  # [m] Offset between blade root and motor hub epsilon
  blade_mass_kg: 0.0055  # [kg] Mass of one blade m_b (included in the body mass)
  propeller_radius_m: 0.127  # [m] Propeller radius r
  rotor_disk_area_m2: 0.0507  # [m^2] Spinning area of one rotor varsigma
  arm_length_m: 0.175  # [m] Distance rotor to centre of mass l
  body:
    mass_kg: 1.07  # [kg] Mass of the drone body (k=1)
    drag_coefficient: 1.49  # [-] Drag coefficient of the drone body (k=1)
    area_m2: 0.0599  # [m^2] Projected area of the drone body (k=1)
  battery:
    mass_kg: 1  # [kg] Mass of the battery (k=2)
    drag_coefficient: 1  # [-] Drag coefficient of the battery (k=2)
    area_m2: 0.0037  # [m^2] Projected area of the battery (k=2)
  payload:
    mass_kg: 0.5  # [kg] Mass of the payload (k=3)
    drag_coefficient: 2.2  # [-] Drag coefficient of the payload (k=3)
    area_m2: 0.0135  # [m^2] Projected area of the payload (k=3)
  thrust_coefficient: 0.0048  # [-] Propeller thrust coefficient C_T
  torque_coefficient: 0.00023515  # [-] Propeller torque coefficient C_Q
  profile_power_factor: 0.79  # [(m/kg)^0.5] Profile power factor kappa_2
  thrust_rotor_speed_factor: 0.0042  # [(m/kg)^-0.5] Thrust-rotor speed scaling factor kappa_3
  inertia_x_kgm2: 0.081  # [kg m^2] Body inertia I_x
  inertia_y_kgm2: 0.081  # [kg m^2] Body inertia I_y
  inertia_z_kgm2: 0.142  # [kg m^2] Body inertia I_z
motor:
  rotor_inertia_kgm2: 4.9e-06  # [kg m^2] Motor moment of inertia J_m
  torque_constant_Vspr: 0.01038  # [V s/rad] Motor torque constant K_T
  friction_torque_Nm: 0.04  # [N m] Motor friction torque T_f
  winding_resistance_ohm: 0.2  # [ohm] Phase winding resistance R
  viscous_damping_Nmspr: 2e-04  # [N m s/rad] Motor viscous damping D_f
  max_speed_radps: 1200  # [rad/s] Maximum motor angular velocity omega_max
landing:
  incentive_decay_rate_pm2: 3  # [1/m^2] Landing-incentive decay rate k of eq. (17)
