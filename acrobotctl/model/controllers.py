r"""The controllers of Section 5, derived symbolically, and their executable closed loops.

Every controller has the form of the tracking law (17) for n = 4,

    u = ( -L_f phi4 + y_d'''' + sum_{i=0}^{3} alpha_i (y_d^(i) - phi_{i+1}) ) / L_g phi4,

with alpha_i the coefficients of the closed-loop polynomial (18) (the listings' K1 = alpha_0, ...,
K4 = alpha_3). The controllers differ only in the coordinates phi = (phi1, ..., phi4) and in how
L_f phi4, L_g phi4 are approximated: ``linear`` (linear.m: the Jacobian linearization at the
upright point), ``schedule`` (schedule.m: first order in (x2, x3, x4), exact in x1),
``nonlinear`` (approximate.m's horule for phi2..phi4, Section 5's exact L_f phi4, L_g phi4) and
``nonlinear-listing`` (approximate.m as printed, with ``by`` corrected). The synthesize stage
(``acrobotctl.stages.controller``) records why each reading was chosen and checks the results.

The derivation keeps beta abstract (Derivative(beta(x1), x1, k)), truncates at every step
(first-order Taylor coefficients in eps after x_i -> eps x_i, computed as derivatives at 0), and
only substitutes beta's closed form when generating code. The generated module (plain Python on
the ``math`` module, see ``acrobotctl.model.codegen``) defines ``control(t, x, ref)``,
``output(x)``, ``coordinates(x)`` and ``rhs(t, x, ref, out)`` in the original coordinates with
``ref = (amplitude, omega, offset, K1, K2, K3, K4)``.

Safety: the executable closed loop is always regenerated from the parameters
(:func:`closed_loop_source`: in-process memo, a private code cache keyed on everything the text
is derived from, or the derivation itself). It is never read from an artifact, and no text read
from an artifact is ever parsed or evaluated.
"""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

from acrobotctl.config import Params
from acrobotctl.errors import ConfigError, StageError
from acrobotctl.model import acrobot as ac
from acrobotctl.model import codegen
from acrobotctl.model.acrobot import params_from_key, physical_key
from acrobotctl.model.linearization import system_for
from acrobotctl.model.output import output_expression
from acrobotctl.options import CONTROLLERS, KNOWN_CONTROLLERS  # noqa: E402, F401  (one list; re-exported)

REF_FIELDS = ("amplitude", "omega", "offset", "K1", "K2", "K3", "K4")
LG_MIN = 1e-9  # |L_g phi4| below this: the law (17) is undefined; rhs returns NaN (diverged)

BAL = (ac.x1, ac.x2, ac.x3, ac.x4)
ORIG = (ac.theta1, ac.theta2, ac.theta1dot, ac.theta2dot)
BETA_SYMBOLS = tuple(sp.Symbol(f"beta_{k}", real=True) for k in range(6))


# --------------------------------------------------------------------------- poles and gains


def format_complex(p: complex) -> str:
    """A pole for messages: ``-3.5`` or ``-2+1j``.

    Parameters
    ----------
    p : complex
        The pole [1/s].

    Returns
    -------
    str
        ``g``-formatted real part, and the imaginary part with its sign when it is non-zero.
    """
    return f"{p.real:g}" if p.imag == 0 else f"{p.real:g}{p.imag:+g}j"


def characteristic_polynomial(poles: list) -> list[float]:
    """[1, alpha_3, alpha_2, alpha_1, alpha_0] of prod (s - p).

    Parameters
    ----------
    poles : list
        The poles [1/s] (four for the law (17)), each a number or a ``[re, im]`` pair; complex
        poles come in conjugate pairs for the coefficients to be real (imaginary parts are dropped).

    Returns
    -------
    list of float
        Coefficients in descending powers of s, leading 1.
    """
    ps = np.array([complex(*p) if isinstance(p, (list, tuple)) else complex(p) for p in poles])
    return [float(c) for c in np.real(np.poly(ps))]


def gains_from_poles(poles: list) -> dict[str, float]:
    """K1 = alpha_0, ..., K4 = alpha_3 (the listings' v = h5 - K . (z - h)).

    Parameters
    ----------
    poles : list
        Four closed-loop poles of the z-dynamics [1/s], as for ``characteristic_polynomial``.

    Returns
    -------
    dict of str to float
        ``{"K1": alpha_0, "K2": alpha_1, "K3": alpha_2, "K4": alpha_3}``.
    """
    coeffs = characteristic_polynomial(poles)
    return {"K1": coeffs[4], "K2": coeffs[3], "K3": coeffs[2], "K4": coeffs[1]}


def lqr_design(A0, b0, Q, R) -> dict:
    r"""The LQR baseline on the Jacobian linearization at the upright point, as the law (17).

    Parameters
    ----------
    A0, b0 : array_like
        The upright-point linearization x' = A0 x + b0 u in the original coordinates
        (theta1, theta2, theta1dot, theta2dot), 4 x 4 and 4.
    Q : array_like
        4 x 4 state weight, symmetric positive semi-definite.
    R : float
        Input weight, positive.

    Returns
    -------
    dict
        ``K`` (the state gain, u = -K x, the convention of Drake and python-control), ``P`` (the
        stabilizing solution of A0' P + P A0 - P b0 R^-1 b0' P + Q = 0), ``riccati_residual`` (max abs of
        that equation's left side, relative to its largest term), ``eigenvalues`` of A0 - b0 K as ``[re, im]``,
        ``characteristic_polynomial`` and ``gains`` (K1..K4 of the law (17), below).

    Notes
    -----
    Tracking goes through the same output as ``linear``: with T the matrix of rows c0 A0^k (k = 0..3),
    z = T x and Y_d = (y_d, y_d', y_d'', y_d'''), the reference state is x_d = T^-1 Y_d with input
    u_d = (y_d'''' - c0 A0^4 x_d) / gamma, gamma = c0 A0^3 b0, and the law is u = u_d - K (x - x_d).
    Written in z, with a = c0 A0^4 T^-1 (so z4' = a z + gamma u), this is

        u = (y_d'''' - a Y_d - gamma K T^-1 (z - Y_d)) / gamma
          = (y_d'''' + sum_i alpha_i (Y_d,i - z_i) - a z) / gamma,   alpha = gamma K T^-1 - a,

    the linear controller's law (17) with gains alpha. In z the closed loop is the companion matrix
    whose last row is a - gamma K T^-1 = -alpha, similar to A0 - b0 K; so alpha_0..alpha_3 are the
    coefficients of det(sI - (A0 - b0 K)): the LQR baseline is the linear controller with its poles at
    the LQR closed-loop eigenvalues, and its executable code is the linear controller's.

    Raises
    ------
    StageError
        When the Riccati equation has no stabilizing solution for ``Q`` and ``R``, or the gain found
        is not finite or does not make A0 - b0 K Hurwitz.
    """
    import scipy.linalg

    A = np.asarray(A0, dtype=float).reshape(4, 4)
    b = np.asarray(b0, dtype=float).reshape(4, 1)
    Qm = np.asarray(Q, dtype=float).reshape(4, 4)
    Rm = np.array([[float(R)]])
    try:
        P = scipy.linalg.solve_continuous_are(A, b, Qm, Rm)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise StageError(
            f"synthesize: the LQR Riccati equation has no stabilizing solution for this Q and R ({exc}); "
            "Q must weigh every unstable mode of the upright linearization"
        ) from None
    K = (b.T @ P / float(R)).ravel()
    terms = (A.T @ P, P @ A, P @ b @ b.T @ P / float(R), Qm)
    residual = terms[0] + terms[1] - terms[2] + terms[3]
    scale = max(float(np.max(np.abs(t))) for t in terms)  # relative to the equation's largest term
    eig = np.linalg.eigvals(A - b @ K[None, :])
    if not (np.all(np.isfinite(K)) and np.all(eig.real < 0)):
        raise StageError("synthesize: the LQR closed loop is not stable for this Q and R (the Riccati solve failed)")
    eig = sorted(eig, key=lambda z: (round(z.real, 12), round(z.imag, 12)))
    charpoly = [float(c) for c in np.real(np.poly(eig))]
    return {
        "K": [float(k) for k in K],
        "P": P.tolist(),
        "riccati_residual": float(np.max(np.abs(residual)) / scale),
        "eigenvalues": [[float(z.real), float(z.imag)] for z in eig],
        "characteristic_polynomial": charpoly,
        "gains": {"K1": charpoly[4], "K2": charpoly[3], "K3": charpoly[2], "K4": charpoly[1]},
    }


# --------------------------------------------------------------------------- derivation


@dataclass(frozen=True)
class ControllerDesign:
    """One controller: coordinates phi1..phi4, L_f phi4, L_g phi4 (sympy), and what it drops.

    coordinates : "balancing" (expressions in x1..x4, beta(x1) abstract) or
                  "original" (theta1, theta2, theta1dot, theta2dot; the linear controller).
    """

    name: str
    coordinates: str
    phi: tuple
    Lf_phi4: sp.Expr
    Lg_phi4: sp.Expr
    drops: str
    reading: str


def _zero(expr, variables):
    return expr.xreplace({v: 0 for v in variables})


def truncate_first_order(expr, variables):
    """Zeroth plus first-order Taylor terms of expr in ``variables`` (about 0), exact in the others.

    This is the eps-series of expr(x_i -> eps x_i) to O(eps), computed as values and
    first derivatives at 0 (no expansion of the trigonometric terms).

    Parameters
    ----------
    expr : sympy.Expr
        The expression to truncate.
    variables : sequence of sympy.Symbol
        The small variables (for the controllers, x2, x3, x4).

    Returns
    -------
    sympy.Expr
        expr(0) + sum_v v d expr/dv (0), unsimplified.
    """
    at0 = {v: 0 for v in variables}
    return expr.xreplace(at0) + sum(v * sp.diff(expr, v).xreplace(at0) for v in variables)


def _mask_trig_x2(expr, masked):
    """Replace x2 inside sin/cos arguments by ``masked`` (so only polynomial x2 remains visible)."""
    return expr.replace(
        lambda e: isinstance(e, (sp.sin, sp.cos)) and e.has(ac.x2),
        lambda e: e.func(e.args[0].xreplace({ac.x2: masked})),
    )


def horule(expr):
    """approximate.m's horule after Expand: drop polynomial monomials of degree >= 2 in (x2, x3, x4).

    The listing's rules y2 y3, y2 y4, y3 y4, y2^2, y3^2, y4^2 -> 0 match monomials
    (Expand does not touch sin(x2 - beta(x1))), so x2 inside a trigonometric function
    is kept. For the acrobot the velocities enter at most quadratically and the
    polynomial x2 of h is linear, so no pure cube y_i^3 (which the literal rules
    would miss) can occur; dropping every degree >= 2 monomial is then the same.

    Parameters
    ----------
    expr : sympy.Expr
        An expression in balancing coordinates x1..x4 (beta abstract).

    Returns
    -------
    sympy.Expr
        ``expr`` with x2 inside sin/cos kept and first order elsewhere in (x2, x3, x4).
    """
    masked = sp.Dummy("x2_in_trig", real=True)
    e = _mask_trig_x2(expr, masked)
    return truncate_first_order(e, (ac.x2, ac.x3, ac.x4)).xreplace({masked: ac.x2})


def lie_along(expr, field, x=BAL):
    """L_field expr = sum_i d expr/dx_i field_i over the non-zero components (balancing coordinates by default).

    Parameters
    ----------
    expr : sympy.Expr
        Scalar function of the state.
    field : sympy.Matrix or sequence of sympy.Expr
        Vector field, one component per state.
    x : sequence of sympy.Symbol
        State symbols, in the order of ``field``; (x1, x2, x3, x4) by default.

    Returns
    -------
    sympy.Expr
        Unsimplified (0 when every component of ``field`` is zero).
    """
    return sum(sp.diff(expr, xi) * fi for xi, fi in zip(x, field, strict=False) if fi != 0)


def derive_schedule(f, g, h) -> ControllerDesign:
    """The ``schedule`` controller (schedule.m): phi, L_f phi4, L_g phi4 to first order in (x2, x3, x4).

    Parameters
    ----------
    f, g : sympy.Matrix, shape (4, 1)
        Drift and input fields of the balancing system (beta abstract).
    h : sympy.Expr
        The artificial output (``output.output_expression``).

    Returns
    -------
    ControllerDesign
        In balancing coordinates.
    """
    S = (ac.x2, ac.x3, ac.x4)
    phi = [truncate_first_order(h, S)]
    for _ in range(3):
        phi.append(truncate_first_order(lie_along(phi[-1], f), S))
    return ControllerDesign(
        name="schedule",
        coordinates="balancing",
        phi=tuple(phi),
        Lf_phi4=truncate_first_order(lie_along(phi[3], f), S),
        Lg_phi4=truncate_first_order(lie_along(phi[3], g), S),
        drops="phi1..phi4, L_f phi4 and L_g phi4 are truncated to first order in (x2, x3, x4) "
        "(Taylor in eps after x_i -> eps x_i, i = 2..4); exact in x1 (schedule.m)",
        reading="schedule.m: reduce = Series to first order in y2, then horule",
    )


def horule_coordinates(f, h) -> tuple:
    """approximate.m's phi1 = h, phi_i = horule(L_f phi_(i-1)) (shared by both readings of approximate.m).

    Parameters
    ----------
    f : sympy.Matrix, shape (4, 1)
        Drift field of the balancing system (beta abstract).
    h : sympy.Expr
        The artificial output.

    Returns
    -------
    tuple of sympy.Expr
        (phi1, phi2, phi3, phi4).
    """
    phi = [h]
    for _ in range(3):
        phi.append(horule(lie_along(phi[-1], f)))
    return tuple(phi)


def derive_nonlinear(f, g, h, phi=None) -> ControllerDesign:
    """The ``nonlinear`` controller: approximate.m's phi (horule), Section 5's exact L_f phi4, L_g phi4.

    Parameters
    ----------
    f, g : sympy.Matrix, shape (4, 1)
        Drift and input fields of the balancing system (beta abstract).
    h : sympy.Expr
        The artificial output.
    phi : tuple of sympy.Expr, optional
        ``horule_coordinates(f, h)`` when already computed; None computes it.

    Returns
    -------
    ControllerDesign
        In balancing coordinates.
    """
    phi = horule_coordinates(f, h) if phi is None else phi
    return ControllerDesign(
        name="nonlinear",
        coordinates="balancing",
        phi=phi,
        Lf_phi4=lie_along(phi[3], f),
        Lg_phi4=lie_along(phi[3], g),
        drops="approximate.m's horule in phi2..phi4: every polynomial monomial of degree >= 2 in (x2, x3, x4) is "
        "dropped (x2 x3 included; x2 inside sin/cos kept, so x3 sin x2 survives); L_f phi4 and L_g phi4 exact "
        "(Section 5: all nonlinearities kept)",
        reading="approximate.m's phi (horule) with Section 5's exact L_f phi4, L_g phi4",
    )


def derive_nonlinear_listing(f, g, h, phi=None) -> ControllerDesign:
    """The ``nonlinear-listing`` controller: approximate.m as printed, horule on L_f phi4 and L_g phi4 too.

    Parameters
    ----------
    f, g : sympy.Matrix, shape (4, 1)
        Drift and input fields of the balancing system (beta abstract).
    h : sympy.Expr
        The artificial output.
    phi : tuple of sympy.Expr, optional
        ``horule_coordinates(f, h)`` when already computed; None computes it.

    Returns
    -------
    ControllerDesign
        In balancing coordinates, with the listing's ``by`` corrected to L_f phi4.
    """
    phi = horule_coordinates(f, h) if phi is None else phi
    return ControllerDesign(
        name="nonlinear-listing",
        coordinates="balancing",
        phi=phi,
        Lf_phi4=horule(lie_along(phi[3], f)),
        Lg_phi4=horule(lie_along(phi[3], g)),
        drops="approximate.m's horule: every polynomial monomial of degree >= 2 in (x2, x3, x4) is dropped "
        "(x2 inside sin/cos kept) in phi2..phi4, in L_g phi4 (ay) and in L_f phi4 (by); by corrected from "
        "the listing's LieD[gy, phi4] to L_f phi4",
        reading="approximate.m as printed (horule), by = L_f phi4",
    )


def linearization_at_upright(params: Params, h) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """A0, b0 (original coordinates) and c0 = d(h o balancing)/dx at theta = 0, exact (cached).

    Parameters
    ----------
    params : Params
        The parameter set.
    h : sympy.Expr
        The artificial output in balancing coordinates (beta abstract); part of the cache key.

    Returns
    -------
    A0 : sympy.Matrix, shape (4, 4)
        df/dx at the upright point (u0 = 0 there).
    b0 : sympy.Matrix, shape (4, 1)
        g at the upright point.
    c0 : sympy.Matrix, shape (1, 4)
        Gradient of h in (theta1, theta2, theta1dot, theta2dot) at the upright point.
    """
    return _linearization_cached(physical_key(params), h)


@lru_cache(maxsize=8)
def _linearization_cached(key: tuple, h):
    params = params_from_key(key)
    sys0 = system_for(params)
    origin = {s: 0 for s in ORIG}
    A0 = sys0.f.jacobian(sp.Matrix(ORIG)).xreplace(origin)  # u = 0 at the upright point
    b0 = sys0.g.xreplace(origin)
    h_orig = ac.in_original_coordinates(h, params)
    c0 = sp.Matrix([[sp.nsimplify(sp.simplify(sp.diff(h_orig, s).subs(origin))) for s in ORIG]])
    return sp.simplify(A0), sp.simplify(b0), c0


def derive_linear(params: Params, h) -> ControllerDesign:
    """The ``linear`` controller (linear.m): z = (c0 x, c0 A0 x, c0 A0^2 x, c0 A0^3 x) at the upright point.

    Parameters
    ----------
    params : Params
        The parameter set.
    h : sympy.Expr
        The artificial output in balancing coordinates (beta abstract).

    Returns
    -------
    ControllerDesign
        In the original coordinates; L_f phi4 = c0 A0^4 x and L_g phi4 = c0 A0^3 b0 (a number).
    """
    A0, b0, c0 = linearization_at_upright(params, h)
    X = sp.Matrix(ORIG)
    rows = [c0]
    for _ in range(4):
        rows.append(rows[-1] * A0)
    phi = tuple(sp.expand((r * X)[0, 0]) for r in rows[:4])
    return ControllerDesign(
        name="linear",
        coordinates="original",
        phi=phi,
        Lf_phi4=sp.expand((rows[4] * X)[0, 0]),
        Lg_phi4=sp.nsimplify((rows[3] * b0)[0, 0]),
        drops="everything but the Jacobian linearization at theta = 0: z = (c0 x, c0 A0 x, c0 A0^2 x, c0 A0^3 x), "
        "u = (-c0 A0^4 x + v)/(c0 A0^3 b0); no trim (linear.m)",
        reading="linear.m",
    )


@lru_cache(maxsize=8)
def _designs_cached(key: tuple) -> dict[str, ControllerDesign]:
    params = params_from_key(key)
    h = output_expression(params)
    bs = balancing_system_cached(key)
    phi = horule_coordinates(bs.f, h)
    designs = {
        "linear": derive_linear(params, h),
        "schedule": derive_schedule(bs.f, bs.g, h),
        "nonlinear": derive_nonlinear(bs.f, bs.g, h, phi),
        "nonlinear-listing": derive_nonlinear_listing(bs.f, bs.g, h, phi),
    }
    # The LQR baseline is the linear controller with other gains (lqr_design): the same code.
    designs["lqr"] = dataclasses.replace(
        designs["linear"],
        name="lqr",
        reading="LQR baseline on the upright linearization (not in the memo)",
        drops=designs["linear"].drops.replace("(linear.m)", "(gains from the LQR closed loop, lqr_design)"),
    )
    # approximate.m exactly as printed: by = LieD[gy, phi4] (= ay) in place of L_f phi4 (diagnostic only).
    listing = designs["nonlinear-listing"]
    designs["nonlinear-listing-printed"] = dataclasses.replace(
        listing,
        name="nonlinear-listing-printed",
        Lf_phi4=listing.Lg_phi4,
        drops=listing.drops + "; by = L_g phi4 as printed (diagnostic only)",
    )
    return designs


def derive_controllers(params: Params) -> dict[str, ControllerDesign]:
    """All designs (plus the diagnostic 'nonlinear-listing-printed'), cached in-process per parameter set.

    Parameters
    ----------
    params : Params
        The parameter set (only its physical values are used).

    Returns
    -------
    dict of str to ControllerDesign
        Keyed by controller name: ``linear``, ``schedule``, ``nonlinear``, ``nonlinear-listing``,
        ``lqr`` (the linear design, whose gains come from ``lqr_design``) and
        ``nonlinear-listing-printed``.
    """
    return _designs_cached(physical_key(params))


# --------------------------------------------------------------------------- code generation


def _abstract_to_symbols(expr):
    """beta(x1) -> beta_0, Derivative(beta(x1), x1, k) -> beta_k."""
    reps = {sp.Derivative(ac.beta(ac.x1), (ac.x1, k)): BETA_SYMBOLS[k] for k in range(5, 0, -1)}
    reps[ac.beta(ac.x1)] = BETA_SYMBOLS[0]
    return expr.xreplace(reps)


def _beta_order(exprs) -> int:
    order = 1  # the balancing transform itself needs beta and beta'
    for e in exprs:
        for d in e.atoms(sp.Derivative):
            order = max(order, sum(c for _, c in d.variable_count))
    return order


def _beta_lines(params: Params, order: int) -> list[str]:
    return list(_beta_lines_cached(physical_key(params), order))


@lru_cache(maxsize=32)
def _beta_lines_cached(key: tuple, order: int) -> tuple:
    params = params_from_key(key)
    derivs = ac.beta_derivatives(params, order=max(order, 1))
    targets = [("beta_0", derivs[0].xreplace({ac.theta2: ac.x1}))]
    for k in range(1, order + 1):
        targets.append((f"beta_{k}", sp.cancel(derivs[k].xreplace({ac.theta2: ac.x1}))))
    return tuple(codegen.assignment_lines(targets, inputs=[ac.x1], prefix="_b"))


@lru_cache(maxsize=8)
def _plant_lines(key: tuple) -> tuple:
    """out[i] = (f + g tau)_i in the original coordinates."""
    sys0 = system_for(params_from_key(key))
    return tuple(
        codegen.assignment_lines(
            [(f"out[{i}]", sys0.f[i] + sys0.g[i] * ac.tau) for i in range(4)], inputs=list(ORIG) + [ac.tau], prefix="_p"
        )
    )


_UNPACK = ["    theta1 = x[0]", "    theta2 = x[1]", "    theta1dot = x[2]", "    theta2dot = x[3]"]


_ORDERED_PRINTER = PythonCodePrinter({"order": "none"})


def _balancing_lines() -> list[str]:
    """``x1 = theta2``, ``x2 = theta1 + beta_0``, ...: ``acrobot.to_balancing`` printed term by term as written."""
    with sp.evaluate(False):
        xs = ac.to_balancing(*ORIG, BETA_SYMBOLS[0], BETA_SYMBOLS[1])
    return [
        f"    {name} = {_ORDERED_PRINTER.doprint(expr)}"
        for name, expr in zip(("x1", "x2", "x3", "x4"), xs, strict=False)
    ]


def _balancing_prologue(params: Params, order: int) -> list[str]:
    # x1 first: the beta lines are functions of it; then x2..x4, which need beta_0 and beta_1.
    x1_line, *rest = _balancing_lines()
    return _UNPACK + [x1_line] + _beta_lines(params, order) + rest


@lru_cache(maxsize=8)
def balancing_system_cached(key: tuple):
    """``acrobot.balancing_system`` per ``physical_key`` (beta abstract; seconds of sympy).

    Parameters
    ----------
    key : tuple
        ``acrobot.physical_key(params)``.

    Returns
    -------
    ControlAffineSystem
    """
    return ac.balancing_system(params_from_key(key))


@lru_cache(maxsize=64)
def _source_cached(key: tuple, name: str) -> str:
    params = params_from_key(key)
    return closed_loop_module_source(params, derive_controllers(params)[name], output_expression(params))


def closed_loop_module_source(params: Params, design: ControllerDesign, h) -> str:
    """The generated module text: control(t, x, ref), output(x), rhs(t, x, ref, out), coordinates(x).

    Parameters
    ----------
    params : Params
        The parameter set (beta's closed form and the plant's f, g are printed for it).
    design : ControllerDesign
        The controller to print.
    h : sympy.Expr
        The artificial output in balancing coordinates (beta abstract).

    Returns
    -------
    str
        Python source using only the ``math`` module.

    Raises
    ------
    ValueError
        When an expression cannot be printed (see ``codegen.check_printable``).
    """
    h_sym = _abstract_to_symbols(h)
    exprs = [_abstract_to_symbols(e) for e in (*design.phi, design.Lf_phi4, design.Lg_phi4)]
    order = _beta_order([h, *design.phi, design.Lf_phi4, design.Lg_phi4])
    bound = list(ORIG) + list(BAL) + list(BETA_SYMBOLS[: order + 1])
    names = ["phi1", "phi2", "phi3", "phi4", "Lf_phi4", "Lg_phi4"]
    plant = list(_plant_lines(physical_key(params)))
    lines = [
        f'"""Closed loop of the acrobot with the {design.name!r} controller (generated by acrobotctl; do not edit).',
        "",
        "x = (theta1, theta2, theta1dot, theta2dot); ref = (amplitude, omega, offset, K1, K2, K3, K4);",
        "y_d = amplitude sin(omega t) + offset. Only math and float arithmetic: runs as is and under numba.njit.",
        '"""',
        "import math",
        "",
        f"CONTROLLER = {design.name!r}",
        f"REF_FIELDS = {REF_FIELDS!r}",
        f"LG_MIN = {LG_MIN!r}",
        "",
        "",
        "def output(x):",
        '    """y = h(x), the Section 4.3 output (the same for every controller)."""',
        *_balancing_prologue(params, _beta_order([h])),
        *codegen.assignment_lines([("y", h_sym)], inputs=list(BAL) + list(BETA_SYMBOLS[:2]), prefix="_h"),
        "    return y",
        "",
        "",
        "def control(t, x, ref):",
        '    """The tracking law (17); NaN where |L_g phi4| < LG_MIN (the law is undefined there)."""',
        *_balancing_prologue(params, order),
        *codegen.assignment_lines(list(zip(names, exprs, strict=False)), inputs=bound, prefix="_c"),
        "    amplitude = ref[0]",
        "    omega = ref[1]",
        "    offset = ref[2]",
        "    s = math.sin(omega*t)",
        "    c = math.cos(omega*t)",
        "    yd0 = amplitude*s + offset",
        "    yd1 = amplitude*omega*c",
        "    yd2 = -amplitude*omega*omega*s",
        "    yd3 = -amplitude*omega*omega*omega*c",
        "    yd4 = amplitude*omega*omega*omega*omega*s",
        "    if not abs(Lg_phi4) >= LG_MIN:",
        "        return math.nan",
        "    v = yd4 + ref[3]*(yd0 - phi1) + ref[4]*(yd1 - phi2) + ref[5]*(yd2 - phi3) + ref[6]*(yd3 - phi4)",
        "    return (v - Lf_phi4)/Lg_phi4",
        "",
        "",
        "def coordinates(x):",
        '    """(phi1, phi2, phi3, phi4, L_f phi4, L_g phi4) at x: the xi of this controller and the terms of (17)."""',
        *_balancing_prologue(params, order),
        *codegen.assignment_lines(list(zip(names, exprs, strict=False)), inputs=bound, prefix="_c"),
        "    return phi1, phi2, phi3, phi4, Lf_phi4, Lg_phi4",
        "",
        "",
        "def rhs(t, x, ref, out):",
        '    """Closed-loop x\' = f(x) + g(x) u(t, x) (original coordinates) written into out[0..3]."""',
        "    tau = control(t, x, ref)",
        *_UNPACK,
        *plant,
        "",
    ]
    return "\n".join(lines)


# Generated modules that may be executed: every controller of the stage and the two diagnostic readings.
EXECUTABLE_CONTROLLERS = (*KNOWN_CONTROLLERS, "nonlinear-listing-printed")

# The executable closed loop is never read from an artifact (artifacts are data: anyone who can write a
# results folder can rewrite one and recompute its unkeyed hashes). It is regenerated from the derivation
# (parameters + controller name), memoised in-process, and kept between processes in a code cache of our
# own (code_cache_dir(): under the user's cache folder, never under a results folder), keyed on everything
# the text is derived from. CODE_CACHE_VERSION: increase when the cache's layout or key changes.
CODE_CACHE_VERSION = 2  # 2: the key hashes the model modules the text is derived from, not stage versions
GENERATOR_MODULES = ("acrobot.py", "codegen.py", "controllers.py", "linearization.py", "output.py", "system.py")
_SOURCES: dict[tuple, str] = {}


def code_cache_dir() -> Path | None:
    """``$ACROBOTCTL_CODE_CACHE`` if set, else ``$XDG_CACHE_HOME/acrobotctl/closed-loop`` (``~/.cache/...``);
    None (no cache between processes: the code is derived again) when that folder cannot be made ours.

    Returns
    -------
    Path or None
        The folder (created with mode 0700), or None.
    """
    env = os.environ.get("ACROBOTCTL_CODE_CACHE")
    if env:
        folder = Path(env)
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        folder = Path(base) / "acrobotctl" / "closed-loop"
    try:
        folder.mkdir(parents=True, exist_ok=True, mode=0o700)
        if not _private(folder):
            return None
    except OSError:
        return None
    return folder


def _private(path: Path) -> bool:
    """Ours and writable by nobody else (POSIX); a cache entry anyone else could have written is not used."""
    if not hasattr(os, "getuid"):
        return True
    st = os.stat(path)
    return st.st_uid == os.getuid() and not (st.st_mode & 0o022)


def _code_key(params: Params, controller: str) -> str:
    """What the generated text depends on: parameters, controller, the package version and the code that
    derives and prints it (every model module it is made from)."""
    from acrobotctl import __version__
    from acrobotctl.artifacts import sha256_of

    return sha256_of(
        {
            "cache_version": CODE_CACHE_VERSION,
            "params": params.physical(),
            "controller": controller,
            "package_version": __version__,
            "code": _generator_digest(),
        }
    )


@lru_cache(maxsize=1)
def _generator_digest() -> str:
    import hashlib

    here = Path(__file__).resolve().parent
    code = hashlib.sha256()
    for name in GENERATOR_MODULES:
        code.update((here / name).read_bytes())
    return code.hexdigest()


def read_cache_entry(filename: str, key: str) -> dict | None:
    """A JSON object kept in ``code_cache_dir()``, if the file is private and names ``key``.

    Parameters
    ----------
    filename : str
        The entry's file name in the cache folder.
    key : str
        The key the entry must record (what it was derived from).

    Returns
    -------
    dict or None
        The entry; None when there is no cache, no such file, or the file is not ours, not JSON or
        records another key (then the caller derives again).
    """
    import json

    folder = code_cache_dir()
    if folder is None:
        return None
    path = folder / filename
    try:
        if not _private(path):
            return None
        entry = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, RecursionError):
        return None
    return entry if isinstance(entry, dict) and entry.get("key") == key else None


def write_cache_entry(filename: str, entry: dict) -> None:
    """Write a JSON object to ``code_cache_dir()``, atomically and private (0600).

    A cache that cannot be written only costs a derivation next time.

    Parameters
    ----------
    filename : str
        The entry's file name in the cache folder.
    entry : dict
        JSON-serializable; it should record its ``key``.
    """
    import json
    import tempfile

    folder = code_cache_dir()
    if folder is None:
        return
    text = json.dumps(entry)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{filename[:24]}.{os.getpid()}.", suffix=".tmp", dir=folder)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(text)
            os.replace(tmp, folder / filename)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    except OSError:
        pass


def _read_code_cache(key: str) -> str | None:
    entry = read_cache_entry(f"cl_{key}.json", key)
    source = entry.get("source") if entry else None
    if not isinstance(source, str) or codegen.source_sha256(source) != entry.get("source_sha256"):
        return None
    return source


def _write_code_cache(key: str, source: str) -> None:
    write_cache_entry(f"cl_{key}.json", {"key": key, "source_sha256": codegen.source_sha256(source), "source": source})


def closed_loop_source(params: Params, controller: str) -> str:
    """The generated closed-loop module of one controller, derived from the parameters (never read from an
    artifact): in-process memo, then the code cache, then the derivation (tens of seconds, written to the cache).

    Parameters
    ----------
    params : Params
        The parameter set; anything else (an artifact's dict, say) is refused.
    controller : str
        One of ``EXECUTABLE_CONTROLLERS``.

    Returns
    -------
    str
        The module text.

    Raises
    ------
    TypeError
        When ``params`` is not a ``Params``.
    ConfigError
        When ``controller`` is unknown.
    StageError
        When the code cannot be generated.
    """
    if not isinstance(params, Params):
        raise TypeError(
            "closed_loop_source(params, controller): the executable closed loop is regenerated from "
            f"the parameters, never taken from an artifact (got {type(params).__name__})"
        )
    if controller not in EXECUTABLE_CONTROLLERS:
        raise ConfigError(f"unknown controller '{controller}' (known: {', '.join(KNOWN_CONTROLLERS)})")
    key = _code_key(params, controller)
    source = _SOURCES.get(key)
    if source is None:
        source = _read_code_cache(key)
    if source is None:
        try:
            source = _source_cached(physical_key(params), controller)
        except ValueError as exc:
            raise StageError(f"cannot generate code for controller '{controller}': {exc}") from None
        _write_code_cache(key, source)
    _SOURCES[key] = source
    return source


def load_closed_loop(params: Params, controller: str, *, jit: bool = False) -> dict:
    """exec the generated module (regenerated from ``params``, see closed_loop_source); a namespace with
    control, output, rhs and coordinates (cached in-process by source hash).

    With ``jit=True`` the functions are numba.njit-compiled (lazily, at first call).

    Parameters
    ----------
    params : Params
        The parameter set.
    controller : str
        One of ``EXECUTABLE_CONTROLLERS``.
    jit : bool
        Compile with numba.

    Returns
    -------
    dict
        The module namespace; shared between callers, do not modify it.

    Raises
    ------
    TypeError, ConfigError, StageError
        As for ``closed_loop_source``.
    """
    return codegen.exec_source(
        closed_loop_source(params, controller), jit=jit, functions=("output", "control", "rhs", "coordinates")
    )
