# ecoflight-plan config: no aerodynamic drag in eqs. (15)-(17) (for the take-off infeasibility check).
version: 1
optimizer:
  drag: none
