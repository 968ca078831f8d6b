version: 1
optimizer:
  nodes: -5
  ipopt: {options: "max_iter=3;tol"}
mission:
  rate_hz: .inf
