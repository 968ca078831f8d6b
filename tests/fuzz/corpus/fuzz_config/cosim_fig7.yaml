# Fig. 7 cruise scenario (docs/cosimulation.md): lockstep, the plant starts trimmed in cruise at
# plant.initial_airspeed_mps, the regulator switches on at 4 s and drives the airspeed to the
# Root-downwash EPM optimum (11.93 m/s, 42.49 J/m).
#
# plant.clamp_motor_speed is off: with the paper's parameters (Table 2) the rotors reach
# omega_max = 1200 rad/s at about 14 m/s in level flight with the body drag of eqs. (15)-(17), so
# the 20 m/s start (1318 rad/s) is outside the motor limit. See docs/cosimulation.md.
version: 1
sim:
  time_mode: lockstep
  duration_s: 30
  startup_min_plant_readers: 2   # energy monitor + recorder: the CSV starts at step 0
plant:
  initial_mode: cruise
  initial_airspeed_mps: 5
  clamp_motor_speed: false
cruise_regulator:
  trigger_time_s: 4
