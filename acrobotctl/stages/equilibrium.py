r"""Stage 'equilibrium': the equilibrium set of Section 2 (Figs. 3-4) and the balancing angle beta.

Derivation (decides the memo's typos)
-------------------------------------
An equilibrium is a state x0 = (theta, 0) with an input u0 such that f(x0) + g(x0) u0 = 0.
With thetadot = 0 the Coriolis term vanishes and eq. (4) reduces to G(theta) = (0, u0), i.e.

    -d sin th1 - e sin(th1 + th2) = 0,        u0 = G_2 = -e sin(th1 + th2),

with G = dV/dtheta, V = d cos th1 + e cos(th1 + th2) (see ``acrobotctl.model.acrobot``).
The memo prints ``u0 = e sin(th1 + th2)`` (sign follows its wrong eq. (3)) and
``d sin th2 = -e sin(th1 + th2)`` (th2 for th1). Expanding the first row,

    (d + e cos th2) sin th1 + e sin th2 cos th1 = 0   =>   th1 = -beta(th2)  or  pi - beta(th2),

with beta(th2) = atan2(e sin th2, d + e cos th2), the centre-of-mass offset angle of eq. (20).
The first family has the centre of mass straight above the bar (the *inverted* component),
the second straight below it (the *hanging* component). The centre of mass is at distance

    r(th2) = sqrt(d^2 + e^2 + 2 d e cos th2) / (g (m1 + m2))

from the bar; the two components can only meet where r = 0, and min r = |d - e| / (g (m1 + m2))
(at th2 = +-pi). Hence the set is connected iff d = e; then on the line th2 = +-pi the first
row reads (e - d) sin th1 = 0 for every th1, the third family of the memo.

The memo's symmetry statement: (-th1, -th2) is an equilibrium with the opposite trim (G is
odd), but (pi +- th1, pi +- th2) is not in general: -d sin(pi + th1) - e sin(2 pi + th1 + th2)
= d sin th1 - e sin(th1 + th2) = 2 d sin th1 on the set. The true extra symmetries are
(th1 + pi, th2) (inverted <-> hanging) and (pi - th1, -th2). This stage measures every
candidate map on the sampled set.

beta fit: the listings (approximate.m, schedule.m) use an odd quintic alpha1 x + alpha3 x^3
+ alpha5 x^5 for beta with alpha = (0.4397, 0.00108799, -0.0018839). That slope is not the
exact beta'(0) = e / (d + e) (= 4/9 for UCB), so the values come from a least-squares fit over
some range; this stage fits by continuous least squares on [-R, R] (Gauss-Legendre quadrature)
and searches the R that reproduces the listing's numbers.

Verdicts come from the samples, not from d and e: the components are counted by union-find over
neighbours along each sampled curve (inverted, hanging, the equilibria of the line theta2 = pi) and
coincident torus points, and the theta1 gap is the widest interval of the circle not covered by
the sampled theta1 of equilibria with the centre of mass at or above the bar. ``judge`` re-derives
every claim from the artifact's data.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np

from acrobotctl.artifacts import Claim, StageResult, stored_form
from acrobotctl.config import Params
from acrobotctl.model.acrobot import link_positions
from acrobotctl.model.memo import LISTING_BETA_FIT  # the odd quintic of approximate.m and schedule.m (UCB)
from acrobotctl.summary import claims_summary

STAGE_VERSION = 3  # 2: judge(), kind and basis on every claim, new diagnostics and claims; 3: poses, beta_curves, coefficients a, b, c

FIT_QUADRATURE_NODES = 400  # Gauss-Legendre nodes: the continuous fit is exact to ~1e-15 with far fewer
RESIDUAL_TOL = 1e-9  # equilibrium residual max |f + g u0| that counts as zero (f is O(100))
SLOPE_TOL = 1e-9
SYMMETRY_TOL = 1e-9
GAP_MIN_WIDTH = 0.5  # rad: an uncovered theta1 interval wider than this is a gap (sampling leaves < 0.09)
BETA_LINEAR_TOL = 0.05  # rad: 'well approximated by a linear function' (Fig. 15 spans about +-0.93 rad)
POSE_THETA2 = np.linspace(-2.4, 2.4, 7)  # Fig. 2: seven poses, theta2 evenly spaced, short of the +-pi ends


# ------------------------------------------------------------------ building blocks


def beta_printed_eq20(params: Params, th2: np.ndarray) -> np.ndarray:
    """Eq. (20) exactly as printed: arcsin(m2 l2 sin th2 / sqrt(...)); NaN where the root vanishes.

    Parameters
    ----------
    params : Params
        The physical parameters (l1, l2, m1, m2 are used).
    th2 : ndarray
        Values of theta2 [rad].

    Returns
    -------
    ndarray
        The printed beta(theta2) [rad], same shape as ``th2``; NaN where the square root is
        below 1e-12 (d = e at theta2 = +-pi).
    """
    l1, l2, m1, m2 = params.l1, params.l2, params.m1, params.m2
    den = np.sqrt(l2**2 * m2**2 + (m1 + m2) ** 2 * l1**2 + 2 * l1 * l2 * m2 * (m1 + m2) * np.cos(th2))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.arcsin(np.clip(m2 * l2 * np.sin(th2) / den, -1.0, 1.0)) + np.where(den > 1e-12, 0.0, np.nan)


@lru_cache(maxsize=4)
def _gauss_legendre(nodes: int):
    return np.polynomial.legendre.leggauss(nodes)


def odd_quintic_fit(beta, radius: float, nodes: int = FIT_QUADRATURE_NODES) -> np.ndarray:
    """Continuous least squares of beta on [-R, R] in the basis (x, x^3, x^5): (alpha1, alpha3, alpha5).

    Parameters
    ----------
    beta : callable
        ``beta(theta2)``, vectorized over a numpy array.
    radius : float
        R [rad]: the fit minimizes the integral of (fit - beta)^2 over [-R, R].
    nodes : int, optional
        Gauss-Legendre nodes of the quadrature (default ``FIT_QUADRATURE_NODES``).

    Returns
    -------
    ndarray, shape (3,)
        (alpha1, alpha3, alpha5), from the normal equations of the quadrature.
    """
    t, w = _gauss_legendre(nodes)
    x = radius * t
    basis = np.column_stack([x, x**3, x**5])
    gram = basis.T @ (w[:, None] * basis)
    rhs = basis.T @ (w * beta(x))
    return np.linalg.solve(gram, rhs)


def search_fit_range(beta, target=LISTING_BETA_FIT) -> dict[str, Any]:
    """The R whose odd quintic fit on [-R, R] is closest (max relative error) to ``target``.

    Parameters
    ----------
    beta : callable
        ``beta(theta2)``, vectorized over a numpy array.
    target : sequence of 3 floats, optional
        (alpha1, alpha3, alpha5) to reproduce (default: the listing's, ``LISTING_BETA_FIT``).

    Returns
    -------
    dict
        ``target``, ``best_range`` (R [rad], from a scan of [0.2, pi] in steps of 0.005 refined by
        bounded Brent), ``coefficients`` (the fit there), ``rel_errors`` and ``max_rel_error``
        against the target, and ``scan`` (how R was searched).
    """
    from scipy.optimize import minimize_scalar

    target = np.asarray(target, dtype=float)

    def worst(radius):
        return float(np.max(np.abs(odd_quintic_fit(beta, radius) - target) / np.abs(target)))

    grid = np.arange(0.2, math.pi + 1e-12, 0.005)
    values = np.array([worst(r) for r in grid])
    r0 = float(grid[int(np.argmin(values))])
    res = minimize_scalar(
        worst, bounds=(max(0.2, r0 - 0.005), min(math.pi, r0 + 0.005)), method="bounded", options={"xatol": 1e-10}
    )
    best = float(res.x) if res.fun <= values.min() else r0
    coeffs = odd_quintic_fit(beta, best)
    rel = np.abs(coeffs - target) / np.abs(target)
    return {
        "target": target.tolist(),
        "best_range": best,
        "coefficients": coeffs.tolist(),
        "rel_errors": rel.tolist(),
        "max_rel_error": float(rel.max()),
        "scan": {"from": float(grid[0]), "to": float(grid[-1]), "step": 0.005, "refined": "bounded Brent, xatol 1e-10"},
    }


def compute_equilibrium_set(params: Params, *, options, inputs: dict | None = None) -> StageResult:
    """The equilibrium set of Section 2: both components over theta2 in [-pi, pi], beta, its slope and fit.

    Parameters
    ----------
    params : Params
        The physical parameters (a Table 1 column or a custom set).
    options : EquilibriumOptions
        ``samples``: the number of theta2 samples on [-pi, pi]; ``fit_range``: fit beta's odd quintic
        on [-R, R] (None: the R closest to the listing's alphas, or the whole circle for d = e).
    inputs : dict, optional
        Unused (the stage has no upstream).

    Returns
    -------
    StageResult
        ``data``: the inverted and hanging components (theta1, theta2, trim) with their residuals,
        the line theta2 = pi, the components and connectedness of the set, the theta1 coverage and
        gap, the symmetry residuals, beta (against eq. (20), its slope, the linear approximation
        and the odd quintic fit), the printed eqs. (1)-(3) against the model, and what Figs. 2 and
        15 draw. ``claims``: :func:`judge` of that data.
    """
    import sympy as sp

    from acrobotctl.model.acrobot import beta_function, memo_coefficients
    from acrobotctl.model.linearization import numeric_fields, system_for, wrap_angle

    co_exact = memo_coefficients(params)
    d, e = float(co_exact["d"]), float(co_exact["e"])
    balanced = sp.simplify(co_exact["d"] - co_exact["e"]) == 0
    fields = numeric_fields(system_for(params))
    beta = beta_function(params)

    th2 = np.linspace(-np.pi, np.pi, options.samples)
    b = np.asarray(beta(th2), dtype=float)
    components, residuals = _components(fields, e, b, th2)
    inv, hang = components["inverted"], components["hanging"]
    line = _theta2_pi_line(fields, d, e, inv, hang)
    comp_count = _component_count(inv, hang, th2, line)
    coverage, gap = _theta1_coverage(d, e, inv, line)
    slope = _beta_slope(params, beta, d, e, b, th2)
    slope_closed = slope["beta_slope"]["closed_form"]
    fit = _beta_fit(beta, options, balanced)

    # Centre of mass distance from the bar (the components can only touch where it is 0).
    mass = params.g * (params.m1 + params.m2)
    r_cm = np.sqrt(np.maximum(d * d + e * e + 2 * d * e * np.cos(th2), 0.0)) / mass
    hang_wrapped = wrap_angle(hang["theta1"] + hang["theta2"] / 2 - np.pi)

    data = {
        "inverted": components["inverted"],
        "hanging": components["hanging"],
        "residual": residuals,
        "residual_max": max(residuals.values()),
        "printed_equations": _printed_equations(d, e, inv, hang, th2),
        "theta1_range": [float(inv["theta1"].min()), float(inv["theta1"].max())],
        "theta1_range_closed_form": _theta1_range_closed_form(d, e),
        "theta1_gap": gap,
        "theta1_coverage": coverage,
        "coefficients": {**{k: float(co_exact[k]) for k in ("a", "b", "c")}, "d": d, "e": e},
        "d_equals_e": bool(balanced),
        "connected": comp_count["count"] == 1,
        "components": comp_count,
        "cm_distance_min": float(r_cm.min()),
        "cm_distance_min_closed_form": abs(d - e) / mass,
        "theta2_pi_line_residual": float(line["residual"].max()),
        "theta2_pi_line": {
            "theta1": line["theta1"],
            "residual": line["residual"],
            "is_equilibrium": line["is_equilibrium"],
        },
        "balanced_lines": {
            "inverted_max_abs_theta1_plus_half_theta2": float(np.max(np.abs(inv["theta1"] + th2 / 2))),
            "hanging_max_abs_theta1_plus_half_theta2_minus_pi": float(np.max(np.abs(hang_wrapped))),
        },
        "symmetry_residuals": _symmetry_residuals(d, e, components),
        "beta": {"theta2": th2, "beta": b},
        "beta_slope": slope["beta_slope"],
        "beta_eq20_max_diff": slope["beta_eq20_max_diff"],
        "x2_section42_max_diff": slope["x2_section42_max_diff"],
        "beta_linear": _beta_linear(beta, slope_closed, b, th2),
        "beta_fit": fit["beta_fit"],
        "model_equations": _model_equations(),
        **_figure_data(params, beta, slope_closed, fit["alpha"], b, th2),
    }
    data = stored_form(data)
    return StageResult(data=data, claims=judge(params, options, data))


def _figure_data(params: Params, beta, slope_closed: float, alpha, b: np.ndarray, th2: np.ndarray) -> dict:
    """What Figs. 2 and 15 draw: poses on the inverted component, and the polynomials against beta on its grid."""
    pose_th1 = -np.asarray(beta(POSE_THETA2), dtype=float)
    listing = LISTING_BETA_FIT[0] * th2 + LISTING_BETA_FIT[1] * th2**3 + LISTING_BETA_FIT[2] * th2**5
    fit_values = alpha[0] * th2 + alpha[1] * th2**3 + alpha[2] * th2**5
    return {
        "poses": {"theta2": POSE_THETA2, "theta1": pose_th1, **link_positions(params, pose_th1, POSE_THETA2)},
        "beta_curves": {
            "theta2": th2,
            "tangent": slope_closed * th2,
            "fit": fit_values,
            "fit_minus_beta": fit_values - b,
            "listing": listing,
            "listing_minus_beta": listing - b,
        },
    }


def _components(fields, e: float, b: np.ndarray, th2: np.ndarray) -> tuple[dict, dict]:
    """theta1 = -beta (inverted) and pi - beta (hanging) with the trim u0 = -e sin(th1 + th2), and max |f + g u0|."""
    from acrobotctl.model.linearization import wrap_angle

    components = {}
    residuals = {}
    for name, th1 in (("inverted", -b), ("hanging", wrap_angle(np.pi - b))):
        trim = -e * np.sin(th1 + th2)
        res = max(
            float(np.max(np.abs(fields.rhs(np.array([a1, a2, 0.0, 0.0]), u))))
            for a1, a2, u in zip(th1, th2, trim, strict=False)
        )
        components[name] = {"theta2": th2, "theta1": th1, "trim": trim}
        residuals[name] = res
    return components, residuals


def _printed_equations(d: float, e: float, inv: dict, hang: dict, th2: np.ndarray) -> dict:
    """The memo's printed pair (u0 = +e sin(th1 + th2), d sin th2 = -e sin(th1 + th2)) on the computed set."""
    both1 = np.concatenate([inv["theta1"], hang["theta1"]])
    both2 = np.concatenate([th2, th2])
    return {
        "condition_residual_max": float(np.max(np.abs(d * np.sin(both2) + e * np.sin(both1 + both2)))),
        "trim_difference_max": float(
            np.max(np.abs(e * np.sin(both1 + both2) - np.concatenate([inv["trim"], hang["trim"]])))
        ),
        "corrected_condition_residual_max": float(np.max(np.abs(d * np.sin(both1) + e * np.sin(both1 + both2)))),
    }


def _theta2_pi_line(fields, d: float, e: float, inv: dict, hang: dict) -> dict:
    """The line theta2 = +-pi sampled in theta1: residuals, which samples are equilibria, and V there."""
    from acrobotctl.model.linearization import wrap_angle

    # The curves' end points are included, so that coincidences with the curves are exact.
    ends = [float(wrap_angle(c["theta1"][k])) for c in (inv, hang) for k in (0, -1)]
    th1_line = np.unique(np.round(np.concatenate([np.linspace(-np.pi, np.pi, 73)[:-1], ends]), 15))
    line_residuals = np.array(
        [float(np.max(np.abs(fields.rhs(np.array([a1, np.pi, 0.0, 0.0]), -e * np.sin(a1 + np.pi))))) for a1 in th1_line]
    )
    return {
        "theta1": th1_line,
        "residual": line_residuals,
        "is_equilibrium": line_residuals < RESIDUAL_TOL,
        # V: the centre of mass height times g (m1 + m2).
        "height": d * np.cos(th1_line) + e * np.cos(th1_line + np.pi),
    }


def _component_count(inv: dict, hang: dict, th2: np.ndarray, line: dict) -> dict:
    """Components of the equilibrium set, counted on the samples (neighbours along each curve + coincident points)."""
    from acrobotctl.model.linearization import count_components

    th1_line, line_is_eq = line["theta1"], line["is_equilibrium"]
    return count_components(
        [
            {"label": "inverted", "theta1": inv["theta1"], "theta2": th2, "keep": np.ones_like(th2, bool)},
            {"label": "hanging", "theta1": hang["theta1"], "theta2": th2, "keep": np.ones_like(th2, bool)},
            {
                "label": "theta2 = pi line",
                "theta1": np.append(th1_line, th1_line[0] + 2 * np.pi),
                "theta2": np.full(len(th1_line) + 1, np.pi),
                "keep": np.append(line_is_eq, line_is_eq[0]),
            },
        ]
    )


def _theta1_coverage(d: float, e: float, inv: dict, line: dict) -> tuple[dict, list]:
    """The theta1 the acrobot can hold with its centre of mass at or above the bar, and the "gap" of Section 2.

    Covered: the inverted curve, and the points of the theta2 = pi line that are equilibria with V >= 0.
    """
    from acrobotctl.model.linearization import wrap_angle

    held = line["is_equilibrium"] & (line["height"] >= -RESIDUAL_TOL * max(d, e))
    covered = np.concatenate([inv["theta1"], line["theta1"][held]])
    covered = np.sort(wrap_angle(covered))
    spacing = np.diff(np.append(covered, covered[0] + 2 * np.pi))
    k = int(np.argmax(spacing))
    coverage = {
        "largest_uncovered_interval": [float(covered[k]), float(covered[k] + spacing[k])],
        "largest_uncovered_width": float(spacing[k]),
        "gap_min_width": GAP_MIN_WIDTH,
        "covered_by": "inverted curve, and points of the theta2 = pi line that are equilibria with the "
        "centre of mass at or above the bar",
    }
    has_gap = coverage["largest_uncovered_width"] > GAP_MIN_WIDTH
    lo, hi = coverage["largest_uncovered_interval"]
    # A gap across theta1 = pi is given as its two pieces in [-pi, pi].
    gap = [[lo, math.pi], [-math.pi, hi - 2 * math.pi]] if has_gap and hi > math.pi else ([[lo, hi]] if has_gap else [])
    return coverage, gap


def _theta1_range_closed_form(d: float, e: float) -> list[float]:
    """[-w, w], the theta1 of the inverted curve: w = asin(e/d) for d > e, pi/2 for d = e, pi for d < e."""
    if d > e:
        half_width = math.asin(e / d)
    elif d == e:
        half_width = math.pi / 2
    else:
        half_width = math.pi
    return [-half_width, half_width]


def _symmetry_residuals(d: float, e: float, components: dict) -> dict:
    """The equilibrium condition's residual of each candidate map applied to both components."""
    maps = {
        "(-th1, -th2)": lambda a1, a2: (-a1, -a2),
        "(pi + th1, pi + th2)": lambda a1, a2: (np.pi + a1, np.pi + a2),
        "(pi + th1, pi - th2)": lambda a1, a2: (np.pi + a1, np.pi - a2),
        "(pi - th1, pi + th2)": lambda a1, a2: (np.pi - a1, np.pi + a2),
        "(pi - th1, pi - th2)": lambda a1, a2: (np.pi - a1, np.pi - a2),
        "(pi + th1, th2)": lambda a1, a2: (np.pi + a1, a2),
        "(pi - th1, -th2)": lambda a1, a2: (np.pi - a1, -a2),
    }
    symmetry = {}
    for label, fn in maps.items():
        worst = 0.0
        for comp in components.values():
            a1, a2 = fn(comp["theta1"], comp["theta2"])
            worst = max(worst, float(np.max(np.abs(-d * np.sin(a1) - e * np.sin(a1 + a2)))))
        symmetry[label] = worst
    return symmetry


def _beta_slope(params: Params, beta, d: float, e: float, b: np.ndarray, th2: np.ndarray) -> dict:
    """beta'(0) three ways (closed form, central difference, the memo's), and beta against eq. (20) and Section 4.2."""
    from acrobotctl.model.acrobot import beta_derivatives, theta2

    derivs = beta_derivatives(params, order=1)
    slope_closed = float(derivs[1].subs(theta2, 0))
    h = 1e-5
    slope_numeric = float((beta(h) - beta(-h)) / (2 * h))
    l1, l2, m1, m2 = params.l1, params.l2, params.m1, params.m2
    slope_memo = l2 * m2 / (l1 * m1 + (l1 + l2) * m2)
    printed20 = beta_printed_eq20(params, th2)
    ok20 = np.isfinite(printed20)
    eq20_diff = float(np.max(np.abs(printed20[ok20] - b[ok20]))) if ok20.any() else None
    sec42 = e * np.sin(th2) / np.sqrt(np.maximum(d * d + e * e + 2 * d * e * np.cos(th2), 1e-300))
    sec42_diff = float(np.max(np.abs(np.where(ok20, sec42 - b, 0.0))))
    return {
        "beta_slope": {"numeric": slope_numeric, "closed_form": slope_closed, "memo": slope_memo},
        "beta_eq20_max_diff": eq20_diff,
        "x2_section42_max_diff": sec42_diff,
    }


def _beta_linear(beta, slope_closed: float, b: np.ndarray, th2: np.ndarray) -> dict:
    """Fig. 15: beta against the straight line of slope beta'(0) on |theta2| < pi/2 (and the least-squares line)."""
    xl = np.linspace(-np.pi / 2, np.pi / 2, 2001)
    bl = np.asarray(beta(xl), dtype=float)
    lsq_slope = float(np.dot(xl, bl) / np.dot(xl, xl))
    err_tangent = np.abs(bl - slope_closed * xl)
    return {
        "range": [-math.pi / 2, math.pi / 2],
        "samples": len(xl),
        "slope": slope_closed,
        "max_abs_error": float(err_tangent.max()),
        "at_theta2": float(xl[int(np.argmax(err_tangent))]),
        "max_abs_beta": float(np.max(np.abs(bl))),
        "lsq_slope": lsq_slope,
        "lsq_max_abs_error": float(np.max(np.abs(bl - lsq_slope * xl))),
        "max_abs_error_whole_circle": float(np.max(np.abs(b - slope_closed * th2))),
    }


def _beta_fit(beta, options, balanced: bool) -> dict:
    """The odd quintic alpha1 x + alpha3 x^3 + alpha5 x^5 of beta on [-R, R], and the search for the listing's R."""
    search = search_fit_range(beta)
    if options.fit_range is not None:
        fit_range, range_source = options.fit_range, "option fit_range"
    elif balanced:
        # beta = theta2/2 exactly: every range gives (1/2, 0, 0); the listing's values are not for this set.
        fit_range, range_source = math.pi, "whole circle (beta is linear for d = e)"
    else:
        fit_range, range_source = search["best_range"], "search (closest to the listing)"
    alpha = odd_quintic_fit(beta, fit_range)
    xf = np.linspace(-fit_range, fit_range, 2001)
    fit_err = np.abs(alpha[0] * xf + alpha[1] * xf**3 + alpha[2] * xf**5 - beta(xf))
    return {
        "alpha": alpha,
        "beta_fit": {
            "alpha1": float(alpha[0]),
            "alpha3": float(alpha[1]),
            "alpha5": float(alpha[2]),
            "range": [-fit_range, fit_range],
            "method": f"continuous least squares on [-R, R], Gauss-Legendre quadrature with {FIT_QUADRATURE_NODES} nodes",
            "max_abs_error": float(fit_err.max()),
            "range_source": range_source,
            "search": search,
        },
    }


def _model_equations() -> dict:
    """The printed eqs. (1)-(3) against the Lagrangian M, C, G of the model (symbolic in a..e)."""
    import sympy as sp

    from acrobotctl.model.acrobot import lagrangian_terms, memo_coefficients, theta1, theta1dot, theta2, theta2dot

    co = memo_coefficients()
    a, b, c, d, e = (co[k] for k in "abcde")
    s2, c2 = sp.sin(theta2), sp.cos(theta2)
    printed = {
        "M": sp.Matrix([[a + b + 2 * c * c2, b + c * c2], [b + c * c2, b]]),
        "C": sp.Matrix([[-c * s2 * theta2dot, -c * s2 * (theta1dot + theta2dot)], [c * s2 * theta1dot, 0]]),
        "G": sp.Matrix([-d * sp.sin(theta1) - e * sp.sin(theta1 + theta2), e * sp.sin(theta1 + theta2)]),
    }
    derived = dict(zip("MCG", lagrangian_terms(), strict=False))
    # "M is uniformly positive definite": det M = ab - c^2 cos^2 th2 >= ab - c^2 = m1 m2 l1^2 l2^2 > 0, M22 > 0.
    detM = derived["M"].det()
    identity = sp.simplify(sp.expand_trig(detM - (a * b - c**2 * sp.cos(theta2) ** 2))) == 0
    bound = sp.factor(sp.simplify(a * b - c**2))
    out = {
        "M_positive_definite": {
            "det_M": "a b - c^2 cos^2 theta2" if identity else str(detM),
            "lower_bound": str(bound),
            "M22": str(derived["M"][1, 1]),
            "det_identity_holds": bool(identity),
            "lower_bound_positive": bool(bound.is_positive),
            "M22_positive": bool(derived["M"][1, 1].is_positive),
        }
    }
    for key in "MCG":
        diff = (derived[key] - printed[key]).applyfunc(lambda v: sp.simplify(sp.expand_trig(v)))
        out[key] = {
            "derived_minus_printed": [[str(v) for v in row] for row in diff.tolist()],
            "difference_is_zero": bool(diff == sp.zeros(*diff.shape)),
        }
    return out


compute = compute_equilibrium_set

_EQ_TEXT = {
    "M": "[[a + b + 2c cos th2, b + c cos th2], [b + c cos th2, b]]",
    "C": "[[-c sin th2 th2dot, -c sin th2 (th1dot + th2dot)], [c sin th2 th1dot, 0]]",
    "G": "[-d sin th1 - e sin(th1 + th2), e sin(th1 + th2)]",
}
# The maps the memo asserts (Section 2): (-th1, -th2) and (pi +- th1, pi +- th2).
MEMO_SYMMETRIES = (
    "(-th1, -th2)",
    "(pi + th1, pi + th2)",
    "(pi + th1, pi - th2)",
    "(pi - th1, pi + th2)",
    "(pi - th1, pi - th2)",
)


def judge(params: Params, options, data: dict) -> list[Claim]:
    """Every claim of the stage, judged from the artifact's data alone (no computation beyond comparisons).

    Parameters
    ----------
    params : Params
        The physical parameters (unused: the data holds everything judged).
    options : EquilibriumOptions
        This stage's options (unused).
    data : dict
        The artifact's data, as :func:`compute_equilibrium_set` stores it.

    Returns
    -------
    list of Claim
        The printed eqs. (1)-(3), then the equilibrium set (Section 2), then beta (Appendix A,
        the listings).
    """
    return _model_claims(data) + _claims(params, data)


def _model_claims(data: dict) -> list[Claim]:
    me = data["model_equations"]
    pd = me["M_positive_definite"]
    out = [
        Claim(
            id="equilibrium.model_M_positive_definite",
            memo="M is the (uniformly positive definite) inertia tensor",
            computed={"det_M": pd["det_M"], "lower_bound": pd["lower_bound"], "M22": pd["M22"]},
            agrees=bool(pd["det_identity_holds"] and pd["lower_bound_positive"] and pd["M22_positive"]),
            note="det M = ab - c^2 cos^2 th2 >= ab - c^2 = m1 m2 l1^2 l2^2 > 0 and M22 = b > 0, uniformly in theta.",
            where="Section 2, after eq. (1)",
            kind="memo",
            basis=(
                "model_equations.M_positive_definite.det_identity_holds",
                "model_equations.M_positive_definite.lower_bound_positive",
                "model_equations.M_positive_definite.M22_positive",
            ),
        )
    ]
    for key, eq in (("M", "1"), ("C", "2"), ("G", "3")):
        ok = bool(me[key]["difference_is_zero"])
        note = (
            "The second row is wrong in sign: with V = d cos th1 + e cos(th1 + th2) (acrobot.m's v[q], "
            "G = Jac[v[q], q]) G2 = dV/dth2 = -e sin(th1 + th2). The derived sign reproduces the printed A "
            "of Section 3.1 and the Drake/Gymnasium accelerations (tests/data); the printed one does not."
            if not ok
            else "Lagrangian of the point-mass acrobot (Hessian of T, Christoffel symbols, dV/dtheta)."
        )
        out.append(
            Claim(
                id=f"equilibrium.model_eq{eq}_{key}",
                memo=_EQ_TEXT[key],
                computed={"derived_minus_printed": me[key]["derived_minus_printed"]},
                agrees=ok,
                note=note,
                where=f"Section 2, eq. ({eq})",
                tolerance="symbolic (sympy.simplify of the difference)",
                affects="" if ok else "trim sign, A matrix, everything downstream",
                kind="memo",
                basis=(f"model_equations.{key}.difference_is_zero",),
            )
        )
    return out


def _claims(params: Params, data: dict) -> list[Claim]:
    """The claims on the equilibrium set (Section 2) and on beta (Appendix A, the listings), in that order."""
    return _claims_equilibrium_set(data) + _claims_theta1(data) + _claims_beta(data) + _claims_beta_fit(data)


def _claims_equilibrium_set(data: dict) -> list[Claim]:
    """Section 2: the equilibrium equations, the set's components, and its symmetries."""
    d, e = data["coefficients"]["d"], data["coefficients"]["e"]
    balanced = bool(data["d_equals_e"])
    sym = data["symmetry_residuals"]
    pe = data["printed_equations"]
    comps = data["components"]
    printed_ok = pe["condition_residual_max"] < RESIDUAL_TOL and pe["trim_difference_max"] < RESIDUAL_TOL
    expected_components = 1 if balanced else 2
    memo_sym_ok = all(sym[k] < SYMMETRY_TOL for k in MEMO_SYMMETRIES)
    return [
        Claim(
            id="equilibrium.equations",
            memo={"u0": "e sin(theta1 + theta2)", "condition": "d sin theta2 = -e sin(theta1 + theta2)"},
            computed={
                "u0": "-e sin(theta1 + theta2)",
                "condition": "d sin theta1 = -e sin(theta1 + theta2)",
                "printed condition, max |d sin th2 + e sin(th1 + th2)| on the set": pe["condition_residual_max"],
                "printed trim, max |e sin(th1 + th2) - u0|": pe["trim_difference_max"],
                "residual_max": data["residual_max"],
            },
            agrees=bool(printed_ok),
            note=("" if printed_ok else "Both printed equations are wrong. ")
            + (
                "With thetadot = 0, f + g u0 = 0 is G(theta) = (0, u0) with G = dV/dtheta, V = d cos th1 + "
                "e cos(th1 + th2): the first row gives d sin th1 = -e sin(th1 + th2) (the memo has th2 for th1) "
                "and the second gives u0 = G2 = -e sin(th1 + th2) (the memo's sign follows its wrong eq. (3)). "
                "On the computed set (where f + g u0 vanishes to "
                f"{data['residual_max']:.3g}) the printed condition leaves {pe['condition_residual_max']:.4g} "
                f"and the printed trim differs by up to {pe['trim_difference_max']:.4g} N m."
            ),
            where="Section 2, equilibrium equations after eq. (4)",
            tolerance=RESIDUAL_TOL,
            affects="trim u0 along the manifold (controllability, output, controllers)",
            kind="memo",
            basis=("printed_equations.condition_residual_max", "printed_equations.trim_difference_max"),
        ),
        Claim(
            id="equilibrium.connected_iff_d_eq_e",
            memo="if d = e the equilibrium set has one connected component, otherwise two (above / below the bar)",
            computed={
                "d": d,
                "e": e,
                "d_equals_e": balanced,
                "components counted": comps["count"],
                "curves of each component": comps["curves"],
                "cm_distance_min": data["cm_distance_min"],
                "theta2_pi_line_residual": data["theta2_pi_line_residual"],
            },
            agrees=bool(comps["count"] == expected_components),
            note=(
                "Counted on the samples (union-find: neighbours along the inverted curve, the hanging curve and the "
                "points of the line theta2 = pi that are equilibria, and coincident points of the torus): "
                f"{comps['count']} component(s), {comps['curves']}; the memo's rule gives {expected_components} for "
                f"d {'=' if balanced else '!='} e. Why: the two curves can only meet where the centre of mass is at "
                "the bar; its distance sqrt(d^2 + e^2 + 2de cos th2)/(g(m1+m2)) >= |d - e|/(g(m1+m2)) is zero only "
                "for d = e at th2 = +-pi, where (e - d) sin th1 = 0 also makes the whole line th2 = +-pi equilibria."
            ),
            where="Section 2, paragraph after the trim",
            tolerance="component count (exact)",
            kind="memo",
            basis=("components.count", "d_equals_e"),
        ),
        Claim(
            id="equilibrium.symmetry",
            memo="if (th1, th2) is an equilibrium then so are (-th1, -th2) and (pi +- th1, pi +- th2)",
            computed={
                "max |G1| after the map": sym,
                "true symmetries": [k for k, v in sym.items() if v < SYMMETRY_TOL],
            },
            agrees=bool(memo_sym_ok),
            note=(
                "(-th1, -th2) holds (G is odd). The four maps (pi +- th1, pi +- th2) do not: on the set, "
                "G1(pi + th1, pi + th2) = d sin th1 - e sin(th1 + th2) = 2 d sin th1, which is not zero "
                f"(max {sym['(pi + th1, pi + th2)']:.4g} here). The true extra symmetries are (th1 + pi, th2), which "
                "swaps the inverted and hanging components, and (pi - th1, -th2)."
            ),
            where="Section 2, Fig. 3",
            tolerance=SYMMETRY_TOL,
            kind="memo",
            basis=tuple(f"symmetry_residuals.{k}" for k in MEMO_SYMMETRIES),
        ),
    ]


def _claims_theta1(data: dict) -> list[Claim]:
    """Section 2, Fig. 4: the gap in theta1 (UCB) or its absence (balanced), and the sampled theta1 range."""
    balanced = bool(data["d_equals_e"])
    cov = data["theta1_coverage"]
    has_gap = cov["largest_uncovered_width"] > cov["gap_min_width"]
    if balanced:
        gap_memo = (
            "(balanced set) the centre of mass is at the bar on theta2 = +-pi, 'and hence every value of "
            "theta1 corresponds to an equilibrium configuration': no gap in theta1"
        )
    else:
        gap_memo = "there is a gap in the range of theta1 for which the 'actual' (UCB) system may be balanced"
    return [
        Claim(
            id="equilibrium.theta1_gap",
            memo=gap_memo,
            computed={
                "largest uncovered theta1 interval": cov["largest_uncovered_interval"],
                "width": cov["largest_uncovered_width"],
                "gap": data["theta1_gap"],
                "inverted theta1 range": data["theta1_range"],
            },
            agrees=bool(has_gap != balanced),
            note=(
                "Measured on the computed set: the theta1 values held with the centre of mass at or above the bar (the "
                "inverted curve, plus the equilibria of the line theta2 = pi with V >= 0) are sorted round the circle and "
                f"the widest interval between neighbours is {cov['largest_uncovered_width']:.4g} rad; a gap is an "
                f"interval wider than {cov['gap_min_width']} rad (the sampling leaves at most ~0.09 rad). "
                "Closed form: on the inverted curve theta1 = -beta(theta2) and |beta| <= asin(e/d) when d > e "
                "(UCB: asin(0.8) = 0.9273 rad); for d = e the line theta2 = +-pi holds every theta1."
            ),
            where="Section 2, end; Fig. 4",
            tolerance=cov["gap_min_width"],
            kind="memo",
            basis=("theta1_coverage.largest_uncovered_width",),
        ),
        Claim(
            id="equilibrium.theta1_range_closed_form",
            memo="(check) the sampled theta1 range of the inverted curve equals the closed form +-asin(e/d) (d > e), "
            "+-pi/2 (d = e)",
            computed={
                "theta1_range": data["theta1_range"],
                "theta1_range_closed_form": data["theta1_range_closed_form"],
            },
            agrees=bool(
                abs(data["theta1_range"][1] - data["theta1_range_closed_form"][1]) < 1e-3
                and abs(data["theta1_range"][0] - data["theta1_range_closed_form"][0]) < 1e-3
            ),
            note="To the sampling resolution (1e-3 rad).",
            where="Section 2, Fig. 4",
            tolerance=1e-3,
            kind="check",
            basis=("theta1_range",),
        ),
    ]


def _claims_beta(data: dict) -> list[Claim]:
    """Appendix A and Section 4.2: eq. (20), the printed x2, beta's slope at 0, and Fig. 15's linear beta."""
    d, e = data["coefficients"]["d"], data["coefficients"]["e"]
    balanced = bool(data["d_equals_e"])
    eq20 = data["beta_eq20_max_diff"]
    slope = data["beta_slope"]
    bl = data["beta_linear"]
    return [
        Claim(
            id="equilibrium.beta_eq20",
            memo="beta = asin(m2 l2 sin th2 / sqrt(l2^2 m2^2 + (m1+m2)^2 l1^2 + 2 l1 l2 m2 (m1+m2) cos th2))",
            computed={"max |eq20 - atan2 form|": eq20},
            agrees=bool(eq20 is not None and eq20 < 1e-9 and d >= e),
            note=(
                "eq. (20) equals beta = atan2(e sin th2, d + e cos th2) on the branch d + e cos th2 >= 0, which holds "
                "everywhere when d >= e (both Table 1 sets); for e > d the printed arcsin takes the wrong branch where "
                "|th2| > acos(-d/e). Points where the root vanishes (d = e, th2 = +-pi) are excluded."
            ),
            where="Appendix A, eq. (20)",
            tolerance=1e-9,
            kind="memo",
            basis=("beta_eq20_max_diff",),
        ),
        Claim(
            id="equilibrium.x2_section42",
            memo="x2 = theta1 + e sin th2 / sqrt(d^2 + e^2 + 2 e d cos th2)",
            computed={"max |printed - (theta1 + beta)|": data["x2_section42_max_diff"]},
            agrees=bool(data["x2_section42_max_diff"] < 1e-9),
            note=(
                "The printed x2 adds sin(beta), not beta: e sin th2 / sqrt(d^2 + e^2 + 2ed cos th2) is the sine of the "
                "centre-of-mass angle (law of sines, Appendix A). The arcsin of eq. (20) is missing; the correct "
                "coordinate is x2 = theta1 + beta(theta2). For the balanced set the printed formula gives "
                "theta1 + sin(theta2/2), not the theta1 + theta2/2 the memo uses in Fig. 9."
            ),
            where="Section 4.2, change of coordinates",
            tolerance=1e-9,
            affects="balancing coordinates (output function, controllers)",
            kind="memo",
            basis=("x2_section42_max_diff",),
        ),
        Claim(
            id="equilibrium.beta_slope",
            memo="slope of beta at 0 = l2 m2 / (l1 m1 + (l1 + l2) m2)",
            computed=slope,
            agrees=bool(
                abs(slope["memo"] - slope["closed_form"]) < SLOPE_TOL
                and abs(slope["numeric"] - slope["closed_form"]) < 1e-8
            ),
            note="beta'(0) = e/(d + e) = m2 l2/((m1 + m2) l1 + m2 l2), the memo's formula; the central difference "
            "(h = 1e-5) agrees to O(h^2).",
            where="Appendix A, after Fig. 15",
            tolerance=SLOPE_TOL,
            kind="memo",
            basis=("beta_slope.numeric", "beta_slope.closed_form"),
        ),
        Claim(
            id="equilibrium.beta_linear_fig15",
            memo="for theta2 < pi/2, beta is well approximated by a simple linear function (Fig. 15, UCB)"
            + (" (here: balanced set, where beta = theta2/2)" if balanced else ""),
            computed={
                "max |beta - beta'(0) theta2| on |theta2| <= pi/2": bl["max_abs_error"],
                "at theta2": bl["at_theta2"],
                "max |beta| there": bl["max_abs_beta"],
                "least-squares slope": bl["lsq_slope"],
                "its max error": bl["lsq_max_abs_error"],
                "max error of the same line on the whole circle": bl["max_abs_error_whole_circle"],
            },
            agrees=bool(bl["max_abs_error"] <= BETA_LINEAR_TOL),
            note=(
                "Measured with the memo's own line, the tangent of slope beta'(0) = e/(d + e), on 2001 points of "
                f"|theta2| <= pi/2: the largest deviation is {bl['max_abs_error']:.3g} rad at theta2 = "
                f"{bl['at_theta2']:.3g} (beta itself reaches {bl['max_abs_beta']:.3g} there); 'well approximated' is "
                f"read as within {BETA_LINEAR_TOL} rad (under 3 % of the plotted range of beta, below what Fig. 15 "
                "can show). The same line is far off on the whole circle "
                f"({bl['max_abs_error_whole_circle']:.3g} rad), so the restriction to |theta2| < pi/2 matters."
            ),
            where="Appendix A, Fig. 15",
            tolerance=BETA_LINEAR_TOL,
            kind="memo",
            basis=("beta_linear.max_abs_error",),
        ),
    ]


def _claims_beta_fit(data: dict) -> list[Claim]:
    """The listings' beta: linear for the balanced set (balance.m), the odd quintic fit otherwise."""
    return _claims_balanced(data) if data["d_equals_e"] else _claims_beta_fit_listing(data)


def _claims_balanced(data: dict) -> list[Claim]:
    """Balanced set (d = e): the three lines of equilibria, and beta = theta2/2 (balance.m)."""
    fit = data["beta_fit"]
    search = fit["search"]
    lines = data["balanced_lines"]
    values = {
        "inverted max |theta1 + theta2/2|": lines["inverted_max_abs_theta1_plus_half_theta2"],
        "hanging max |wrap(theta1 + theta2/2 - pi)|": lines["hanging_max_abs_theta1_plus_half_theta2_minus_pi"],
        "theta2 = pi line residual": data["theta2_pi_line_residual"],
    }
    return [
        Claim(
            id="equilibrium.balanced_set",
            memo="balanced values: equilibria are theta1 + theta2/2 = 0, theta1 + theta2/2 = pi, and theta2 = +-pi",
            computed=values,
            agrees=all(abs(v) < 1e-9 for v in values.values()),
            note="For d = e, beta = atan2(sin th2, 1 + cos th2) = th2/2, and on th2 = +-pi every theta1 is an equilibrium.",
            where="Section 2, after Table 1",
            tolerance=1e-9,
            kind="memo",
            basis=(
                "balanced_lines.inverted_max_abs_theta1_plus_half_theta2",
                "balanced_lines.hanging_max_abs_theta1_plus_half_theta2_minus_pi",
                "theta2_pi_line_residual",
            ),
        ),
        Claim(
            id="equilibrium.beta_linear_balanced",
            memo="balance.m: for the balanced parameters the balancing angle is linear, beta = l2 m2 th2/(l1 m1 + (l1 + l2) m2) = th2/2",
            computed={
                "alpha1": fit["alpha1"],
                "alpha3": fit["alpha3"],
                "alpha5": fit["alpha5"],
                "fit_max_abs_error": fit["max_abs_error"],
            },
            agrees=bool(abs(fit["alpha1"] - 0.5) < 1e-9 and abs(fit["alpha3"]) < 1e-9 and abs(fit["alpha5"]) < 1e-9),
            note=(
                "The odd quintic fit of beta returns (1/2, 0, 0) exactly because beta = th2/2 for d = e. The listing's "
                "alpha = ({:g}, {:g}, {:g}) are UCB values and are not compared for this set ".format(*LISTING_BETA_FIT)
                + f"(the closest any range gets is a relative error of {search['max_rel_error']:.3g})."
            ),
            where="balance.m; approximate.m, schedule.m",
            tolerance=1e-9,
            kind="memo",
            basis=("beta_fit.alpha1", "beta_fit.alpha3", "beta_fit.alpha5"),
        ),
    ]


def _claims_beta_fit_listing(data: dict) -> list[Claim]:
    """d != e: the listing's alpha1, alpha3, alpha5 against a continuous least-squares fit of beta."""
    fit = data["beta_fit"]
    search = fit["search"]
    slope = data["beta_slope"]
    return [
        Claim(
            id="equilibrium.beta_fit_listing",
            memo={
                "alpha1": LISTING_BETA_FIT[0],
                "alpha3": LISTING_BETA_FIT[1],
                "alpha5": LISTING_BETA_FIT[2],
                "range": "not stated",
            },
            computed={
                "alpha1": fit["alpha1"],
                "alpha3": fit["alpha3"],
                "alpha5": fit["alpha5"],
                "range": fit["range"],
                "rel_errors": search["rel_errors"],
                "exact_slope": slope["closed_form"],
            },
            agrees=bool(search["max_rel_error"] < 1e-3),
            note=(
                f"A continuous least-squares odd quintic fit of beta on |theta2| <= {search['best_range']:.6f} rad "
                f"({math.degrees(search['best_range']):.2f} deg) reproduces the listing's three coefficients to a relative "
                f"error of {search['max_rel_error']:.2g} (alpha1, alpha3, alpha5: "
                + ", ".join(f"{v:.2g}" for v in search["rel_errors"])
                + "); the memo does not say how the values were "
                "obtained. alpha1 is not the slope beta'(0) = e/(d+e): the fit trades slope for range. Only the UCB "
                "parameters are expected to match (compare.m uses real[])."
            ),
            where="approximate.m and schedule.m, Params alpha1, alpha3, alpha5",
            tolerance=1e-3,
            kind="memo",
            basis=("beta_fit.search.max_rel_error",),
        ),
    ]


def summarize(artifact) -> str:
    """Readable summary for stdout.

    Parameters
    ----------
    artifact : EquilibriumManifold
        This stage's artifact.

    Returns
    -------
    str
        The sampling, d and e with the component count, the residual, the theta1 range and gap,
        beta'(0) and the beta fit, and the claims' tally (several lines, no final newline).
    """
    meta = artifact.meta
    fit = artifact.beta_fit
    slope = artifact.beta_slope
    lo, hi = artifact.theta1_range
    lines = [
        f"equilibrium set ({meta['params_name']}): {len(artifact.inverted['theta2'])} samples of theta2 in [-pi, pi]",
        f"  d = {artifact.coefficients['d']:.6g}, e = {artifact.coefficients['e']:.6g}: "
        + ("one connected component (d = e)" if artifact.connected else "two components (d != e)"),
        f"  residual max |f + g u0| = {artifact.residual_max:.3g}",
        f"  inverted theta1 range [{lo:.6f}, {hi:.6f}] rad"
        + (f"; gap |theta1| > {artifact.theta1_range_closed_form[1]:.6f}" if artifact.theta1_gap else "; no gap"),
        f"  beta'(0) = {slope['closed_form']:.10g} (memo formula {slope['memo']:.10g}, numeric {slope['numeric']:.10g})",
        f"  beta fit on [{fit['range'][0]:.6f}, {fit['range'][1]:.6f}]: alpha1 = {fit['alpha1']:.6g}, "
        f"alpha3 = {fit['alpha3']:.6g}, alpha5 = {fit['alpha5']:.6g}",
    ]
    lines.append(claims_summary(artifact.claims))
    return "\n".join(lines)
