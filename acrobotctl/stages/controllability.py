r"""Stage 'controllability': Jacobian linearization at the upright point, the transfer function
theta1/tau, and the controllability determinant along the inverted equilibrium manifold
(Section 3.1, eq. (5), Fig. 6).

Method
------
* ``A = d(f + g u)/dx`` and ``b = g`` at (x0, u0) (Section 3.1), computed exactly with sympy
  from the model (parameters as rationals), and once more with *symbolic* l1, l2, m1, m2, g
  to compare with the memo's printed A and b entry by entry (``sympy.simplify(diff) == 0``).
  At the upright point u0 = 0, so the trim term u0 dg/dx vanishes there.
* Transfer function from the hip torque to theta1: c (sI - A)^{-1} b with c = (1, 0, 0, 0),
  numerator from the adjugate and denominator det(sI - A) (monic), exact, highest power first.
* Along the inverted manifold (theta1 = -beta(theta2), rates 0, trim u_e = -e sin(th1 + th2),
  taken from the equilibrium artifact) the linearization keeps the trim term:
  A(x_e) = df/dx + u_e dg/dx. The memo's listing linearize.m instead substitutes
  theta1 -> -theta2/2 (the *balanced* manifold) for both parameter sets and drops u_e dg/dx;
  that variant is reported as ``manifold_listing`` so the difference is visible. For the UCB
  set the two disagree qualitatively: on UCB's own manifold the determinant does not vanish
  at theta2 = +-pi.

Structure at rest (decides several claims)
------------------------------------------
At an equilibrium (rates 0, e2 u0 = G) the trim terms cancel and

    A = [[0, I], [L, 0]],  L = -M^{-1} dG/dtheta,      b = (0, bv),  bv = M^{-1} e2,

so W = [b, Ab, A^2 b, A^3 b] has det W = -det[bv, L bv]^2 <= 0. G and the trim are proportional to
g, M and bv are not: det W ~ g^2 (acrobot.m's real[] has gr -> 98/100 for Table 1's 9.8, a Fig. 6
100 times smaller). Under theta1 -> theta1 + pi, G changes sign, so the hanging component has the
inverted component's det at the same theta2. DF(x0, u0) = [A, b] has rank 3 + rank grad G1, which
drops only where cos th1 = cos(th1 + th2) = 0, possible on the set only for d = e (the crossings
(-+pi/2, +-pi) of the curves with the line theta2 = +-pi). On that line (d = e) dG/dtheta =
e cos th1 [[0, 1], [1, 1]]: controllable except at the crossings, so E has four components for the
balanced set (the memo says two).

Zero dynamics (Section 3.2): for y = c x with relative degree r, the feedback
u = (v - c A^r x) / (c A^(r-1) b) leaves the zero dynamics on ker [c; ..; c A^(r-1)], whose
eigenvalues are the transfer function's zeros.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from acrobotctl.artifacts import Claim, StageResult, stored_form
from acrobotctl.config import Params
from acrobotctl.errors import StageError
from acrobotctl.model.memo import (
    LISTING_OF_COLUMN,
    LISTING_SUBSTITUTIONS,
    TABLE1_COLUMNS,
    is_table1_balanced,
    table1_column,
)

STAGE_VERSION = 2  # 2: judge(), kind and basis on every claim, new diagnostics and claims

EQUILIBRIUM_OPTIONS = {"samples": 361}  # the equilibrium stage's defaults: one shared artifact
DET_ZERO_REL = 1e-9  # |det| below this fraction of max |det| on the manifold counts as a zero
RANK_TOL = 1e-9  # sigma_min / sigma_max of DF below this: rank deficient
LEMMA1_TOL = 1e-8  # sine of the largest principal angle between the two spans (round-off ~1e-13)
ZD_TOL = 1e-6  # zero-dynamics eigenvalues vs transfer-function zeros (np.roots of an exact quadratic)
SYMBOLIC_NOTE = "symbolic in l1, l2, m1, m2, g (sympy.simplify of the difference)"


# ------------------------------------------------------------------ memo's printed results


def printed_A_b():
    """The A and b printed in Section 3.1 (symbolic in l1, l2, m1, m2, g).

    Returns
    -------
    A : sympy.Matrix, shape (4, 4)
        The printed linearization at theta = 0, thetadot = 0, u0 = 0.
    b : sympy.Matrix, shape (4, 1)
        The printed input vector g(0).
    """
    import sympy as sp

    from acrobotctl.model.acrobot import grav as g
    from acrobotctl.model.acrobot import l1, l2, m1, m2

    A = sp.Matrix(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [g / l1, -g * m2 / (l1 * m1), 0, 0],
            [-g / l1, g * (l1 * m1 + l1 * m2 + l2 * m2) / (l1 * l2 * m1), 0, 0],
        ]
    )
    b = sp.Matrix(
        [0, 0, -(l1 + l2) / (l1**2 * l2 * m1), (l1**2 * m1 + (l1 + l2) ** 2 * m2) / (l1**2 * l2**2 * m1 * m2)]
    )
    return A, b


def printed_transfer_function():
    """The memo's theta1/tau for the balanced values: 3 (s + 2 sqrt(5/3))(s - 2 sqrt(5/3)) / (4 (s^4 - 60 s^2 + 400)).

    Returns
    -------
    s : sympy.Symbol
        The Laplace variable.
    tf : sympy.Expr
        The printed transfer function (numerator expanded), as printed, sign included.
    """
    import sympy as sp

    s = sp.Symbol("s")
    r = 2 * sp.sqrt(sp.Rational(5, 3))
    return s, sp.expand(3 * (s + r) * (s - r)) / (4 * (s**4 - 60 * s**2 + 400))


# ------------------------------------------------------------------ computations


def transfer_function(A, b, c):
    """The transfer function c (sI - A)^{-1} b, exactly.

    Parameters
    ----------
    A : sympy.Matrix, shape (n, n)
        State matrix (exact entries).
    b : sympy.Matrix, shape (n, 1)
        Input vector.
    c : sympy.Matrix, shape (1, n)
        Output row.

    Returns
    -------
    num : list of sympy.Expr
        Numerator coefficients, highest power of s first (from the adjugate of sI - A).
    den : list of sympy.Expr
        Denominator coefficients of det(sI - A), highest power first, divided by its leading
        coefficient (monic).
    """
    import sympy as sp

    s = sp.Symbol("s")
    n = A.shape[0]
    sI_A = s * sp.eye(n) - A
    den = sp.Poly(sp.expand(sI_A.det()), s)
    num = sp.Poly(sp.expand((c * sI_A.adjugate() * b)[0, 0]), s)
    lead = den.LC()
    return [sp.nsimplify(v / lead) for v in num.all_coeffs()], [sp.nsimplify(v / lead) for v in den.all_coeffs()]


def _roots(coeffs: list[float]) -> list[dict]:
    coeffs = np.trim_zeros(np.asarray(coeffs, dtype=float), "f")
    roots = np.roots(coeffs) if coeffs.size > 1 else np.array([])
    roots = sorted(roots, key=lambda z: (round(z.real, 12), round(z.imag, 12)))
    return [{"re": float(z.real), "im": float(z.imag)} for z in roots]


def find_det_zeros(theta2: np.ndarray, det: np.ndarray, det_fn) -> list[float]:
    """Zeros of det(theta2): sign changes (Brent) and local minima of |det| below DET_ZERO_REL * max |det|.

    Parameters
    ----------
    theta2 : ndarray, shape (n,)
        Increasing samples of theta2 [rad].
    det : ndarray, shape (n,)
        The determinant at those samples.
    det_fn : callable
        ``det_fn(theta2) -> float``, the same determinant anywhere (refines each zero).

    Returns
    -------
    list of float
        The zeros [rad], sorted, those closer than 1e-6 merged: each bracketed sign change refined
        by Brent's method, and each local minimum of |det| (refined by a bounded scalar minimization
        between its neighbours; at the ends, the sample itself) whose value is at most
        ``DET_ZERO_REL`` times max |det|.
    """
    from scipy.optimize import brentq, minimize_scalar

    scale = float(np.max(np.abs(det))) or 1.0
    zeros = []
    for i in range(len(theta2) - 1):
        if det[i] == 0 or np.sign(det[i]) * np.sign(det[i + 1]) < 0:
            zeros.append(float(theta2[i]) if det[i] == 0 else brentq(det_fn, theta2[i], theta2[i + 1], xtol=1e-14))
    mag = np.abs(det)
    for i in range(len(theta2)):
        left = mag[i - 1] if i > 0 else np.inf
        right = mag[i + 1] if i < len(theta2) - 1 else np.inf
        if mag[i] <= left and mag[i] <= right:
            if 0 < i < len(theta2) - 1:
                res = minimize_scalar(
                    lambda t: abs(det_fn(t)),
                    bounds=(theta2[i - 1], theta2[i + 1]),
                    method="bounded",
                    options={"xatol": 1e-12},
                )
                t, v = float(res.x), float(res.fun)
            else:
                t, v = float(theta2[i]), float(mag[i])
            if v <= DET_ZERO_REL * scale:
                zeros.append(t)
    out = []
    for z in sorted(zeros):
        if not out or abs(z - out[-1]) > 1e-6:
            out.append(z)
    return out


def compute_controllability(params: Params, *, options, inputs: dict) -> StageResult:
    """Linearize the acrobot at the upright point and along its equilibrium set (Section 3.1, Fig. 6).

    Parameters
    ----------
    params : Params
        The physical parameters (a Table 1 column or a custom set).
    options : ControllabilityOptions
        This stage's options (it has none); passed on to :func:`judge`.
    inputs : dict
        ``{"equilibrium": EquilibriumManifold}``: the sampled inverted and hanging components with
        their trim, and the line theta2 = pi.

    Returns
    -------
    StageResult
        ``data``: A, b, det W and theta1/tau, theta2/tau at the upright point, exact and symbolic,
        against the printed A and b; det W along the inverted and hanging components and the line
        theta2 = pi (the own manifold and linearize.m's variant); the controllable set E and its
        components; the rank of DF; Lemma 1; the g^2 scaling. ``claims``: :func:`judge` of that data.

    Raises
    ------
    StageError
        If det W is not finite somewhere on the inverted manifold.
    """
    from acrobotctl.model.acrobot import beta_function, memo_coefficients
    from acrobotctl.model.linearization import numeric_fields, system_for

    system = system_for(params)
    up = _upright_linearization(params, system)
    symbolic = _symbolic_linearization(params, up["A"], up["b"])

    # Along the equilibrium set: A(x_e) = df/dx + u_e dg/dx with the trim u_e = -e sin(th1 + th2).
    eq = inputs["equilibrium"]
    th2 = np.asarray(eq.inverted["theta2"], dtype=float)
    fields = numeric_fields(system)
    e = float(memo_coefficients(params)["e"])
    beta = beta_function(params)
    inv = _inverted_manifold(fields, e, beta, eq, th2)
    hang = _hanging_manifold(fields, e, beta, eq, th2)
    line = _theta2_pi_line(fields, e, eq)
    E = _controllable_equilibria(inv, hang, line, th2)
    df_rank = _df_rank(fields, inv, hang, E, th2)

    # Lemma 1: span{b, A b, .., A^(j-2) b} = span{b, Abar b, .., Abar^(j-2) b}, Abar = A + b du_c/dx.
    lemma1 = _lemma1(
        fields, e, [(inv["theta1"], inv["trim"], E["ctrl_inv"]), (hang["theta1"], hang["trim"], E["ctrl_hang"])], th2
    )

    listing = _listing_parameters(params)
    gravity = _gravity_scaling(params, e, inv, th2, E["scale"], listing)
    det_manifold = inv["det"]

    data = {
        **_upright_data(up, symbolic),
        "manifold": {
            "theta2": th2,
            "theta1": inv["theta1"],
            "det": det_manifold,
            "method": "A = df/dx + u_e dg/dx at (theta1, theta2) = (-beta(theta2), theta2), this set's inverted manifold",
        },
        "det_zeros_theta2": inv["det_zeros_theta2"],
        # |det| at theta2 = -pi and +pi over max |det| on the manifold (the memo's zeros, Fig. 6).
        "det_at_theta2_pm_pi_rel": [
            float(abs(det_manifold[0]) / np.max(np.abs(det_manifold))),
            float(abs(det_manifold[-1]) / np.max(np.abs(det_manifold))),
        ],
        "manifold_listing": _manifold_listing(params, inv, gravity),
        "hanging_manifold": {
            "theta2": th2,
            "theta1": hang["theta1"],
            "det": hang["det"],
            "det_zeros_theta2": hang["det_zeros_theta2"],
            "method": "A = df/dx + u_e dg/dx at (pi - beta(theta2), theta2), the hanging component",
        },
        "theta2_pi_line": {"theta1": line["theta1"], "is_equilibrium": line["is_equilibrium"], "det": line["det"]},
        "controllable_equilibria": E["components"],
        "DF_rank": df_rank,
        "lemma1": lemma1,
        "gravity_scaling": gravity["gravity_scaling"],
        "listing_parameters": listing,
        "A_with_printed_eq3": _A_with_printed_eq3(params, up["A"]),
    }
    if is_table1_balanced(params):  # the printed transfer function is for these values only
        data["transfer_function_memo"] = _printed_transfer_function_coefficients()
    data = stored_form(data)
    return StageResult(data=data, claims=judge(params, options, data))


def _upright_data(up: dict, symbolic: dict) -> dict:
    """The artifact's entries at the upright point (Section 3.1-3.2): A, b, det W, the transfer functions."""
    A_num, b_num = up["A"], up["b"]
    return {
        "point": {"theta1": 0.0, "theta2": 0.0, "theta1dot": 0.0, "theta2dot": 0.0, "u0": 0.0},
        "A": A_num,
        "b": b_num,
        "A_exact": [[str(v) for v in row] for row in up["A_exact"].tolist()],
        "b_exact": [str(v) for v in up["b_exact"]],
        "A_symbolic": symbolic["A_symbolic"],
        "b_symbolic": symbolic["b_symbolic"],
        "printed_A_b": symbolic["printed_A_b"],
        "ctrb_det": float(up["det_exact"]),
        "ctrb_det_exact": str(up["det_exact"]),
        "ctrb_det_symbolic": symbolic["ctrb_det_symbolic"],
        "transfer_function": up["transfer_function"],
        "transfer_function_theta2": up["transfer_function_theta2"],
        "open_loop_unstable": any(p["re"] > 1e-9 for p in up["transfer_function"]["poles"]),
        "zero_dynamics": {
            "theta1": zero_dynamics(A_num, b_num, np.array([1.0, 0, 0, 0])),
            "theta2": zero_dynamics(A_num, b_num, np.array([0, 1.0, 0, 0])),
        },
        "gravity_free": symbolic["gravity_free"],
    }


def _transfer_function_data(A_exact, b_exact, output: str, *, exact_coefficients: bool) -> dict:
    """``output``/tau at the upright point: coefficients, zeros, poles, gain and a factored string."""
    import sympy as sp

    c = sp.Matrix([[1, 0, 0, 0]]) if output == "theta1" else sp.Matrix([[0, 1, 0, 0]])
    num_exact, den_exact = transfer_function(A_exact, b_exact, c)
    num = [float(v) for v in num_exact]
    den = [float(v) for v in den_exact]
    nz = np.trim_zeros(np.asarray(num), "f")
    s = sp.Symbol("s")
    out = {
        "num": num,
        "den": den,
        "zeros": _roots(num),
        "poles": _roots(den),
        "gain": float(nz[0]) if nz.size else 0.0,
    }
    if exact_coefficients:
        out["num_exact"] = [str(v) for v in num_exact]
        out["den_exact"] = [str(v) for v in den_exact]
    out["string"] = (f"({sp.factor(sp.Poly(num_exact, s).as_expr())}) / ({sp.Poly(den_exact, s).as_expr()})").replace(
        "**", "^"
    )
    out["input"] = "tau"
    out["output"] = output
    return out


def _upright_linearization(params: Params, system) -> dict:
    """A, b, det W exactly (rationals) at the upright point, and the transfer functions to theta1, theta2."""
    import sympy as sp

    from acrobotctl.model.acrobot import memo_coefficients, theta1, theta1dot, theta2, theta2dot
    from acrobotctl.model.system import controllability_matrix

    origin = {theta1: 0, theta2: 0, theta1dot: 0, theta2dot: 0}
    u_up = -memo_coefficients(params)["e"] * sp.sin(0)  # trim at the upright point: 0
    A_exact, b_exact = system.jacobian_linearization(origin, u_up)
    A_exact, b_exact = sp.nsimplify(A_exact), sp.nsimplify(b_exact)
    return {
        "A_exact": A_exact,
        "b_exact": b_exact,
        "A": np.array(A_exact, dtype=float),
        "b": np.array(b_exact, dtype=float).ravel(),
        "det_exact": sp.nsimplify(controllability_matrix(A_exact, b_exact).det()),
        "transfer_function": _transfer_function_data(A_exact, b_exact, "theta1", exact_coefficients=True),
        # theta2/tau as well: Section 3.2 says both obvious outputs have unstable zero dynamics.
        "transfer_function_theta2": _transfer_function_data(A_exact, b_exact, "theta2", exact_coefficients=False),
    }


def _symbolic_linearization(params: Params, A_num: np.ndarray, b_num: np.ndarray) -> dict:
    """A, b and det W with symbolic l1, l2, m1, m2, g; compared with the printed A, b; and with g = 0."""
    import sympy as sp

    from acrobotctl.model.acrobot import param_subs, symbolic_upright_linearization
    from acrobotctl.model.system import controllability_matrix

    A_sym, b_sym = symbolic_upright_linearization()
    A_memo, b_memo = printed_A_b()
    subs = param_subs(params)
    A_memo_num = np.array(A_memo.subs(subs), dtype=float)
    b_memo_num = np.array(b_memo.subs(subs), dtype=float).ravel()
    det_sym = sp.factor(sp.simplify(controllability_matrix(A_sym, b_sym).det()))
    return {
        "A_symbolic": [[str(v) for v in row] for row in A_sym.tolist()],
        "b_symbolic": [str(v) for v in b_sym],
        "printed_A_b": {
            "A_symbolic_equals_printed": bool(all(sp.simplify(v) == 0 for v in (A_sym - A_memo))),
            "b_symbolic_equals_printed": bool(all(sp.simplify(v) == 0 for v in (b_sym - b_memo))),
            "A_printed_numeric": A_memo_num,
            "b_printed_numeric": b_memo_num,
            "A_max_abs_diff": float(np.max(np.abs(A_num - A_memo_num))),
            "b_max_abs_diff": float(np.max(np.abs(b_num - b_memo_num))),
        },
        "ctrb_det_symbolic": str(det_sym),
        "gravity_free": _gravity_free(A_sym, b_sym, det_sym),
    }


def _gravity_free(A_sym, b_sym, det_sym) -> dict:
    """The controllability columns with g = 0 (eq. (5) 'is not satisfied if g = 0')."""
    import sympy as sp

    from acrobotctl.model.acrobot import grav

    A0 = A_sym.subs(grav, 0)
    cols_g0 = [sp.simplify(b_sym), sp.simplify(A0 * b_sym), sp.simplify(A0 * A0 * b_sym), sp.simplify(A0**3 * b_sym)]
    return {
        "Ab": [str(v) for v in cols_g0[1]],
        "Ab_is_zero": all(v == 0 for v in cols_g0[1]),
        "A2b_is_zero": all(v == 0 for v in cols_g0[2]),
        "A3b_is_zero": all(v == 0 for v in cols_g0[3]),
        "rank": int(sp.Matrix.hstack(*cols_g0).rank()),
        "det": str(sp.simplify(det_sym.subs(grav, 0))),
    }


def _det_along(fields, theta1, theta2, trim) -> np.ndarray:
    """det W of the linearization with the trim term at the rest states (theta1, theta2, 0, 0)."""
    from acrobotctl.model.linearization import ctrb_det

    return np.array(
        [
            ctrb_det(*fields.linearization(np.array([a1, a2, 0.0, 0.0]), u))
            for a1, a2, u in zip(theta1, theta2, trim, strict=False)
        ]
    )


def _inverted_manifold(fields, e: float, beta, eq, th2: np.ndarray) -> dict:
    """det W on the inverted component (own manifold, with its trim) and linearize.m's variant, with zeros."""
    from acrobotctl.model.linearization import ctrb_det

    def det_own(t2):
        t1 = -float(beta(t2))
        A, b = fields.linearization(np.array([t1, t2, 0.0, 0.0]), -e * math.sin(t1 + t2))
        return ctrb_det(A, b)

    def det_listing(t2):
        # linearize.m: theta1 -> -theta2/2 (the balanced manifold) and Jac[f] without the u0 dg/dx term.
        A, b = fields.linearization(np.array([-t2 / 2, t2, 0.0, 0.0]), 0.0)
        return ctrb_det(A, b)

    th1 = np.asarray(eq.inverted["theta1"], dtype=float)
    trim = np.asarray(eq.inverted["trim"], dtype=float)
    det_manifold = _det_along(fields, th1, th2, trim)
    det_list = np.array([det_listing(t) for t in th2])
    zeros_own = find_det_zeros(th2, det_manifold, det_own)
    zeros_list = find_det_zeros(th2, det_list, det_listing)
    if not np.all(np.isfinite(det_manifold)):
        raise StageError("controllability: the controllability determinant is not finite on the inverted manifold")
    return {
        "theta2": th2,
        "theta1": th1,
        "trim": trim,
        "det": det_manifold,
        "det_listing": det_list,
        "det_zeros_theta2": zeros_own,
        "listing_det_zeros_theta2": zeros_list,
    }


def _manifold_listing(params: Params, inv: dict, gravity: dict) -> dict:
    """linearize.m's curve (balanced manifold for every set, no trim term) beside the own manifold."""
    det_manifold, det_list = inv["det"], inv["det_listing"]
    th2 = inv["theta2"]
    return {
        "theta2": th2,
        "det": det_list,
        "det_zeros_theta2": inv["listing_det_zeros_theta2"],
        "g": params.g,
        "g_listing": gravity["g_listing"],
        "det_with_listing_g": gravity["det_with_listing_g"],
        "rel_diff_to_manifold": float(
            np.max(np.abs(det_list - det_manifold)) / max(float(np.max(np.abs(det_manifold))), 1e-300)
        ),
        "method": (
            "linearize.m: theta1 -> -theta2/2 (balanced manifold) for every set, Jac[f] "
            f"without u0 dg/dx; 'det' with g = {params.g:g} (Table 1), 'det_with_listing_g' "
            f"with acrobot.m's g = {gravity['g_listing']:g}"
        ),
    }


def _hanging_manifold(fields, e: float, beta, eq, th2: np.ndarray) -> dict:
    """det W on the hanging component (centre of mass below the bar), with its trim, and its zeros."""
    from acrobotctl.model.linearization import ctrb_det

    def det_hanging(t2):
        t1 = math.pi - float(beta(t2))
        A, b = fields.linearization(np.array([t1, t2, 0.0, 0.0]), -e * math.sin(t1 + t2))
        return ctrb_det(A, b)

    h1 = np.asarray(eq.hanging["theta1"], dtype=float)
    h_trim = np.asarray(eq.hanging["trim"], dtype=float)
    det_hang = _det_along(fields, h1, th2, h_trim)
    return {
        "theta1": h1,
        "trim": h_trim,
        "det": det_hang,
        "det_zeros_theta2": find_det_zeros(th2, det_hang, det_hanging),
    }


def _theta2_pi_line(fields, e: float, eq) -> dict:
    """det W on the line theta2 = +-pi, where it is made of equilibria (d = e), with its trim."""
    from acrobotctl.model.linearization import ctrb_det

    line = eq.theta2_pi_line or {"theta1": [], "is_equilibrium": []}
    l1_line = np.asarray(line["theta1"], dtype=float)
    det_line = np.array(
        [
            ctrb_det(*fields.linearization(np.array([a1, math.pi, 0.0, 0.0]), -e * math.sin(a1 + math.pi)))
            for a1 in l1_line
        ]
    )
    return {"theta1": l1_line, "is_equilibrium": np.asarray(line["is_equilibrium"], dtype=bool), "det": det_line}


def _controllable_equilibria(inv: dict, hang: dict, line: dict, th2: np.ndarray) -> dict:
    """E: the controllable equilibria (|det W| above DET_ZERO_REL of its largest value), and its components."""
    from acrobotctl.model.linearization import count_components

    det_manifold, det_hang = inv["det"], hang["det"]
    l1_line, line_eq, det_line = line["theta1"], line["is_equilibrium"], line["det"]
    scale = float(max(np.max(np.abs(det_manifold)), np.max(np.abs(det_hang))))
    ctrl_inv = np.abs(det_manifold) > DET_ZERO_REL * scale
    ctrl_hang = np.abs(det_hang) > DET_ZERO_REL * scale
    ctrl_line = line_eq & (np.abs(det_line) > DET_ZERO_REL * scale) if len(l1_line) else np.zeros(0, bool)
    # The line closes on itself: its first sample is repeated at theta1 + 2 pi.
    components = count_components(
        [
            {"label": "inverted", "theta1": inv["theta1"], "theta2": th2, "keep": ctrl_inv},
            {"label": "hanging", "theta1": hang["theta1"], "theta2": th2, "keep": ctrl_hang},
            {
                "label": "theta2 = pi line",
                "theta1": np.append(l1_line, l1_line[:1] + 2 * np.pi),
                "theta2": np.full(len(l1_line) + (1 if len(l1_line) else 0), math.pi),
                "keep": np.append(ctrl_line, ctrl_line[:1]),
            },
        ]
    )
    components.update(
        {
            "det_zero_rel": DET_ZERO_REL,
            "det_scale": scale,
            "uncontrollable_theta2": {"inverted": th2[~ctrl_inv], "hanging": th2[~ctrl_hang]},
            "line_equilibria": int(line_eq.sum()),
            "line_controllable": int(ctrl_line.sum()),
            "line_max_abs_det": float(np.max(np.abs(det_line[line_eq]))) if line_eq.any() else None,
        }
    )
    return {"components": components, "scale": scale, "ctrl_inv": ctrl_inv, "ctrl_hang": ctrl_hang}


def _df_rank(fields, inv: dict, hang: dict, E: dict, th2: np.ndarray) -> dict:
    """Theorem 2: DF(x0, u0) = (A0, b0), 4 x 5, has rank n = 4 on E (sigma_min / sigma_max at every sample)."""

    def df_ratio(a1, a2, u):
        A, b = fields.linearization(np.array([a1, a2, 0.0, 0.0]), u)
        s = np.linalg.svd(np.column_stack([A, b]), compute_uv=False)
        return float(s[-1] / s[0])

    ctrl_inv, ctrl_hang = E["ctrl_inv"], E["ctrl_hang"]
    ratio_inv = np.array([df_ratio(a1, a2, u) for a1, a2, u in zip(inv["theta1"], th2, inv["trim"], strict=False)])
    ratio_hang = np.array([df_ratio(a1, a2, u) for a1, a2, u in zip(hang["theta1"], th2, hang["trim"], strict=False)])
    on_E = np.concatenate([ratio_inv[ctrl_inv], ratio_hang[ctrl_hang]])
    off_E = np.concatenate([ratio_inv[~ctrl_inv], ratio_hang[~ctrl_hang]])
    return {
        "inverted_sigma_ratio": ratio_inv,
        "hanging_sigma_ratio": ratio_hang,
        "min_ratio_on_E": float(on_E.min()) if on_E.size else None,
        "min_ratio_off_E": float(off_E.min()) if off_E.size else None,
        "rank_tol": RANK_TOL,
        "method": "sigma_min / sigma_max of [A, b] (4 x 5) at every sample of both components",
    }


def _gravity_scaling(params: Params, e: float, inv: dict, th2: np.ndarray, scale: float, listing) -> dict:
    """det W ~ g^2: both inverted curves once more with g / 10 (for UCB, acrobot.m's real[] value 98/100)."""
    from acrobotctl.model.linearization import ctrb_det, numeric_fields, system_for

    det_manifold, det_list = inv["det"], inv["det_listing"]
    g_alt = params.g / 10
    fields_alt = numeric_fields(system_for(replace(params, g=g_alt)))
    # The trim is proportional to g.
    det_own_alt = _det_along(fields_alt, inv["theta1"], th2, inv["trim"] * g_alt / params.g)
    det_list_alt = np.array([ctrb_det(*fields_alt.linearization(np.array([-t / 2, t, 0.0, 0.0]), 0.0)) for t in th2])
    big = (np.abs(det_manifold) > 1e-6 * scale) & (np.abs(det_own_alt) > 0)
    big_l = (np.abs(det_list) > 1e-6 * float(np.max(np.abs(det_list)))) & (np.abs(det_list_alt) > 0)
    log_ratio = np.concatenate(
        [np.log10(det_manifold[big] / det_own_alt[big]), np.log10(det_list[big_l] / det_list_alt[big_l])]
    )
    g_listing = listing["listing"]["g"] if listing else params.g
    if math.isclose(g_listing, params.g, rel_tol=1e-12):
        det_listing_g = det_list
    elif math.isclose(g_listing, g_alt, rel_tol=1e-12):
        det_listing_g = det_list_alt
    else:
        det_listing_g = None
    return {
        "gravity_scaling": {
            "g": params.g,
            "g_alt": g_alt,
            "e_alt": e * g_alt / params.g,
            "samples": int(log_ratio.size),
            "exponent_min": float(log_ratio.min()),
            "exponent_max": float(log_ratio.max()),
            "method": "log10(det(g) / det(g/10)) on both curves (own manifold and linearize.m's), samples "
            "with |det| > 1e-6 max |det|",
        },
        "g_listing": g_listing,
        "det_with_listing_g": det_listing_g,
    }


def _A_with_printed_eq3(params: Params, A_num: np.ndarray) -> np.ndarray:
    """The upright A with the lower block that the printed eq. (3) (G2 = +e sin(th1 + th2)) would give."""
    from acrobotctl.model.acrobot import memo_coefficients

    co = {k: float(v) for k, v in memo_coefficients(params).items()}
    M0 = np.array([[co["a"] + co["b"] + 2 * co["c"], co["b"] + co["c"]], [co["b"] + co["c"], co["b"]]])
    dG_printed = np.array([[-co["d"] - co["e"], -co["e"]], [co["e"], co["e"]]])
    A_printed_eq3 = np.array(A_num)
    A_printed_eq3[2:, :2] = -np.linalg.solve(M0, dG_printed)
    return A_printed_eq3


def _printed_transfer_function_coefficients() -> dict:
    """The memo's theta1/tau (balanced values) as monic coefficients, highest power first."""
    import sympy as sp

    s_, tf_memo = printed_transfer_function()
    num_m, den_m = sp.fraction(sp.cancel(tf_memo))
    lead = sp.Poly(den_m, s_).LC()
    return {
        "num": [float(v / lead) for v in sp.Poly(num_m, s_).all_coeffs()],
        "den": [float(v / lead) for v in sp.Poly(den_m, s_).all_coeffs()],
    }


compute = compute_controllability


def zero_dynamics(A: np.ndarray, b: np.ndarray, c: np.ndarray) -> dict:
    """Zero dynamics of (A, b, c) under the input/output linearizing feedback (Section 3.2).

    r = relative degree (first k with c A^(k-1) b != 0); the feedback u = (v - c A^r x) / (c A^(r-1) b)
    gives A_cl = A - b c A^r / (c A^(r-1) b), whose kernel of [c; c A; ..; c A^(r-1)] is invariant: the
    zero dynamics are A_cl restricted to it (orthonormal basis N: N^T A_cl N). Their eigenvalues are
    the closed-loop poles that cancel the transfer function's zeros.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix.
    b : ndarray, shape (n,)
        Input vector.
    c : ndarray, shape (n,)
        Output row, y = c x.

    Returns
    -------
    dict
        ``relative_degree`` (None if every Markov parameter c A^k b, k < n, is below 1e-12 of the
        largest), ``markov`` (c A^k b, k = 0..n-1), ``eigenvalues`` (of the zero dynamics) and
        ``closed_loop_poles`` (of A_cl), each a sorted list of ``{"re", "im"}``, and ``method`` (when r exists).
    """
    from scipy.linalg import null_space

    A, b, c = np.asarray(A, float), np.asarray(b, float), np.asarray(c, float)
    n = len(b)
    markov = [float(c @ np.linalg.matrix_power(A, k) @ b) for k in range(n)]
    scale = max(abs(m) for m in markov) or 1.0
    r = next((k + 1 for k, m in enumerate(markov) if abs(m) > 1e-12 * scale), None)
    if r is None:
        return {"relative_degree": None, "markov": markov, "eigenvalues": [], "closed_loop_poles": []}
    A_cl = A - np.outer(b, c @ np.linalg.matrix_power(A, r)) / markov[r - 1]
    Ob = np.vstack([c @ np.linalg.matrix_power(A, k) for k in range(r)])  # observability rows of the output
    N = null_space(Ob)
    eig = np.linalg.eigvals(N.T @ A_cl @ N) if N.shape[1] else np.array([])
    as_list = lambda zs: [
        {"re": float(z.real), "im": float(z.imag)}
        for z in sorted(zs, key=lambda z: (round(z.real, 12), round(z.imag, 12)))
    ]
    return {
        "relative_degree": r,
        "markov": markov,
        "eigenvalues": as_list(eig),
        "closed_loop_poles": as_list(np.linalg.eigvals(A_cl)),
        "method": "A_cl = A - b c A^r / (c A^(r-1) b) restricted to ker [c; ..; c A^(r-1)]",
    }


def _lemma1(fields, e, components, th2) -> dict:
    """Largest principal-angle sine between span{b, .., A^(j-2) b} and span{b, .., Abar^(j-2) b}, j = 2, 3, 4.

    Two trim functions with u_c(x_e) = u_e: the trim formula u_c = -e sin(th1 + th2), and the same plus
    3 th1dot - 2 th2dot (zero on the manifold, but du_c/dx b != 0, so Abar b != A b already).
    Samples where W is nearly singular (sigma_min/sigma_max < 1e-6) are left out: the spans are ill-posed there.
    """
    from scipy.linalg import subspace_angles

    trims = {
        "-e sin(th1 + th2)": lambda a1, a2: np.array([-e * math.cos(a1 + a2), -e * math.cos(a1 + a2), 0, 0]),
        "-e sin(th1 + th2) + 3 th1dot - 2 th2dot": lambda a1, a2: np.array(
            [-e * math.cos(a1 + a2), -e * math.cos(a1 + a2), 3.0, -2.0]
        ),
    }
    worst = {f"j={j}": 0.0 for j in (2, 3, 4)}
    differ = {f"j={j}": 0.0 for j in (2, 3, 4)}
    used = 0
    for th1, trim, _ in components:
        for a1, a2, u in zip(th1, th2, trim, strict=False):
            A, b = fields.linearization(np.array([a1, a2, 0.0, 0.0]), u)
            W = np.column_stack([np.linalg.matrix_power(A, k) @ b for k in range(4)])
            s = np.linalg.svd(W, compute_uv=False)
            if s[-1] / s[0] < 1e-6:
                continue
            used += 1
            for grad in trims.values():
                Abar = A + np.outer(b, grad(a1, a2))
                Wbar = np.column_stack([np.linalg.matrix_power(Abar, k) @ b for k in range(4)])
                for j in (2, 3, 4):
                    k = j - 1
                    ang = subspace_angles(W[:, :k], Wbar[:, :k])
                    worst[f"j={j}"] = max(worst[f"j={j}"], float(np.sin(np.max(ang))))
                    differ[f"j={j}"] = max(
                        differ[f"j={j}"],
                        float(np.linalg.norm(Wbar[:, k - 1] - W[:, k - 1]) / np.linalg.norm(W[:, k - 1])),
                    )
    return {
        "trim_functions": list(trims),
        "max_sin_principal_angle": worst,
        "max_rel_difference_last_column": differ,
        "samples_used": used,
        "tol": LEMMA1_TOL,
        "method": "scipy.linalg.subspace_angles of the first j - 1 columns of W and Wbar, both components",
    }


def _listing_parameters(params: Params) -> dict | None:
    column = table1_column(params)
    if column is None:
        return None
    listing = LISTING_OF_COLUMN[column]
    return {
        "table1_column": column,
        "listing_function": listing,
        "table1": dict(TABLE1_COLUMNS[column]),
        "listing": dict(LISTING_SUBSTITUTIONS[listing]),
    }


def judge(params: Params, options, data: dict) -> list[Claim]:
    """Every claim of the stage, judged from the artifact's data alone (no computation beyond comparisons).

    Parameters
    ----------
    params : Params
        The physical parameters (unused: the data holds everything judged).
    options : ControllabilityOptions
        This stage's options (unused).
    data : dict
        The artifact's data, as :func:`compute_controllability` stores it.

    Returns
    -------
    list of Claim
        In the memo's order: Section 3.1 at the upright point, the transfer functions and zero
        dynamics (Section 3.2), Fig. 6, the equilibrium set E (Section 4.2, Lemma 1), the listing.
    """
    return (
        _claims_upright(data)
        + _claims_transfer_function(data)
        + _zero_dynamics_claims(data)
        + _claims_printed_transfer_function(data)
        + _claims_fig6(data)
        + _manifold_claims(data)
        + _listing_claims(data)
    )


def _claims_upright(data: dict) -> list[Claim]:
    """Section 3.1: the printed A and b, controllability at the upright point, and eq. (5) with g = 0."""
    pr = data["printed_A_b"]
    A = data["A"]
    g0 = data["gravity_free"]
    return [
        Claim(
            id="controllability.A_upright",
            memo=[
                ["0", "0", "1", "0"],
                ["0", "0", "0", "1"],
                ["g/l1", "-g m2/(l1 m1)", "0", "0"],
                ["-g/l1", "g (l1 m1 + l1 m2 + l2 m2)/(l1 l2 m1)", "0", "0"],
            ],
            computed={
                "symbolic": data["A_symbolic"],
                "numeric": A,
                "max_abs_diff_numeric": pr["A_max_abs_diff"],
                "A_with_printed_eq3": data["A_with_printed_eq3"],
            },
            agrees=bool(pr["A_symbolic_equals_printed"] and pr["A_max_abs_diff"] < 1e-12),
            note=(
                "Reproduced exactly, symbolically in l1, l2, m1, m2, g and numerically for this set, with G derived "
                "from V = d cos th1 + e cos(th1 + th2) (G2 = -e sin(th1 + th2)). The printed eq. (3) (G2 = +e sin) "
                "would give a different lower block, -M(0)^{-1} dG/dtheta = "
                + str([[round(v, 6) for v in row[:2]] for row in data["A_with_printed_eq3"][2:]])
                + ", which the printed A contradicts: eq. (3) is the typo, A is right."
            ),
            where="Section 3.1, A at theta = 0",
            tolerance={"symbolic": SYMBOLIC_NOTE, "numeric": 1e-12},
            kind="memo",
            basis=("printed_A_b.A_symbolic_equals_printed", "printed_A_b.A_max_abs_diff"),
        ),
        Claim(
            id="controllability.b_upright",
            memo=["0", "0", "-(l1 + l2)/(l1^2 l2 m1)", "(l1^2 m1 + (l1 + l2)^2 m2)/(l1^2 l2^2 m1 m2)"],
            computed={
                "symbolic": data["b_symbolic"],
                "numeric": data["b"],
                "max_abs_diff_numeric": pr["b_max_abs_diff"],
            },
            agrees=bool(pr["b_symbolic_equals_printed"] and pr["b_max_abs_diff"] < 1e-12),
            note="b = g(0) = (0, M(0)^{-1} (0, 1)); reproduced exactly.",
            where="Section 3.1, b at theta = 0",
            tolerance={"symbolic": SYMBOLIC_NOTE, "numeric": 1e-12},
            kind="memo",
            basis=("printed_A_b.b_symbolic_equals_printed", "printed_A_b.b_max_abs_diff"),
        ),
        Claim(
            id="controllability.controllable_upright",
            memo="the linearization is completely controllable at theta1 = theta2 = 0 (straight up)",
            computed={
                "ctrb_det": data["ctrb_det"],
                "ctrb_det_exact": data["ctrb_det_exact"],
                "ctrb_det_symbolic": data["ctrb_det_symbolic"],
            },
            agrees=bool(abs(data["ctrb_det"]) > 0),
            note="det [b, Ab, A^2 b, A^3 b] at the upright point, exact rational.",
            where="Section 3.1, eq. (5)",
            kind="memo",
            basis=("ctrb_det",),
        ),
        Claim(
            id="controllability.gravity_needed",
            memo="equation (5) is not satisfied if g = 0 (Ab is zero)",
            computed=g0,
            agrees=bool(g0["rank"] < 4 and g0["Ab_is_zero"]),
            note=(
                "With g = 0 the controllability determinant is indeed 0 (rank 2), but Ab is not zero: A = [[0, I], "
                "[K, 0]] with K proportional to g, so Ab = (b3, b4, 0, 0) (the lower half of b moved up) and it is "
                "A^2 b = (0, 0, K (b3, b4)) and A^3 b that vanish. The conclusion (gravity is needed) stands; the "
                "parenthesis should read 'A^2 b is zero'."
            ),
            where="Section 3.1, after Fig. 5",
            kind="memo",
            basis=("gravity_free.Ab_is_zero", "gravity_free.rank"),
        ),
    ]


def _claims_transfer_function(data: dict) -> list[Claim]:
    """Section 3.1-3.2: theta1/tau's right half plane zero, the open-loop poles, and both outputs' zeros."""
    tf = data["transfer_function"]
    rhp = [z for z in tf["zeros"] if z["re"] > 1e-9 and abs(z["im"]) < 1e-9]
    unstable_poles = [p for p in tf["poles"] if p["re"] > 1e-9]
    tf2 = data["transfer_function_theta2"]
    rhp2 = [z for z in tf2["zeros"] if z["re"] > 1e-9 and abs(z["im"]) < 1e-9]
    return [
        Claim(
            id="controllability.rhp_zero",
            memo="inertial coupling shows as a right half plane zero of theta1/tau",
            computed={"zeros": tf["zeros"]},
            agrees=bool(rhp),
            note="A real zero in the right half plane: theta1/tau is non-minimum phase.",
            where="Section 3.1, before the transfer function",
            tolerance=1e-9,
            kind="memo",
            basis=("transfer_function.zeros",),
        ),
        Claim(
            id="controllability.open_loop_unstable",
            memo="solving for the poles of this transfer function verifies that the acrobot is open loop unstable",
            computed={"poles": tf["poles"]},
            agrees=bool(unstable_poles),
            note="At least one pole with positive real part (the poles come in pairs +-p: det(sI - A) is even in s).",
            where="Section 3.1, after the transfer function",
            tolerance=1e-9,
            kind="memo",
            basis=("transfer_function.poles",),
        ),
        Claim(
            id="controllability.obvious_outputs_unstable_zero_dynamics",
            memo="both of the obvious output functions (theta1 and theta2) have unstable zero dynamics",
            computed={"theta1/tau zeros": tf["zeros"], "theta2/tau zeros": tf2["zeros"]},
            agrees=bool(rhp and rhp2),
            note=(
                "Checked on the linearization at the upright point: the zero dynamics of (A, b, c) have the "
                "transfer-function zeros as eigenvalues (A, b controllable), and both theta1/tau and theta2/tau have a "
                "real zero in the right half plane. The nonlinear statement is not tested beyond this."
            ),
            where="Section 3.2, input/output linearization paragraph",
            tolerance=1e-9,
            kind="memo",
            basis=("transfer_function.zeros", "transfer_function_theta2.zeros"),
        ),
    ]


def _claims_printed_transfer_function(data: dict) -> list[Claim]:
    """The printed theta1/tau (for Table 1's balanced values only: otherwise no claim)."""
    if "transfer_function_memo" not in data:
        return []
    tf = data["transfer_function"]
    memo_num, memo_den = data["transfer_function_memo"]["num"], data["transfer_function_memo"]["den"]
    own_num = tf["num"][-len(memo_num) :]
    same_den = len(memo_den) == len(tf["den"]) and all(
        abs(a - b) <= 1e-12 for a, b in zip(memo_den, tf["den"], strict=False)
    )
    same_num = all(abs(a - b) <= 1e-12 for a, b in zip(memo_num, own_num, strict=False))
    flipped = all(abs(a + b) <= 1e-12 for a, b in zip(memo_num, own_num, strict=False))
    return [
        Claim(
            id="controllability.transfer_function",
            memo={
                "string": "3 (s + 2 sqrt(5/3)) (s - 2 sqrt(5/3)) / (4 (s^4 - 60 s^2 + 400))",
                "num": memo_num,
                "den": memo_den,
            },
            computed={"num": tf["num"], "den": tf["den"], "string": tf["string"], "gain": tf["gain"]},
            agrees=bool(same_den and same_num),
            note=(
                "The poles and zeros agree (zeros +-2 sqrt(5/3) = +-2.582, den s^4 - 60 s^2 + 400) but the printed "
                "sign is wrong"
                if (same_den and flipped)
                else "Compare num and den."
            )
            + (
                ": theta1/tau = -3 (s^2 - 20/3) / (4 (s^4 - 60 s^2 + 400)). Its high-frequency gain is "
                "b3 = (M^{-1})_12 = -(b + c)/det M(0) = -3/4 < 0: a positive hip torque first accelerates link 1 "
                "the other way, the very inertial coupling the memo describes in the sentence before. The printed A "
                "and b (which the memo and this stage agree on) give the minus sign; DC gain "
                "-3 (-20/3)/(4 * 400) = +1/80."
                if (same_den and flipped)
                else ""
            ),
            where="Section 3.1, transfer function (balanced values)",
            tolerance=1e-12,
            affects="sign of the theta1 response; report's transfer-function table",
            kind="memo",
            basis=("transfer_function.num", "transfer_function.den"),
        ),
    ]


def _claims_fig6(data: dict) -> list[Claim]:
    """Fig. 6: linearize.m's curve against the defined one, and where det W vanishes on the inverted manifold."""
    zeros = data["det_zeros_theta2"]
    # "Controllable except at theta2 = +-pi": no zero elsewhere, and det vanishes at both ends.
    at_pi = all(abs(abs(z) - math.pi) < 1e-6 for z in zeros) and all(
        v < DET_ZERO_REL for v in data["det_at_theta2_pm_pi_rel"]
    )
    ml = data["manifold_listing"]
    rel_diff = ml["rel_diff_to_manifold"]
    th2 = data["manifold"]["theta2"]
    mid = min(range(len(th2)), key=lambda i: abs(th2[i] - math.pi / 2))
    return [
        Claim(
            id="controllability.fig6_method",
            memo="linearize.m: det of the controllability matrix of Jac[f[x], x] and g[x] at x1 -> -x2/2, x3 = x4 = 0, for both sets",
            computed={
                "max |det_listing - det| / max |det|": rel_diff,
                "det_at_theta2_pi_over_2": {
                    "listing": ml["det"][mid],
                    "this stage": data["manifold"]["det"][mid],
                    "theta2": th2[mid],
                },
                "g": ml["g"],
                "g_listing": ml["g_listing"],
            },
            agrees=bool(rel_diff < 1e-9),
            note=(
                "Section 3.1 defines A = d(f + g u)/dx at (x0, u0), which includes u0 dg/dx; linearize.m drops that term "
                "(Jac[f[x], x] only), and it substitutes the balanced manifold theta1 = -theta2/2 for both parameter "
                "sets, which for d != e are not equilibria. Fig. 6 therefore shows a different curve from the "
                "determinant along each set's own equilibrium manifold; manifold_listing reproduces the listing, "
                "manifold is the defined quantity. The curves agree at theta2 = 0 (u0 = 0 there). Both curves here use "
                f"Table 1's g = {ml['g']:g}; acrobot.m's substitution has g = {ml['g_listing']:g} "
                "(see controllability.listing_parameters)."
            ),
            where="Fig. 6; linearize.m",
            tolerance=1e-9,
            affects="Fig. 6",
            kind="memo",
            basis=("manifold_listing.rel_diff_to_manifold",),
        ),
        Claim(
            id="controllability.det_zeros_theta2",
            memo="the system is controllable except at points where theta2 = +-pi (Fig. 6, both parameter sets)",
            computed={
                "det_zeros_theta2": zeros,
                "det_at_theta2_pm_pi": [data["manifold"]["det"][0], data["manifold"]["det"][-1]],
                "listing_det_zeros_theta2": ml["det_zeros_theta2"],
            },
            agrees=bool(at_pi),
            note=(
                "On this set's own inverted manifold (theta1 = -beta(theta2), trim term kept) the determinant vanishes "
                "exactly at theta2 = +-pi, where the centre of mass sits on the bar (d = e)."
                if at_pi
                else "On this set's own inverted manifold (theta1 = -beta(theta2), trim term kept) the determinant does not "
                f"vanish anywhere on [-pi, pi] (zeros found: {zeros}); at theta2 = +-pi the centre of mass is still above "
                "the bar (d != e) and gravity still couples the links. The memo's zeros at +-pi come from linearize.m, "
                "which evaluates every set on the balanced manifold theta1 = -theta2/2 (and drops u0 dg/dx): that variant "
                "(manifold_listing) does vanish at +-pi, but for this set those points are not equilibria."
            )
            + " Zero test: sign change (Brent) or |det| < 1e-9 max |det| at a refined local minimum.",
            where="Section 3.1, Fig. 6; linearize.m",
            tolerance=DET_ZERO_REL,
            affects="Fig. 6 (right)",
            kind="memo",
            basis=("det_zeros_theta2", "det_at_theta2_pm_pi_rel"),
        ),
    ]


def _zero_dynamics_claims(data: dict) -> list[Claim]:
    zd1, zd2 = data["zero_dynamics"]["theta1"], data["zero_dynamics"]["theta2"]
    zeros1 = data["transfer_function"]["zeros"]
    zeros2 = data["transfer_function_theta2"]["zeros"]

    def matches(eigs, zeros):
        return len(eigs) == len(zeros) and all(
            min(abs(complex(z["re"], z["im"]) - complex(v["re"], v["im"])) for z in zeros) < ZD_TOL for v in eigs
        )

    unstable1 = [v for v in zd1["eigenvalues"] if v["re"] > 1e-9]
    unstable2 = [v for v in zd2["eigenvalues"] if v["re"] > 1e-9]
    cancels = matches(zd1["eigenvalues"], zeros1)
    fmt = lambda vs: ", ".join(f"{v['re']:.6g}" + (f"{v['im']:+.3g}j" if abs(v["im"]) > 1e-12 else "") for v in vs)
    return [
        Claim(
            id="controllability.theta1_io_feedback_cancels_rhp_zero",
            memo=(
                "with y = theta1, the input/output linearizing feedback cancels the right half plane zero with a pole "
                "at the same location and results in unstable zero dynamics"
            ),
            computed={
                "relative_degree": zd1["relative_degree"],
                "zero_dynamics_eigenvalues": zd1["eigenvalues"],
                "transfer_function_zeros": zeros1,
                "closed_loop_poles": zd1["closed_loop_poles"],
            },
            agrees=bool(cancels and unstable1),
            note=(
                "On the linearization at the upright point: c = (1, 0, 0, 0) has c b = 0, c A b = b3 != 0, so r = 2 "
                "and u = (v - c A^2 x)/(c A b) leaves y'' = v. The closed loop A_cl = A - b c A^2/(c A b) has two poles "
                "at 0 (the chain y'' = v) and, on ker [c; c A], the zero dynamics, with eigenvalues "
                f"{fmt(zd1['eigenvalues'])}: the zeros of theta1/tau ({fmt(zeros1)}) "
                + (
                    "exactly (to " + str(ZD_TOL) + "), i.e. the feedback puts poles on the zeros, one of them in the "
                    "right half plane."
                    if cancels
                    else "do not match."
                )
            ),
            where="Section 3.2, input/output linearization paragraph",
            tolerance=ZD_TOL,
            kind="memo",
            basis=("zero_dynamics.theta1.eigenvalues", "transfer_function.zeros"),
        ),
        Claim(
            id="controllability.theta2_zero_dynamics_unstable",
            memo="similar problems [unstable zero dynamics] occur when using theta2 as the output",
            computed={
                "relative_degree": zd2["relative_degree"],
                "zero_dynamics_eigenvalues": zd2["eigenvalues"],
                "theta2/tau zeros": zeros2,
                "theta2/tau": data["transfer_function_theta2"]["string"],
            },
            agrees=bool(unstable2),
            note=(
                "c = (0, 1, 0, 0): c A b = b4 != 0, r = 2; the zero dynamics (same construction) have eigenvalues "
                f"{fmt(zd2['eigenvalues'])}, the zeros of theta2/tau. With A = [[0, I], [K, 0]] and b = (0, bv) the "
                "numerator is e2^T adj(s^2 I - K) bv, a quadratic in s^2 (balanced: 5/4 s^2 - 10, zeros +-2 sqrt 2): "
                + (
                    "a real zero in the right half plane, so the theta2 output has unstable zero dynamics too."
                    if unstable2
                    else "no zero in the right half plane."
                )
            ),
            where="Section 3.2, input/output linearization paragraph",
            tolerance=1e-9,
            kind="memo",
            basis=("zero_dynamics.theta2.eigenvalues",),
        ),
    ]


def _manifold_claims(data: dict) -> list[Claim]:
    """Section 4.2-4.3: the components of E, Theorem 2 and Lemma 1."""
    return _claims_components(data) + _claims_theorem2_lemma1(data)


def _claims_components(data: dict) -> list[Claim]:
    """Section 4.2: the hanging component is controllable, and E has two components."""
    hang = data["hanging_manifold"]
    E = data["controllable_equilibria"]
    hz = hang["det_zeros_theta2"]
    hang_ok = all(abs(abs(z) - math.pi) < 1e-6 for z in hz)
    return [
        Claim(
            id="controllability.hanging_controllable",
            memo=(
                "(Section 4.2: E has an inverted and a non-inverted component) the linearization is controllable "
                "on the hanging equilibria, except where theta2 = +-pi"
            ),
            computed={"det_zeros_theta2": hz, "det_range": [min(hang["det"]), max(hang["det"])]},
            agrees=bool(hang_ok),
            note=(
                "det [b, Ab, A^2 b, A^3 b] along theta1 = pi - beta(theta2) with the trim (the same zero test as "
                f"det_zeros_theta2): zeros at {hz or 'none'}. "
                "Why it mirrors the inverted curve: at rest A = [[0, I], [L, 0]] with L = -M^{-1} dG/dtheta and "
                "b = (0, bv), so det W = -det[bv, L bv]^2; M depends on theta2 only and (theta1 + pi, theta2) flips "
                "the sign of G, hence L -> -L and det W is the same as on the inverted curve at the same theta2."
            ),
            where="Section 4.2",
            tolerance=DET_ZERO_REL,
            kind="memo",
            basis=("hanging_manifold.det_zeros_theta2",),
        ),
        Claim(
            id="controllability.E_two_components",
            memo="for the acrobot there are always two components [of E], consisting of the inverted and non-inverted "
            "equilibrium points",
            computed={
                "components": E["count"],
                "curves": E["curves"],
                "sizes": E["sizes"],
                "uncontrollable samples (theta2)": E["uncontrollable_theta2"],
                "theta2 = pi line: equilibria / controllable": [E["line_equilibria"], E["line_controllable"]],
            },
            agrees=bool(E["count"] == 2),
            note=(
                "E = the equilibria where det W != 0 (|det| > 1e-9 of its largest value on the set), counted on the "
                "samples of the inverted curve, the hanging curve and the equilibria of the line theta2 = pi "
                f"(union-find over neighbours along each curve and coincident points): {E['count']} component(s), "
                f"{E['curves']}. "
                + (
                    "For UCB (d != e) the line theta2 = pi holds no equilibria besides the curves' own points, and the "
                    "two closed curves (centre of mass above / below the bar) are controllable throughout: two "
                    "components, as the memo says."
                    if E["line_equilibria"] <= 2
                    else "For d = e the line theta2 = +-pi is made of equilibria (centre of mass on the bar), and it is "
                    f"controllable at {E['line_controllable']} of its {E['line_equilibria']} samples: at (theta1, pi) "
                    "dG/dtheta = e cos theta1 [[0, 1], [1, 1]] and M(pi) = [[a + b - 2c, b - c], [b - c, b]], so "
                    "det W = -det[bv, L bv]^2 vanishes only where cos theta1 = 0 (balanced values: det W = "
                    "-(25/16) cos^2 theta1), i.e. exactly at the two points (-+pi/2, +-pi) where the line crosses the "
                    "inverted and hanging curves. Those crossings are the uncontrollable points theta2 = +-pi of "
                    "Fig. 6; removing them cuts the connected equilibrium set into four controllable pieces: the "
                    "inverted arc, the hanging arc and two arcs of the line (|theta1| < pi/2 and |theta1 - pi| < pi/2). "
                    "'Always two components' holds for d != e, not for the balanced set."
                )
            ),
            where="Section 4.2, after Theorem 2",
            tolerance="component count (exact)",
            kind="memo",
            basis=("controllable_equilibria.count",),
        ),
    ]


def _claims_theorem2_lemma1(data: dict) -> list[Claim]:
    """Theorem 2 (DF has full rank on E) and Lemma 1 (the trim feedback leaves the spans unchanged)."""
    df = data["DF_rank"]
    lem = data["lemma1"]
    lemma_ok = all(v < lem["tol"] for v in lem["max_sin_principal_angle"].values())
    return [
        Claim(
            id="controllability.theorem2_DF_full_rank",
            memo="Theorem 2: at any controllable equilibrium point DF(x0, u0) = (A0, b0) is full rank, so E is a "
            "manifold of dimension 1",
            computed={
                "min sigma_min/sigma_max on E": df["min_ratio_on_E"],
                "min off E (uncontrollable points)": df["min_ratio_off_E"],
            },
            agrees=bool(df["min_ratio_on_E"] is not None and df["min_ratio_on_E"] > df["rank_tol"]),
            note=(
                "Singular values of the 4 x 5 matrix [A, b] at every sample of both components. Derivation: at rest "
                "the top rows are [0, I, 0] and the bottom rows [-M^{-1} dG/dtheta, 0, M^{-1} e2] (the trim terms "
                "cancel because e2 u0 - G = 0), so rank DF = 3 + rank grad G1, with G1 = -d sin th1 - e sin(th1 + th2); "
                "grad G1 = 0 needs cos th1 = cos(th1 + th2) = 0, which together with G1 = 0 forces d = e: only the "
                "balanced set loses rank, at (theta1, theta2) = (-+pi/2, +-pi), where the curves cross the line of "
                "equilibria (not in E)."
            ),
            where="Section 4.2, Theorem 2 and its proof",
            tolerance=df["rank_tol"],
            kind="memo",
            basis=("DF_rank.min_ratio_on_E",),
        ),
        Claim(
            id="controllability.lemma1_equal_spans",
            memo="Lemma 1: span{b, .., A^(j-2) b} = span{b, .., Abar^(j-2) b}, j = 2, 3, ..., for Abar = A + b du_c/dx",
            computed={
                "max sin(principal angle)": lem["max_sin_principal_angle"],
                "max relative difference of the last column": lem["max_rel_difference_last_column"],
                "samples": lem["samples_used"],
                "trim functions": lem["trim_functions"],
            },
            agrees=bool(lemma_ok),
            note=(
                "Both components, two trim functions with u_c(x_e) = u_e (the trim formula, and the same plus "
                "3 th1dot - 2 th2dot so that du_c/dx b != 0). The columns themselves differ (relative differences "
                + ", ".join(f"{k}: {v:.3g}" for k, v in lem["max_rel_difference_last_column"].items())
                + ") but the spans agree to round-off (largest principal-angle sine "
                + f"{max(lem['max_sin_principal_angle'].values()):.2g} < {lem['tol']}), as the induction of the "
                "proof says: Abar^k b = A Abar^(k-1) b + b (du_c/dx Abar^(k-1) b)."
            ),
            where="Section 4.3, Lemma 1",
            tolerance=lem["tol"],
            kind="memo",
            basis=tuple(f"lemma1.max_sin_principal_angle.j={j}" for j in (2, 3, 4)),
        ),
    ]


def _listing_claims(data: dict) -> list[Claim]:
    lp = data["listing_parameters"]
    gs = data["gravity_scaling"]
    out = []
    if lp is not None:
        differs = {
            k: [lp["table1"][k], lp["listing"][k]]
            for k in lp["table1"]
            if not math.isclose(lp["table1"][k], lp["listing"][k], rel_tol=1e-12)
        }
        note = (
            f"acrobot.m's {lp['listing_function']} substitutes "
            + ", ".join(f"{k} -> {v:g}" for k, v in lp["listing"].items())
            + f"; Table 1 ({lp['table1_column']}) has "
            + ", ".join(f"{k} = {v:g}" for k, v in lp["table1"].items())
            + "."
        )
        if "g" in differs:
            note += (
                f" gr -> 98/100 is Table 1's 9.8 divided by 10. At rest A = [[0, I], [L, 0]] with L = "
                "-M^{-1} dG/dtheta proportional to g (G and the trim are both proportional to g; M and b are not), "
                "and det W = -det[bv, L bv]^2, so det W scales as g^2: a Fig. 6 computed with the listing's value "
                f"is (9.8/0.98)^2 = 100 times smaller (checked: log10 of the ratio over {gs['samples']} samples is "
                f"{gs['exponent_min']:.12g} to {gs['exponent_max']:.12g} for g/10). The shape, and the zeros, are "
                "the same; only the scale of the right plot of Fig. 6 depends on it."
            )
        out.append(
            Claim(
                id="controllability.listing_parameters",
                memo=f"acrobot.m's {lp['listing_function']} uses Table 1's {lp['table1_column'].lower()}s",
                computed={"table1": lp["table1"], "listing": lp["listing"], "differences [table, listing]": differs},
                agrees=not differs,
                note=note,
                where="Table 1; acrobot.m, balance[] and real[]",
                tolerance="relative 1e-12",
                affects="the scale of Fig. 6 (right), if computed with the listing" if differs else "",
                kind="memo",
                basis=tuple(f"listing_parameters.listing.{k}" for k in lp["listing"]),
            )
        )
    out.append(
        Claim(
            id="controllability.det_scales_as_g_squared",
            memo="(check) det W is proportional to g^2 on the equilibrium manifold (derived: det W = -det[bv, L bv]^2, L ~ g)",
            computed={
                "log10(det(g)/det(g/10)) range": [gs["exponent_min"], gs["exponent_max"]],
                "samples": gs["samples"],
            },
            agrees=bool(abs(gs["exponent_min"] - 2) < 1e-9 and abs(gs["exponent_max"] - 2) < 1e-9),
            note="The same two curves (own manifold with its trim, and linearize.m's) recomputed with g/10: the ratio is "
            "100 at every sample, the exponent 2 of the derivation.",
            where="Fig. 6; acrobot.m real[]",
            tolerance=1e-9,
            kind="check",
            basis=("gravity_scaling.exponent_min", "gravity_scaling.exponent_max"),
        )
    )
    return out


def summarize(artifact) -> str:
    """Readable summary for stdout.

    Parameters
    ----------
    artifact : Linearization
        This stage's artifact.

    Returns
    -------
    str
        A, b, det W and theta1/tau at the upright point, the range and zeros of det W on the
        inverted manifold, and the claims' tally (several lines, no final newline).
    """
    from acrobotctl.summary import claims_summary

    tf = artifact.transfer_function
    fmt_row = lambda row: "[" + ", ".join(f"{v:10.6g}" for v in row) + "]"
    lines = [
        f"controllability ({artifact.meta['params_name']}): linearization at theta = 0, thetadot = 0, u0 = 0",
        "  A =",
    ]
    lines += ["    " + fmt_row(r) for r in artifact.A]
    lines.append("  b = " + fmt_row(artifact.b))
    lines.append(f"  det [b, Ab, A^2b, A^3b] = {artifact.ctrb_det:.10g}  ({artifact.ctrb_det_exact})")
    lines.append(f"  theta1/tau = {tf['string']}")
    zs = ", ".join(f"{z['re']:.6g}{z['im']:+.3g}j" if abs(z["im"]) > 1e-12 else f"{z['re']:.6g}" for z in tf["zeros"])
    ps = ", ".join(f"{p['re']:.6g}{p['im']:+.3g}j" if abs(p["im"]) > 1e-12 else f"{p['re']:.6g}" for p in tf["poles"])
    lines.append(f"    zeros: {zs}; poles: {ps}; gain {tf['gain']:.6g}")
    dets = np.asarray(artifact.manifold["det"], dtype=float)
    lines.append(
        f"  inverted manifold: det in [{dets.min():.6g}, {dets.max():.6g}], zeros at theta2 = "
        + (", ".join(f"{z:.6f}" for z in artifact.det_zeros_theta2) or "none")
    )
    lines.append(claims_summary(artifact.claims))
    return "\n".join(lines)
