# ecoflight-plan config for the paper-faithful Fig. 10 "without incentive" curve: no ground
# contact, so a drone that reaches z = 0 early must still hover there (the paper's eq. 34 model).
version: 1
optimizer:
  ground_contact: false
