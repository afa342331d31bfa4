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
"""

from __future__ import annotations

import math

from acrobotctl.artifacts import Claim, StageResult
from acrobotctl.config import Params
from acrobotctl.errors import ConfigError, StageError

STAGE_VERSION = 1

DEFAULT_POINTS = [
    [0.1, 0.2, 0.3, 0.4],
    [0.3, -0.2, 0.1, 0.5],
    [0.0, 0.0, 0.0, 0.0],
    [1.0, -0.5, 0.7, -1.2],
    [-0.4, 1.1, -2.0, 0.3],
]
DEFAULT_DPS = 50
EXTRA_DPS = 30  # the second evaluation's extra digits
MAX_EXPR_CHARS = 20000  # expressions longer than this are summarized, not stored (artifact size)
BRACKET_CONVENTION = "[a, b] = (db/dx) a - (da/dx) b;  ad_f g = [f, g],  ad_f^k g = [f, ad_f^(k-1) g]"


def normalize_options(options: dict) -> dict:
    """``points`` (list of n-vectors), ``dps`` (int in [20, 200]), ``max_expr_chars`` (int >= 0)."""
    problems = []
    for k in sorted(set(options) - {"points", "dps", "max_expr_chars"}):
        problems.append(f"exact-check: unknown option '{k}' (allowed: points, dps, max_expr_chars)")
    points = options.get("points", DEFAULT_POINTS)
    ok_points = isinstance(points, (list, tuple)) and len(points) > 0 and all(
        isinstance(p, (list, tuple)) and len(p) == 4 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in p) for p in points)
    if not ok_points:
        problems.append(f"exact-check: option 'points' = {points!r} must be a non-empty list of 4 finite numbers each")
    dps = options.get("dps", DEFAULT_DPS)
    if isinstance(dps, bool) or not isinstance(dps, int) or not 20 <= dps <= 200:
        problems.append(f"exact-check: option 'dps' = {dps!r} must be an integer in [20, 200]")
    max_chars = options.get("max_expr_chars", MAX_EXPR_CHARS)
    if isinstance(max_chars, bool) or not isinstance(max_chars, int) or max_chars < 0:
        problems.append(f"exact-check: option 'max_expr_chars' = {max_chars!r} must be a non-negative integer")
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in exact-check options",
                          problems)
    return {"points": [[float(v) for v in p] for p in points], "dps": int(dps), "max_expr_chars": int(max_chars)}


def bracket_fields(system):
    """The ad-chain g, ad_f g, ..., ad_f^(n-1) g and the brackets of every pair of Delta's generators.

    Returns (chain, brackets): chain[k] = ad_f^k g (k = 0 .. n-1); brackets is a list of
    (label, (i, j), [ad_f^i g, ad_f^j g]) over 0 <= i < j <= n-2, unsimplified.
    """
    from acrobotctl.model.system import lie_bracket

    x = system.x
    chain = [system.g]
    for _ in range(system.n - 1):
        chain.append(lie_bracket(system.f, chain[-1], x))
    brackets = []
    for i in range(system.n - 1):
        for j in range(i + 1, system.n - 1):
            brackets.append(((i, j), lie_bracket(chain[i], chain[j], x)))
    return chain, brackets


def _name(k: int) -> str:
    return "g" if k == 0 else ("ad_f g" if k == 1 else f"ad_f^{k} g")


def _bracket_order(pairs: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """exact.m's order for n = 4: (0,1), (1,2), (0,2); otherwise lexicographic."""
    if sorted(pairs) == [(0, 1), (0, 2), (1, 2)]:
        return [(0, 1), (1, 2), (0, 2)]
    return sorted(pairs)


def _expr_record(expr, max_chars: int) -> dict:
    """{"expr": str or None, "chars": length of the string, "omitted": bool} (unsimplified sympy string)."""
    import sympy as sp

    # order="none" skips sympy's canonical term ordering, which costs seconds on these sizes.
    text = sp.sstr(list(expr), order="none")
    omitted = len(text) > max_chars
    return {"expr": None if omitted else text, "chars": len(text), "omitted": omitted}


def check_involutivity(params: Params, *, options: dict, inputs: dict | None = None) -> StageResult:
    """Evaluate d1, d2, d3 (and the rank condition) at the points, in high precision."""
    from acrobotctl.stages.linearization import system_for

    options = normalize_options(options)
    data = involutivity_of(system_for(params), points=options["points"], dps=options["dps"],
                           max_expr_chars=options["max_expr_chars"])
    labels = sorted(data["determinants"])
    order = [tuple(data["pairs"][lab]) for lab in labels]
    return StageResult(data=data, claims=_claims(data, labels, order))


compute = check_involutivity


def involutivity_of(system, *, points, dps: int = DEFAULT_DPS, max_expr_chars: int = MAX_EXPR_CHARS) -> dict:
    """The exact-check data for any single-input ControlAffineSystem (n >= 3): see the module docstring."""
    import mpmath
    import sympy as sp

    n = system.n
    if n < 3:
        raise StageError(f"exact-check: the involutivity test needs n >= 3 states (got n = {n})")
    for point in points:
        if len(point) != n:
            raise StageError(f"exact-check: point {point!r} has {len(point)} coordinates; the system has n = {n}")
    chain, brackets = bracket_fields(system)
    by_pair = dict(brackets)
    order = _bracket_order(list(by_pair))
    labels = [f"d{k + 1}" for k in range(len(order))]
    xs = list(system.states)
    exprs = chain + [by_pair[p] for p in order]
    fn = sp.lambdify(xs, sp.Matrix.hstack(*exprs), modules="mpmath", cse=True)

    def evaluate(point, dps):
        with mpmath.workdps(dps):
            cols = fn(*[mpmath.mpf(repr(v)) for v in point])
            cols = mpmath.matrix(cols)
            vec = [[cols[i, k] for i in range(n)] for k in range(len(exprs))]
            norm = lambda v: mpmath.sqrt(mpmath.fsum(c * c for c in v))
            delta = vec[: n - 1]
            rank_det = mpmath.det(mpmath.matrix([[vec[k][i] for k in range(n)] for i in range(n)]))
            rank_rel = rank_det / mpmath.fprod(norm(v) for v in vec[:n])
            dets = []
            for k in range(len(order)):
                B = vec[n + k]
                M = mpmath.matrix([[c[i] for c in delta + [B]] for i in range(n)])
                d = mpmath.det(M)
                scale = mpmath.fprod(norm(v) for v in delta) * norm(B)
                # Least-squares coordinates of B in Delta and the relative residual: B in Delta iff it is 0.
                D = mpmath.matrix([[c[i] for c in delta] for i in range(n)])
                Bm = mpmath.matrix(B)
                coef = mpmath.lu_solve(D.T * D, D.T * Bm)
                resid = mpmath.norm(Bm - D * coef) / (mpmath.norm(Bm) or 1)
                dets.append((d, d / scale if scale != 0 else mpmath.mpf(0), [coef[i] for i in range(n - 1)], resid))
            return vec, rank_det, rank_rel, dets

    points_out = []
    nonzero_any = {lab: False for lab in labels}
    rank_ok_all = True
    for point in points:
        vec, rank_det, rank_rel, dets = evaluate(point, dps)
        _, _, _, dets_hi = evaluate(point, dps + EXTRA_DPS)
        entry = {"x": point}
        zero_tol = mpmath.mpf(10) ** (-(dps - 10))
        verdicts = {}
        for lab, (d, rel, coef, resid), (d_hi, rel_hi, _, _) in zip(labels, dets, dets_hi):
            is_zero = abs(rel) < zero_tol and abs(rel_hi) < zero_tol
            entry[lab] = float(d)
            entry[f"{lab}_rel"] = float(rel)
            entry[f"{lab}_digits"] = mpmath.nstr(d, 30)
            entry[f"{lab}_rel_high_precision"] = float(rel_hi)
            entry[f"{lab}_projection"] = {"coefficients": [float(c) for c in coef], "residual_rel": float(resid)}
            verdicts[lab] = "zero" if is_zero else "nonzero"
            nonzero_any[lab] = nonzero_any[lab] or not is_zero
        entry["verdict"] = verdicts
        entry["rank_det"] = float(rank_det)
        entry["rank_det_rel"] = float(rank_rel)
        rank_ok = abs(rank_rel) > zero_tol
        rank_ok_all = rank_ok_all and rank_ok
        entry["full_rank"] = bool(rank_ok)
        entry["fields"] = {_name(k): [float(c) for c in vec[k]] for k in range(n)}
        entry["brackets"] = {f"[{_name(i)}, {_name(j)}]": [float(c) for c in vec[n + k]]
                             for k, (i, j) in enumerate(order)}
        points_out.append(entry)
    if not points_out:
        raise StageError("exact-check: no points to evaluate")

    linearizable = bool(rank_ok_all and not any(nonzero_any.values()))
    max_chars = max_expr_chars
    data = {
        "route": (f"unsimplified symbolic brackets (exact rational parameters), lambdified with CSE for mpmath, "
                  f"evaluated at each point with {dps} and {dps + EXTRA_DPS} significant digits; "
                  f"'zero' means |d| / (product of column norms) < 1e-{dps - 10} at both precisions"),
        "bracket_convention": BRACKET_CONVENTION,
        "state_names": list(system.state_names),
        "fields": {_name(k): _expr_record(chain[k], max_chars) for k in range(n - 1)},
        "brackets": {lab: {"bracket": f"[{_name(i)}, {_name(j)}]", **_expr_record(by_pair[(i, j)], max_chars)}
                     for lab, (i, j) in zip(labels, order)},
        "determinants": {lab: f"det [{', '.join(_name(k) for k in range(n - 1))}, [{_name(i)}, {_name(j)}]]"
                         for lab, (i, j) in zip(labels, order)},
        "points": points_out,
        "nonzero": nonzero_any,
        "rank_condition_holds": bool(rank_ok_all),
        "linearizable": linearizable,
        "evidence": _evidence(labels, order, nonzero_any, rank_ok_all, points_out),
        "dps": dps,
        "pairs": {lab: list(p) for lab, p in zip(labels, order)},
    }
    return data


def _evidence(labels, order, nonzero_any, rank_ok_all, points) -> str:
    parts = []
    for lab, (i, j) in zip(labels, order):
        vals = ", ".join(f"{p[lab + '_rel']:.3g}" for p in points)
        parts.append(f"{lab} (with [{_name(i)}, {_name(j)}]) is {'nonzero' if nonzero_any[lab] else 'zero'} "
                     f"(relative values {vals})")
    text = "; ".join(parts) + ". "
    if any(nonzero_any.values()):
        text += ("A determinant that is nonzero at one point is a nonzero real-analytic function of x (f, g are analytic "
                 "where M is invertible, i.e. everywhere), so it is nonzero on an open dense set: Delta is not "
                 "involutive on any open set and condition (ii) of Theorem 1 fails. Not input/state linearizable.")
    elif rank_ok_all:
        text += "All brackets lie in Delta at every point tested and the rank condition holds there."
    else:
        text += "The rank condition (i) fails at some point tested."
    return text


def _claims(data: dict, labels, order) -> list[Claim]:
    nz = data["nonzero"]
    pos = {p: lab for lab, p in zip(labels, order)}
    second = pos.get((0, 2))  # [g, ad_f^2 g], the second expression of eq. (8)
    claims = []
    if second is not None:
        claims.append(Claim(
            id="exact-check.second_bracket_determinant",
            memo="the determinant obtained using Delta and the second expression in eq. (8), [g, ad_f^2 g], is nonzero",
            computed={lab: ("nonzero" if nz[lab] else "zero") for lab in labels},
            agrees=bool(nz[second]),
            note=("" if nz[second] else
                  f"det [g, ad_f g, ad_f^2 g, [g, ad_f^2 g]] ({second}) vanishes at every point tested (to "
                  f"{data['dps']} digits, shrinking with precision): [g, ad_f^2 g] lies in Delta. The determinant that "
                  "is nonzero is " + ", ".join(f"{lab} with [{_name(i)}, {_name(j)}]" for lab, (i, j) in
                                               zip(labels, order) if nz[lab])
                  + ". exact.m computes d2 with c5 = Lie[c2, c3] = [ad_f g, ad_f^2 g], so the text's 'second' matches "
                    "the listing's second determinant, not the second expression of eq. (8). The conclusion (not "
                    "input/state linearizable) is right."),
            where="Section 3.2, after eq. (8); exact.m",
            tolerance=f"relative 1e-{data['dps'] - 10}",
        ))
    claims.append(Claim(
        id="exact-check.not_linearizable",
        memo="the acrobot is not input/state linearizable",
        computed={"linearizable": data["linearizable"], "nonzero": nz,
                  "rank_condition_holds": data["rank_condition_holds"]},
        agrees=not data["linearizable"],
        note=data["evidence"],
        where="Section 3.2, end of the involutivity paragraph and the summary",
    ))
    first = pos.get((0, 1))
    if first is not None:
        claims.append(Claim(
            id="exact-check.first_bracket_in_delta",
            memo="(not printed) exact.m computes d1 = det [g, ad_f g, ad_f^2 g, [g, ad_f g]]",
            computed={first: "nonzero" if nz[first] else "zero"},
            agrees=True,
            note=("[g, ad_f g] lies in Delta at every point tested (d1 = 0)." if not nz[first] else
                  "[g, ad_f g] is not in Delta.") + " Recorded for the report; the memo prints no value.",
            where="exact.m",
        ))
    return claims


def summarize(artifact: dict) -> str:
    """Readable summary for stdout."""
    from acrobotctl.stages.equilibrium import _claims_summary

    labels = sorted(artifact["determinants"])
    lines = [f"exact-check ({artifact['meta']['params_name']}): involutivity of Delta = span{{g, ad_f g, ad_f^2 g}}",
             f"  convention: {artifact['bracket_convention']}"]
    for lab in labels:
        lines.append(f"  {lab} = {artifact['determinants'][lab]}")
    for p in artifact["points"]:
        vals = "  ".join(f"{lab} = {p[lab]:+.6e} ({p['verdict'][lab]})" for lab in labels)
        lines.append(f"  x = {tuple(p['x'])}: {vals}")
    lines.append(f"  input/state linearizable: {'yes' if artifact['linearizable'] else 'no'}")
    lines.append(_claims_summary(artifact["claims"]))
    return "\n".join(lines)
