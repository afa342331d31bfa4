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

import math
from functools import lru_cache

import numpy as np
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
    """A parameter as an exact rational (0.75 -> 3/4, 9.8 -> 49/5), so closed forms stay exact.

    Parameters
    ----------
    value : float
        A parameter value; it is read through its shortest float repr, so 9.8 gives 49/5, not
        the binary expansion of the nearest double.

    Returns
    -------
    sympy.Rational
    """
    return sp.Rational(repr(float(value)))


def param_subs(params: Params) -> dict:
    """Substitutions from the symbols l1, l2, m1, m2, g to a parameter set's exact values.

    Parameters
    ----------
    params : Params
        The parameter set (lengths in m, masses in kg, g in m/s^2).

    Returns
    -------
    dict
        ``{symbol: sympy.Rational}`` for the five physical symbols (see ``exact``), ready for
        ``expr.subs``.
    """
    return {
        l1: exact(params.l1),
        l2: exact(params.l2),
        m1: exact(params.m1),
        m2: exact(params.m2),
        grav: exact(params.g),
    }


def physical_key(params: Params) -> tuple:
    """The five physical parameters as a hashable, order-independent key (for per-parameter-set caches).

    Parameters
    ----------
    params : Params
        The parameter set; its name, description and scenarios do not enter the key.

    Returns
    -------
    tuple of (str, float)
        ``(name, value)`` pairs for l1, l2, m1, m2, g, sorted by name.
    """
    return tuple(sorted(params.physical().items()))


def params_from_key(key: tuple) -> Params:
    """A parameter set back from ``physical_key`` (unnamed: only the physical values matter to the model).

    Parameters
    ----------
    key : tuple of (str, float)
        As returned by ``physical_key``.

    Returns
    -------
    Params
        Named ``"_"``, with no description, scenarios or stage sections.
    """
    return Params(name="_", **dict(key))


def memo_coefficients(params: Params | None = None) -> dict[str, sp.Expr]:
    """The memo's a, b, c, d, e (Section 2), symbolic or for a parameter set.

    Parameters
    ----------
    params : Params, optional
        The parameter set to substitute. None keeps l1, l2, m1, m2, g symbolic.

    Returns
    -------
    dict of str to sympy.Expr
        ``a = (m1 + m2) l1^2``, ``b = m2 l2^2``, ``c = m2 l1 l2`` [kg m^2] and
        ``d = g (m1 + m2) l1``, ``e = g m2 l2`` [N m]; exact rationals when ``params`` is given.
    """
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

    Returns
    -------
    M : sympy.Matrix, shape (2, 2)
        Inertia matrix, the Hessian of the kinetic energy in thetadot.
    C : sympy.Matrix, shape (2, 2)
        Coriolis matrix.
    G : sympy.Matrix, shape (2, 1)
        dV/dtheta.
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
            C[k, j] = sp.simplify(
                sum(
                    sp.Rational(1, 2)
                    * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                    * qd[i]
                    for i in range(2)
                )
            )
    return M, C, G


def mcg(params: Params | None = None) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """M, C, G, with the parameters substituted when given.

    Parameters
    ----------
    params : Params, optional
        The parameter set to substitute (exactly, see ``param_subs``). None keeps the symbolic
        parameters.

    Returns
    -------
    M : sympy.Matrix, shape (2, 2)
        Inertia matrix M(theta).
    C : sympy.Matrix, shape (2, 2)
        Coriolis matrix C(theta, thetadot).
    G : sympy.Matrix, shape (2, 1)
        Gravity term G(theta) = dV/dtheta.
    """
    M, C, G = lagrangian_terms()
    if params is None:
        return M, C, G
    subs = param_subs(params)
    return M.subs(subs), C.subs(subs), G.subs(subs)


def vector_fields(M: sp.Matrix, C: sp.Matrix, G: sp.Matrix, *, simplify: bool = True) -> ControlAffineSystem:
    """f and g of eq. (4), x' = f(x) + g(x) tau, from M, C, G (the one place M^{-1} is formed).

    Parameters
    ----------
    M, C, G : sympy.Matrix
        Inertia (2 x 2), Coriolis (2 x 2) and gravity (2 x 1) terms of eq. (1), symbolic or with the
        parameters substituted.
    simplify : bool
        Simplify det M and the accelerations (worth it with numeric parameters; with symbolic ones it
        costs minutes and the callers simplify what they keep).

    Returns
    -------
    ControlAffineSystem
        In the original coordinates x = (theta1, theta2, theta1dot, theta2dot), input tau.

    Notes
    -----
    M thetaddot + C thetadot + G = (0, tau) gives thetaddot = -M^{-1} (C thetadot + G) + M^{-1} (0, 1) tau.
    """
    qd = sp.Matrix([theta1dot, theta2dot])
    Minv = M.adjugate() / (sp.simplify(M.det()) if simplify else M.det())
    accel = -Minv * (C * qd + G)
    accel_u = Minv * sp.Matrix([0, 1])
    if simplify:
        accel, accel_u = sp.simplify(accel), sp.simplify(accel_u)
    f = sp.Matrix([theta1dot, theta2dot, accel[0], accel[1]])
    g = sp.Matrix([0, 0, accel_u[0], accel_u[1]])
    return ControlAffineSystem(states=(theta1, theta2, theta1dot, theta2dot), f=f, g=g, u=tau, state_names=STATE_NAMES)


def acrobot_system(params: Params) -> ControlAffineSystem:
    """f and g of eq. (4) in the original coordinates x = (theta1, theta2, theta1dot, theta2dot).

    Parameters
    ----------
    params : Params
        The parameter set, substituted exactly before M is inverted.

    Returns
    -------
    ControlAffineSystem
        x' = f(x) + g(x) tau, simplified, with input tau [N m].
    """
    return vector_fields(*mcg(params), simplify=True)


def symbolic_upright_linearization() -> tuple[sp.Matrix, sp.Matrix]:
    """A, b at theta = thetadot = 0, u0 = 0 with symbolic l1, l2, m1, m2, g (from the Lagrangian M, C, G).

    Returns
    -------
    A : sympy.Matrix, shape (4, 4)
        d(f + g u)/dx at the upright point (u0 = 0 there, so the trim term u0 dg/dx vanishes).
    b : sympy.Matrix, shape (4, 1)
        g at the upright point.
    """
    A, b = _symbolic_upright_linearization()
    return A.copy(), b.copy()  # copies: a caller may change its matrices in place


@lru_cache(maxsize=1)
def _symbolic_upright_linearization() -> tuple[sp.Matrix, sp.Matrix]:
    # derived once per process (about a second of simplification; two stages ask for it)
    system = vector_fields(*lagrangian_terms(), simplify=False)
    origin = {theta1: 0, theta2: 0, theta1dot: 0, theta2dot: 0}
    A, b = system.jacobian_linearization(origin, 0)
    return sp.simplify(A), sp.simplify(b)


def trim(params: Params, th1, th2):
    """The input holding an equilibrium (th1, th2) at rest: u0 = G_2 = -e sin(th1 + th2).

    Parameters
    ----------
    params : Params
        The parameter set (gives e = g m2 l2).
    th1, th2 : float or sympy.Expr
        Joint angles of the equilibrium [rad].

    Returns
    -------
    sympy.Expr
        The holding torque u0 [N m] (call ``float`` on it for numeric angles).
    """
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

    Parameters
    ----------
    params : Params
        The parameter set (gives d and e exactly).
    th2 : sympy.Expr, optional
        The argument; the symbol theta2 by default.

    Returns
    -------
    sympy.Expr
        beta(th2) [rad].
    """
    co = memo_coefficients(params)
    return sp.atan2(co["e"] * sp.sin(th2), co["d"] + co["e"] * sp.cos(th2))


def beta_derivatives(params: Params, order: int = 4) -> list[sp.Expr]:
    """[beta, beta', beta'', ...] of theta2, closed forms (rational in sin, cos).

    Parameters
    ----------
    params : Params
        The parameter set (gives d and e exactly).
    order : int
        Highest derivative returned.

    Returns
    -------
    list of sympy.Expr
        ``order + 1`` expressions in the symbol theta2: beta and its derivatives up to ``order``.
    """
    co = memo_coefficients(params)
    d, e = co["d"], co["e"]
    # d/dth2 atan2(e sin, d + e cos) = e (e + d cos) / (d^2 + e^2 + 2 d e cos)
    first = e * (e + d * sp.cos(theta2)) / (d**2 + e**2 + 2 * d * e * sp.cos(theta2))
    out = [beta_closed_form(params), first]
    for _ in range(order - 1):
        out.append(sp.diff(out[-1], theta2))
    return out


def beta_numeric(theta2, d: float, e: float, *, backend: str = "numpy"):
    """beta(theta2) = atan2(e sin th2, d + e cos th2) in floating point (the numeric twin of ``beta_closed_form``).

    Parameters
    ----------
    theta2 : float or ndarray
        Relative angle of link 2 [rad] (broadcasts with the numpy backend).
    d, e : float
        The memo's coefficients d = g (m1 + m2) l1 and e = g m2 l2 [N m].
    backend : "numpy" or "math"
        "math" for scalars where the result must match, bit for bit, the generated closed-loop code
        (which evaluates beta with the math module).

    Returns
    -------
    float or ndarray
        beta [rad].
    """
    sin, cos, atan2 = _BACKENDS[backend]
    return atan2(e * sin(theta2), d + e * cos(theta2))


def beta_prime_numeric(theta2, d: float, e: float, *, backend: str = "numpy"):
    """beta'(theta2) = e (e + d cos th2) / (d^2 + e^2 + 2 d e cos th2) in floating point (see ``beta_numeric``).

    Parameters
    ----------
    theta2 : float or ndarray
        Relative angle of link 2 [rad].
    d, e : float
        The memo's coefficients [N m].
    backend : "numpy" or "math"
        As for ``beta_numeric``.

    Returns
    -------
    float or ndarray
        dbeta/dtheta2 (dimensionless).
    """
    cos = _BACKENDS[backend][1]
    return e * (e + d * cos(theta2)) / (d * d + e * e + 2 * d * e * cos(theta2))


_BACKENDS = {"numpy": (np.sin, np.cos, np.arctan2), "math": (math.sin, math.cos, math.atan2)}


def coefficients_d_e(params: Params) -> tuple[float, float]:
    """The memo's d and e for ``params`` as floats [N m].

    Parameters
    ----------
    params : Params
        The parameter set.

    Returns
    -------
    d, e : float
        d = g (m1 + m2) l1 and e = g m2 l2 [N m].
    """
    co = memo_coefficients(params)
    return float(co["d"]), float(co["e"])


def beta_function(params: Params, *, backend: str = "numpy"):
    """beta(theta2) of ``params`` as a function of theta2 alone (``beta_numeric`` with its d, e).

    Parameters
    ----------
    params : Params
        The parameter set.
    backend : "numpy" or "math"
        As for ``beta_numeric``.

    Returns
    -------
    callable
        ``beta(th2) -> float or ndarray`` [rad].
    """
    d, e = coefficients_d_e(params)
    return lambda th2: beta_numeric(th2, d, e, backend=backend)


def inverted_equilibrium(params: Params, x1: float) -> list[float]:
    """x_e(x1) in the original coordinates: theta2 = x1, theta1 = -beta(x1), at rest.

    beta is evaluated with the math module, as the generated closed-loop code does, so the
    closed loop is checked exactly at the point its own coordinates call x_e(x1).

    Parameters
    ----------
    params : Params
        The parameter set.
    x1 : float
        Position on the manifold: theta2 of the equilibrium [rad].

    Returns
    -------
    list of float
        ``[theta1, theta2, theta1dot, theta2dot]`` = ``[-beta(x1), x1, 0, 0]`` [rad, rad, rad/s, rad/s].
    """
    d, e = coefficients_d_e(params)
    return [-beta_numeric(x1, d, e, backend="math"), x1, 0.0, 0.0]


def to_balancing(theta1, theta2, theta1dot, theta2dot, beta0, beta1) -> tuple:
    """The balancing coordinates of Section 4.2 from the original ones (sympy, numpy or floats alike):

        x1 = theta2,  x2 = theta1 + beta(theta2),  x3 = theta2dot,  x4 = theta1dot + beta'(theta2) theta2dot

    with ``beta0`` = beta(theta2) and ``beta1`` = beta'(theta2) given (closed form, abstract or numeric).
    x2 is the angle of the centre of mass from the upright vertical; x4 is its rate.

    Parameters
    ----------
    theta1, theta2 : float, ndarray or sympy.Expr
        Joint angles [rad].
    theta1dot, theta2dot : float, ndarray or sympy.Expr
        Joint rates [rad/s].
    beta0, beta1 : float, ndarray or sympy.Expr
        beta(theta2) [rad] and beta'(theta2), of the same kind as the angles.

    Returns
    -------
    tuple
        ``(x1, x2, x3, x4)`` [rad, rad, rad/s, rad/s].
    """
    return (theta2, theta1 + beta0, theta2dot, theta1dot + beta1 * theta2dot)


def from_balancing(x1_, x2_, x3_, x4_, beta0, beta1) -> tuple:
    """The inverse of ``to_balancing``: (theta1, theta2, theta1dot, theta2dot), beta0 = beta(x1), beta1 = beta'(x1).

    Parameters
    ----------
    x1_, x2_, x3_, x4_ : float, ndarray or sympy.Expr
        Balancing coordinates [rad, rad, rad/s, rad/s].
    beta0, beta1 : float, ndarray or sympy.Expr
        beta(x1) [rad] and beta'(x1).

    Returns
    -------
    tuple
        ``(theta1, theta2, theta1dot, theta2dot)`` [rad, rad, rad/s, rad/s].
    """
    return (x2_ - beta0, x1_, x4_ - beta1 * x3_, x3_)


def balancing_system(params: Params) -> ControlAffineSystem:
    """The acrobot in the balancing coordinates of Section 4.2 / Appendix A:

        x1 = theta2,  x2 = theta1 + beta(theta2),  x3 = x1',  x4 = x2'

    with beta kept as an abstract function beta(x1) (its derivatives appear as
    Derivative(beta(x1), x1, k)), as the listings do with beta0 ... beta3. The
    inverted equilibrium manifold is {(x1, 0, 0, 0)}.

    Parameters
    ----------
    params : Params
        The parameter set, substituted exactly.

    Returns
    -------
    ControlAffineSystem
        States (x1, x2, x3, x4), input tau [N m]; f and g contain beta(x1) and its derivatives
        unevaluated (see ``substitute_beta``).
    """
    from acrobotctl.model.linearization import system_for  # the simplified system, derived once per process

    sys0 = system_for(params)
    B = beta(x1)
    dB = sp.diff(B, x1)
    to_original = dict(zip((theta1, theta2, theta1dot, theta2dot), from_balancing(x1, x2, x3, x4, B, dB), strict=False))
    F = sys0.f.subs(to_original)
    Gv = sys0.g.subs(to_original)
    a1, a2 = F[2], F[3]
    g1, g2 = Gv[2], Gv[3]
    f = sp.Matrix([x3, x4, a2, a1 + sp.diff(dB, x1) * x3**2 + dB * a2])
    g = sp.Matrix([0, 0, g2, g1 + dB * g2])
    return ControlAffineSystem(states=(x1, x2, x3, x4), f=f, g=g, u=tau, state_names=BALANCING_NAMES)


def substitute_beta(expr, params: Params, symbolic_x1=x1):
    """Replace beta(x1) and its derivatives by their closed forms.

    Parameters
    ----------
    expr : sympy.Expr or sympy.Matrix
        An expression in beta(symbolic_x1) and its derivatives up to the fifth.
    params : Params
        The parameter set whose beta is substituted.
    symbolic_x1 : sympy.Symbol
        The argument of beta in ``expr``; the symbol x1 by default.

    Returns
    -------
    sympy.Expr or sympy.Matrix
        ``expr`` with beta written out in ``symbolic_x1``.
    """
    derivs = beta_derivatives(params, order=5)
    reps = {}
    for k in range(5, 0, -1):
        reps[sp.Derivative(beta(symbolic_x1), (symbolic_x1, k))] = derivs[k].subs(theta2, symbolic_x1)
    reps[beta(symbolic_x1)] = derivs[0].subs(theta2, symbolic_x1)
    return expr.subs(reps)


def in_original_coordinates(expr, params: Params) -> sp.Expr:
    """A function of the balancing coordinates written in the original ones: expr(x(theta)), beta substituted.

    Parameters
    ----------
    expr : sympy.Expr
        In x1..x4, beta(x1) abstract (the artificial output h, for one).
    params : Params
        The parameter set whose beta and balancing transform are used.

    Returns
    -------
    sympy.Expr
        In theta1, theta2, theta1dot, theta2dot.
    """
    beta0 = beta_closed_form(params, theta2)
    to_bal = dict(
        zip(
            (x1, x2, x3, x4),
            to_balancing(theta1, theta2, theta1dot, theta2dot, beta0, sp.diff(beta0, theta2)),
            strict=False,
        )
    )
    return substitute_beta(expr, params).xreplace(to_bal)


def to_balancing_numeric(params: Params):
    """A numpy function x (4, ...) -> y (4, ...) mapping original to balancing coordinates.

    Parameters
    ----------
    params : Params
        The parameter set (gives d and e for beta).

    Returns
    -------
    callable
        ``phiB(x) -> ndarray``: x = (theta1, theta2, theta1dot, theta2dot) of shape (4, ...) to
        (x1, x2, x3, x4) of the same shape (see ``to_balancing``).
    """
    d, e = coefficients_d_e(params)

    def phiB(x):
        th1, th2, th1d, th2d = np.asarray(x, dtype=float)
        return np.array(to_balancing(th1, th2, th1d, th2d, beta_numeric(th2, d, e), beta_prime_numeric(th2, d, e)))

    return phiB


def link_positions(params, theta1, theta2) -> dict[str, np.ndarray]:
    """Hip, tip and centre of mass [m], x to the right and y up, for angles of any (equal) shape.

    p1 = l1 (sin th1, cos th1), p2 = p1 + l2 (sin(th1 + th2), cos(th1 + th2)) (the conventions of
    acrobotctl.model.acrobot); centre of mass (m1 p1 + m2 p2) / (m1 + m2). Each value has shape
    (2,) + shape(theta1): row 0 is x, row 1 is y.

    Parameters
    ----------
    params : Params
        The parameter set (link lengths l1, l2 [m], masses m1, m2 [kg]).
    theta1, theta2 : float or array_like
        Joint angles [rad], of equal shape.

    Returns
    -------
    dict of str to ndarray
        ``"hip"``, ``"tip"`` and ``"centre_of_mass"`` positions [m], each of shape
        (2,) + shape(theta1).
    """
    th1, th2 = np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float)
    hip = params.l1 * np.array([np.sin(th1), np.cos(th1)])
    tip = hip + params.l2 * np.array([np.sin(th1 + th2), np.cos(th1 + th2)])
    com = (params.m1 * hip + params.m2 * tip) / (params.m1 + params.m2)
    return {"hip": hip, "tip": tip, "centre_of_mass": com}
