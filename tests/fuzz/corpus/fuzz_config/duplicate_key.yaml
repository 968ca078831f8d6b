version: 1
sim:
  step_ns: 10000000
  step_ns: 5000000
