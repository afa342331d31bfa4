r"""The acrobot: conventions, Lagrangian derivation of M, C, G, and the vector fields f, g.

Conventions (fixed here, used everywhere)
-----------------------------------------
::

             o  tip, point mass m2
            /
       l2  /   theta2: angle of link 2 relative to link 1 (+ toward +x)
          /
         o  hip, point mass m1, actuated: torque tau acts between the links
         |
     l1  |    theta1: angle of link 1 from the UPRIGHT vertical (+ toward +x)
         |
    =====o=====  bar (passive joint)

* Positive angles turn from the vertical toward +x (p1 = l1 (sin th1, cos th1)):
  clockwise in a drawing with x to the right and y up. The dynamics do not depend
  on the sense chosen, only on its being the same for both joints.
* State ``x = (theta1, theta2, theta1dot, theta2dot)`` [rad, rad, rad/s, rad/s];
  input ``u = tau`` [N m]; SI units throughout. theta1 = theta2 = 0 is straight up.
* Point masses at the link ends, no link inertia, no friction (the memo's
  "point mass approximations").
* Time series are stored as (nstates, ntimes).

Derivation and the memo's eq. (3)
---------------------------------
With the mass positions p1 = l1 (sin th1, cos th1) and
p2 = p1 + l2 (sin(th1+th2), cos(th1+th2)) (y up), the potential energy is

    V = d cos th1 + e cos(th1 + th2),    d = g (m1 + m2) l1,  e = g m2 l2,

exactly as acrobot.m writes it, and G = dV/dtheta is

    G = ( -d sin th1 - e sin(th1 + th2),   -e sin(th1 + th2) ).

The memo's printed eq. (3) has ``+e sin(th1 + th2)`` in the second row; that
sign is an error (the listing's ``G[q_] := Jac[v[q], q]`` and the printed A
matrix of Section 3.1 both follow from the minus sign; see the tests and the
controllability stage's claims). Consequently the trim is u0 = -e sin(th1 + th2),
not the printed +e sin(th1 + th2).
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from acrobotctl.config import Params
from acrobotctl.model.system import ControlAffineSystem

STATE_NAMES = ("theta1", "theta2", "theta1dot", "theta2dot")
STATE_UNITS = ("rad", "rad", "rad/s", "rad/s")
BALANCING_NAMES = ("x1", "x2", "x3", "x4")  # memo Section 4.2: (theta2, centre-of-mass angle, rates)

# One symbol factory, so every module shares the same sympy symbols.
theta1, theta2, theta1dot, theta2dot = sp.symbols("theta1 theta2 theta1dot theta2dot", real=True)
l1, l2, m1, m2, grav = sp.symbols("l1 l2 m1 m2 g", positive=True)
tau = sp.Symbol("tau", real=True)
x1, x2, x3, x4 = sp.symbols("x1 x2 x3 x4", real=True)
beta = sp.Function("beta")  # centre-of-mass offset angle beta(theta2), eq. (20)


def exact(value: float) -> sp.Rational:
    """A parameter as an exact rational (0.75 -> 3/4, 9.8 -> 49/5), so closed forms stay exact."""
    return sp.Rational(repr(float(value)))


def param_subs(params: Params) -> dict:
    return {l1: exact(params.l1), l2: exact(params.l2), m1: exact(params.m1),
            m2: exact(params.m2), grav: exact(params.g)}


def memo_coefficients(params: Params | None = None) -> dict[str, sp.Expr]:
    """The memo's a, b, c, d, e (Section 2), symbolic or for a parameter set."""
    coeffs = {
        "a": m1 * l1**2 + m2 * l1**2,
        "b": m2 * l2**2,
        "c": m2 * l1 * l2,
        "d": grav * (m1 + m2) * l1,
        "e": grav * m2 * l2,
    }
    if params is not None:
        subs = param_subs(params)
        coeffs = {k: sp.nsimplify(v.subs(subs)) for k, v in coeffs.items()}
    return coeffs


@lru_cache(maxsize=1)
def lagrangian_terms() -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """M(theta), C(theta, thetadot), G(theta) from the Lagrangian (symbolic parameters).

    C is built from the Christoffel symbols, C_kj = sum_i c_ijk thetadot_i, which for
    this system gives exactly the memo's eq. (2).
    """
    q = sp.Matrix([theta1, theta2])
    qd = sp.Matrix([theta1dot, theta2dot])
    p1 = sp.Matrix([l1 * sp.sin(theta1), l1 * sp.cos(theta1)])
    p2 = p1 + sp.Matrix([l2 * sp.sin(theta1 + theta2), l2 * sp.cos(theta1 + theta2)])
    v1 = p1.jacobian(q) * qd
    v2 = p2.jacobian(q) * qd
    T = sp.Rational(1, 2) * (m1 * v1.dot(v1) + m2 * v2.dot(v2))
    V = grav * (m1 * p1[1] + m2 * p2[1])
    M = sp.simplify(sp.hessian(T, qd))
    G = sp.simplify(sp.Matrix([V]).jacobian(q).T)
    C = sp.zeros(2, 2)
    for k in range(2):
        for j in range(2):
            C[k, j] = sp.simplify(sum(
                sp.Rational(1, 2) * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k])) * qd[i]
                for i in range(2)))
    return M, C, G


def mcg(params: Params | None = None) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """M, C, G, with the parameters substituted when given."""
    M, C, G = lagrangian_terms()
    if params is None:
        return M, C, G
    subs = param_subs(params)
    return M.subs(subs), C.subs(subs), G.subs(subs)


def acrobot_system(params: Params) -> ControlAffineSystem:
    """f and g of eq. (4) in the original coordinates x = (theta1, theta2, theta1dot, theta2dot)."""
    M, C, G = mcg(params)
    qd = sp.Matrix([theta1dot, theta2dot])
    Minv = M.adjugate() / sp.simplify(M.det())
    accel = sp.simplify(-Minv * (C * qd + G))
    accel_u = sp.simplify(Minv * sp.Matrix([0, 1]))
    f = sp.Matrix([theta1dot, theta2dot, accel[0], accel[1]])
    g = sp.Matrix([0, 0, accel_u[0], accel_u[1]])
    return ControlAffineSystem(states=(theta1, theta2, theta1dot, theta2dot), f=f, g=g, u=tau,
                               state_names=STATE_NAMES)


def trim(params: Params, th1, th2):
    """The input holding an equilibrium (th1, th2) at rest: u0 = G_2 = -e sin(th1 + th2)."""
    e = memo_coefficients(params)["e"]
    return -e * sp.sin(th1 + th2)


# ---------------------------------------------------------------- balancing coordinates

def beta_closed_form(params: Params, th2=theta2) -> sp.Expr:
    r"""Centre-of-mass offset angle: sigma = theta1 + beta(theta2).

    beta = atan2(e sin th2, d + e cos th2). This is eq. (20) of the memo,
    beta = asin(m2 l2 sin th2 / sqrt(...)), on the branch where the angle of the
    triangle in Fig. 14 is acute (d + e cos th2 >= 0). That holds for both of the
    memo's parameter sets (balanced: d = e; UCB: d = 73.5 > e = 58.8), but for a
    parameter set with e > d the printed arcsin takes the wrong branch where
    |th2| > acos(-d/e); atan2 is right everywhere.
    """
    co = memo_coefficients(params)
    return sp.atan2(co["e"] * sp.sin(th2), co["d"] + co["e"] * sp.cos(th2))


def beta_derivatives(params: Params, order: int = 4) -> list[sp.Expr]:
    """[beta, beta', beta'', ...] of theta2, closed forms (rational in sin, cos)."""
    co = memo_coefficients(params)
    d, e = co["d"], co["e"]
    # d/dth2 atan2(e sin, d + e cos) = e (e + d cos) / (d^2 + e^2 + 2 d e cos)
    first = e * (e + d * sp.cos(theta2)) / (d**2 + e**2 + 2 * d * e * sp.cos(theta2))
    out = [beta_closed_form(params), first]
    for _ in range(order - 1):
        out.append(sp.diff(out[-1], theta2))
    return out


def balancing_system(params: Params) -> ControlAffineSystem:
    """The acrobot in the balancing coordinates of Section 4.2 / Appendix A:

        x1 = theta2,  x2 = theta1 + beta(theta2),  x3 = x1',  x4 = x2'

    with beta kept as an abstract function beta(x1) (its derivatives appear as
    Derivative(beta(x1), x1, k)), as the listings do with beta0 ... beta3. The
    inverted equilibrium manifold is {(x1, 0, 0, 0)}.
    """
    sys0 = acrobot_system(params)
    B = beta(x1)
    dB = sp.diff(B, x1)
    to_original = {theta1: x2 - B, theta2: x1, theta1dot: x4 - dB * x3, theta2dot: x3}
    F = sys0.f.subs(to_original)
    Gv = sys0.g.subs(to_original)
    a1, a2 = F[2], F[3]
    g1, g2 = Gv[2], Gv[3]
    f = sp.Matrix([x3, x4, a2, a1 + sp.diff(dB, x1) * x3**2 + dB * a2])
    g = sp.Matrix([0, 0, g2, g1 + dB * g2])
    return ControlAffineSystem(states=(x1, x2, x3, x4), f=f, g=g, u=tau, state_names=BALANCING_NAMES)


def substitute_beta(expr, params: Params, symbolic_x1=x1):
    """Replace beta(x1) and its derivatives by their closed forms."""
    derivs = beta_derivatives(params, order=5)
    reps = {}
    for k in range(5, 0, -1):
        reps[sp.Derivative(beta(symbolic_x1), (symbolic_x1, k))] = derivs[k].subs(theta2, symbolic_x1)
    reps[beta(symbolic_x1)] = derivs[0].subs(theta2, symbolic_x1)
    return expr.subs(reps)


def to_balancing_numeric(params: Params):
    """A numpy function x (4, ...) -> y (4, ...) mapping original to balancing coordinates."""
    import numpy as np

    co = {k: float(v) for k, v in memo_coefficients(params).items()}
    d, e = co["d"], co["e"]

    def phiB(x):
        x = np.asarray(x, dtype=float)
        th1, th2, th1d, th2d = x
        b0 = np.arctan2(e * np.sin(th2), d + e * np.cos(th2))
        b1 = e * (e + d * np.cos(th2)) / (d * d + e * e + 2 * d * e * np.cos(th2))
        return np.array([th2, th1 + b0, th2d, th1d + b1 * th2d])

    return phiB
