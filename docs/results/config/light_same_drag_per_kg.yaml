# ecoflight-plan config for the 1.631 kg drone (with --mass 1.631): the body drag coefficient
# scaled by 1.631 / 2.57 (1.49 -> 0.94558), so that its drag per kilogram k_d = C_D1 A_1 rho / (2 m)
# equals the 2.57 kg drone's (issue 13: with it the tf = 22 s landing converges).
version: 1
drone:
  body:
    drag_coefficient: 0.94558
