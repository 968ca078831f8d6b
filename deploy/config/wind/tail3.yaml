# Issue 12 scenario: the delivery flight (../mission.yaml) in a steady 3 m/s tailwind along the
# route (towards +x). Pick the regulator with cruise_regulator.objective: epm or epgm.
base: ../mission.yaml
plant:
  wind:
    steady_x_mps: 3
