# Spong's acrobot (M. W. Spong, "Swing up control of the acrobot", ICRA 1994) with link inertias about the
# centres of mass and viscous joint damping; the numbers are Drake's AcrobotPlant defaults
# (RobotLocomotion/drake, examples/acrobot/acrobot_params_named_vector.yaml, which cites Spong 1994):
# m1 = m2 = 1 kg, l1 = 1 m, l2 = 2 m, lc1 = 0.5 m, lc2 = 1 m, Ic1 = 0.083, Ic2 = 0.33 kg m^2,
# b1 = b2 = 0.1 kg m^2/s, g = 9.81 m/s^2. Elbow torque (input on theta2).
# Angles here are measured as in the memo: theta1 from the UPRIGHT vertical (Drake measures it from
# hanging down: theta1_drake = theta1 + pi), theta2 relative to link 1. Upright is (0, 0).
model: lagrangian
name: acrobot-spong
source: "M. W. Spong, Swing up control of the acrobot, Proc. IEEE ICRA 1994; parameters: Drake AcrobotPlant defaults (examples/acrobot/acrobot_params_named_vector.yaml)"
description: "Spong's acrobot with link inertias and damping (Drake's default parameters)"
coordinates: [theta1, theta2]
parameters: {m1: 1.0, m2: 1.0, l1: 1.0, l2: 2.0, lc1: 0.5, lc2: 1.0, Ic1: 0.083, Ic2: 0.33, g: 9.81}
# T = (m1 lc1^2 + Ic1) th1'^2 / 2 + m2 |c2'|^2 / 2 + Ic2 (th1' + th2')^2 / 2,
# c2 = l1 (sin th1, cos th1) + lc2 (sin(th1 + th2), cos(th1 + th2)) the centre of mass of link 2
kinetic: >
  (m1 * lc1**2 + Ic1) * theta1_dot**2 / 2
  + m2 * (l1**2 * theta1_dot**2 + lc2**2 * (theta1_dot + theta2_dot)**2
          + 2 * l1 * lc2 * cos(theta2) * theta1_dot * (theta1_dot + theta2_dot)) / 2
  + Ic2 * (theta1_dot + theta2_dot)**2 / 2
potential: "g * (m1 * lc1 + m2 * l1) * cos(theta1) + g * m2 * lc2 * cos(theta1 + theta2)"
input: [0, 1]
upright: [0, 0]
manifold_parameter: theta2
damping: [0.1, 0.1]
