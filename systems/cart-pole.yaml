# The cart-pole: a uniform pole of mass mp and half-length l hinged on a cart of mass mc, a horizontal
# force on the cart (A. G. Barto, R. S. Sutton and C. W. Anderson, "Neuronlike adaptive elements that can
# solve difficult learning control problems", IEEE Trans. SMC 13(5), 1983; equations as corrected by
# R. V. Florian, "Correct equations for the dynamics of the cart-pole system", 2007), without friction.
# Parameters: Gymnasium's CartPole-v1 (masscart 1.0, masspole 0.1, length 0.5 = half the pole, gravity 9.8,
# force_mag 10). theta is the pole angle from the UPRIGHT vertical, x the cart position [m].
# Pole centre of mass at (x + l sin theta, l cos theta); its inertia about the centre is mp (2 l)^2 / 12.
model: lagrangian
name: cart-pole
source: "Barto, Sutton & Anderson, IEEE Trans. SMC 13(5):834-846, 1983; Florian (2007), Correct equations for the dynamics of the cart-pole system; parameters of Gymnasium CartPole-v1"
description: "Cart-pole, force on the cart (Gymnasium CartPole-v1 parameters, frictionless)"
coordinates: [x, theta]
parameters: {mc: 1.0, mp: 0.1, l: 0.5, g: 9.8}
kinetic: >
  (mc + mp) * x_dot**2 / 2 + mp * l * cos(theta) * x_dot * theta_dot
  + mp * l**2 * theta_dot**2 / 2 + (mp * (2 * l)**2 / 12) * theta_dot**2 / 2
potential: "mp * g * l * cos(theta)"
input: [1, 0]
upright: [0, 0]
manifold_parameter: x  # the pole upright over any cart position
input_limit: 10
