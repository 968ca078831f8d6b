# Issue 12 scenario: the delivery flight (../mission.yaml) in a 3 m/s headwind with discrete
# 1-cosine gusts along the route (MIL-F-8785C shape): every 20 s from t = 60 s, 5 s long, up to 4 m/s
# against the flight, each scaled by U(0, 1) from the seed.
base: ../mission.yaml
plant:
  wind:
    steady_x_mps: -3
    gust_model: one_cosine
    gust_amplitude_mps: 4
    gust_direction_x: -1
    gust_direction_y: 0
    gust_direction_z: 0
    gust_start_s: 60
    gust_length_s: 5
    gust_period_s: 20
    gust_random_amplitude: true
    gust_seed: 7
