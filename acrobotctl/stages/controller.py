r"""Stage ``synthesize``: the tracking controllers of Section 5 (linear.m, schedule.m, approximate.m).

Every controller has the form of the tracking law (17) for n = 4,

    u = ( -L_f phi4 + y_d'''' + sum_{i=0}^{3} alpha_i (y_d^(i) - phi_{i+1}) ) / L_g phi4,

with alpha_i the coefficients of the requested closed-loop polynomial (18),
s^4 + alpha_3 s^3 + ... + alpha_0 = prod (s - p_k). The listings name them
K1 = alpha_0, ..., K4 = alpha_3 (150.0625, 171.5, 73.5, 14 for four poles at -3.5).
The controllers differ only in the coordinates phi = (phi1, ..., phi4) and in how
L_f phi4, L_g phi4 are approximated:

``linear`` (linear.m)
    Jacobian linearization at the upright point in the ORIGINAL coordinates,
    A0 = d(f + g u)/dx (0), b0 = g(0), c0 = d h/dx (0) with h composed with the
    balancing transform; z = (c0 x, c0 A0 x, c0 A0^2 x, c0 A0^3 x),
    u = (-c0 A0^4 x + v) / (c0 A0^3 b0). No trim: it cannot hold the acrobot at an
    equilibrium other than the upright one (Section 5.2).
``schedule`` (schedule.m)
    phi1 = h, phi_i = L_f phi_(i-1), each truncated to first order in (x2, x3, x4)
    and exact in x1; the same truncation for L_g phi4 (the listing's ``ay``) and
    L_f phi4 (``by``).
``nonlinear`` (approximate.m, read together with Section 5's text)
    phi1 = h, phi_i = horule(L_f phi_(i-1)), i = 2..4 (approximate.m's
    ``horule = {y2 y3 -> 0, y2 y4 -> 0, y3 y4 -> 0, y2^2 -> 0, y3^2 -> 0, y4^2 -> 0}``
    after ``Expand``: it kills the bare polynomial monomials of degree >= 2 in
    (x2, x3, x4), including x2 x3; ``sin x2`` is not the symbol x2, so a term such as
    x3 sin x2 survives -- exactly the text's example, "terms of the form x3 sin x2 are
    not thrown away"); L_f phi4 and L_g phi4 EXACT, as the text says ("*all*
    nonlinearities are kept in the calculations of L_f phi_n and L_g phi_n").
    The listing applies horule to ``ay`` and ``by`` as well; that is the only point
    where text and listing disagree, and the reading that agrees with both is this one.
    The untrimmed drift f is used, as the listing does: with horule the input never
    appears before phi4 (L_g phi2 = g3(x1) + c2(x1) g4(x1) = 0 exactly, because g in
    balancing coordinates depends on x1 only and c solves (14)), which is the special
    case at the end of Section 4.4.
``nonlinear-listing`` (approximate.m as printed, with ``by`` corrected)
    The same phi1..phi4; horule applied to ``ay`` = L_g phi4 and ``by`` = L_f phi4 too.
    The listing computes ``by = LieD[gy, phi4]``, i.e. L_g phi4 a second time, which
    cannot be right (then u = v/ay - 1, no drift compensation at all); we use L_f phi4.

A reading rejected: dropping only the terms of order >= 2 in the velocities (x3, x4)
and keeping x2 x3 (a literal reading of "throws away higher order terms in the system
velocities"). It contradicts the listing's horule (which kills y2 y3) and makes the
input appear in phi3 (L_g phi2 = c2'(x1) x2 g3(x1) != 0), so the untrimmed drift of the
listing would lose a first-order term; it also puts a zero of L_g phi4 within
|x2| ~ 0.1 of the manifold, where the law (17) is singular, and Fig. 9's run from
theta2 = 0.2 diverges at t ~ 0.45 s under it, while the memo shows it converging.

Beta: we use the exact centre-of-mass angle beta(x1) = atan2(e sin x1, d + e cos x1)
and its derivatives, not the listings' quintic fit (alpha1 = 0.4397, alpha3 =
0.00108799, alpha5 = -0.0018839); the size of the difference is a claim.

The derivation keeps beta abstract (Derivative(beta(x1), x1, k)), truncates at
every step (first-order Taylor coefficients in eps after x_i -> eps x_i, computed
as derivatives at 0, never by expanding), and only substitutes beta's closed form
when generating code. The generated code (``acrobotctl.model.codegen``) defines
``control(t, x, ref)``, ``output(x)`` and ``rhs(t, x, ref, out)`` in the original
coordinates with ``ref = (amplitude, omega, offset, K1, K2, K3, K4)``. The artifact keeps
it as documentation only: what ``simulate`` and ``roa`` execute is regenerated from the
parameters (``acrobotctl.model.controllers.closed_loop_source``: in-process memo, a private
code cache keyed on the derivation's inputs, or the derivation itself), never text read from
a results folder. The derivations and the code generation live in ``acrobotctl.model.controllers``;
this module chooses between the readings, checks the closed loops and records the claims.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import sympy as sp

from acrobotctl.artifacts import Claim, StageResult, to_jsonable
from acrobotctl.config import Params
from acrobotctl.errors import StageError
from acrobotctl.model import acrobot as ac
from acrobotctl.model import codegen
from acrobotctl.model.acrobot import inverted_equilibrium as equilibrium_state
from acrobotctl.model.acrobot import physical_key as _pkey
from acrobotctl.model.controllers import (
    BAL,
    CONTROLLERS,
    KNOWN_CONTROLLERS,
    LG_MIN,
    ORIG,
    REF_FIELDS,
    ControllerDesign,
    balancing_system_cached,
    characteristic_polynomial,
    closed_loop_source,
    derive_controllers,
    format_complex,
    gains_from_poles,
    lie_along,
    linearization_at_upright,
    lqr_design,
)
from acrobotctl.model.linearization import system_for as acrobot_system
from acrobotctl.model.memo import LISTING_BETA_FIT
from acrobotctl.model.output import output_expression

STAGE_VERSION = 10  # 10: the LQR baseline (controllers.lqr)

CHECK_X1 = (0.0, 0.5, 1.0)  # equilibria x_e(x1) at which the closed-loop poles are measured
POLE_TOL = 1e-5  # relative error of characteristic-polynomial coefficients (central differences, h = 1e-6)
ZERO_TOL = 1e-10  # "the input never appears": max |L_g phi_i| over the sample box, i < 4
GAIN_PROFILE_X1 = (-2.5, 2.5, 101)  # x1 samples of the linear controller's effective gain (a figure)
MANIFOLD_X1 = (-3.0, 3.0, 601)  # x1 samples of E for L_g phi4 != 0 (controllability is lost at x1 = +-pi)

# The listings' quintic fit of beta (schedule.m / approximate.m, UCB acrobot).
MEMO_BETA_FIT = dict(zip(("alpha1", "alpha3", "alpha5"), LISTING_BETA_FIT, strict=False))
BETA_FIT_RANGE = (-math.pi / 2, math.pi / 2)  # Fig. 15: "for theta2 < pi/2, b is well approximated ..."


# --------------------------------------------------------------------------- options

# --------------------------------------------------------------------------- numerical checks


def closed_loop_jacobian(namespace: dict, x: list[float], ref: tuple, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of rhs at (t = 0, x).

    Parameters
    ----------
    namespace : dict
        A generated closed-loop module (``controllers.load_closed_loop``); its ``rhs`` is used.
    x : list of float
        State (theta1, theta2, theta1dot, theta2dot) [rad, rad, rad/s, rad/s].
    ref : tuple
        ``(amplitude, omega, offset, K1, K2, K3, K4)`` (see ``controllers.REF_FIELDS``).
    h : float
        Difference step in every state component.

    Returns
    -------
    ndarray, shape (4, 4)
        d(closed-loop rhs)/dx [1/s].
    """
    rhs = namespace["rhs"]
    J = np.zeros((4, 4))
    out_p, out_m = [0.0] * 4, [0.0] * 4
    for j in range(4):
        xp = list(x)
        xm = list(x)
        xp[j] += h
        xm[j] -= h
        rhs(0.0, xp, ref, out_p)
        rhs(0.0, xm, ref, out_m)
        J[:, j] = [(a - b) / (2 * h) for a, b in zip(out_p, out_m, strict=False)]
    return J


def pole_check(params: Params, namespace: dict, gains: dict, x1: float) -> dict:
    """Closed-loop linearization at x_e(x1) with the reference at rest (offset = h(x_e) = x1).

    Parameters
    ----------
    params : Params
        The parameter set.
    namespace : dict
        The controller's generated closed-loop module.
    gains : dict
        ``K1``..``K4`` of the law (17).
    x1 : float
        Point of the inverted equilibrium manifold [rad].

    Returns
    -------
    dict
        ``x1``; ``offset`` (h(x_e), the reference used); ``equilibrium_residual`` (max |rhs| at x_e);
        ``charpoly`` (5 coefficients of the Jacobian's characteristic polynomial, NaN if the Jacobian
        is not finite); ``eigenvalues`` (four ``[re, im]``, sorted).
    """
    x_e = equilibrium_state(params, x1)
    ref = (0.0, 1.0, float(namespace["output"](x_e)), gains["K1"], gains["K2"], gains["K3"], gains["K4"])
    out = [0.0] * 4
    namespace["rhs"](0.0, x_e, ref, out)
    J = closed_loop_jacobian(namespace, x_e, ref)
    charpoly = np.real(np.poly(J)) if np.all(np.isfinite(J)) else np.full(5, np.nan)
    eig = np.linalg.eigvals(J) if np.all(np.isfinite(J)) else np.full(4, np.nan)
    return {
        "x1": x1,
        "offset": ref[2],
        "equilibrium_residual": float(np.max(np.abs(out))),
        "charpoly": [float(c) for c in charpoly],
        "eigenvalues": [[float(e.real), float(e.imag)] for e in sorted(eig, key=lambda z: (z.real, z.imag))],
    }


def _safe_pole_check(params: Params, namespace: dict, gains: dict, x1: float) -> dict:
    """pole_check, with NaN results where the generated code hits a math error (a singular point)."""
    try:
        return pole_check(params, namespace, gains, x1)
    except (ZeroDivisionError, OverflowError, ValueError):
        return {
            "x1": x1,
            "offset": math.nan,
            "equilibrium_residual": math.nan,
            "charpoly": [math.nan] * 5,
            "eigenvalues": [[math.nan, math.nan]] * 4,
        }


def _charpoly_error(found: list, wanted: list) -> float:
    errs = [abs(a - b) / max(1.0, abs(b)) for a, b in zip(found, wanted, strict=False)]
    return math.inf if any(not math.isfinite(e) for e in errs) else max(errs)


def _numeric(expr, params, variables):
    """A math-module callable of a balancing-coordinate expression (beta substituted)."""
    return sp.lambdify(variables, ac.substitute_beta(expr, params), "math")


def _sample_box(seed: int = 3, n: int = 64) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([rng.uniform(-1.0, 1.0, n), rng.uniform(-0.5, 0.5, (n, 3))])


def lg_phi4_nearest_zero(params: Params, design: ControllerDesign) -> dict:
    """How close to the manifold the law (17) becomes singular: the smallest |x2| with L_g phi4 = 0.

    For the balancing-coordinate controllers phi4 is linear in the velocities, so L_g phi4
    depends on (x1, x2) only (evaluated at x3 = x4 = 0). Scanned on |x1| <= 1 (41 points) and
    |x2| <= 1 (401 points each side of 0); ``min_abs_x2`` is null when no sign change is found.

    Parameters
    ----------
    params : Params
        The parameter set (beta substituted for it).
    design : ControllerDesign
        The controller; for one in original coordinates L_g phi4 is a constant and nothing is scanned.

    Returns
    -------
    dict
        ``min_abs_x2`` (float [rad] or None), ``at_x1`` (the x1 [rad] where it was found, or None) and
        ``scan`` (the grid, as text).
    """
    if design.coordinates != "balancing":
        return {"min_abs_x2": None, "at_x1": None, "scan": "L_g phi4 = c0 A0^3 b0 is a constant"}
    fn = sp.lambdify((ac.x1, ac.x2), ac.substitute_beta(design.Lg_phi4.xreplace({ac.x3: 0, ac.x4: 0}), params), "numpy")
    best, at = math.inf, None
    side = np.linspace(0.0, 1.0, 401)
    x1s = np.linspace(-1.0, 1.0, 41)
    for sign in (1.0, -1.0):
        X1, X2 = np.meshgrid(x1s, sign * side, indexing="ij")
        with np.errstate(all="ignore"):
            vals = np.broadcast_to(np.asarray(fn(X1, X2), dtype=float), X1.shape)
        for i, x1 in enumerate(x1s):
            change = np.nonzero((vals[i, :-1] == 0) | (vals[i, :-1] * vals[i, 1:] < 0))[0]
            if change.size and side[change[0] + 1] < best:
                best, at = float(side[change[0] + 1]), float(x1)
    return {
        "min_abs_x2": best if math.isfinite(best) else None,
        "at_x1": at,
        "scan": "|x1| <= 1 (41 points), |x2| <= 1 (step 0.0025), x3 = x4 = 0",
    }


@lru_cache(maxsize=32)
def _lg_zero_cached(key: tuple, name: str) -> dict:
    params = Params(name="_", **dict(key))
    return lg_phi4_nearest_zero(params, derive_controllers(params)[name])


@lru_cache(maxsize=8)
def _lg_phi_i_cached(key: tuple) -> dict:
    """max |L_g phi_i| (i < 4) over the seeded sample box, per balancing controller."""
    params = Params(name="_", **dict(key))
    designs = derive_controllers(params)
    bs = balancing_system_cached(key)
    pts = _sample_box()
    out = {}
    for name in ("schedule", "nonlinear-listing", "nonlinear"):
        worst = 0.0
        for i in range(3):
            fn = _numeric(lie_along(designs[name].phi[i], bs.g), params, BAL)
            worst = max(worst, max(abs(float(fn(*p))) for p in pts))
        out[name] = worst
    return out


@lru_cache(maxsize=8)
def _lg_upright_cached(key: tuple) -> dict:
    params = Params(name="_", **dict(key))
    designs = derive_controllers(params)
    return {n: float(_numeric(designs[n].Lg_phi4, params, BAL)(0.0, 0.0, 0.0, 0.0)) for n in CONTROLLERS[1:]}


def _beta_fit_comparison(params: Params) -> dict:
    co = {k: float(v) for k, v in ac.memo_coefficients(params).items()}
    d, e = co["d"], co["e"]
    grid = np.linspace(*BETA_FIT_RANGE, 2001)
    exact = ac.beta_numeric(grid, d, e)
    a1, a3, a5 = MEMO_BETA_FIT["alpha1"], MEMO_BETA_FIT["alpha3"], MEMO_BETA_FIT["alpha5"]
    fit = a1 * grid + a3 * grid**3 + a5 * grid**5
    dexact = ac.beta_prime_numeric(grid, d, e)
    dfit = a1 + 3 * a3 * grid**2 + 5 * a5 * grid**4
    # Sensitivity of the output function to beta': c2 = (a + b + 2c cos x1) / ((b + c cos x1) - beta' (a + b +
    # 2c cos x1)) has a denominator that is a small difference, so a small slope error moves c2 a lot.
    a, b, c = co["a"], co["b"], co["c"]

    def c2(slope):
        return (a + b + 2 * c) / ((b + c) - slope * (a + b + 2 * c))

    return {
        "range": list(BETA_FIT_RANGE),
        "max_abs_beta_minus_fit": float(np.max(np.abs(exact - fit))),
        "max_abs_dbeta_minus_dfit": float(np.max(np.abs(dexact - dfit))),
        "slope_at_0_exact": e / (d + e),
        "slope_at_0_fit": a1,
        "fit": dict(MEMO_BETA_FIT),
        "c2_at_0_exact": c2(e / (d + e)),
        "c2_at_0_fit": c2(a1),
    }


# --------------------------------------------------------------------------- the stage


def _sstr(expr) -> str:
    return sp.sstr(expr)


def _readings_difference(namespaces: dict, gains: dict) -> dict:
    """|u_nonlinear - u_listing| on 64 seeded states: do the text's and the listing's approximate.m differ?"""
    ns_a, ns_b = namespaces["nonlinear"], namespaces["nonlinear-listing"]
    ref = (0.0, 1.0, 0.0, gains["K1"], gains["K2"], gains["K3"], gains["K4"])
    rng = np.random.default_rng(5)
    diffs, scale = [], []
    for _ in range(64):
        x = [
            float(rng.uniform(-0.3, 0.3)),
            float(rng.uniform(-0.6, 0.6)),
            float(rng.uniform(-1, 1)),
            float(rng.uniform(-1, 1)),
        ]
        ua, ub = ns_a["control"](0.0, x, ref), ns_b["control"](0.0, x, ref)
        diffs.append(abs(ua - ub))
        scale.append(abs(ua))
    med, med_u = float(np.median(diffs)), float(np.median(scale))
    return {
        "median_abs_difference": med,
        "median_abs_u": med_u,
        "max_abs_difference": float(max(diffs)),
        "relative": med / max(med_u, 1e-300),
        "states": "64 seeded states (|theta1| <= 0.3, |theta2| <= 0.6, |rates| <= 1), reference at rest",
    }


def lg_phi4_along_manifold(params: Params, design: ControllerDesign) -> dict:
    """L_g phi4 at x_e(x1) = (x1, 0, 0, 0) for x1 on MANIFOLD_X1: its smallest |value| and sign changes.

    Parameters
    ----------
    params : Params
        The parameter set.
    design : ControllerDesign
        The controller (for the linear one, L_g phi4 = c0 A0^3 b0 on the whole manifold).

    Returns
    -------
    dict
        ``x1_range`` [rad], ``points``, ``min_abs``, ``sign_changes`` (int) and ``at_upright``
        (the value at x1 = 0).
    """
    x1s = np.linspace(*MANIFOLD_X1)
    if design.coordinates == "balancing":
        fn = sp.lambdify(
            ac.x1, ac.substitute_beta(design.Lg_phi4.xreplace({ac.x2: 0, ac.x3: 0, ac.x4: 0}), params), "numpy"
        )
        vals = np.broadcast_to(np.asarray(fn(x1s), dtype=float), x1s.shape)
    else:  # the linear controller's L_g phi4 is the constant c0 A0^3 b0 it was designed with
        vals = np.full(x1s.shape, float(design.Lg_phi4))
    return {
        "x1_range": [float(x1s[0]), float(x1s[-1])],
        "points": int(x1s.size),
        "min_abs": float(np.min(np.abs(vals))),
        "sign_changes": int(np.sum(np.sign(vals[:-1]) != np.sign(vals[1:]))),
        "at_upright": float(vals[x1s.size // 2]),
    }


def velocity_position_terms(params: Params, design: ControllerDesign) -> float:
    """max |d^2 phi_i / dx2 dx_j| (i = 2..4, j = 3, 4) at x_e(x1), x1 in CHECK_X1: terms such as x3 sin x2.

    Zero when every term of second order in (x2, x3, x4) was dropped (schedule.m); non-zero when a
    velocity times a trigonometric function of x2 survives (approximate.m's horule, Section 5's example).

    Parameters
    ----------
    params : Params
        The parameter set.
    design : ControllerDesign
        A controller in balancing coordinates.

    Returns
    -------
    float
        The largest such mixed second derivative in absolute value.
    """
    worst = 0.0
    for phi in design.phi[1:]:
        for xj in (ac.x3, ac.x4):
            d2 = sp.diff(phi, ac.x2, xj).xreplace({ac.x2: 0, ac.x3: 0, ac.x4: 0})
            fn = sp.lambdify(ac.x1, ac.substitute_beta(d2, params), "math")
            worst = max(worst, max(abs(float(fn(x1))) for x1 in CHECK_X1))
    return worst


def linear_gain_ratios(params: Params, h) -> dict:
    """The linear controller's input gain at x_e(x1), relative to the c0 A0^3 b0 it was designed with.

    Its fourth output derivative is d/dt (c0 A0^3 x) = c0 A0^3 (f(x) + g(x) u), so near x_e(x1)
    the input enters with c0 A0^3 g(x_e(x1)), while the law divides by c0 A0^3 b0 = c0 A0^3 g(0):
    the ratio is the gain the controller actually has there (Section 5.1's "reduced effective gain").

    Parameters
    ----------
    params : Params
        The parameter set.
    h : sympy.Expr
        The artificial output in balancing coordinates (beta abstract).

    Returns
    -------
    dict
        ``x1`` (CHECK_X1) and ``gain_ratio`` there; ``profile`` (``x1``, ``gain_ratio`` on
        GAIN_PROFILE_X1).
    """
    A0, b0, c0 = linearization_at_upright(params, h)
    row = c0 * A0**3
    designed = float((row * b0)[0, 0])
    g_num = sp.lambdify(ORIG, list(acrobot_system(params).g), "math")
    row_num = np.array(row.tolist(), dtype=float).ravel()

    def ratio(x1: float) -> float:
        return float(np.dot(row_num, np.array(g_num(*equilibrium_state(params, x1)), dtype=float).ravel())) / designed

    profile_x1 = np.linspace(*GAIN_PROFILE_X1)
    return {
        "x1": list(CHECK_X1),
        "gain_ratio": [ratio(x1) for x1 in CHECK_X1],
        "profile": {"x1": profile_x1.tolist(), "gain_ratio": [ratio(float(x)) for x in profile_x1]},
    }


def linear_effective_gain(ratios: dict, checks: list[dict]) -> dict:
    """The artifact's ``linear_effective_gain``: the gain ratios beside the slowest closed-loop pole.

    Parameters
    ----------
    ratios : dict
        ``linear_gain_ratios(params, h)``.
    checks : list of dict
        The linear controller's ``pole_check`` results at CHECK_X1 (their ``eigenvalues`` are used).

    Returns
    -------
    dict
        ``x1`` and ``gain_ratio`` at the checked points; ``slowest_pole`` (largest real part [1/s]
        at each); ``profile`` (``x1``, ``gain_ratio`` on GAIN_PROFILE_X1); ``definition`` (text).
    """
    return {
        "x1": [c["x1"] for c in checks],
        "gain_ratio": ratios["gain_ratio"],
        "slowest_pole": [max(e[0] for e in c["eigenvalues"]) for c in checks],
        "profile": ratios["profile"],
        "definition": "c0 A0^3 g(x_e(x1)) / (c0 A0^3 b0); slowest pole = largest real part of the closed loop "
        "linearized at x_e(x1)",
    }


# --------------------------------------------------------------------------- what does not depend on the poles

# Everything the stage records from the symbolic derivation (the output h, the controllers' coordinates as
# text, where L_g phi4 vanishes, the upright linearization) depends on the physical parameters only, not on
# the poles or Q, R: it is derived once per parameter set and kept, as data (JSON: nothing in it is ever
# executed), in the private cache folder beside the generated code (model.controllers.code_cache_dir), keyed
# on the parameters and the code that derives it. A sweep over poles then pays for the sympy work once per
# parameter set, not once per point and worker. DESIGN_CACHE_VERSION: increase when the entry's layout changes.
DESIGN_CACHE_VERSION = 1
_DESIGN_KEYS = (
    "output",
    "linearization",
    "entries",
    "input_appears",
    "Lg_phi4_upright",
    "velocity_position_terms",
    "linear_gain",
)
_DESIGNS: dict[str, dict] = {}


def _design_key(params: Params) -> str:
    from pathlib import Path

    from acrobotctl import __version__
    from acrobotctl.artifacts import sha256_of
    from acrobotctl.model.controllers import _generator_digest

    return sha256_of(
        {
            "cache": "synthesize-design",
            "cache_version": DESIGN_CACHE_VERSION,
            "params": params.physical(),
            "package_version": __version__,
            "code": _generator_digest(),
            "stage": codegen.source_sha256(Path(__file__).read_text(encoding="utf-8")),
        }
    )


def derive_design_data(params: Params) -> dict:
    """The pole-independent part of the artifact, derived now (tens of seconds of sympy).

    Parameters
    ----------
    params : Params
        The parameter set.

    Returns
    -------
    dict
        JSON-compatible: ``output`` (h as text), ``linearization`` (A0, b0, c0 as lists, c0 A0^3 b0),
        ``entries`` (per controller: coordinates, reading, phi1..phi4, L_f phi4, L_g phi4 as text, drops,
        ``lg_phi4_nearest_zero``, ``lg_phi4_on_manifold``), ``input_appears``, ``Lg_phi4_upright``,
        ``velocity_position_terms`` and ``linear_gain`` (``linear_gain_ratios``).
    """
    h = output_expression(params)
    designs = derive_controllers(params)
    A0, b0, c0 = linearization_at_upright(params, h)
    entries = {}
    for name in KNOWN_CONTROLLERS:
        design = designs[name]
        entries[name] = {
            "coordinates": design.coordinates,
            "reading": design.reading,
            "phi1": _sstr(design.phi[0]),
            "phi2": _sstr(design.phi[1]),
            "phi3": _sstr(design.phi[2]),
            "phi4": _sstr(design.phi[3]),
            "Lf_phi4": _sstr(design.Lf_phi4),
            "Lg_phi4": _sstr(design.Lg_phi4),
            "drops": design.drops,
            "lg_phi4_nearest_zero": _lg_zero_cached(_pkey(params), design.name),
            "lg_phi4_on_manifold": lg_phi4_along_manifold(params, design),
        }
    return to_jsonable(
        {
            "output": _sstr(h),
            "linearization": {
                "A0": np.array(A0.tolist(), dtype=float),
                "b0": np.array(b0.tolist(), dtype=float).ravel(),
                "c0": np.array(c0.tolist(), dtype=float).ravel(),
                "c0_A0_3_b0": float((c0 * A0**3 * b0)[0, 0]),
            },
            "entries": entries,
            "input_appears": _lg_phi_i_cached(_pkey(params)),
            "Lg_phi4_upright": _lg_upright_cached(_pkey(params)),
            "velocity_position_terms": {
                n: velocity_position_terms(params, designs[n]) for n in ("schedule", "nonlinear")
            },
            "linear_gain": linear_gain_ratios(params, h),
        }
    )


def _digest(data) -> str:
    import hashlib
    import json

    return hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def _well_formed(data) -> bool:
    """A cache entry's data has the layout derive_design_data writes (anything else is derived again)."""
    return (
        isinstance(data, dict)
        and all(k in data for k in _DESIGN_KEYS)
        and isinstance(data["entries"], dict)
        and all(isinstance(data["entries"].get(n), dict) for n in KNOWN_CONTROLLERS)
        and isinstance(data["linearization"], dict)
        and all(isinstance(data["linearization"].get(k), list) for k in ("A0", "b0", "c0"))
    )


def design_data(params: Params) -> dict:
    """``derive_design_data(params)``, from the in-process memo, the private cache, or derived (and kept).

    Parameters
    ----------
    params : Params
        The parameter set.

    Returns
    -------
    dict
        As ``derive_design_data``; shared between callers, do not modify it.
    """
    from acrobotctl.model.controllers import read_cache_entry, write_cache_entry

    key = _design_key(params)
    data = _DESIGNS.get(key)
    if data is None:
        entry = read_cache_entry(f"design_{key}.json", key)
        data = entry.get("data") if entry else None
        # the digest catches an entry edited or damaged deep inside (a value the layout check cannot see)
        if not (_well_formed(data) and entry.get("data_sha256") == _digest(data)):
            data = derive_design_data(params)
            write_cache_entry(f"design_{key}.json", {"key": key, "data_sha256": _digest(data), "data": data})
        _DESIGNS[key] = data
    return data


def _closed_loop(params: Params, name: str) -> tuple[str, dict]:
    """The generated closed-loop module of one controller: its text (remembered for simulate and roa) and namespace."""
    try:
        source = closed_loop_source(params, name)
    except StageError as exc:
        raise StageError(f"synthesize: {exc}") from None
    return source, codegen.exec_source(source, functions=("output", "control", "rhs"))


def _controller_entry(design: dict, source: str, checks: list, wanted: list) -> dict:
    """``controllers.<name>``: the design as text, its pole checks, where L_g phi4 vanishes, and the code."""
    # The upright linearization's controllers place their poles at the upright point only.
    pts = checks if design["coordinates"] == "balancing" else checks[:1]
    text = ("coordinates", "reading", "phi1", "phi2", "phi3", "phi4", "Lf_phi4", "Lg_phi4", "drops")
    return {
        **{k: design[k] for k in text},
        "closed_loop_checks": checks,
        "charpoly_error": max(_charpoly_error(c["charpoly"], wanted) for c in pts),
        "lg_phi4_nearest_zero": design["lg_phi4_nearest_zero"],
        "lg_phi4_on_manifold": design["lg_phi4_on_manifold"],
        "source": source,
        "source_sha256": codegen.source_sha256(source),
    }


def compute(params: Params, *, options: dict, inputs: dict) -> StageResult:
    """Derive every controller, generate its closed-loop code, and check the closed-loop poles.

    The symbolic part (``design_data``) does not depend on the poles and is derived once per parameter set.

    Parameters
    ----------
    params : Params
        The parameter set.
    options : SynthesizeOptions
        ``poles`` (the memo's controllers' closed-loop poles [1/s]), ``Q`` and ``R`` (the LQR baseline).
    inputs : dict
        Upstream artifacts by stage name (not read: the output function is derived again here).

    Returns
    -------
    StageResult
        The artifact data (poles, gains, one entry per controller with its code and checks,
        diagnostics) and its claims (``judge``).

    Raises
    ------
    StageError
        When a controller's code cannot be generated or the LQR design fails.
    """
    poles = options.poles
    charpoly = characteristic_polynomial(poles)
    gains = gains_from_poles(poles)
    design = design_data(params)
    lin = design["linearization"]

    lqr = lqr_design(np.array(lin["A0"], dtype=float), np.array(lin["b0"], dtype=float)[:, None], options.Q, options.R)
    gains_of = {"lqr": lqr["gains"]}  # every other controller: the requested poles
    wanted_of = {"lqr": lqr["characteristic_polynomial"]}

    controllers, checks, namespaces = {}, {}, {}
    for name in (*KNOWN_CONTROLLERS, "nonlinear-listing-printed"):
        source, namespaces[name] = _closed_loop(params, name)
        checks[name] = [_safe_pole_check(params, namespaces[name], gains_of.get(name, gains), x1) for x1 in CHECK_X1]
        if name in KNOWN_CONTROLLERS:
            wanted = wanted_of.get(name, charpoly)
            controllers[name] = _controller_entry(design["entries"][name], source, checks[name], wanted)
            if name in gains_of:
                controllers[name]["gains"] = gains_of[name]
    controllers["lqr"]["lqr"] = {"Q": options.Q, "R": options.R, **lqr}

    printed = checks["nonlinear-listing-printed"][0]
    data = {
        "poles": poles,
        "characteristic_polynomial": charpoly,
        "gains": gains,
        "controllers": controllers,
        "controller_names": list(CONTROLLERS),
        "output": design["output"],
        "linearization": {
            "A0": np.array(lin["A0"], dtype=float),
            "b0": np.array(lin["b0"], dtype=float),
            "c0": np.array(lin["c0"], dtype=float),
            "c0_A0_3_b0": lin["c0_A0_3_b0"],
        },
        "beta": {
            "used": "exact: beta(x1) = atan2(e sin x1, d + e cos x1) and its derivatives (closed forms)",
            "memo_fit_comparison": _beta_fit_comparison(params),
        },
        "codegen": {
            "interface": "control(t, x, ref) -> u; output(x) -> y; rhs(t, x, ref, out) -> None",
            "ref_fields": list(REF_FIELDS),
            "lg_min": LG_MIN,
            "state": list(ac.STATE_NAMES),
        },
        "check_x1": list(CHECK_X1),
        "input_appears": {
            **design["input_appears"],
            "sample": f"max |L_g phi_i|, i = 1..3, over {len(_sample_box())} seeded states, "
            "|x1| <= 1, |x2..x4| <= 0.5",
        },
        "readings_difference": _readings_difference(namespaces, gains),
        "listing_printed": {
            "charpoly_error": _charpoly_error(printed["charpoly"], charpoly),
            "eigenvalues": printed["eigenvalues"],
            "ay_upright": design["Lg_phi4_upright"]["nonlinear-listing"],
        },
        "Lg_phi4_upright": design["Lg_phi4_upright"],
        "velocity_position_terms": design["velocity_position_terms"],
        "linear_effective_gain": linear_effective_gain(design["linear_gain"], checks["linear"]),
    }
    return StageResult(data=data, claims=judge(params, options, to_jsonable(data)))


LQR_RICCATI_TOL = 1e-9  # relative residual of the algebraic Riccati equation


def _lqr_claim(entry: dict) -> Claim:
    """The LQR baseline: a stabilizing Riccati solution, and the generated closed loop has its poles."""
    lqr = entry["lqr"]
    residual, err = _finite_or_inf(lqr["riccati_residual"]), _finite_or_inf(entry["charpoly_error"])
    stable = all(re < 0 for re, _ in lqr["eigenvalues"])
    return Claim(
        id="synthesize.lqr",
        kind="check",
        memo="not in the memo: an LQR baseline on the upright linearization (u = -K x, Q, R), tracking through h",
        computed=f"K = [{', '.join(f'{k:.6g}' for k in lqr['K'])}]; closed-loop poles {_fmt_eigs(lqr['eigenvalues'])}; "
        f"Riccati residual {residual:.1e}; generated closed loop's characteristic polynomial off by {err:.1e}",
        agrees=bool(stable and residual < LQR_RICCATI_TOL and err < POLE_TOL),
        tolerance=f"Riccati residual < {LQR_RICCATI_TOL:g}; characteristic polynomial < {POLE_TOL:g}",
        where="(baseline)",
        note="The LQR law u = u_d - K (x - x_d), x_d = T^-1 (y_d, y_d', y_d'', y_d^(3)), is the linear controller's "
        "law (17) with K1..K4 the coefficients of det(sI - (A0 - b0 K)) (acrobotctl.model.controllers.lqr_design).",
        basis=(
            "controllers.lqr.lqr.riccati_residual",
            "controllers.lqr.charpoly_error",
            "controllers.lqr.lqr.eigenvalues",
        ),
    )


def _fmt_eigs(eigs) -> str:
    return ", ".join(format_complex(complex(round(a, 4), round(b, 4))) for a, b in eigs)


def judge(params: Params, options: dict, data: dict) -> list[Claim]:
    """The stage's claims, judged from its artifact data alone, in the order of the memo's sections.

    Parameters
    ----------
    params : Params
        The parameter set (not read: the claims depend on ``data`` only).
    options : SynthesizeOptions
        The stage's options (not read).
    data : dict
        The artifact data in its JSON form (``to_jsonable``).

    Returns
    -------
    list of Claim
        In the order of ``CLAIM_PARTS``.
    """
    return [claim for part in CLAIM_PARTS for claim in part(data)]


def _memo_gains_claims(data: dict) -> list[Claim]:
    """The listings' K1..K4 for the memo's poles (only when the poles are the memo's)."""
    gains = data["gains"]
    claims: list[Claim] = []
    if all(abs(complex(*p) - (-3.5)) == 0 for p in data["poles"]):
        memo_K = {"K1": 150.0625, "K2": 171.5, "K3": 73.5, "K4": 14.0}
        err = max(abs(gains[k] - memo_K[k]) for k in memo_K)
        claims.append(
            Claim(
                id="synthesize.gains",
                memo=memo_K,
                computed=gains,
                agrees=err < 1e-9,
                tolerance=1e-9,
                where="Section 5 and the listings' Params[{K1=150.0625, K2=171.5, K3=73.5, K4=14}]",
                note="(s + 3.5)^4 = s^4 + 14 s^3 + 73.5 s^2 + 171.5 s + 150.0625; K1 multiplies (y_d - phi1).",
                affects="all controllers",
                basis=tuple(f"gains.{k}" for k in memo_K),
            )
        )
    return claims


def _pole_claims(data: dict) -> list[Claim]:
    """Closed-loop poles along the manifold: a design check (the gains were chosen to place them)."""
    ctrls = data["controllers"]
    claims: list[Claim] = []
    for name in CONTROLLERS:
        pts = ctrls[name]["closed_loop_checks"] if name != "linear" else ctrls[name]["closed_loop_checks"][:1]
        worst = _finite_or_inf(ctrls[name]["charpoly_error"])
        claims.append(
            Claim(
                id=f"synthesize.poles.{name}",
                kind="check",
                memo="all poles of the (approximating) closed loop at the requested locations (Section 5)",
                computed=f"max relative error of the closed-loop characteristic polynomial = {worst:.2e} at "
                "x1 = " + ", ".join(f"{c['x1']:g}" for c in pts),
                agrees=bool(worst < POLE_TOL),
                tolerance=POLE_TOL,
                where="Section 5, eq. (17)-(18)",
                note="numerical Jacobian of the generated rhs at x_e(x1), reference at rest with offset h(x_e)"
                + (
                    "; the linear controller only at the upright point, where it was designed"
                    if name == "linear"
                    else ""
                ),
                basis=(f"controllers.{name}.charpoly_error",),
            )
        )
    return claims


def _lqr_claims(data: dict) -> list[Claim]:
    """The LQR baseline (when the artifact has it)."""
    ctrls = data["controllers"]
    claims: list[Claim] = []
    if "lqr" in ctrls:
        claims.append(_lqr_claim(ctrls["lqr"]))
    return claims


def _linear_no_trim_claims(data: dict) -> list[Claim]:
    """Section 5.2: the linear controller has no trim."""
    ctrls = data["controllers"]
    claims: list[Claim] = []
    lin = ctrls["linear"]["closed_loop_checks"]
    lin_off = [i for i, c in enumerate(lin) if c["x1"] != 0]
    others = [(n, i) for n in CONTROLLERS[1:] for i in range(len(ctrls[n]["closed_loop_checks"]))]

    def residual(n, i):
        return _finite_or_inf(ctrls[n]["closed_loop_checks"][i]["equilibrium_residual"])

    claims.append(
        Claim(
            id="synthesize.linear_no_trim",
            memo="a strictly linear controller cannot calculate the input necessary to hold the nonlinear system at "
            "more than one operating point; the nonlinear controllers provide the nonlinear trim (Section 5.2)",
            computed="max |rhs(x_e)| with offset = h(x_e): linear "
            + ", ".join(f"{residual('linear', i):.3g} (x1 = {lin[i]['x1']:g})" for i in lin_off)
            + "; nonlinear controllers "
            + f"{max(residual(n, i) for n, i in others):.2e}",
            agrees=bool(
                min(residual("linear", i) for i in lin_off) > 1e-3 and max(residual(n, i) for n, i in others) < 1e-9
            ),
            tolerance="linear > 1e-3 off the upright point; every other controller < 1e-9",
            where="Section 5.2",
            note="rhs(x_e) = 0 means the controller holds x_e(x1) with the reference at h(x_e): the trim u_e(x1) is "
            "part of its law.",
            basis=tuple(f"controllers.linear.closed_loop_checks.{i}.equilibrium_residual" for i in lin_off)
            + tuple(f"controllers.{n}.closed_loop_checks.{i}.equilibrium_residual" for n, i in others),
        )
    )
    return claims


def _input_never_appears_claims(data: dict) -> list[Claim]:
    """End of Section 4.4: the input never appears before phi4."""
    claims: list[Claim] = []
    appear = data["input_appears"]
    claims.append(
        Claim(
            id="synthesize.input_never_appears",
            memo="for the approximations constructed for the acrobot, the input never appears [in L_g phi_i, i < n], so "
            "the untrimmed f can be used (end of Section 4.4)",
            computed="; ".join(f"{n}: max |L_g phi_i| (i < 4) = {appear[n]:.2e}" for n in ("schedule", "nonlinear"))
            + f" ({appear['sample']})",
            agrees=bool(all(appear[n] < ZERO_TOL for n in ("schedule", "nonlinear"))),
            tolerance=ZERO_TOL,
            where="Section 4.4 (last paragraph); schedule.m, approximate.m",
            note="Derivation: h = x1 + c2(x1) x2 depends on the positions only and g = (0, 0, g3(x1), g4(x1)) in "
            "balancing coordinates (M depends on theta2 = x1 only), so L_g phi1 = 0. L_f h = (1 + c2' x2) x3 + c2 x4; "
            "horule (like schedule.m's first-order truncation) drops the monomial c2' x2 x3, so phi2 = x3 + c2(x1) x4 "
            "and L_g phi2 = g3 + c2 g4 = c . A b = 0 identically, because c solves (14) at every x1. L_f phi2 = "
            "c2' x3 x4 + f3 + c2 f4: the first term is a y3 y4 monomial and the Coriolis terms of f3, f4 are "
            "quadratic in the velocities, so horule keeps only the gravity part, a function of (x1, x2): phi3 does "
            "not depend on x3, x4 and L_g phi3 = 0. A truncation that kept x2 x3 in phi2 would give L_g phi2 = "
            "c2'(x1) x2 g3(x1), not zero.",
            affects="nonlinear, schedule",
            basis=("input_appears.schedule", "input_appears.nonlinear"),
        )
    )
    return claims


def _truncation_claims(data: dict) -> list[Claim]:
    """Section 5: what each approximation keeps and drops."""
    claims: list[Claim] = []
    vp = data["velocity_position_terms"]
    claims.append(
        Claim(
            id="synthesize.section5_truncations",
            memo='schedule.m "ignores all second order and higher nonlinearities in the variables x2, x3, x4"; '
            'approximate.m throws away higher order terms in the velocities, "thus terms of the form x3 sin x2 are '
            'not thrown away" (Section 5)',
            computed="max |d^2 phi_i/dx2 dx_j| (i = 2..4, j = 3, 4) on x_e(x1), x1 = "
            + ", ".join(f"{x:g}" for x in data["check_x1"])
            + f": schedule {vp['schedule']:.3g}, "
            f"nonlinear {vp['nonlinear']:.3g}",
            agrees=bool(vp["schedule"] < 1e-12 and vp["nonlinear"] > 1e-6),
            tolerance="schedule < 1e-12 (nothing of second order kept), nonlinear > 1e-6 (velocity x trig(x2) kept)",
            where="Section 5; schedule.m, approximate.m",
            note="approximate.m's horule = {y2 y3 -> 0, y2 y4 -> 0, y3 y4 -> 0, y2^2 -> 0, y3^2 -> 0, y4^2 -> 0} after "
            "Expand matches monomials only: sin(x2 - beta(x1) + x1) is not the symbol x2, so the gravity terms' "
            "x2-dependence survives and L_f of it gives x4 cos(x2 + ...), a velocity times a trigonometric function "
            "of x2 (the text's x3 sin x2), while the monomial x2 x3 is dropped. That is how text and listing agree "
            "on phi1..phi4.",
            affects="schedule, nonlinear",
            basis=("velocity_position_terms.schedule", "velocity_position_terms.nonlinear"),
        )
    )
    return claims


def _text_vs_listing_claims(data: dict) -> list[Claim]:
    """The nonlinear controller read from the text against approximate.m."""
    claims: list[Claim] = []
    rd = data["readings_difference"]
    claims.append(
        Claim(
            id="synthesize.nonlinear_text_vs_listing",
            memo='Section 5: "*all* nonlinearities are kept in the calculations of L_f phi_n and L_g phi_n"; '
            "approximate.m applies horule to ay = L_g phi4 and by as well",
            computed=f"median |u_nonlinear - u_nonlinear-listing| = {rd['median_abs_difference']:.4g} N m (median "
            f"|u_nonlinear| = {rd['median_abs_u']:.4g}, ratio {rd['relative']:.3g}; max difference "
            f"{rd['max_abs_difference']:.4g}) over {rd['states']}",
            agrees=bool(rd["relative"] < 1e-9),
            tolerance="median relative difference < 1e-9 (the same control law)",
            where="Section 5; approximate.m",
            note="The text and the listing agree on phi1..phi4 (horule) and disagree on L_f phi4, L_g phi4 only. "
            "Decision: 'nonlinear' follows the text there (exact L_f phi4, L_g phi4), which is the one reading that "
            "agrees with both the text and the listing's phi; 'nonlinear-listing' is the listing as printed (with "
            "by corrected). No memo claim is judged on 'nonlinear-listing'.",
            affects="nonlinear, nonlinear-listing",
            basis=("readings_difference.relative",),
        )
    )
    return claims


def _listing_by_claims(data: dict) -> list[Claim]:
    """approximate.m's by = LieD[gy, phi4] as printed."""
    claims: list[Claim] = []
    lp = data["listing_printed"]
    claims.append(
        Claim(
            id="synthesize.listing_by",
            memo="approximate.m: by = Together[Expand[LieD[gy, phi4, y]] /. horule] (the same formula as ay)",
            computed=f"with the printed by = ay the law is u = v/ay - 1 (at rest at the upright point u = -1 N m instead "
            f"of 0; ay(0) = {lp['ay_upright']:.6g}); its closed loop at the upright point (reference 0) has "
            f"eigenvalues {_fmt_eigs(lp['eigenvalues'])} (characteristic polynomial off by "
            f"{_finite_or_inf(lp['charpoly_error']):.3g}, relative) instead of the requested poles",
            agrees=bool(_finite_or_inf(lp["charpoly_error"]) < POLE_TOL),
            tolerance=POLE_TOL,
            where="approximate.m",
            note="Listing error: the law (17) needs L_f phi4 there; corrected to by = LieD[fy, phi4, y] (as schedule.m "
            "has it).",
            affects="nonlinear-listing",
            basis=("listing_printed.charpoly_error",),
        )
    )
    return claims


def _beta_fit_claims(data: dict) -> list[Claim]:
    """The exact beta against the listings' quintic fit."""
    claims: list[Claim] = []
    fit = data["beta"]["memo_fit_comparison"]
    claims.append(
        Claim(
            id="synthesize.beta_exact_vs_fit",
            memo="schedule.m/approximate.m evaluate beta by a quintic fit, alpha1 = {:g}, alpha3 = {:g}, "
            "alpha5 = {:g}".format(*LISTING_BETA_FIT),
            computed=f"max |beta - fit| = {fit['max_abs_beta_minus_fit']:.3g} rad and max |beta' - fit'| = "
            f"{fit['max_abs_dbeta_minus_dfit']:.3g} on |x1| <= pi/2 (exact slope at 0 {fit['slope_at_0_exact']:.6g}"
            f" vs fit {fit['slope_at_0_fit']:.6g}); the output coefficient c2(0) is {fit['c2_at_0_exact']:.6g} "
            f"with the exact beta' and {fit['c2_at_0_fit']:.6g} with the fit's",
            agrees=bool(fit["max_abs_beta_minus_fit"] < 1e-2),
            tolerance=1e-2,
            where="schedule.m, approximate.m; eq. (20)",
            note="Decision: the controllers use the exact beta = atan2(e sin x1, d + e cos x1) (eq. (20) on its valid "
            "branch) and its exact derivatives; the fit is not needed in generated code and would make the "
            "controller inconsistent with h (c2 depends on beta' through a small difference). The listings' fit "
            "is for the UCB parameters; for the balanced set beta = x1/2 exactly.",
            affects="schedule, nonlinear",
            basis=("beta.memo_fit_comparison.max_abs_beta_minus_fit",),
        )
    )
    return claims


def _lg_phi4_manifold_claims(data: dict) -> list[Claim]:
    """L_g phi4 along the manifold and at the upright point."""
    ctrls = data["controllers"]
    claims: list[Claim] = []
    bal = [n for n in CONTROLLERS if ctrls[n]["coordinates"] == "balancing"]
    man = {n: ctrls[n]["lg_phi4_on_manifold"] for n in bal}
    near = {n: ctrls[n]["lg_phi4_nearest_zero"] for n in bal}
    rng = man[bal[0]]["x1_range"]
    claims.append(
        Claim(
            id="synthesize.lg_phi4_nonzero_on_manifold",
            memo="since the linearization is controllable on E and dh/dx satisfies (14), L_g phi_n(x0) != 0 for x0 in E "
            "(Section 4.4)",
            computed="; ".join(
                f"{n}: min |L_g phi4(x_e(x1))| = {m['min_abs']:.4g}, {m['sign_changes']} sign changes"
                for n, m in man.items()
            )
            + f" (x1 in [{rng[0]:g}, {rng[1]:g}], {man[bal[0]]['points']} points). Off the manifold: "
            + "; ".join(
                f"{n}: L_g phi4 = 0 at |x2| = {z['min_abs_x2']:.4g} (x1 = {z['at_x1']:.3g})"
                if z["min_abs_x2"] is not None
                else f"{n}: no zero for |x1| <= 1, |x2| <= 1"
                for n, z in near.items()
            ),
            agrees=bool(all(m["sign_changes"] == 0 and m["min_abs"] > LG_MIN for m in man.values())),
            tolerance=f"no sign change and min |L_g phi4| > {LG_MIN:g} on the sampled manifold",
            where="Section 4.4",
            note="The law (17) divides by L_g phi4; where it vanishes off the manifold, a trajectory that reaches the "
            "zero set diverges.",
            affects="schedule, nonlinear",
            basis=tuple(
                f"controllers.{n}.lg_phi4_on_manifold.{k}"
                for n in ("schedule", "nonlinear")
                for k in ("min_abs", "sign_changes")
            ),
        )
    )

    lg, ref_lg = data["Lg_phi4_upright"], data["linearization"]["c0_A0_3_b0"]
    claims.append(
        Claim(
            id="synthesize.Lg_phi4_upright",
            kind="check",
            memo="L_g phi_n(x0) != 0 on the equilibrium manifold (Section 4.4); at the upright point all controllers "
            "agree with the linear one",
            computed=f"c0 A0^3 b0 = {ref_lg:.10g}; L_g phi4(0) = "
            + ", ".join(f"{lg[n]:.10g} ({n})" for n in CONTROLLERS if n in lg),
            agrees=bool(max(abs(v - ref_lg) for v in lg.values()) < 1e-9 * max(1, abs(ref_lg)) and abs(ref_lg) > 0),
            tolerance=1e-9,
            where="Section 4.4",
            basis=("linearization.c0_A0_3_b0",),
            note="At x = 0 every approximation keeps the linear terms, so L_g phi4(0) = c0 A0^3 b0 for all of them.",
        )
    )
    return claims


def _reduced_gain_claims(data: dict) -> list[Claim]:
    """Section 5.1: the linear controller's reduced effective gain."""
    claims: list[Claim] = []
    eff = data["linear_effective_gain"]
    off = [i for i, x in enumerate(eff["x1"]) if x != 0]
    at0 = eff["x1"].index(0.0)
    reduced = all(eff["gain_ratio"][i] < 1 for i in off)
    slower = all(eff["slowest_pole"][i] > eff["slowest_pole"][at0] for i in off)
    claims.append(
        Claim(
            id="synthesize.linear_reduced_gain",
            memo="the linear controller sees a reduced effective gain at system configurations away from the nominal "
            "operating point, so it converges somewhat more slowly (Section 5.1)",
            computed="input gain c0 A0^3 g(x_e) / c0 A0^3 b0 = "
            + ", ".join(f"{eff['gain_ratio'][i]:.4g} (x1 = {eff['x1'][i]:g})" for i in range(len(eff["x1"])))
            + "; slowest closed-loop pole "
            + ", ".join(f"{eff['slowest_pole'][i]:.4g} (x1 = {eff['x1'][i]:g})" for i in range(len(eff["x1"]))),
            agrees=bool(reduced and slower),
            where="Section 5.1",
            tolerance="gain ratio < 1 and slowest pole to the right of the upright point's at every x1 != 0 checked",
            note=eff["definition"],
            affects="linear",
            basis=tuple(f"linear_effective_gain.gain_ratio.{i}" for i in off)
            + tuple(f"linear_effective_gain.slowest_pole.{i}" for i in off),
        )
    )
    return claims


CLAIM_PARTS = (
    _memo_gains_claims,
    _pole_claims,
    _lqr_claims,
    _linear_no_trim_claims,
    _input_never_appears_claims,
    _truncation_claims,
    _text_vs_listing_claims,
    _listing_by_claims,
    _beta_fit_claims,
    _lg_phi4_manifold_claims,
    _reduced_gain_claims,
)


def _finite_or_inf(v) -> float:
    return math.inf if v is None or not math.isfinite(v) else float(v)


def summarize(artifact) -> str:
    """A few lines for the terminal: poles, gains, what each controller drops, the claims' tally.

    Parameters
    ----------
    artifact : Artifact
        The synthesize stage's stored artifact.

    Returns
    -------
    str
        Lines joined by newlines, no trailing newline.
    """
    lines = [
        f"synthesize ({artifact.meta['params_name']}): poles "
        + ", ".join(format_complex(complex(*p)) for p in artifact.poles)
        + "; gains "
        + ", ".join(f"{k} = {v:.10g}" for k, v in artifact.gains.items())
    ]
    for name, c in artifact.controllers.items():
        lines.append(f"  {name:<18} ({c['coordinates']} coordinates) drops: {c['drops']}")
    from acrobotctl.summary import claims_summary

    lines.append(claims_summary(artifact.claims))
    return "\n".join(lines)
