# The Pendubot: a two-link arm actuated at the shoulder, elbow passive (M. W. Spong and D. J. Block,
# "The Pendubot: a mechatronic system for control research and education", IEEE CDC 1995).
# The model is Spong & Block's; the parameter values here are illustrative (two uniform 1 kg, 1 m rods:
# lc = l/2, I = m l^2 / 12 about the centre of mass), not the identified values of their hardware.
# Angles measured from the UPRIGHT vertical (Spong & Block measure q1 from the horizontal:
# q1_SB = q1 + pi/2), q2 of link 2 relative to link 1; the shoulder torque acts on q1.
model: lagrangian
name: pendubot
source: "M. W. Spong and D. J. Block, The Pendubot: a mechatronic system for control research and education, Proc. 34th IEEE CDC, 1995 (model); parameters illustrative (uniform rods)"
description: "Pendubot, torque at the shoulder (illustrative uniform-rod parameters)"
coordinates: [q1, q2]
parameters: {m1: 1.0, m2: 1.0, l1: 1.0, l2: 1.0, lc1: 0.5, lc2: 0.5, I1: 0.083, I2: 0.083, g: 9.81}
kinetic: >
  (m1 * lc1**2 + I1) * q1_dot**2 / 2
  + m2 * (l1**2 * q1_dot**2 + lc2**2 * (q1_dot + q2_dot)**2
          + 2 * l1 * lc2 * cos(q2) * q1_dot * (q1_dot + q2_dot)) / 2
  + I2 * (q1_dot + q2_dot)**2 / 2
potential: "g * (m1 * lc1 + m2 * l1) * cos(q1) + g * m2 * lc2 * cos(q1 + q2)"
input: [1, 0]
upright: [0, 0]
manifold_parameter: q1  # on the manifold link 2 points straight up: q2 = -q1
input_limit: 10
