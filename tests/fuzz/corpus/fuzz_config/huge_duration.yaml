version: 1
sim:
  duration_s: 1e8
