r"""Stage 'exact-check': the involutivity test for exact (input/state) linearization (Section 3.2,
eq. (8), exact.m), generic over a single-input ControlAffineSystem x' = f(x) + g(x) u.

Theorem 1 of the memo: the system is input/state linearizable on an open set U iff
(i) g, ad_f g, ..., ad_f^{n-1} g span R^n on U and (ii) Delta = span{g, ..., ad_f^{n-2} g} is
involutive on U. For n = 4, (ii) means that each bracket of eq. (8),
[g, ad_f g], [g, ad_f^2 g], [ad_f g, ad_f^2 g], lies in Delta, i.e. that

    d(B) = det [g, ad_f g, ad_f^2 g, B]

vanishes for each of them. We name them as exact.m does: d1 for B = [g, ad_f g], d2 for
B = [ad_f g, ad_f^2 g], d3 for B = [g, ad_f^2 g] (exact.m computes them in that order).

Route (why not simplify): exact.m factors and simplifies at every step, which takes minutes in
sympy. Here the brackets are built symbolically *without* simplification (the parameters are
exact rationals, so the expressions are exact), lambdified with common-subexpression
elimination for mpmath, and evaluated at each point with ``dps`` significant digits (default
50), then again with ``dps + 30`` digits. A determinant that is zero in exact arithmetic
shows up as a relative value of order 10^-dps that shrinks with the precision; a nonzero one
stays put. The relative value is d / (|c1| |c2| |c3| |B|) (Hadamard's bound), so it lies in
[-1, 1] whatever the units.

Bracket convention: [a, b] = (db/dx) a - (da/dx) b, ad_f g = [f, g] (acrobotctl.model.system).
The determinants do not depend on the sign convention up to an overall sign per column.

At an equilibrium the ad-chain is compared with the linearization (``ad_chain_at_equilibria``):
with the trim in the drift (f(x0) = 0) ad^j g(x0) = (-A)^j b exactly; for the untrimmed f only
j <= 1, but the spans (and the determinant) still agree because [g, ad_f g] is parallel to g.
"""

from __future__ import annotations

import math

import numpy as np

from acrobotctl.artifacts import Claim, StageResult, stored_form
from acrobotctl.config import Params

# The generic test (any single-input system) lives in the model, so that system files use it too; the
# stage keeps the acrobot's claims. bracket_fields and involutivity_of are re-exported for callers.
from acrobotctl.model.involution import (  # noqa: F401
    BRACKET_CONVENTION,
    EXTRA_DPS,
    _name,
    bracket_fields,
    involutivity_of,
)

STAGE_VERSION = 2  # 2: judge(), kind and basis on every claim, new diagnostics and claims

# Equilibria where the ad-chain is compared with the linearization: theta2 on both components.
MANIFOLD_THETA2 = (-2.5, -1.2, 0.0, 0.6, 2.2)
AD_TOL = 1e-9  # relative difference of two float64 evaluations of the same vector (round-off ~1e-15)


def check_involutivity(params: Params, *, options: dict, inputs: dict | None = None) -> StageResult:
    """Evaluate d1, d2, d3 (and the rank condition) at the points, in high precision; the ad-chain at equilibria.

    Parameters
    ----------
    params : Params
        The physical parameters (exact rationals in the model).
    options : ExactCheckOptions
        ``points`` (the states tested), ``dps`` (working digits) and ``max_expr_chars`` (longer
        bracket expressions are recorded by length only).
    inputs : dict, optional
        Unused (the stage has no upstream).

    Returns
    -------
    StageResult
        ``data``: :func:`involutivity_of` of the acrobot, plus ``ad_chain_at_equilibria``
        (:func:`ad_chain_at_equilibria`); ``claims``: :func:`judge` of that data.
    """
    from acrobotctl.model.linearization import system_for

    system = system_for(params)
    data = involutivity_of(system, points=options.points, dps=options.dps, max_expr_chars=options.max_expr_chars)
    data["ad_chain_at_equilibria"] = ad_chain_at_equilibria(params, system)
    data = stored_form(data)
    return StageResult(data=data, claims=judge(params, options, data))


compute = check_involutivity


def ad_chain_at_equilibria(params: Params, system) -> dict:
    r"""ad^j g at equilibria x0 (both components) against (-A)^j b, for three drifts.

    * untrimmed: f of eq. (6); f(x0) = -g(x0) u0 != 0 wherever u0 != 0;
    * frozen trim: f + g u0 (u0 the constant trim of x0), so that f(x0) = 0 and D(f + g u0) = A;
    * trim function: fbar = f + g u_c(x) with u_c = -e sin(theta1 + theta2) (= u_e on the set), Abar = A + b du_c/dx.

    With f(x0) = 0, ad_f^j g(x0) = [f, ad^(j-1)](x0) = -Df(x0) ad^(j-1)(x0), hence (-Df(x0))^j b. For the
    untrimmed f, ad_f g(x0) = Dg f(x0) - Df g = -u0 Dg g - Df g = -A b still (the trim term of A is
    exactly Dg f(x0)), but ad_f^2 g(x0) = -u0 D(ad_f g) g - Df ad_f g = A^2 b - u0 [g, ad_f g](x0).
    Evaluated in float64 (numpy lambdify of the unsimplified brackets).

    Parameters
    ----------
    params : Params
        The physical parameters (e and beta place the equilibria and their trim).
    system : ControlAffineSystem
        The acrobot, x = (theta1, theta2, theta1dot, theta2dot).

    Returns
    -------
    dict
        ``points``: per equilibrium (``MANIFOLD_THETA2`` on the inverted and hanging components),
        the relative differences per column j for the three drifts, the untrimmed chain's
        determinant and span differences, the off-g part of [g, ad_f g] and the residual of the
        j = 2 formula; their maxima over the points (``max_rel_diff``, ``*_max``); ``tol``,
        ``trim_function`` and ``method``.
    """
    from acrobotctl.model.acrobot import beta_function, memo_coefficients
    from acrobotctl.model.linearization import numeric_fields

    fn_U, fn_bar = _ad_chain_functions(params, system)
    fields = numeric_fields(system)
    beta = beta_function(params)
    e = float(memo_coefficients(params)["e"])
    points = []
    for component in ("inverted", "hanging"):
        for t2 in MANIFOLD_THETA2:
            t1 = -float(beta(t2)) + (math.pi if component == "hanging" else 0.0)
            points.append(_ad_chain_point(component, t1, t2, e, fields, fn_U, fn_bar, system.n))
    worst = lambda key: [max(p[key][j] for p in points) for j in range(len(points[0][key]))]
    return {
        "points": points,
        "max_rel_diff": {
            "untrimmed": worst("untrimmed_rel_diff"),
            "frozen_trim": worst("frozen_trim_rel_diff"),
            "trim_function": worst("trim_function_rel_diff"),
        },
        "untrimmed_det_rel_diff_max": max(p["untrimmed_det_rel_diff"] for p in points),
        "untrimmed_span_sin_max": worst("untrimmed_span_sin"),
        "g_adfg_off_g_rel_max": max(p["g_adfg_off_g_rel"] for p in points),
        "j2_formula_rel_residual_max": max(p["j2_formula_rel_residual"] for p in points),
        "tol": AD_TOL,
        "trim_function": "u_c(x) = -e sin(theta1 + theta2)",
        "method": "numpy lambdify of unsimplified ad-chains of f + g U (U = 0: untrimmed; U = u0: frozen trim) and "
        "of f + g u_c(x); A = Df + u0 Dg, Abar = A + b du_c/dx; relative 2-norm differences per column j",
    }


def _ad_chain_functions(params: Params, system):
    """numpy functions of the ad-chains: of f + g U (with [g, ad_f g] appended), args (x, U); of f + g u_c, args x."""
    import sympy as sp

    from acrobotctl.model.acrobot import memo_coefficients
    from acrobotctl.model.system import lie_bracket

    x, xs = system.x, list(system.states)
    e = memo_coefficients(params)["e"]
    U = sp.Symbol("U_trim")
    u_c = -e * sp.sin(xs[0] + xs[1])

    def chain(f):
        out = [system.g]
        for _ in range(system.n - 1):
            out.append(lie_bracket(f, out[-1], x))
        return out

    chain_U = chain(system.f + system.g * U)
    fn_U = sp.lambdify(xs + [U], sp.Matrix.hstack(*chain_U, lie_bracket(system.g, chain_U[1], x)), "numpy", cse=True)
    fn_bar = sp.lambdify(xs, sp.Matrix.hstack(*chain(system.f + system.g * u_c)), "numpy", cse=True)
    return fn_U, fn_bar


def _ad_chain_point(component: str, t1: float, t2: float, e: float, fields, fn_U, fn_bar, n: int) -> dict:
    """The three ad-chains at the equilibrium (t1, t2, 0, 0) against (-A)^j b and (-Abar)^j b."""
    from scipy.linalg import subspace_angles

    def rel(a, b):
        return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))

    x0 = np.array([t1, t2, 0.0, 0.0])
    u0 = -e * math.sin(t1 + t2)
    A, b = fields.linearization(x0, u0)
    Abar = A + np.outer(b, [-e * math.cos(t1 + t2), -e * math.cos(t1 + t2), 0.0, 0.0])
    pw = lambda M, j, b=b: np.linalg.matrix_power(-M, j) @ b
    cols0 = np.asarray(fn_U(*x0, 0.0), dtype=float)
    untrimmed, g_adfg = cols0[:, :n], cols0[:, n]
    frozen = np.asarray(fn_U(*x0, u0), dtype=float)[:, :n]
    bar = np.asarray(fn_bar(*x0), dtype=float)
    W = np.column_stack([pw(A, j) for j in range(n)])
    # [g, ad_f g] against g (parallel?) and the j = 2 formula of the docstring.
    coef = float(g_adfg @ b / (b @ b))
    return {
        "component": component,
        "x": x0,
        "u0": u0,
        "untrimmed_rel_diff": [rel(untrimmed[:, j], pw(A, j)) for j in range(n)],
        "frozen_trim_rel_diff": [rel(frozen[:, j], pw(A, j)) for j in range(n)],
        "trim_function_rel_diff": [rel(bar[:, j], pw(Abar, j)) for j in range(n)],
        "untrimmed_det_rel_diff": abs(np.linalg.det(untrimmed) - np.linalg.det(W)) / abs(np.linalg.det(W)),
        "untrimmed_span_sin": [float(np.sin(np.max(subspace_angles(untrimmed[:, :k], W[:, :k])))) for k in range(1, n)],
        "g_adfg_off_g_rel": rel(g_adfg, coef * b) if np.linalg.norm(g_adfg) > 0 else 0.0,
        "j2_formula_rel_residual": rel(untrimmed[:, 2], pw(A, 2) - u0 * g_adfg),
    }


def _is_zero(point: dict, lab: str, zero_tol: float) -> bool:
    return abs(point[f"{lab}_rel"]) < zero_tol and abs(point[f"{lab}_rel_high_precision"]) < zero_tol


def judge(params: Params, options, data: dict) -> list[Claim]:
    """Every claim of the stage, judged from the artifact's data alone (no computation beyond comparisons).

    Parameters
    ----------
    params : Params
        The physical parameters (unused).
    options : ExactCheckOptions
        This stage's options (unused: ``dps`` is read from the data).
    data : dict
        The artifact's data, as :func:`check_involutivity` stores it.

    Returns
    -------
    list of Claim
        The determinants of eq. (8) and linearizability (Section 3.2), then the ad-chain at
        equilibria (Sections 3.2, 4.3).
    """
    labels = sorted(data["determinants"])
    order = [tuple(data["pairs"][lab]) for lab in labels]
    return _claims(data, labels, order) + _ad_chain_claims(data)


def _claims(data: dict, labels, order) -> list[Claim]:
    zero_tol = 10.0 ** (-(data["dps"] - 10))
    pts = data["points"]
    nz = {lab: any(not _is_zero(p, lab, zero_tol) for p in pts) for lab in labels}
    rank_ok = all(abs(p["rank_det_rel"]) > zero_tol for p in pts)
    linearizable = bool(rank_ok and not any(nz.values()))
    pos = {p: lab for lab, p in zip(labels, order, strict=False)}
    second = pos.get((0, 2))  # [g, ad_f^2 g], the second expression of eq. (8)
    det_basis = lambda lab: tuple(
        f"points.{i}.{lab}{sfx}" for i in range(len(pts)) for sfx in ("_rel", "_rel_high_precision")
    )
    claims = []
    if second is not None:
        claims.append(
            Claim(
                id="exact-check.second_bracket_determinant",
                memo="the determinant obtained using Delta and the second expression in eq. (8), [g, ad_f^2 g], is nonzero",
                computed={lab: ("nonzero" if nz[lab] else "zero") for lab in labels},
                agrees=bool(nz[second]),
                note=(
                    ""
                    if nz[second]
                    else f"det [g, ad_f g, ad_f^2 g, [g, ad_f^2 g]] ({second}) vanishes at every point tested (to "
                    f"{data['dps']} digits, shrinking with precision): [g, ad_f^2 g] lies in Delta. The determinant that "
                    "is nonzero is "
                    + ", ".join(
                        f"{lab} with [{_name(i)}, {_name(j)}]"
                        for lab, (i, j) in zip(labels, order, strict=False)
                        if nz[lab]
                    )
                    + ". exact.m computes d2 with c5 = Lie[c2, c3] = [ad_f g, ad_f^2 g], so the text's 'second' matches "
                    "the listing's second determinant, not the second expression of eq. (8). The conclusion (not "
                    "input/state linearizable) is right."
                ),
                where="Section 3.2, after eq. (8); exact.m",
                tolerance=zero_tol,
                kind="memo",
                basis=det_basis(second),
            )
        )
    claims.append(
        Claim(
            id="exact-check.not_linearizable",
            memo="the acrobot is not input/state linearizable",
            computed={"linearizable": linearizable, "nonzero": nz, "rank_condition_holds": rank_ok},
            agrees=not linearizable,
            note=data["evidence"],
            where="Section 3.2, end of the involutivity paragraph and the summary",
            tolerance=zero_tol,
            kind="memo",
            basis=tuple(b for lab in labels for b in det_basis(lab)),
        )
    )
    first = pos.get((0, 1))
    if first is not None:
        claims.append(
            Claim(
                id="exact-check.first_bracket_in_delta",
                memo="(check; not printed) exact.m's d1 = det [g, ad_f g, ad_f^2 g, [g, ad_f g]] vanishes: [g, ad_f g] in Delta",
                computed={
                    first: "nonzero" if nz[first] else "zero",
                    "relative values": [p[f"{first}_rel"] for p in pts],
                },
                agrees=not nz[first],
                note=(
                    "[g, ad_f g] lies in Delta at every point tested (d1 = 0 to the working precision at both "
                    "precisions)."
                    if not nz[first]
                    else "[g, ad_f g] is not in Delta at some point tested."
                )
                + " The memo prints no value; exact.m computes it first.",
                where="exact.m",
                tolerance=zero_tol,
                kind="check",
                basis=det_basis(first),
            )
        )
    return claims


def _ad_chain_claims(data: dict) -> list[Claim]:
    """Section 4.3 and 3.2: the ad-chain at equilibria, with the trim in the drift and without it."""
    ad = data.get("ad_chain_at_equilibria")
    if not ad:
        return []
    return _claims_ad_chain_trimmed(ad) + _claims_ad_chain_untrimmed(ad)


def _ad_fmt(v) -> str:
    return "[" + ", ".join(f"{x:.2g}" for x in v) + "]"


def _claims_ad_chain_trimmed(ad: dict) -> list[Claim]:
    """Section 4.3: with fbar = f + g u_c (or f + g u0) the ad-chain is (-Abar)^j b (or (-A)^j b)."""
    tol = ad["tol"]
    mx = ad["max_rel_diff"]
    trimmed_ok = max(mx["trim_function"]) < tol and max(mx["frozen_trim"]) < tol
    fmt = _ad_fmt
    n_pts = len(ad["points"])
    return [
        Claim(
            id="exact-check.ad_chain_trimmed",
            memo="with the trimmed drift fbar = f + g u_c, ad_fbar^j g(x_e) = (-Abar)^j b at each equilibrium",
            computed={
                "max relative difference per j (trim function u_c)": mx["trim_function"],
                "same with the frozen trim f + g u0 against (-A)^j b": mx["frozen_trim"],
                "points": n_pts,
            },
            agrees=bool(trimmed_ok),
            note=(
                f"At {n_pts} equilibria (theta2 in {list(MANIFOLD_THETA2)}, inverted and hanging), j = 0..3: "
                f"fbar = f + g u_c with {ad['trim_function']} gives {fmt(mx['trim_function'])} against "
                f"(-Abar)^j b, Abar = A + b du_c/dx; the frozen trim f + g u0 gives {fmt(mx['frozen_trim'])} "
                "against (-A)^j b. Why: fbar(x_e) = 0, so ad_fbar^j g(x_e) = [fbar, ad^(j-1) g](x_e) = "
                "-Dfbar(x_e) ad^(j-1) g(x_e) and induction gives (-Abar)^j b."
            ),
            where="Section 4.3, before eq. (13)",
            tolerance=tol,
            kind="memo",
            basis=(
                "ad_chain_at_equilibria.max_rel_diff.trim_function",
                "ad_chain_at_equilibria.max_rel_diff.frozen_trim",
            ),
        ),
    ]


def _claims_ad_chain_untrimmed(ad: dict) -> list[Claim]:
    """Section 3.2: for the untrimmed f, condition (i) still agrees with the linearization; the j = 2 formula."""
    tol = ad["tol"]
    mx = ad["max_rel_diff"]
    rank_ok = ad["untrimmed_det_rel_diff_max"] < tol and max(ad["untrimmed_span_sin_max"]) < tol
    fmt = _ad_fmt
    return [
        Claim(
            id="exact-check.condition_i_agrees_with_linearization",
            memo="(Section 3.2, drift f of eq. (6)) the first condition of Theorem 1 is a controllability test and "
            "agrees with the linearization when evaluated at an equilibrium point",
            computed={
                "max |det[g, .., ad_f^3 g] - det W| / |det W|": ad["untrimmed_det_rel_diff_max"],
                "max sin(principal angle), spans of the first k columns, k = 1, 2, 3": ad["untrimmed_span_sin_max"],
                "columns: max relative |ad_f^j g - (-A)^j b|, j = 0..3": mx["untrimmed"],
            },
            agrees=bool(rank_ok),
            note=(
                "The rank test agrees: at every equilibrium tested det[g, ad_f g, ad_f^2 g, ad_f^3 g](x0) = det W to "
                f"{ad['untrimmed_det_rel_diff_max']:.2g} and the nested spans agree (sines "
                f"{fmt(ad['untrimmed_span_sin_max'])}). The columns themselves are not (-A)^j b: the identity "
                "ad_f^j g(x0) = (-A)^j b needs f(x0) = 0, i.e. the trim in the drift (Section 4.3 / 4.4). For the "
                "untrimmed f it holds for j <= 1 (Dg f(x0) = -u0 Dg g is exactly the trim term of A) and fails for "
                f"j >= 2 wherever u0 != 0 (relative differences {fmt(mx['untrimmed'])}): ad_f^2 g(x0) = A^2 b - u0 "
                "[g, ad_f g](x0) (checked: exact-check.untrimmed_ad_chain_formula). The spans survive because "
                f"[g, ad_f g] is parallel to g (relative off-g part {ad['g_adfg_off_g_rel_max']:.2g}), so the extra "
                "terms lie in the span of the earlier columns."
            ),
            where="Section 3.2, after Theorem 1",
            tolerance=tol,
            kind="memo",
            basis=(
                "ad_chain_at_equilibria.untrimmed_det_rel_diff_max",
                "ad_chain_at_equilibria.untrimmed_span_sin_max",
            ),
        ),
        Claim(
            id="exact-check.untrimmed_ad_chain_formula",
            memo="(check) for the untrimmed f at an equilibrium: ad_f^2 g(x0) = A^2 b - u0 [g, ad_f g](x0), and "
            "[g, ad_f g] is parallel to g",
            computed={
                "max relative residual of the j = 2 formula": ad["j2_formula_rel_residual_max"],
                "max relative off-g part of [g, ad_f g]": ad["g_adfg_off_g_rel_max"],
            },
            agrees=bool(ad["j2_formula_rel_residual_max"] < tol and ad["g_adfg_off_g_rel_max"] < tol),
            note="ad_f^2 g = D(ad_f g) f - Df ad_f g with f(x0) = -g u0 and ad_f g(x0) = -A b gives "
            "-u0 D(ad_f g) g + Df A b = A^2 b - u0 (D(ad_f g) g - Dg ad_f g) = A^2 b - u0 [g, ad_f g].",
            where="Section 3.2 / 4.3",
            tolerance=tol,
            kind="check",
            basis=("ad_chain_at_equilibria.j2_formula_rel_residual_max", "ad_chain_at_equilibria.g_adfg_off_g_rel_max"),
        ),
    ]


def summarize(artifact) -> str:
    """Readable summary for stdout.

    Parameters
    ----------
    artifact : InvolutivityCheck
        This stage's artifact.

    Returns
    -------
    str
        The bracket convention, what each determinant is, its value and verdict at every point,
        the conclusion, and the claims' tally (several lines, no final newline).
    """
    from acrobotctl.summary import claims_summary

    labels = sorted(artifact.determinants)
    lines = [
        f"exact-check ({artifact.meta['params_name']}): involutivity of Delta = span{{g, ad_f g, ad_f^2 g}}",
        f"  convention: {artifact.bracket_convention}",
    ]
    for lab in labels:
        lines.append(f"  {lab} = {artifact.determinants[lab]}")
    for p in artifact.points:
        vals = "  ".join(f"{lab} = {p[lab]:+.6e} ({p['verdict'][lab]})" for lab in labels)
        lines.append(f"  x = {tuple(p['x'])}: {vals}")
    lines.append(f"  input/state linearizable: {'yes' if artifact.linearizable else 'no'}")
    lines.append(claims_summary(artifact.claims))
    return "\n".join(lines)
