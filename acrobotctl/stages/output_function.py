r"""Stage ``output``: the artificial output function h of Section 4.3 (output.m).

In balancing coordinates the controllable inverted equilibria are x_e(x1) = (x1, 0, 0, 0).
Freezing the trim u_e(x1) (the memo's A(x1), not the trim-function-dependent
A-bar(x1); Lemma 1 shows they span the same subspaces), the linearization along the
manifold is

    A(x1) = d(f + g u)/dx at (x_e(x1), u_e(x1)),    b(x1) = g(x_e(x1)),

and c(x1) is the left null vector of W = [b, A b, ..., A^(n-2) b], eq. (14),
normalized so that c1 = 1 (Lemma 2). Then h(x) = x1 + c2(x1) x2 + ... + cn(x1) xn.

Two independent routes, compared in the claims:

* symbolic: for n = 4 the left null vector of the 4 x 3 matrix W is given by its
  signed 3 x 3 minors, c_i = (-1)^i det(W without row i) (a generalized cross
  product); the ratios c_i / c_1 are cancelled and simplified, keeping beta(x1)
  abstract (``output_expression``, used by the controllers) and with beta's closed
  form substituted (the ``h`` string);
* numeric: the null space of W from an SVD at each sample of x1.

For this mechanical system c3 = c4 = 0 identically (the velocity part of c must be
orthogonal to both b and A^2 b restricted to the velocities, which span R^2), so
h = x1 + c2(x1) x2; for the balanced parameters c2 = 6 + 4 cos x1, as the memo prints.

Eq. (14) prints the second column as A(x1) b0; the construction (eq. (13) with every column built
from b(x1), and output.m's ``W = Join[W, {Ae.Last[W]}]``) uses A(x1) b(x1). The literal reading
(b0 = b at the upright point) is computed too (``eq14_printed``): it changes c away from x1 = 0.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from acrobotctl.artifacts import Claim, StageResult, stored_form
from acrobotctl.config import Params
from acrobotctl.model import acrobot as ac
from acrobotctl.model.acrobot import physical_key as _key
from acrobotctl.model.memo import is_table1_balanced
from acrobotctl.model.output import coefficients as _coefficients
from acrobotctl.model.output import linearization_along_manifold as _linearization_along_manifold
from acrobotctl.model.output import output_closed_form, output_expression
from acrobotctl.model.system import controllability_matrix

STAGE_VERSION = 2  # 2: judge(), kind and basis on every claim, new diagnostics and claims
RANK_TOL = 1e-9  # sigma_min / sigma_max below this: W is rank deficient (uncontrollable point)
AGREE_TOL = 1e-9  # symbolic vs SVD coefficients


def _numeric_null_vectors(params: Params, x1_grid: np.ndarray):
    """c(x1) from an SVD of W at each sample; None where W is rank deficient.

    Also eq. (14) as printed: its second column is A(x1) b0; read literally (b0 = b at the upright
    point x1 = 0, as in linear.m's b0 = g at x = 0) the null vector of [b(x1), A(x1) b0, A(x1)^2 b(x1)].
    """
    system, A, b = _linearization_along_manifold(_key(params))
    A_num = sp.lambdify(ac.x1, ac.substitute_beta(A, params), "numpy")
    b_num = sp.lambdify(ac.x1, ac.substitute_beta(b, params), "numpy")
    b0 = np.array(b_num(0.0), dtype=float).reshape(-1)
    rows, c1_raw, rel_degree_ok, printed_rows, printed_markov = [], [], [], [], []
    for x1 in x1_grid:
        with np.errstate(all="ignore"):  # beta's closed form is 0/0 at x1 = +-pi when d = e
            Ak = np.array(A_num(x1), dtype=float)
            bk = np.array(b_num(x1), dtype=float).reshape(-1)
        W = controllability_matrix(Ak, bk)
        finite = bool(np.all(np.isfinite(W)))
        s = np.linalg.svd(W[:, :-1], compute_uv=False) if finite else None
        if not finite or s[-1] / s[0] < RANK_TOL or abs(np.linalg.det(W)) < 1e-12 * np.prod(np.linalg.norm(W, axis=0)):
            rows.append(None)
            c1_raw.append(None)
            rel_degree_ok.append(False)
            printed_rows.append(None)
            printed_markov.append(None)
            continue
        U, _, _ = np.linalg.svd(W[:, :-1])
        c = U[:, -1]
        c1_raw.append(float(c[0]))
        c = c / c[0]
        rows.append([float(v) for v in c])
        markov = [float(c @ np.linalg.matrix_power(Ak, i) @ bk) for i in range(4)]
        rel_degree_ok.append(
            max(abs(m) for m in markov[:3]) < 1e-9 * max(1.0, abs(markov[3])) and abs(markov[3]) > 1e-9
        )
        Wp = np.column_stack([bk, Ak @ b0, Ak @ Ak @ bk])
        Up, _, _ = np.linalg.svd(Wp)
        cp = Up[:, -1] / Up[0, -1]
        printed_rows.append([float(v) for v in cp])
        # c_printed A(x1) b(x1): zero iff the printed c still gives relative degree > 2 at x1.
        printed_markov.append(float(cp @ Ak @ bk) / max(abs(markov[3]), 1e-300))
    return rows, c1_raw, rel_degree_ok, printed_rows, printed_markov


def compute(params: Params, *, options: dict, inputs: dict) -> StageResult:
    """The output function h along the inverted equilibrium manifold (Section 4.3, eq. (14)).

    Parameters
    ----------
    params : Params
        The physical parameters.
    options : OutputOptions
        ``samples``: the number of x1 samples on [-pi, pi].
    inputs : dict
        Unused (h is derived from the model, not from an upstream artifact).

    Returns
    -------
    StageResult
        ``data``: h (closed form, LaTeX, and with beta abstract), its coefficients c2..c4, c(x1)
        from an SVD at every sample (None where W is singular) against the symbolic minors, c1 of
        the unit null vector, the relative-degree test per sample, c3 = c4 = 0, the printed
        eq. (14) read literally, and (balanced values) the printed h. ``claims``: :func:`judge`.
    """
    x1_grid = np.linspace(-np.pi, np.pi, options.samples)
    h_abstract = output_expression(params)
    h_closed = output_closed_form(params)
    coeffs_closed = [sp.simplify(ac.substitute_beta(c, params)) for c in _coefficients(_key(params))]
    closed_num = sp.lambdify(ac.x1, sp.Matrix([1, *coeffs_closed]), "numpy")

    c_rows, c1_raw, rel_ok, printed_rows, printed_markov = _numeric_null_vectors(params, x1_grid)
    worst = 0.0
    for x1, row in zip(x1_grid, c_rows, strict=False):
        if row is not None:
            with np.errstate(all="ignore"):
                worst = max(worst, float(np.max(np.abs(np.array(closed_num(x1), dtype=float).ravel() - row))))
    singular = [float(x) for x, r in zip(x1_grid, c_rows, strict=False) if r is None]
    printed_diff = [
        float(np.max(np.abs(np.array(p) - np.array(r)))) if r is not None else None
        for p, r in zip(printed_rows, c_rows, strict=False)
    ]
    ok = [i for i, v in enumerate(printed_diff) if v is not None]
    k_worst = max(ok, key=lambda i: printed_diff[i])
    data = {
        "x1": x1_grid,
        "c": c_rows,
        "singular_x1": singular,
        "h": sp.sstr(h_closed),
        "h_latex": sp.latex(h_closed),
        "h_abstract_beta": sp.sstr(h_abstract),
        "coefficients": {f"c{i + 2}": sp.sstr(c) for i, c in enumerate(coeffs_closed)},
        "method": "left null vector of W = [b, A b, A^2 b] along (x1, 0, 0, 0) with the trim frozen (A(x1) of "
        "Section 4.3): symbolic signed minors, cancelled and simplified; checked against an SVD null space",
        "coordinates": "balancing: x1 = theta2, x2 = theta1 + beta(theta2), x3 = x1', x4 = x2'",
        "symbolic_vs_svd_max_diff": worst,
        "controllable_samples": sum(r is not None for r in c_rows),
        "c1_unit_null_vector": c1_raw,
        "c1_min_abs": min(abs(v) for v in c1_raw if v is not None),
        "relative_degree_ok": rel_ok,
        "c3_is_zero": bool(coeffs_closed[1] == 0),
        "c4_is_zero": bool(coeffs_closed[2] == 0),
        "eq14_printed": {
            "c": printed_rows,
            "max_abs_diff_c": max(printed_diff[i] for i in ok),
            "at_x1": float(x1_grid[k_worst]),
            "c_at_worst": printed_rows[k_worst],
            "c_output_m_at_worst": c_rows[k_worst],
            "max_abs_cAb_rel": max(abs(printed_markov[i]) for i in ok),
            "method": "null vector of [b(x1), A(x1) b0, A(x1)^2 b(x1)] with b0 = b(0) (the upright point), c1 = 1; "
            "cAb_rel = c_printed A(x1) b(x1) / (c A^3 b)",
        },
    }
    if is_table1_balanced(params):  # the memo prints h for the balanced values
        memo_h = ac.x1 + (6 + 4 * sp.cos(ac.x1)) * ac.x2
        data["h_memo"] = "x1 + (6 + 4 cos x1) x2"
        data["h_equals_memo"] = bool(sp.simplify(h_closed - memo_h) == 0)
    data = stored_form(data)
    return StageResult(data=data, claims=judge(params, options, data))


def judge(params: Params, options, data: dict) -> list[Claim]:
    """Every claim of the stage, judged from the artifact's data alone (no computation beyond comparisons).

    Parameters
    ----------
    params : Params
        The physical parameters (unused).
    options : OutputOptions
        This stage's options (unused).
    data : dict
        The artifact's data, as :func:`compute` stores it.

    Returns
    -------
    list of Claim
        The null vector c(x1) of eq. (14) and Lemma 2, then the printed eq. (14) and (for the
        balanced set) the printed h.
    """
    return _claims_null_vector(data) + _claims_printed(data)


def _claims_null_vector(data: dict) -> list[Claim]:
    """Section 4.3: c(x1) by two routes, Lemma 2 (c1 != 0), relative degree 4, and c3 = c4 = 0."""
    worst = data["symbolic_vs_svd_max_diff"]
    n_ctrl = data["controllable_samples"]
    c1 = [v for v in data["c1_unit_null_vector"] if v is not None]
    singular = data["singular_x1"]
    co = data["coefficients"]
    return [
        Claim(
            id="output.symbolic_vs_svd",
            memo="(check) c(x1) solves c [b, A b, A^2 b] = 0 along the manifold, eq. (14): symbolic minors vs SVD",
            computed=f"max |c_symbolic - c_svd| = {worst:.3e} over {n_ctrl} samples",
            agrees=worst < AGREE_TOL,
            tolerance=AGREE_TOL,
            where="Section 4.3, eq. (14); output.m",
            note="Signed-minor (symbolic) and SVD (numeric) null vectors agree."
            if worst < AGREE_TOL
            else "The two routes disagree: a bug, not a memo error.",
            kind="check",
            basis=("symbolic_vs_svd_max_diff",),
        ),
        Claim(
            id="output.lemma2_c1_nonzero",
            memo="Lemma 2: c1(x1) != 0 wherever the linearization is controllable",
            computed=f"min |c1| of the unit null vector = {data['c1_min_abs']:.4g}; "
            f"W singular at x1 = {', '.join(f'{v:.6g}' for v in singular) or 'none'}",
            agrees=all(abs(v) > 1e-6 for v in c1),
            where="Section 4.3, Lemma 2",
            note="The first component of the unit left null vector of [b, A b, A^2 b] at every controllable sample.",
            tolerance=1e-6,
            kind="memo",
            basis=("c1_unit_null_vector",),
        ),
        Claim(
            id="output.relative_degree",
            memo="the linearized system with y = c x has relative degree n = 4 along the manifold",
            computed=f"c A^i b = 0 (i < 3) and c A^3 b != 0 at {sum(data['relative_degree_ok'])} of {n_ctrl} "
            "controllable samples",
            agrees=sum(data["relative_degree_ok"]) == n_ctrl,
            where="Section 4.3 and Section 5",
            note="Markov parameters c A^i b of the linearization at each controllable sample (|c A^i b| < 1e-9 "
            "max(1, |c A^3 b|) for i < 3).",
            kind="memo",
            basis=("relative_degree_ok",),
        ),
        Claim(
            id="output.velocity_coefficients_vanish",
            memo="(implicit in the printed h) h depends on the configuration only",
            computed=f"c3 = {co['c3']}, c4 = {co['c4']}",
            agrees=bool(data["c3_is_zero"] and data["c4_is_zero"]),
            where="Section 4.3",
            note="For this mechanical system the velocity part of c must be orthogonal to the velocity parts of b and "
            "A^2 b, which span R^2, so c3 = c4 = 0 identically.",
            kind="memo",
            basis=("c3_is_zero", "c4_is_zero"),
        ),
    ]


def _claims_printed(data: dict) -> list[Claim]:
    """The printed eq. (14) (b0 for b(x1)) and, for the balanced values, the printed h."""
    p14 = data["eq14_printed"]
    claims = [
        Claim(
            id="output.eq14_b0_typo",
            memo="eq. (14): c(x1) [b(x1), A(x1) b0, .., A(x1)^(n-2) b(x1)] = 0",
            computed={
                "max |c_printed - c|": p14["max_abs_diff_c"],
                "at x1": p14["at_x1"],
                "c_printed there": p14["c_at_worst"],
                "c (output.m) there": p14["c_output_m_at_worst"],
                "max |c_printed A b| / |c A^3 b|": p14["max_abs_cAb_rel"],
            },
            agrees=bool(p14["max_abs_diff_c"] < AGREE_TOL),
            note=(
                "The second column should be A(x1) b(x1): eq. (14) comes from eq. (13), c [b, Abar b, .., Abar^(n-2) b] "
                "= 0 with every column built from b(x1) = g(x_e(x1)) (ad_fbar^j g(x_e) = (-Abar)^j b, Lemma 1 to "
                "replace Abar by A), and output.m builds W = {be}, W = Join[W, {Ae.Last[W]}], i.e. A(x1) b(x1). Read "
                "literally, with b0 = b at the upright point (linear.m's b0 = g at x = 0), the null vector differs "
                f"from output.m's by up to {p14['max_abs_diff_c']:.3g} (at x1 = {p14['at_x1']:.3g}) and no longer "
                f"gives relative degree 4: c_printed A(x1) b(x1) is up to {p14['max_abs_cAb_rel']:.3g} of c A^3 b. "
                "They agree only at x1 = 0. A typo (b0 for b(x1)); the computed h is output.m's."
            ),
            where="Section 4.3, eq. (14); output.m",
            tolerance=AGREE_TOL,
            kind="memo",
            basis=("eq14_printed.max_abs_diff_c",),
        ),
    ]
    if "h_equals_memo" in data:
        claims.append(
            Claim(
                id="output.h_balanced",
                memo="h(x) = x1 + (6 + 4 cos x1) x2",
                computed=f"h(x) = {data['h']}",
                agrees=bool(data["h_equals_memo"]),
                where="Section 4.3 (output.m)",
                tolerance="symbolic: simplify(difference) == 0",
                note="sympy.simplify(h - (x1 + (6 + 4 cos x1) x2)) == 0.",
                affects="all controllers (Section 5)",
                kind="memo",
                basis=("h_equals_memo",),
            )
        )
    return claims


def summarize(artifact) -> str:
    """Readable summary for stdout.

    Parameters
    ----------
    artifact : OutputFunction
        This stage's artifact.

    Returns
    -------
    str
        h (closed form and with beta abstract), the coordinates, the singular x1 if any, and the
        claims' tally.
    """
    lines = [
        f"output function ({artifact.meta['params_name']}), Section 4.3:",
        f"  h(x) = {artifact.h}",
        f"  with beta kept abstract: h(x) = {artifact.h_abstract_beta}",
        f"  coordinates: {artifact.coordinates}",
    ]
    if artifact.singular_x1:
        lines.append(f"  not defined (uncontrollable) at x1 = {', '.join(f'{v:.6g}' for v in artifact.singular_x1)}")
    from acrobotctl.summary import claims_summary

    lines.append(claims_summary(artifact.claims))
    return "\n".join(lines)
