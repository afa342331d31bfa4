r"""The involutivity test (Section 3.2) and the artificial output (Section 4.3, eq. (14)) for a Lagrangian
system file, as generic findings (printed by the command line, never cached).

Involutivity (``exact-check``)
------------------------------
Theorem 1 of the memo for n = 4: x' = f(x) + g(x) u is exactly (input/state) feedback-linearizable about
the upright point x0 iff, near x0,

(i)  g, ad_f g, ad_f^2 g, ad_f^3 g span R^4  (at x0: det [g, ad_f g, ad_f^2 g, ad_f^3 g](x0) != 0), and
(ii) Delta = span{g, ad_f g, ad_f^2 g} is involutive: each of the three brackets [X_i, X_j] of its
     generators lies in Delta, i.e. d = det [g, ad_f g, ad_f^2 g, [X_i, X_j]] vanishes near x0.

The brackets, their high-precision evaluation and the verdict per point are the acrobot stage's
(:func:`acrobotctl.model.involution.involutivity_of`, convention [a, b] = (db/dx) a - (da/dx) b of
acrobotctl.model.system). The points are x0 itself and seeded random states in the box
|x_i - x0_i| <= ``radius`` (velocities included: for several systems the determinants vanish at rest and
only show with nonzero velocities). Since f and g are real-analytic where M is invertible, a determinant
that is nonzero at one point is nonzero on an open dense set, so one nonzero value near x0 decides (ii)
against linearizability; zero at every sampled point is evidence, not proof, unless the symbolic
determinant (computed when the expressions are short) simplifies to 0.

Artificial output (``output``)
------------------------------
Along the equilibrium manifold x_e(x1) (Section 2), in the coordinates of Section 4.2 generalized to any
system file,

    x1 = p (the manifold parameter),   x2 = o - o_e(p) (the other coordinate minus its equilibrium value),
    x3 = x1',                          x4 = x2' = o' - o_e'(p) p',

(for the acrobot with p = theta2, o = theta1, o_e = -beta: exactly the memo's balancing coordinates), the
linearization at (x_e(x1), u_e(x1)) with the trim frozen is A(x1) = T A_q T^{-1}, b(x1) = T b_q, where
A_q, b_q are the Jacobian linearization in the original state and T = dz/dx there (the second derivatives
of the coordinate change multiply f + g u_e = 0 and drop out). c(x1) is the left null vector of
W = [b, A b, A^2 b], eq. (14), normalized to c1 = 1 (Lemma 2), and h = x1 + c2 x2 + c3 x3 + c4 x4. Eq. (14)
has no such solution where W has rank < 3 (c is not determined) or where the null vector has c1 = 0; both
are reported. At the upright point the relative degree of y = c z is checked from the Markov parameters
c A^k b (4 exactly when c A^k b = 0 for k < 3 and c A^3 b != 0).
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from acrobotctl.errors import StageError
from acrobotctl.options import EXACT_DPS

SEED = 20_260_101  # the sample states near upright; fixed so that the printed findings are reproducible
SAMPLE_POINTS = 8  # random states near upright, besides upright itself
SAMPLE_RADIUS = 0.3  # half-width of the box around upright (rad or m; rad/s or m/s for the velocities)
SYMBOLIC_MAX_CHARS = 3000  # a determinant is simplified symbolically only when its columns are this short
RANK_TOL = 1e-9  # sigma_3 / sigma_1 of W below this: rank deficient, c(x1) not determined
C1_TOL = 1e-9  # |c1| of the unit null vector below this: c1 = 1 is impossible
ROUNDOFF = 1e-12  # |c_i| below this times max |c|: an exact zero blurred by the SVD (c3 = c4 = 0 for the acrobot)
MARKOV_TOL = 1e-9  # |c A^k b| / (|c| |A|^k |b|) below this counts as zero


# ---------------------------------------------------------------- exact-check


def sample_states(system, *, count: int = SAMPLE_POINTS, radius: float = SAMPLE_RADIUS, seed: int = SEED):
    """The upright point and ``count`` seeded states uniformly in the box of half-width ``radius`` around it.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system (its ``upright``).
    count : int
        Random states besides upright.
    radius : float
        Half-width of the box, in every state coordinate.
    seed : int
        Seed of ``np.random.default_rng``.

    Returns
    -------
    list of list of float
        ``count + 1`` states, upright first.
    """
    x0 = np.array([float(v) for v in system.upright.values()])
    rng = np.random.default_rng(seed)
    return [x0.tolist()] + [(x0 + rng.uniform(-radius, radius, x0.size)).tolist() for _ in range(count)]


def _symbolic_determinants(system, labels, pairs) -> dict:
    """Each d = det [g, ad_f g, ad_f^2 g, [X_i, X_j]] simplified, where its columns are short; else None."""
    from acrobotctl.model.involution import bracket_fields

    chain, brackets = bracket_fields(system)
    by_pair = dict(brackets)
    out = {}
    for lab in labels:
        columns = [*chain[:3], by_pair[tuple(pairs[lab])]]
        if sum(len(sp.sstr(list(c), order="none")) for c in columns) > SYMBOLIC_MAX_CHARS:
            out[lab] = None
            continue
        out[lab] = sp.sstr(sp.simplify(sp.Matrix.hstack(*columns).det(method="berkowitz")))
    return out


def exact_check_summary(
    system, *, count: int = SAMPLE_POINTS, radius: float = SAMPLE_RADIUS, seed: int = SEED, dps: int = EXACT_DPS
) -> dict:
    """The involutivity test of Section 3.2 about ``upright``, as plain data (see the module docstring).

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    count, radius, seed : int, float, int
        The sample states (:func:`sample_states`).
    dps : int
        Working digits of the first evaluation (the second adds 30).

    Returns
    -------
    dict
        ``system``, ``states``, ``bracket_convention``, ``determinants`` (what each d_k is), ``points``
        (per state: ``x``, each d_k, its relative value d / (product of column norms) and verdict),
        ``rank_det_upright`` and ``rank_det_rel_upright`` (condition (i) at x0), ``full_rank_upright`` and
        ``rank_upright`` (of {g, .., ad_f^3 g} at x0; when it is below 4, condition (ii) is not evaluated:
        ``points`` is empty and ``involutive``, ``largest`` are None),
        ``involutive`` (every d_k zero at every point), ``largest`` (the largest relative |d_k|: its label,
        value and state), ``symbolic`` (simplified d_k where cheap, else None), ``linearizable`` and
        ``sampling``.

    Raises
    ------
    StageError
        When f or g cannot be evaluated at a sample state (for example M singular there).
    """
    from acrobotctl.model.involution import involutivity_of

    points = sample_states(system, count=count, radius=radius, seed=seed)
    rank = _rank_at_upright(system)
    if rank < 4:
        return _rank_deficient(system, rank, count=count, radius=radius, seed=seed, dps=dps)
    try:
        data = involutivity_of(system.system, points=points, dps=dps, max_expr_chars=0)
    except (ArithmeticError, ValueError, TypeError) as exc:  # f or g not defined somewhere in the box
        raise StageError(
            f"exact-check: the vector fields of {system.name} cannot be evaluated within {radius:g} of upright "
            f"({type(exc).__name__}: {str(exc)[:80]}), so the involutivity test does not apply there"
        ) from None
    labels = sorted(data["determinants"])
    upright = data["points"][0]
    rows = [
        {
            "x": [float(v) for v in p["x"]],
            **{lab: p[lab] for lab in labels},
            **{f"{lab}_rel": p[f"{lab}_rel"] for lab in labels},
            "verdict": dict(p["verdict"]),
        }
        for p in data["points"]
    ]
    lab, row = max(((lab, r) for r in rows for lab in labels), key=lambda item: abs(item[1][f"{item[0]}_rel"]))
    involutive = not any(data["nonzero"].values())
    symbolic = _symbolic_determinants(system.system, labels, data["pairs"])
    if involutive and any(v not in (None, "0") for v in symbolic.values()):
        involutive = False  # a symbolic determinant that is not 0 outranks zeros at the samples
    return {
        "system": system.name,
        "states": list(system.state_names),
        "upright": [float(v) for v in system.upright.values()],
        "bracket_convention": data["bracket_convention"],
        "determinants": data["determinants"],
        "points": rows,
        "rank_det_upright": upright["rank_det"],
        "rank_det_rel_upright": upright["rank_det_rel"],
        "full_rank_upright": bool(upright["full_rank"]),
        "rank_upright": 4 if upright["full_rank"] else rank,
        "involutive": bool(involutive),
        "largest": {"determinant": lab, "relative": row[f"{lab}_rel"], "value": row[lab], "x": row["x"]},
        "symbolic": symbolic,
        "linearizable": bool(upright["full_rank"] and involutive),
        "sampling": {"count": count, "radius": radius, "seed": seed, "dps": dps, "route": data["route"]},
    }


def _rank_at_upright(system) -> int:
    """The rank of {g, ad_f g, ad_f^2 g, ad_f^3 g} at upright (float64, columns scaled to unit length: their
    units differ; a column that vanishes there counts for nothing)."""
    from acrobotctl.model.involution import bracket_fields

    chain, _ = bracket_fields(system.system)
    fn = sp.lambdify(list(system.states), sp.Matrix.hstack(*chain), modules="numpy", cse=True)
    with np.errstate(all="ignore"):
        columns = np.asarray(fn(*[float(v) for v in system.upright.values()]), dtype=float).reshape(4, 4)
    if not np.all(np.isfinite(columns)):
        raise StageError(
            f"exact-check: the vector fields g, ad_f g, ... of {system.name} are not finite at upright, so the "
            "involutivity test does not apply there"
        )
    norms = np.linalg.norm(columns, axis=0)
    return int(np.linalg.matrix_rank(columns / np.where(norms > 0, norms, 1.0), tol=RANK_TOL))


def _rank_deficient(system, rank: int, **sampling) -> dict:
    """The findings when condition (i) already fails at upright: not linearizable, (ii) not evaluated."""
    from acrobotctl.model.involution import BRACKET_CONVENTION

    return {
        "system": system.name,
        "states": list(system.state_names),
        "upright": [float(v) for v in system.upright.values()],
        "bracket_convention": BRACKET_CONVENTION,
        "determinants": {},
        "points": [],
        "rank_det_upright": 0.0,
        "rank_det_rel_upright": 0.0,
        "full_rank_upright": False,
        "rank_upright": rank,
        "involutive": None,
        "largest": None,
        "symbolic": {},
        "linearizable": False,
        "sampling": {**sampling, "route": "not evaluated: the rank condition (i) fails at upright"},
    }


# ---------------------------------------------------------------- output (eq. (14))


def _coordinate_slope(system):
    """do_e/dp along the manifold as a numpy function of (q1, q2): from the closed form, else implicitly."""
    m = system.manifold
    if m.other_closed_form is not None:
        slope = sp.diff(m.other_closed_form, m.parameter)
    elif m.equation == 0 or not m.equation.has(m.other):
        slope = sp.Integer(0)
    else:  # equation(p, o_e(p)) = 0  =>  o_e' = -(d equation/dp) / (d equation/do)
        slope = -sp.diff(m.equation, m.parameter) / sp.diff(m.equation, m.other)
    return sp.lambdify(list(system.q), slope, modules="numpy")


def _balancing_transform(system, slope: float) -> np.ndarray:
    """T = dz/dx at a manifold point: z = (p, o - o_e(p), p', o' - o_e'(p) p'), x = (q1, q2, q1', q2')."""
    k = system.q.index(system.manifold.parameter)
    T = np.zeros((4, 4))
    T[0, k] = 1.0
    T[1, 1 - k], T[1, k] = 1.0, -slope
    T[2, 2 + k] = 1.0
    T[3, 3 - k], T[3, 2 + k] = 1.0, -slope
    return T


def _null_vector(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray | None, str]:
    """c with c [b, A b, A^2 b] = 0 and c1 = 1 (eq. (14)), or None and the reason it has no solution."""
    W = np.column_stack([b, A @ b, A @ A @ b])
    if not np.all(np.isfinite(W)):
        return None, "the linearization is not finite"
    U, s, _ = np.linalg.svd(W)
    if s[0] == 0 or s[-1] / s[0] < RANK_TOL:
        return None, f"W = [b, A b, A^2 b] has rank < 3 (sigma_3 / sigma_1 = {s[-1] / s[0] if s[0] else 0:.3g})"
    c = U[:, -1]
    if abs(c[0]) < C1_TOL:
        return None, f"the left null vector of W has c1 = {c[0]:.3g}: it cannot be normalized to c1 = 1"
    return c / c[0], ""


def _relative_degree(c: np.ndarray, A: np.ndarray, b: np.ndarray) -> tuple[int | None, list[float], list[float]]:
    """The relative degree of y = c z for z' = A z + b u: the first k + 1 with c A^k b != 0 (None if none)."""
    markov, relative = [], []
    for k in range(4):
        value = float(c @ np.linalg.matrix_power(A, k) @ b)
        scale = np.linalg.norm(c) * np.linalg.norm(A, 2) ** k * np.linalg.norm(b)
        markov.append(value)
        relative.append(abs(value) / scale if scale > 0 else 0.0)
    degree = next((k + 1 for k in range(4) if relative[k] > MARKOV_TOL), None)
    return degree, markov, relative


def output_coefficients(system, values) -> list[dict]:
    """c(x1) of eq. (14) at each value of the manifold parameter (see the module docstring).

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    values : array_like, shape (k,)
        Values of the manifold parameter x1.

    Returns
    -------
    list of dict
        Per value: ``parameter``, ``c`` = [1, c2, c3, c4] (None where eq. (14) has no solution), ``reason``
        (why not, else ""), and ``A``, ``b`` (the linearization in the coordinates z, None where the manifold
        point was not found).
    """
    values = np.asarray(values, dtype=float).ravel()
    x_e, u_e = system.manifold_points(values)
    slope_fn = _coordinate_slope(system)
    out = []
    for i, p in enumerate(values):
        entry = {"parameter": float(p), "c": None, "reason": "", "A": None, "b": None}
        if not (np.all(np.isfinite(x_e[:, i])) and np.isfinite(u_e[i])):
            entry["reason"] = "no equilibrium found there (the manifold was not continued to this value)"
            out.append(entry)
            continue
        with np.errstate(all="ignore"):
            slope = float(np.asarray(slope_fn(x_e[0, i], x_e[1, i]), dtype=float))
        if not math.isfinite(slope):
            entry["reason"] = "the manifold is vertical there (d other / d parameter is not finite)"
            out.append(entry)
            continue
        A_q, b_q = system.numeric.linearization(x_e[:, i], u_e[i])
        T = _balancing_transform(system, slope)
        A, b = T @ A_q @ np.linalg.inv(T), T @ b_q
        entry["A"], entry["b"] = A, b
        c, entry["reason"] = _null_vector(A, b)
        if c is not None:  # round-off of the SVD (|c_i| ~ 1e-16 |c|) is written as the exact 0 it stands for
            c = np.where(np.abs(c) < ROUNDOFF * np.max(np.abs(c)), 0.0, c)
        entry["c"] = None if c is None else [float(v) + 0.0 for v in c]  # + 0.0: no -0.0 in the output
        out.append(entry)
    return out


def output_summary(system, samples: int = 61) -> dict:
    """The artificial output h = x1 + c2 x2 + c3 x3 + c4 x4 of eq. (14) along the manifold, as plain data.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    samples : int
        Values of the manifold parameter, evenly spaced on ``spec.manifold_range``.

    Returns
    -------
    dict
        ``system``, ``coordinates`` (what x1..x4 are), ``points`` (per sample: ``parameter``, ``c`` or None
        and ``reason``), ``solvable`` (count), ``not_solvable`` (the parameter values and reasons),
        ``upright`` (``parameter``, ``c``, ``markov`` = c A^k b for k = 0..3, their relative sizes and
        ``relative_degree``: 4 where the method applies).

    Raises
    ------
    StageError
        When eq. (14) has no solution at any sample (nor at upright).
    """
    m = system.manifold
    p, o = str(m.parameter), str(m.other)
    k = system.q.index(m.parameter)
    p0 = float(system.spec.upright[k])
    values = np.linspace(*system.spec.manifold_range, samples)
    points = output_coefficients(system, values)
    at_upright = output_coefficients(system, [p0])[0]
    solvable = [q for q in points if q["c"] is not None]
    if not solvable and at_upright["c"] is None:
        raise StageError(
            f"output: eq. (14) has no solution anywhere on the sampled manifold of {system.name} "
            f"({samples} values of {p} in [{values[0]:.6g}, {values[-1]:.6g}]): {at_upright['reason']}"
        )
    upright = {"parameter": p0, "c": at_upright["c"], "reason": at_upright["reason"]}
    if at_upright["c"] is not None:
        degree, markov, relative = _relative_degree(np.array(at_upright["c"]), at_upright["A"], at_upright["b"])
        upright.update(relative_degree=degree, markov=markov, markov_relative=relative)
    else:
        upright.update(relative_degree=None, markov=None, markov_relative=None)
    return {
        "system": system.name,
        "coordinates": {
            "x1": p,
            "x2": f"{o} - {o}_e({p})",
            "x3": f"{p}_dot",
            "x4": f"{o}_dot - d{o}_e/d{p} {p}_dot",
        },
        "method": "left null vector (SVD) of W = [b, A b, A^2 b] of the Jacobian linearization at (x_e(x1), u_e(x1)) "
        "with the trim frozen, in the coordinates z (A = T A_q T^-1, b = T b_q), normalized to c1 = 1",
        "points": [{"parameter": q["parameter"], "c": q["c"], "reason": q["reason"]} for q in points],
        "solvable": len(solvable),
        "not_solvable": [{"parameter": q["parameter"], "reason": q["reason"]} for q in points if q["c"] is None],
        "upright": upright,
    }
