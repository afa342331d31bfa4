# The UC Berkeley acrobot of Murray & Hauser (1991), Table 1 ("Actual Value" column, configs/ucb.yaml),
# written as a Lagrangian: point masses m1 at the hip and m2 at the tip, no link inertia, no friction.
# Angles as in the memo and acrobotctl/model/acrobot.py: theta1 from the UPRIGHT vertical, theta2 of
# link 2 relative to link 1; the hip torque tau acts on theta2. Mass positions
#   p1 = l1 (sin theta1, cos theta1),  p2 = p1 + l2 (sin(theta1 + theta2), cos(theta1 + theta2)).
model: lagrangian
name: acrobot-ucb
source: "R. M. Murray and J. Hauser, A Case Study in Approximate Linearization: The Acrobot Example, UCB/ERL M91/46 (1991), Section 2 and Table 1 (UCB acrobot)"
description: "The memo's UCB acrobot (point masses), as a system file"
coordinates: [theta1, theta2]
parameters: {l1: 0.5, l2: 0.75, m1: 7.0, m2: 8.0, g: 9.8}
# T = m1 |p1'|^2 / 2 + m2 |p2'|^2 / 2
kinetic: >
  (m1 + m2) * l1**2 * theta1_dot**2 / 2
  + m2 * l2**2 * (theta1_dot + theta2_dot)**2 / 2
  + m2 * l1 * l2 * cos(theta2) * theta1_dot * (theta1_dot + theta2_dot)
# V = g (m1 + m2) l1 cos theta1 + g m2 l2 cos(theta1 + theta2): the memo's d cos th1 + e cos(th1 + th2)
potential: "g * (m1 + m2) * l1 * cos(theta1) + g * m2 * l2 * cos(theta1 + theta2)"
input: [0, 1]
upright: [0, 0]
manifold_parameter: theta2  # the memo's x1 = theta2 (Section 4.2): theta1 = -beta(theta2) on the manifold

# The runs of configs/ucb.yaml: with them this file gives every table and figure of --params ucb (it is the
# Table 1 acrobot, so the acrobot pipeline runs it; see table1_parameters in acrobotctl/model/lagrangian.py).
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
