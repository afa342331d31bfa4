# The memo's open question (Section 5.4): "the effect of the choice of poles on the region of attraction
# is not presented". Every pole set below is placed by each controller of the memo (Section 5 places all
# four at -3.5), beside the LQR baseline, for both parameter sets of Table 1; at every point the region of
# attraction (attraction.m's 16 rays and the 101 x 101 grid) and the tracking error of y_d = sin(omega t)
# at omega = 1, 0.5, 0.25
# (omega t_final kept, as the memo's tracking runs: 20 s, 40 s, 80 s).
#
#   acrobotctl sweep studies/poles.yaml            # 28 points; hours on 2 cores (the controller synthesis
#                                                  # of each pole set and set takes most of it)
description: "Effect of the closed-loop poles on the region of attraction and on tracking (memo Section 5.4)"
params: balanced
axes:
  params: [balanced, ucb]
  synthesize.poles:
    # real, repeated
    - [-1, -1, -1, -1]
    - [-2, -2, -2, -2]
    - [-3.5, -3.5, -3.5, -3.5]   # the memo's choice
    - [-5, -5, -5, -5]
    - [-7, -7, -7, -7]
    - [-10, -10, -10, -10]
    # real, distinct
    - [-1, -2, -3, -4]
    - [-2, -3, -4, -5]
    - [-4, -6, -8, -10]
    - [-1, -1, -10, -10]
    # complex pairs
    - ["-2+1j", "-2-1j", "-3+1j", "-3-1j"]
    - ["-3.5+2j", "-3.5-2j", "-3.5+2j", "-3.5-2j"]
    - ["-1+1j", "-1-1j", "-5+5j", "-5-5j"]
    - ["-5+2j", "-5-2j", "-8+1j", "-8-1j"]
# The controllers every run computes and the table's rows: the memo's three and the LQR baseline (Q = I,
# R = 1: its gain does not depend on the poles, so it is the same baseline at every pole set).
controllers: [linear, schedule, nonlinear, lqr]
stages:
  roa: {stage: roa, set: {method: both}}
  track-w1: {stage: simulate, set: {scenario: tracking, omega: 1.0, t_final: 20}}
  track-w05: {stage: simulate, set: {scenario: tracking, omega: 0.5, t_final: 40}}
  track-w025: {stage: simulate, set: {scenario: tracking, omega: 0.25, t_final: 80}}
metrics:
  roa_area_rays: roa.rays.polygon_area.{controller}       # rad^2, the 16-ray polygon (Fig. 10's outline)
  roa_area_grid: roa.grid.area.{controller}               # rad^2, converged points of the grid
  rms_w1: track-w1.controllers.{controller}.metrics.rms_error      # rad, second half of the run
  rms_w05: track-w05.controllers.{controller}.metrics.rms_error
  rms_w025: track-w025.controllers.{controller}.metrics.rms_error
