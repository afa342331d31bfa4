# Table 1 of Murray & Hauser (1991), "Balanced Value" column: d = e, so the
# equilibrium set is connected and the centre-of-mass angle is theta1 + theta2/2.
# This is the memo's default parameter set.
description: "Balanced acrobot (Table 1, balanced values)"
l1: 0.5    # length of link 1, pivot to hip [m]
l2: 1.0    # length of link 2, hip to tip [m]
m1: 8.0    # point mass at the hip (end of link 1) [kg]
m2: 8.0    # point mass at the tip (end of link 2) [kg]
g: 10.0    # gravitational acceleration [m/s^2]

# Closed-loop scenarios; x0 = (theta1, theta2, theta1dot, theta2dot) [rad, rad/s],
# reference y_d = amplitude sin(omega t) + offset [rad], times in s.
scenarios:
  stability:
    description: "Regulation from theta1 = 0, theta2 = 0.2 at rest to the upright point (stability.m)"
    figure: "9"
    x0: [0.0, 0.2, 0.0, 0.0]
    amplitude: 0.0
    omega: 1.0
    t_final: 5.0
    dt: 0.02
  tracking:
    description: "Tracking y_d = sin(t) from rest (tracking.m)"
    figure: "11"
    x0: [0.0, 0.0, 0.0, 0.0]
    amplitude: 1.0
    omega: 1.0
    t_final: 20.0
    dt: 0.02
