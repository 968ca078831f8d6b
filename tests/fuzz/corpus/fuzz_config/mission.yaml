# The paper's delivery flight (docs/mission.md): take-off from the pad at Three Crosses Regional
# Hospital (x = 0), cruise along the corridor at 200 m with the airspeed regulator (eqs. 8-9), and
# landing on the pad at Memorial Medical Center (x = 6070.21 m). Lockstep: deterministic, as fast as
# the machine allows; the plant waits for the energy monitor, the regulator and the mission, and
# the mission holds the plant's step while a plan is computed. The run ends when the mission does.
version: 1
sim:
  time_mode: lockstep
  duration_s: 0                  # until the mission ends (landed or aborted) ...
  end_with: "mission"            # ... which ends the plant's run (also in real time)
  lockstep_wait_for: "energy_monitor,cruise_regulator,mission"
  plant_state_reliable: true     # the monitor gets every state; the plant waits for it at the regulator's ticks only
plant:
  initial_mode: idle             # on the origin pad, motors at rest
  ground_contact: true
cruise_regulator:
  trigger_time_s: 0              # engages as soon as the mission hands over to cruise
