"""The synthesize stage: gains, closed-loop poles along the manifold, the linear controller against an
independent derivation, the readings of approximate.m, and the generated code (plain Python and numba)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from acrobotctl.errors import ConfigError
from acrobotctl.model import acrobot as ac
from acrobotctl.model import codegen
from acrobotctl.model import controllers as MC
from acrobotctl.options import parse

# Memo, Section 5 and the listings: Params[{K1=150.0625, K2=171.5, K3=73.5, K4=14}] for poles at -3.5.
MEMO_GAINS = {"K1": 150.0625, "K2": 171.5, "K3": 73.5, "K4": 14.0}
# (s + 3.5)^4 expanded by hand: s^4 + 14 s^3 + 73.5 s^2 + 171.5 s + 150.0625.
WANTED = np.array([1.0, 14.0, 73.5, 171.5, 150.0625])
FD_STEP = 1e-6
CHARPOLY_RTOL = 1e-5  # central differences (h = 1e-6) on O(10-100) Jacobian entries; coefficients up to 150
U_RTOL = 1e-9  # two evaluations of the same algebra in double precision


class _LazySynth(dict):
    """synthesize artifacts (default poles) per parameter set, computed through the pipeline on first use."""

    def __init__(self, root):
        super().__init__()
        self.root = root

    def __missing__(self, name):
        from acrobotctl.config import load_params
        from acrobotctl.pipeline import Runner, Store

        p = load_params(name)
        self[name] = (p, Runner(params=p, store=Store(self.root, p.name)).run("synthesize", {}).to_dict())
        return self[name]


@pytest.fixture(scope="module")
def synth(tmp_path_factory):
    return _LazySynth(tmp_path_factory.mktemp("synth"))


# The UCB set doubles the symbolic work; its checks run with -m slow (the balanced ones always run).
BOTH = ["balanced", pytest.param("ucb", marks=pytest.mark.slow)]


def _jacobian(rhs, x, ref):
    J = np.zeros((4, 4))
    for j in range(4):
        xp, xm = list(x), list(x)
        xp[j] += FD_STEP
        xm[j] -= FD_STEP
        op, om = [0.0] * 4, [0.0] * 4
        rhs(0.0, xp, ref, op)
        rhs(0.0, xm, ref, om)
        J[:, j] = (np.array(op) - np.array(om)) / (2 * FD_STEP)
    return J


def _equilibrium(params, x1):
    """x_e(x1): theta2 = x1, theta1 = -beta(x1) with beta the centre-of-mass angle from the mass positions."""
    m1, m2, l1, l2 = params.m1, params.m2, params.l1, params.l2
    beta = math.atan2(m2 * l2 * math.sin(x1), (m1 + m2) * l1 + m2 * l2 * math.cos(x1))
    return [-beta, x1, 0.0, 0.0]


def test_default_gains_are_the_memos(synth):
    for _, art in [synth["balanced"]]:
        for k, v in MEMO_GAINS.items():
            assert art["gains"][k] == pytest.approx(v, rel=1e-14), k


def test_complex_poles_give_real_gains():
    # ((s + 2)^2 + 1)(s + 3)(s + 4) = (s^2 + 4 s + 5)(s^2 + 7 s + 12)
    #   = s^4 + 11 s^3 + 45 s^2 + 83 s + 60, expanded by hand.
    opts = parse("synthesize", {"poles": "-2+1j,-2-1j,-3,-4"})
    g = MC.gains_from_poles(opts.poles)
    np.testing.assert_allclose([g["K1"], g["K2"], g["K3"], g["K4"]], [60, 83, 45, 11], rtol=1e-12)


def test_poles_order_does_not_change_the_options():
    assert parse("synthesize", {"poles": "-3,-4,-2-1j,-2+1j"}) == parse("synthesize", {"poles": "-2+1j,-2-1j,-3,-4"})
    again = parse("synthesize", parse("synthesize", {"poles": "-2+1j,-2-1j,-3,-4"}).to_dict())
    assert again == parse("synthesize", {"poles": "-2+1j,-2-1j,-3,-4"})


@pytest.mark.parametrize(
    "spec, words",
    [
        ("-1,-2,-3", "exactly 4"),
        ("-1,-2,-3,0.5", "left half plane"),
        ("-1,-2,-3,0", "left half plane"),
        ("-1+1j,-2,-3,-4", "conjugate"),
        ("-1,-2,-3,abc", "cannot read"),
        ("-1,-2,-3,nan", "not finite"),
    ],
)
def test_bad_poles_are_config_errors(spec, words):
    with pytest.raises(ConfigError, match=words):
        parse("synthesize", {"poles": spec})


@pytest.mark.parametrize("params_name", BOTH)
@pytest.mark.parametrize("controller", ["schedule", "nonlinear", "nonlinear-listing"])
@pytest.mark.parametrize("x1", [0.0, 0.5, 1.0])
def test_closed_loop_poles_along_the_manifold(synth, params_name, controller, x1):
    """Section 5: all poles of the approximating closed loop at -3.5, at every equilibrium of the manifold."""
    params, art = synth[params_name]
    ns = MC.load_closed_loop(params, controller)
    x_e = _equilibrium(params, x1)
    ref = (0.0, 1.0, x1, *MEMO_GAINS.values())  # reference at rest at y = h(x_e) = x1 (x2 = 0 on the manifold)
    assert ns["output"](x_e) == pytest.approx(x1, abs=1e-12)
    out = [0.0] * 4
    ns["rhs"](0.0, x_e, ref, out)
    np.testing.assert_allclose(out, 0.0, atol=1e-9, err_msg="x_e must be a closed-loop equilibrium (nonlinear trim)")
    charpoly = np.real(np.poly(_jacobian(ns["rhs"], x_e, ref)))
    np.testing.assert_allclose(charpoly, WANTED, rtol=CHARPOLY_RTOL, err_msg=f"{controller} at x1 = {x1}")


@pytest.mark.parametrize("params_name", BOTH)
def test_linear_controller_poles_at_the_upright_point_only(synth, params_name):
    """linear.m places the poles at theta = 0; elsewhere it has no trim, so x_e(x1) is not even an
    equilibrium of its closed loop (Section 5.2: a linear controller cannot hold more than one point)."""
    params, art = synth[params_name]
    ns = MC.load_closed_loop(params, "linear")
    ref0 = (0.0, 1.0, 0.0, *MEMO_GAINS.values())
    np.testing.assert_allclose(np.real(np.poly(_jacobian(ns["rhs"], [0.0] * 4, ref0))), WANTED, rtol=CHARPOLY_RTOL)
    for x1 in (0.5, 1.0):
        out = [0.0] * 4
        ns["rhs"](0.0, _equilibrium(params, x1), (0.0, 1.0, x1, *MEMO_GAINS.values()), out)
        assert max(abs(v) for v in out) > 0.1, x1


def _independent_linear_law(params, parts=False):
    """linear.m derived here from the memo's equations (1)-(3) (with G2 = -e sin(th1 + th2)) by finite
    differences, and c0 from h = x1 + c2(x1) x2 with c2 = -g3/g4 on the manifold (Section 4.3)."""
    m1, m2, l1, l2, g = params.m1, params.m2, params.l1, params.l2, params.g
    a, b, c = (m1 + m2) * l1**2, m2 * l2**2, m2 * l1 * l2
    d, e = g * (m1 + m2) * l1, g * m2 * l2

    def M(th2):
        return np.array([[a + b + 2 * c * math.cos(th2), b + c * math.cos(th2)], [b + c * math.cos(th2), b]])

    def field(x, u):
        th1, th2, w1, w2 = x
        Cm = np.array([[-c * math.sin(th2) * w2, -c * math.sin(th2) * (w1 + w2)], [c * math.sin(th2) * w1, 0.0]])
        G = np.array([-d * math.sin(th1) - e * math.sin(th1 + th2), -e * math.sin(th1 + th2)])
        acc = np.linalg.solve(M(th2), -Cm @ np.array([w1, w2]) - G + np.array([0.0, u]))
        return np.array([w1, w2, acc[0], acc[1]])

    eps = 1e-6
    A0 = np.column_stack([(field(np.eye(4)[j] * eps, 0) - field(-np.eye(4)[j] * eps, 0)) / (2 * eps) for j in range(4)])
    b0 = field(np.zeros(4), 1.0) - field(np.zeros(4), 0.0)

    def beta(th2):
        return math.atan2(e * math.sin(th2), d + e * math.cos(th2))

    def h(x):
        th1, th2 = x[0], x[1]
        dbeta = (beta(th2 + 1e-6) - beta(th2 - 1e-6)) / 2e-6
        q = np.linalg.solve(M(th2), [0.0, 1.0])
        c2 = -q[1] / (q[0] + dbeta * q[1])
        return th2 + c2 * (th1 + beta(th2))

    c0 = np.array([(h(np.eye(4)[j] * 1e-5) - h(-np.eye(4)[j] * 1e-5)) / 2e-5 for j in range(4)])
    rows = [c0 @ np.linalg.matrix_power(A0, i) for i in range(5)]

    def u(t, x, amplitude, omega, offset, K):
        yd = [amplitude * omega**k * math.sin(omega * t + k * math.pi / 2) for k in range(5)]
        yd[0] += offset
        z = [r @ np.asarray(x) for r in rows[:4]]
        v = yd[4] + sum(K[i] * (yd[i] - z[i]) for i in range(4))
        return (-rows[4] @ np.asarray(x) + v) / (rows[3] @ b0)

    if parts:
        return {"u": u, "field": field, "rows": rows, "b0": b0, "beta": beta}
    return u, field


@pytest.mark.parametrize("params_name", BOTH)
def test_linear_controller_matches_an_independent_derivation(synth, params_name):
    params, art = synth[params_name]
    ns = MC.load_closed_loop(params, "linear")
    u_ref, _ = _independent_linear_law(params)
    rng = np.random.default_rng(11)
    K = list(MEMO_GAINS.values())
    for _ in range(10):
        x = list(rng.uniform(-0.3, 0.3, 4))
        t = float(rng.uniform(0, 10))
        mine = ns["control"](t, x, (0.7, 1.3, 0.1, *K))
        theirs = u_ref(t, x, 0.7, 1.3, 0.1, K)
        assert mine == pytest.approx(theirs, rel=1e-5, abs=1e-6)  # finite-difference A0, c0 in the reference


@pytest.mark.parametrize("params_name", BOTH)
def test_linear_effective_gain_matches_an_independent_derivation(synth, params_name):
    """Section 5.1's 'reduced effective gain': c0 A0^3 g(x_e(x1)) / c0 A0^3 b0 from the memo's equations, with
    g(x) = f(x, u = 1) - f(x, u = 0) (the field is affine in u) and x_e(x1) = (-beta(x1), x1, 0, 0)."""
    params, art = synth[params_name]
    ref = _independent_linear_law(params, parts=True)
    prof = art["linear_effective_gain"]["profile"]
    for x1, ratio in list(zip(prof["x1"], prof["gain_ratio"], strict=False))[::10]:
        x_e = np.array([-ref["beta"](x1), x1, 0.0, 0.0])
        g_e = ref["field"](x_e, 1.0) - ref["field"](x_e, 0.0)
        assert ratio == pytest.approx((ref["rows"][3] @ g_e) / (ref["rows"][3] @ ref["b0"]), rel=1e-5, abs=1e-8)
    assert prof["gain_ratio"][len(prof["x1"]) // 2] == pytest.approx(1.0, abs=1e-12)  # x1 = 0: the design point


def test_balanced_c0_and_Lg_at_upright(synth):
    # Balanced: h = x1 + (6 + 4 cos x1) x2 with x2 = theta1 + theta2/2 (beta = theta2/2), so at theta = 0
    # c0 = dh/dtheta = (10, 1 + 5, 0, 0) = (10, 6, 0, 0) (Section 4.3).
    _, art = synth["balanced"]
    np.testing.assert_allclose(art["linearization"]["c0"], [10.0, 6.0, 0.0, 0.0], atol=1e-12)


def _literal_horule(expr, x2, x3, x4):
    """approximate.m's rule list applied as Mathematica does after Expand: a term of the expanded sum is
    dropped when its bare factors x2, x3, x4 have total degree >= 2 (x2 inside sin/cos is not a bare x2)."""
    kept = []
    for term in sp.Add.make_args(sp.expand(expr)):
        powers = term.as_powers_dict()
        if sum(powers.get(v, 0) for v in (x2, x3, x4)) < 2:
            kept.append(term)
    return sp.Add(*kept)


def _balanced_fields(balanced):
    """f and g of the balanced acrobot in balancing coordinates, written out independently (beta = x1/2)."""
    s0 = ac.acrobot_system(balanced)
    x1, x2, x3, x4 = ac.x1, ac.x2, ac.x3, ac.x4
    B = x1 / 2
    sub = {ac.theta1: x2 - B, ac.theta2: x1, ac.theta1dot: x4 - x3 / 2, ac.theta2dot: x3}
    a1, a2 = s0.f[2].xreplace(sub), s0.f[3].xreplace(sub)
    q1, q2 = s0.g[2].xreplace(sub), s0.g[3].xreplace(sub)
    return [x3, x4, a2, a1 + a2 / 2], [0, 0, q2, q1 + q2 / 2]


def test_nonlinear_matches_an_independent_horule_derivation(balanced):
    """'nonlinear' = approximate.m's phi (horule after Expand, term by term) with exact L_f phi4, L_g phi4,
    derived here from the balanced f, g with beta = x1/2 substituted from the start (Section 4.3: h)."""
    d = MC.derive_controllers(balanced)["nonlinear"]
    F, G = _balanced_fields(balanced)
    X = [ac.x1, ac.x2, ac.x3, ac.x4]

    def lie(expr, V):
        return sum(sp.diff(expr, X[i]) * V[i] for i in range(4))

    phi = [ac.x1 + (6 + 4 * sp.cos(ac.x1)) * ac.x2]
    for _ in range(3):
        phi.append(_literal_horule(lie(phi[-1], F), *X[1:]))
    ref = [*phi, lie(phi[3], F), lie(phi[3], G)]
    mine = [ac.substitute_beta(e, balanced) for e in (*d.phi, d.Lf_phi4, d.Lg_phi4)]
    f_mine = sp.lambdify(X, mine, "math")
    f_ref = sp.lambdify(X, ref, "math")
    rng = np.random.default_rng(2)
    for _ in range(5):
        pt = [rng.uniform(-1, 1), rng.uniform(-0.5, 0.5), rng.uniform(-1, 1), rng.uniform(-1, 1)]
        np.testing.assert_allclose(f_mine(*pt), f_ref(*pt), rtol=1e-10, atol=1e-10)
    # And the input never appears before phi4 for this construction (end of Section 4.4), exactly.
    for k in range(3):
        assert sp.simplify(lie(phi[k], G)) == 0


def test_keeping_x2_x3_would_make_the_input_appear(balanced):
    """The rejected reading (drop only velocity terms of order >= 2, keep x2 x3): L_g phi2 = c2'(x1) x2 g3 != 0."""
    F, G = _balanced_fields(balanced)
    X = [ac.x1, ac.x2, ac.x3, ac.x4]
    h = ac.x1 + (6 + 4 * sp.cos(ac.x1)) * ac.x2
    phi2 = sum(sp.diff(h, X[i]) * F[i] for i in range(4))  # linear in the velocities already: nothing dropped
    lg_phi2 = sp.lambdify(X, sum(sp.diff(phi2, X[i]) * G[i] for i in range(4)), "math")
    assert abs(lg_phi2(0.5, 0.2, 0.0, 0.0)) > 1e-2
    assert lg_phi2(0.5, 0.0, 0.0, 0.0) == pytest.approx(0.0, abs=1e-12)  # zero on the manifold only


def test_horule_keeps_trig_of_x2_and_drops_monomials():
    x1, x2, x3, x4 = ac.x1, ac.x2, ac.x3, ac.x4
    expr = 3 + x2 + x3 * sp.sin(x2) + x2 * x3 + x3**2 * sp.cos(x1) + x4 * x2**2 + sp.sin(x2 - x1) * x4 * x3
    assert sp.simplify(MC.horule(expr) - (3 + x2 + x3 * sp.sin(x2))) == 0
    # The schedule truncation is the first-order Taylor polynomial (sin x2 -> x2).
    assert sp.simplify(MC.truncate_first_order(expr, (x2, x3, x4)) - (3 + x2)) == 0


def test_input_never_appears_claim(synth):
    """End of Section 4.4: true for schedule.m's truncation and approximate.m's horule (derived above)."""
    for name in ("balanced",):
        _, art = synth[name]
        claim = next(c for c in art["claims"] if c["id"] == "synthesize.input_never_appears")
        assert claim["agrees"] is True and claim["kind"] == "memo"
        assert art["input_appears"]["schedule"] < 1e-10 and art["input_appears"]["nonlinear"] < 1e-10


def test_nonlinear_readings_differ_at_second_order(synth):
    """Text vs listing: horule on L_f phi4, L_g phi4 drops only terms of degree >= 2 in (x2, x3, x4), so the two
    laws agree on the manifold and their difference shrinks like the square of the distance from it."""
    params, art = synth["balanced"]
    a, b = MC.load_closed_loop(params, "nonlinear"), MC.load_closed_loop(params, "nonlinear-listing")
    ref = (0.0, 1.0, 0.5, *MEMO_GAINS.values())
    x_e = _equilibrium(params, 0.5)
    d = np.array([0.3, 0.0, 0.4, -0.2])  # off the manifold in x2 (theta1) and the velocities

    def diff(s):
        x = list(np.array(x_e) + s * d)
        return abs(a["control"](0.0, x, ref) - b["control"](0.0, x, ref))

    assert diff(0.0) < 1e-9
    assert diff(0.05) > 1e-6
    assert diff(0.05) / diff(0.025) == pytest.approx(4.0, rel=0.1)


def test_lg_zero_gives_nan_not_an_exception(balanced, synth):
    """L_g phi4 of 'nonlinear' changes sign off the manifold (|x2| ~ 0.4); at its zero rhs must give NaN."""
    from scipy.optimize import brentq

    params, art = synth["balanced"]
    d = MC.derive_controllers(params)["nonlinear"]
    lg = sp.lambdify((ac.x1, ac.x2), ac.substitute_beta(d.Lg_phi4, params).subs({ac.x3: 0, ac.x4: 0}), "math")
    grid = np.linspace(-1.0, 1.0, 401)
    x1 = -1.0
    vals = [lg(x1, v) for v in grid]
    i = next(k for k in range(len(grid) - 1) if vals[k] * vals[k + 1] < 0)
    x2 = brentq(lambda v: lg(x1, v), grid[i], grid[i + 1], xtol=1e-16)
    x = [x2 - x1 / 2, x1, 0.0, 0.0]  # theta1 = x2 - beta(x1), beta = x1/2 (balanced)
    ns = MC.load_closed_loop(params, "nonlinear")
    out = [0.0] * 4
    ns["rhs"](0.0, x, (0.0, 1.0, 0.0, *MEMO_GAINS.values()), out)
    assert all(math.isnan(v) for v in out[2:])


def test_generated_code_is_math_only_and_runs_under_numba(synth):
    params, _ = synth["balanced"]
    for name in MC.CONTROLLERS:
        src = MC.closed_loop_source(params, name)
        assert "sympy" not in src and "numpy" not in src and "Derivative" not in src and "beta(" not in src
    numba = pytest.importorskip("numba")  # noqa: F841
    ns_py = MC.load_closed_loop(params, "nonlinear-listing")
    ns_jit = MC.load_closed_loop(params, "nonlinear-listing", jit=True)
    x, ref = np.array([0.1, 0.2, 0.3, -0.1]), (1.0, 1.0, 0.0, *MEMO_GAINS.values())
    out_py, out_jit = [0.0] * 4, np.zeros(4)
    ns_py["rhs"](0.3, list(x), ref, out_py)
    ns_jit["rhs"](0.3, x, ref, out_jit)
    np.testing.assert_allclose(out_jit, out_py, rtol=U_RTOL)


def test_unknown_controller_is_a_config_error(synth):
    params, _ = synth["balanced"]
    with pytest.raises(ConfigError, match="unknown controller"):
        MC.closed_loop_source(params, "pid")


@pytest.mark.slow
def test_beta_fit_claim_for_ucb(synth):
    # The listings' fit is for the UCB acrobot; max |beta - fit| is a few milliradians on |x1| <= pi/2.
    _, art = synth["ucb"]
    cmp = art["beta"]["memo_fit_comparison"]
    assert 1e-4 < cmp["max_abs_beta_minus_fit"] < 1e-2
    assert cmp["slope_at_0_exact"] == pytest.approx(58.8 / (73.5 + 58.8), rel=1e-12)  # e / (d + e)


def test_the_printed_listing_by_does_not_stabilize(balanced, synth):
    """approximate.m prints by = LieD[gy, phi4] (= ay): u = v/ay - 1 holds no equilibrium at the upright
    point (u = -1 N m at rest) and its linearization there is unstable; the corrected by = L_f phi4 is not."""
    from acrobotctl.model.output import output_expression

    params, _ = synth["balanced"]
    d = MC.derive_controllers(params)["nonlinear-listing-printed"]
    ns = codegen.exec_source(MC.closed_loop_module_source(params, d, output_expression(params)))
    ref = (0.0, 1.0, 0.0, *MEMO_GAINS.values())
    assert ns["control"](0.0, [0.0] * 4, ref) == pytest.approx(-1.0, abs=1e-12)
    assert np.max(np.linalg.eigvals(_jacobian(ns["rhs"], [0.0] * 4, ref)).real) > 0


def test_any_hurwitz_poles_are_placed(synth):
    """Property: the gains enter only through ref, so for random Hurwitz pole sets (real and conjugate pairs)
    the closed-loop polynomial at x_e(0.5) is prod (s - p) for every balancing-coordinate controller."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    params, art = synth["balanced"]
    namespaces = {n: MC.load_closed_loop(params, n) for n in ("schedule", "nonlinear", "nonlinear-listing")}
    x_e = _equilibrium(params, 0.5)
    re = st.floats(min_value=-6.0, max_value=-0.5)

    @settings(max_examples=15, deadline=None, derandomize=True)
    @given(re, re, re, st.floats(min_value=0.0, max_value=3.0), st.booleans())
    def check(a, b, c, imag, pair):
        poles = (
            [complex(a, imag), complex(a, -imag), complex(b), complex(c)]
            if pair
            else [complex(a), complex(b), complex(c), complex((a + b) / 2)]
        )
        opts = parse("synthesize", {"poles": [[p.real, p.imag] for p in poles]})
        g = MC.gains_from_poles(opts.poles)
        wanted = np.real(np.poly(np.array(poles, dtype=complex)))
        ref = (0.0, 1.0, 0.5, g["K1"], g["K2"], g["K3"], g["K4"])
        for name, ns in namespaces.items():
            found = np.real(np.poly(_jacobian(ns["rhs"], x_e, ref)))
            np.testing.assert_allclose(found, wanted, rtol=CHARPOLY_RTOL, atol=1e-6, err_msg=name)

    check()


def test_generated_code_computes_the_balancing_coordinates_as_section_4_2():
    """The generated prologue is x1 = theta2, x2 = theta1 + beta, x3 = theta2dot, x4 = theta1dot + beta' theta2dot."""
    assert MC._balancing_lines() == [
        "    x1 = theta2",
        "    x2 = theta1 + beta_0",
        "    x3 = theta2dot",
        "    x4 = theta1dot + beta_1*theta2dot",
    ]
