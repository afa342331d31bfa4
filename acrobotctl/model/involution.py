r"""The involutivity test of Section 3.2 (Theorem 1, eq. (8)) for any single-input ControlAffineSystem:
the ad-chain g, ad_f g, ..., its brackets and the determinants d = det [g, ..., ad_f^(n-2) g, [X_i, X_j]],
evaluated in high precision (the route is described in acrobotctl.stages.involutivity, the acrobot's stage,
which uses these functions; so do the generic findings for a system file, acrobotctl.model.system_findings).

Bracket convention: [a, b] = (db/dx) a - (da/dx) b, ad_f g = [f, g] (acrobotctl.model.system).
"""

from __future__ import annotations

from acrobotctl.errors import StageError
from acrobotctl.options import EXACT_DPS, MAX_EXPR_CHARS

EXTRA_DPS = 30  # the second evaluation's extra digits
BRACKET_CONVENTION = "[a, b] = (db/dx) a - (da/dx) b;  ad_f g = [f, g],  ad_f^k g = [f, ad_f^(k-1) g]"


def bracket_fields(system):
    """The ad-chain g, ad_f g, ..., ad_f^(n-1) g and the brackets of every pair of Delta's generators.

    Parameters
    ----------
    system : ControlAffineSystem
        x' = f(x) + g(x) u, single input, n states.

    Returns
    -------
    chain : list of sympy.Matrix
        ``chain[k]`` = ad_f^k g, k = 0 .. n-1 (column vectors, unsimplified).
    brackets : list of tuple
        ``((i, j), [ad_f^i g, ad_f^j g])`` for 0 <= i < j <= n-2, in lexicographic order,
        unsimplified.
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


def involutivity_of(system, *, points, dps: int = EXACT_DPS, max_expr_chars: int = MAX_EXPR_CHARS) -> dict:
    """The exact-check data for any single-input ControlAffineSystem (n >= 3): see the module docstring.

    Parameters
    ----------
    system : ControlAffineSystem
        x' = f(x) + g(x) u with a single input and n >= 3 states (exact sympy expressions).
    points : sequence of sequences of float
        The states where the determinants are evaluated, each of length n.
    dps : int, optional
        Significant digits of the first evaluation (the second adds ``EXTRA_DPS``).
    max_expr_chars : int, optional
        Bracket expressions whose string is longer than this are recorded by length only.

    Returns
    -------
    dict
        ``fields`` and ``brackets`` (the unsimplified expressions), ``determinants`` (what each
        d_k is), ``points`` (per point: each d_k, its relative value at both precisions and its
        projection on Delta, the verdict, the rank determinant, the field and bracket values),
        ``nonzero``, ``rank_condition_holds``, ``linearizable``, ``evidence``, ``route``,
        ``bracket_convention``, ``state_names``, ``dps`` and ``pairs``.

    Raises
    ------
    StageError
        If n < 3, a point does not have n coordinates, or there are no points.
    """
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
    exprs = chain + [by_pair[p] for p in order]
    fn = sp.lambdify(list(system.states), sp.Matrix.hstack(*exprs), modules="mpmath", cse=True)

    points_out = []
    nonzero_any = {lab: False for lab in labels}
    rank_ok_all = True
    for point in points:
        entry = _point_entry(fn, point, dps, n, labels, order)
        for lab in labels:
            nonzero_any[lab] = nonzero_any[lab] or entry["verdict"][lab] == "nonzero"
        rank_ok_all = rank_ok_all and entry["full_rank"]
        points_out.append(entry)
    if not points_out:
        raise StageError("exact-check: no points to evaluate")

    linearizable = bool(rank_ok_all and not any(nonzero_any.values()))
    max_chars = max_expr_chars
    return {
        "route": (
            f"unsimplified symbolic brackets (exact rational parameters), lambdified with CSE for mpmath, "
            f"evaluated at each point with {dps} and {dps + EXTRA_DPS} significant digits; "
            f"'zero' means |d| / (product of column norms) < 1e-{dps - 10} at both precisions"
        ),
        "bracket_convention": BRACKET_CONVENTION,
        "state_names": list(system.state_names),
        "fields": {_name(k): _expr_record(chain[k], max_chars) for k in range(n - 1)},
        "brackets": {
            lab: {"bracket": f"[{_name(i)}, {_name(j)}]", **_expr_record(by_pair[(i, j)], max_chars)}
            for lab, (i, j) in zip(labels, order, strict=False)
        },
        "determinants": {
            lab: f"det [{', '.join(_name(k) for k in range(n - 1))}, [{_name(i)}, {_name(j)}]]"
            for lab, (i, j) in zip(labels, order, strict=False)
        },
        "points": points_out,
        "nonzero": nonzero_any,
        "rank_condition_holds": bool(rank_ok_all),
        "linearizable": linearizable,
        "evidence": _evidence(labels, order, nonzero_any, rank_ok_all, points_out),
        "dps": dps,
        "pairs": {lab: list(p) for lab, p in zip(labels, order, strict=False)},
    }


def _evaluate_at(fn, point, dps: int, n: int, n_brackets: int):
    """The chain and the brackets at ``point`` with ``dps`` digits: the columns, the rank determinant, each d_k.

    Each d_k comes with its relative value d / (product of the column norms), the least-squares
    coordinates of its bracket B in Delta and the relative residual (B in Delta iff it is 0).
    """
    import mpmath

    with mpmath.workdps(dps):
        cols = fn(*[mpmath.mpf(repr(v)) for v in point])
        cols = mpmath.matrix(cols)
        vec = [[cols[i, k] for i in range(n)] for k in range(n + n_brackets)]
        norm = lambda v: mpmath.sqrt(mpmath.fsum(c * c for c in v))
        delta = vec[: n - 1]
        rank_det = mpmath.det(mpmath.matrix([[vec[k][i] for k in range(n)] for i in range(n)]))
        rank_rel = rank_det / mpmath.fprod(norm(v) for v in vec[:n])
        dets = []
        for k in range(n_brackets):
            B = vec[n + k]
            M = mpmath.matrix([[c[i] for c in delta + [B]] for i in range(n)])
            d = mpmath.det(M)
            scale = mpmath.fprod(norm(v) for v in delta) * norm(B)
            D = mpmath.matrix([[c[i] for c in delta] for i in range(n)])
            Bm = mpmath.matrix(B)
            coef = mpmath.lu_solve(D.T * D, D.T * Bm)
            resid = mpmath.norm(Bm - D * coef) / (mpmath.norm(Bm) or 1)
            dets.append((d, d / scale if scale != 0 else mpmath.mpf(0), [coef[i] for i in range(n - 1)], resid))
        return vec, rank_det, rank_rel, dets


def _point_entry(fn, point, dps: int, n: int, labels, order) -> dict:
    """One point of the artifact: each d_k at both precisions with its verdict, the rank test, the values."""
    import mpmath

    vec, rank_det, rank_rel, dets = _evaluate_at(fn, point, dps, n, len(order))
    _, _, _, dets_hi = _evaluate_at(fn, point, dps + EXTRA_DPS, n, len(order))
    entry = {"x": point}
    # Zero in exact arithmetic shows as ~10^-dps and shrinks with the precision; 10 digits of margin.
    zero_tol = mpmath.mpf(10) ** (-(dps - 10))
    verdicts = {}
    for lab, (d, rel, coef, resid), (_d_hi, rel_hi, _, _) in zip(labels, dets, dets_hi, strict=False):
        is_zero = abs(rel) < zero_tol and abs(rel_hi) < zero_tol
        entry[lab] = float(d)
        entry[f"{lab}_rel"] = float(rel)
        entry[f"{lab}_digits"] = mpmath.nstr(d, 30)
        entry[f"{lab}_rel_high_precision"] = float(rel_hi)
        entry[f"{lab}_projection"] = {"coefficients": [float(c) for c in coef], "residual_rel": float(resid)}
        verdicts[lab] = "zero" if is_zero else "nonzero"
    entry["verdict"] = verdicts
    entry["rank_det"] = float(rank_det)
    entry["rank_det_rel"] = float(rank_rel)
    entry["full_rank"] = bool(abs(rank_rel) > zero_tol)
    entry["fields"] = {_name(k): [float(c) for c in vec[k]] for k in range(n)}
    entry["brackets"] = {f"[{_name(i)}, {_name(j)}]": [float(c) for c in vec[n + k]] for k, (i, j) in enumerate(order)}
    return entry


def _evidence(labels, order, nonzero_any, rank_ok_all, points) -> str:
    parts = []
    for lab, (i, j) in zip(labels, order, strict=False):
        vals = ", ".join(f"{p[lab + '_rel']:.3g}" for p in points)
        parts.append(
            f"{lab} (with [{_name(i)}, {_name(j)}]) is {'nonzero' if nonzero_any[lab] else 'zero'} "
            f"(relative values {vals})"
        )
    text = "; ".join(parts) + ". "
    if any(nonzero_any.values()):
        text += (
            "A determinant that is nonzero at one point is a nonzero real-analytic function of x (f, g are analytic "
            "where M is invertible, i.e. everywhere), so it is nonzero on an open dense set: Delta is not "
            "involutive on any open set and condition (ii) of Theorem 1 fails. Not input/state linearizable."
        )
    elif rank_ok_all:
        text += "All brackets lie in Delta at every point tested and the rank condition holds there."
    else:
        text += "The rank condition (i) fails at some point tested."
    return text
