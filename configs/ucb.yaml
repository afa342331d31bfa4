# Table 1 of Murray & Hauser (1991), "Actual Value" column: the UC Berkeley
# acrobot. d != e, so the equilibrium set has two components and the inverted
# acrobot cannot balance for every theta1 (the "gap" of Section 2).
description: "UC Berkeley acrobot (Table 1, actual values)"
l1: 0.5    # length of link 1, pivot to hip [m]
l2: 0.75   # length of link 2, hip to tip [m]
m1: 7.0    # point mass at the hip (end of link 1) [kg]
m2: 8.0    # point mass at the tip (end of link 2) [kg]
g: 9.8     # gravitational acceleration [m/s^2]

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
  tracking-fast:
    description: "Tracking y_d = sin(0.5 t) from rest, UCB parameters"
    figure: "12"
    x0: [0.0, 0.0, 0.0, 0.0]
    amplitude: 1.0
    omega: 0.5
    t_final: 40.0
    dt: 0.02
  tracking-slow:
    description: "Tracking y_d = sin(0.25 t) from rest, UCB parameters"
    figure: "13"
    x0: [0.0, 0.0, 0.0, 0.0]
    amplitude: 1.0
    omega: 0.25
    t_final: 80.0
    dt: 0.02
