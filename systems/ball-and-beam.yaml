# The ball and beam of J. Hauser, S. Sastry and P. Kokotovic, "Nonlinear control via approximate
# input-output linearization: the ball and beam example", IEEE Trans. Automatic Control 37(3):392-398, 1992,
# eq. (2.1): a torque tau turns the beam (angle theta, inertia J about its pivot); a ball of mass M, radius R
# and inertia Jb rolls without slipping at position r along the beam:
#   0   = (Jb/R^2 + M) r'' + M g sin(theta) - M r theta'^2
#   tau = (M r^2 + J + Jb) theta'' + 2 M r r' theta' + M g r cos(theta)
# which is Euler-Lagrange with the T and V below. A solid ball: Jb = 2/5 M R^2 (their B = M/(Jb/R^2 + M) = 5/7).
# Parameter values are illustrative (the paper works with the normalized B and G).
model: lagrangian
name: ball-and-beam
source: "J. Hauser, S. Sastry and P. Kokotovic, Nonlinear control via approximate input-output linearization: the ball and beam example, IEEE TAC 37(3):392-398, 1992, eq. (2.1); parameters illustrative"
description: "Ball and beam, torque on the beam (Hauser, Sastry and Kokotovic 1992)"
coordinates: [r, theta]
parameters: {M: 0.05, R: 0.01, Jb: 2.0e-6, J: 0.02, g: 9.81}
kinetic: "(Jb / R**2 + M) * r_dot**2 / 2 + (M * r**2 + J + Jb) * theta_dot**2 / 2"
potential: "M * g * r * sin(theta)"
input: [0, 1]
upright: [0, 0]
manifold_parameter: r  # the beam level, the ball anywhere on it, held by tau = M g r
