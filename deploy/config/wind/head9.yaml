# Issue 12 scenario: the delivery flight (../mission.yaml) in a steady 9 m/s headwind along the
# route (the route runs along +x, so the wind blows towards -x). Pick the regulator with
# cruise_regulator.objective: epm (the paper's) or epgm (energy per ground metre).
base: ../mission.yaml
plant:
  wind:
    steady_x_mps: -9
