# The reaction-wheel pendulum: a pendulum carrying a wheel at distance l1 from the pivot, a motor on the
# pendulum applying the torque tau between pendulum and wheel (M. W. Spong, P. Corke and R. Lozano,
# "Nonlinear control of the reaction wheel pendulum", Automatica 37(11), 2001: d11 q1'' + d12 q2'' + phi(q1) = 0,
# d21 q1'' + d22 q2'' = tau with d12 = d21 = d22 = I2). q1: pendulum angle from the UPRIGHT vertical,
# q2: wheel angle relative to the pendulum (so tau acts on q2 alone). Parameter values are illustrative.
# m1, lc1, I1: pendulum mass, pivot-to-centre distance, inertia about its centre; m2, I2: wheel mass and
# inertia about its axle; l1: pivot to axle.
model: lagrangian
name: reaction-wheel
source: "M. W. Spong, P. Corke and R. Lozano, Nonlinear control of the reaction wheel pendulum, Automatica 37(11):1845-1851, 2001 (model); parameters illustrative"
description: "Reaction-wheel pendulum, motor torque between pendulum and wheel (illustrative parameters)"
coordinates: [q1, q2]
parameters: {m1: 0.2, lc1: 0.15, I1: 0.0015, l1: 0.3, m2: 0.1, I2: 0.0005, g: 9.81}
kinetic: "(m1 * lc1**2 + I1 + m2 * l1**2) * q1_dot**2 / 2 + I2 * (q1_dot + q2_dot)**2 / 2"
potential: "(m1 * lc1 + m2 * l1) * g * cos(q1)"
input: [0, 1]
upright: [0, 0]
manifold_parameter: q2  # the wheel angle is free: the pendulum is upright for every q2
