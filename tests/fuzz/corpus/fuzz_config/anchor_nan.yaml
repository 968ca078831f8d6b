version: 1
base: &b {initial_airspeed_mps: .nan}
plant: *b
