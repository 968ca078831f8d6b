# ecoflight-plan config: the optimizer's tilt bound 0.33 rad instead of pi/10 (issue 13, the
# light drone's landing at tf = 22 s converges with it).
version: 1
optimizer:
  max_tilt_rad: 0.33
