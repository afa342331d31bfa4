"""Stage 'controllability' against the memo's printed A, b and transfer function and against
independent derivations written here (finite-difference Jacobians of the numpy reference model,
the characteristic polynomial from eigenvalues, the numerator by polynomial interpolation of
det(sI - A) c (sI - A)^{-1} b, the block structure of A for the determinant).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
import reference_acrobot as ref
import sympy as sp

from acrobotctl.artifact_types import Linearization
from acrobotctl.config import load_params
from acrobotctl.stages import controllability

FD_ATOL = 1e-6  # central differences, h = 1e-6, entries O(10)


@pytest.fixture(scope="module")
def art(stage_artifact):
    return {name: stage_artifact(name, "controllability") for name in ("balanced", "ucb")}


def _claim(artifact, cid):
    found = [c for c in artifact["claims"] if c["id"] == cid]
    assert found, f"claim {cid} missing"
    return found[0]


def printed_A_b(p):
    """Section 3.1 as printed, evaluated for a parameter set."""
    l1, l2, m1, m2, g = p.l1, p.l2, p.m1, p.m2, p.g
    A = np.array(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [g / l1, -g * m2 / (l1 * m1), 0, 0],
            [-g / l1, g * (l1 * m1 + l1 * m2 + l2 * m2) / (l1 * l2 * m1), 0, 0],
        ],
        dtype=float,
    )
    b = np.array([0, 0, -(l1 + l2) / (l1**2 * l2 * m1), (l1**2 * m1 + (l1 + l2) ** 2 * m2) / (l1**2 * l2**2 * m1 * m2)])
    return A, b


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_A_b_match_printed_and_finite_differences(art, name):
    p = load_params(name)
    A, b = np.asarray(art[name]["A"]), np.asarray(art[name]["b"])
    A_memo, b_memo = printed_A_b(p)
    np.testing.assert_allclose(A, A_memo, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b, b_memo, rtol=0, atol=1e-12)
    A_fd, b_fd = ref.jacobian(p, np.zeros(4), 0.0)
    np.testing.assert_allclose(A, A_fd, rtol=0, atol=FD_ATOL)
    np.testing.assert_allclose(b, b_fd, rtol=0, atol=1e-12)
    assert _claim(art[name], "controllability.A_upright")["agrees"] is True
    assert _claim(art[name], "controllability.b_upright")["agrees"] is True


def test_balanced_A_b_exact_values(art):
    # Section 3.1 with Table 1 balanced values, by hand: g/l1 = 20, g m2/(l1 m1) = 20, g(4 + 4 + 8)/4 = 40;
    # b3 = -(3/2)/(1/4 * 8) = -3/4, b4 = (2 + 9/4 * 8)/(1/4 * 64) = 5/4.
    A = np.asarray(art["balanced"]["A"])
    assert A[2].tolist() == [20, -20, 0, 0] and A[3].tolist() == [-20, 40, 0, 0]
    assert art["balanced"]["b"] == [0, 0, -0.75, 1.25]


def test_symbolic_A_b_strings_equal_printed_formulas(art):
    l1, l2, m1, m2, g = sp.symbols("l1 l2 m1 m2 g", positive=True)
    loc = {"l1": l1, "l2": l2, "m1": m1, "m2": m2, "g": g}
    A = sp.Matrix([[sp.sympify(v, locals=loc) for v in row] for row in art["ucb"]["A_symbolic"]])
    b = sp.Matrix([sp.sympify(v, locals=loc) for v in art["ucb"]["b_symbolic"]])
    A_memo = sp.Matrix(
        [
            [0, 0, 1, 0],
            [0, 0, 0, 1],
            [g / l1, -g * m2 / (l1 * m1), 0, 0],
            [-g / l1, g * (l1 * m1 + l1 * m2 + l2 * m2) / (l1 * l2 * m1), 0, 0],
        ]
    )
    b_memo = sp.Matrix(
        [0, 0, -(l1 + l2) / (l1**2 * l2 * m1), (l1**2 * m1 + (l1 + l2) ** 2 * m2) / (l1**2 * l2**2 * m1 * m2)]
    )
    assert sp.simplify(A - A_memo) == sp.zeros(4, 4)
    assert sp.simplify(b - b_memo) == sp.zeros(4, 1)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_ctrb_det_from_block_structure(art, name):
    """A = [[0, I], [K, 0]], b = (0, beta): det [b, Ab, A^2 b, A^3 b] = -(beta x K beta)^2 (2-D cross product)."""
    A, b = np.asarray(art[name]["A"]), np.asarray(art[name]["b"])
    K, beta = A[2:, :2], b[2:]
    Kb = K @ beta
    expected = -((beta[0] * Kb[1] - beta[1] * Kb[0]) ** 2)
    assert art[name]["ctrb_det"] == pytest.approx(expected, rel=1e-12)
    assert art[name]["ctrb_det"] != 0
    assert _claim(art[name], "controllability.controllable_upright")["agrees"] is True


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_transfer_function_independent(art, name):
    """den from the eigenvalues of A; num by interpolating det(sI - A) * c (sI - A)^{-1} b at 5 points."""
    A, b = np.asarray(art[name]["A"]), np.asarray(art[name]["b"])
    tf = art[name]["transfer_function"]
    den = np.real(np.poly(A))
    np.testing.assert_allclose(tf["den"], den, rtol=0, atol=1e-9)
    assert tf["den"][0] == 1.0
    s_pts = np.array([-2.0, -1.0, 0.5, 1.5, 3.0])
    vals = [np.polyval(den, s) * np.linalg.solve(s * np.eye(4) - A, b)[0] for s in s_pts]
    num = np.polyfit(s_pts, vals, 3)
    num = np.trim_zeros(np.where(np.abs(num) < 1e-9, 0.0, num), "f")
    np.testing.assert_allclose(tf["num"], num, rtol=1e-9, atol=1e-9)
    assert tf["gain"] == pytest.approx(b[2])  # high-frequency gain of theta1/tau is b3
    zeros = sorted(z["re"] for z in tf["zeros"])
    np.testing.assert_allclose(zeros, sorted(np.real(np.roots(num))), atol=1e-9)
    poles = sorted(p["re"] for p in tf["poles"])
    np.testing.assert_allclose(poles, sorted(np.real(np.linalg.eigvals(A))), atol=1e-9)


def test_balanced_transfer_function_vs_memo(art):
    """Memo: 3 (s + 2 sqrt(5/3))(s - 2 sqrt(5/3)) / (4 (s^4 - 60 s^2 + 400)). Same poles and zeros, opposite sign."""
    tf = art["balanced"]["transfer_function"]
    memo_num = [0.75, 0.0, -5.0]  # 3/4 (s^2 - 20/3)
    memo_den = [1.0, 0.0, -60.0, 0.0, 400.0]
    np.testing.assert_allclose(tf["den"], memo_den, atol=1e-12)
    np.testing.assert_allclose(tf["num"], [-v for v in memo_num], atol=1e-12)
    r = 2 * math.sqrt(5 / 3)
    np.testing.assert_allclose(sorted(z["re"] for z in tf["zeros"]), [-r, r], atol=1e-12)
    c = _claim(art["balanced"], "controllability.transfer_function")
    assert c["agrees"] is False and "sign" in c["note"]
    # DC gain: theta1 / tau at s = 0 is (-3/4)(-20/3)/400 = +1/80
    assert np.polyval(tf["num"], 0) / np.polyval(tf["den"], 0) == pytest.approx(1 / 80)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_rhp_zero_and_open_loop_unstable(art, name):
    tf = art[name]["transfer_function"]
    assert any(z["re"] > 0 and abs(z["im"]) < 1e-12 for z in tf["zeros"])
    assert any(p["re"] > 0 for p in tf["poles"])
    assert art[name]["open_loop_unstable"] is True
    assert _claim(art[name], "controllability.open_loop_unstable")["agrees"] is True
    assert _claim(art[name], "controllability.rhp_zero")["agrees"] is True


def test_gravity_free_statement():
    """'(5) is not satisfied if g = 0 (Ab is zero)': with g = 0, A^2 b = 0 but Ab != 0 (reference model)."""
    p = replace(load_params("balanced"), g=0.0)  # bypasses validation on purpose
    A, b = ref.jacobian(p, np.zeros(4), 0.0)
    assert np.linalg.norm(A @ b) > 0.1
    assert np.linalg.norm(A @ A @ b) < 1e-9
    assert abs(ref.ctrb_det(A, b)) < 1e-12


def test_gravity_free_claim(art):
    c = _claim(art["balanced"], "controllability.gravity_needed")
    assert c["agrees"] is False
    assert c["computed"]["Ab_is_zero"] is False and c["computed"]["A2b_is_zero"] is True
    assert c["computed"]["det"] == "0" and c["computed"]["rank"] == 2


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_manifold_determinant_matches_reference(art, name):
    p = load_params(name)
    e = ref.coefficients(p)["e"]
    m = art[name]["manifold"]
    assert len(m["theta2"]) == 361 and m["theta2"][0] == pytest.approx(-math.pi)
    for i in range(0, 361, 24):
        th1, th2 = m["theta1"][i], m["theta2"][i]
        A, b = ref.jacobian(p, [th1, th2, 0, 0], -e * math.sin(th1 + th2))
        want = ref.ctrb_det(A, b)
        assert m["det"][i] == pytest.approx(want, rel=1e-5, abs=1e-7), (i, th2)


def test_balanced_det_vanishes_only_at_pm_pi(art):
    zeros = art["balanced"]["det_zeros_theta2"]
    assert len(zeros) == 2 and zeros[0] == pytest.approx(-math.pi) and zeros[1] == pytest.approx(math.pi)
    dets = np.asarray(art["balanced"]["manifold"]["det"])
    assert np.all(dets[1:-1] < 0)
    # the zero at th2 = pi is quadratic: det(pi - h) / h^2 settles (reference model)
    p = load_params("balanced")
    e = ref.coefficients(p)["e"]
    ratios = []
    for h in (1e-2, 5e-3):
        th2 = math.pi - h
        th1 = -th2 / 2
        A, b = ref.jacobian(p, [th1, th2, 0, 0], -e * math.sin(th1 + th2))
        ratios.append(ref.ctrb_det(A, b) / h**2)
    assert ratios[0] == pytest.approx(ratios[1], rel=0.05)
    assert _claim(art["balanced"], "controllability.det_zeros_theta2")["agrees"] is True


def test_ucb_det_does_not_vanish_on_its_own_manifold(art):
    """Memo (Fig. 6 right): zero at th2 = +-pi. On UCB's own manifold (th1 = 0 at th2 = pi) it is not."""
    p = load_params("ucb")
    A, b = ref.jacobian(p, [0.0, math.pi, 0, 0], 0.0)  # th1 = -beta(pi) = 0, trim -e sin(pi) = 0
    assert abs(ref.ctrb_det(A, b)) > 1.0
    assert art["ucb"]["det_zeros_theta2"] == []
    # linearize.m's variant (balanced manifold th1 = -th2/2, no trim term) does vanish at pi
    A, b = ref.jacobian(p, [-math.pi / 2, math.pi, 0, 0], 0.0)
    assert abs(ref.ctrb_det(A, b)) < 1e-8
    listing = art["ucb"]["manifold_listing"]
    assert [round(abs(z), 6) for z in listing["det_zeros_theta2"]] == [round(math.pi, 6)] * 2
    assert _claim(art["ucb"], "controllability.det_zeros_theta2")["agrees"] is False


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_strict_json_and_summary(art, name):
    json.dumps(art[name], allow_nan=False)
    text = controllability.summarize(Linearization.from_dict(art[name]))
    assert "theta1/tau" in text and "det" in text


def test_theta2_output_transfer_function_balanced(art):
    """By hand from A, b (balanced): (s^2 - 20) X1 + 20 X2 = -3/4 U, 20 X1 + (s^2 - 40) X2 = 5/4 U
    => X2/U = (5/4 (s^2 - 20) - 20 (-3/4)) / det = (5/4 s^2 - 10) / (s^4 - 60 s^2 + 400): zeros +-2 sqrt(2)."""
    tf2 = art["balanced"]["transfer_function_theta2"]
    np.testing.assert_allclose(tf2["num"], [1.25, 0.0, -10.0], atol=1e-12)
    np.testing.assert_allclose(sorted(z["re"] for z in tf2["zeros"]), [-2 * math.sqrt(2), 2 * math.sqrt(2)], atol=1e-12)
    for name in ("balanced", "ucb"):
        assert _claim(art[name], "controllability.obvious_outputs_unstable_zero_dynamics")["agrees"] is True


def test_printed_eq3_would_contradict_printed_A(art):
    """With the printed G2 = +e sin(th1 + th2), -M(0)^{-1} dG/dtheta (by hand for balanced: M(0) = [[20, 12],
    [12, 8]], dG = [[-160, -80], [80, 80]]) is [[140, 100], [-220, -160]], not the printed [[20, -20], [-20, 40]]."""
    got = np.asarray(art["balanced"]["A_with_printed_eq3"])[2:, :2]
    M0 = np.array([[20.0, 12.0], [12.0, 8.0]])
    np.testing.assert_allclose(got, -np.linalg.solve(M0, np.array([[-160.0, -80.0], [80.0, 80.0]])), atol=1e-9)
    np.testing.assert_allclose(got, [[140, 100], [-220, -160]], atol=1e-9)


def test_fig6_listing_method_differs(art):
    """linearize.m drops u0 dg/dx: at theta2 = pi/2 (balanced, theta1 = -pi/4) the two determinants differ."""
    p = load_params("balanced")
    e = ref.coefficients(p)["e"]
    x = [-math.pi / 4, math.pi / 2, 0, 0]
    with_trim = ref.ctrb_det(*ref.jacobian(p, x, -e * math.sin(math.pi / 4)))
    # Jac[f] alone equals the Jacobian of f + g u at u = 0 (g's Jacobian is multiplied by u)
    without = ref.ctrb_det(*ref.jacobian(p, x, 0.0))
    c = _claim(art["balanced"], "controllability.fig6_method")
    got = c["computed"]["det_at_theta2_pi_over_2"]
    assert got["this stage"] == pytest.approx(with_trim, rel=1e-5)
    assert got["listing"] == pytest.approx(without, rel=1e-5)
    assert abs(with_trim - without) > 0.1
    assert c["agrees"] is False


def test_balanced_line_theta2_pi_is_controllable_except_at_the_crossings(art, balanced):
    """d = e: on (theta1, pi) dG/dtheta = e cos th1 [[0, 1], [1, 1]], M(pi) = [[4, 4], [4, 8]], bv = (-1/4, 1/4),
    L bv = -(e cos th1 / 16)(2, -1), det[bv, L bv] = e cos th1 / 64, det W = -(25/16) cos^2 th1 (by hand); the
    reference model's finite-difference A agrees."""
    e = ref.coefficients(balanced)["e"]
    for th1 in (0.0, 0.7, 2.0, -2.8):
        A, b = ref.jacobian(balanced, [th1, math.pi, 0, 0], -e * math.sin(th1 + math.pi))
        assert ref.ctrb_det(A, b) == pytest.approx(-25 / 16 * math.cos(th1) ** 2, abs=1e-5)
    line = art["balanced"]["theta2_pi_line"]
    np.testing.assert_allclose(line["det"], -25 / 16 * np.cos(line["theta1"]) ** 2, rtol=0, atol=1e-12)


def test_E_components(art):
    """Section 4.2 says E always has two components: true for ucb; for balanced the line theta2 = pi adds two arcs."""
    assert art["ucb"]["controllable_equilibria"]["count"] == 2
    assert art["balanced"]["controllable_equilibria"]["count"] == 4
    assert _claim(art["ucb"], "controllability.E_two_components")["agrees"] is True
    assert _claim(art["balanced"], "controllability.E_two_components")["agrees"] is False


def test_theorem2_rank_drops_only_at_the_balanced_crossings(art, balanced):
    """rank DF = 3 + rank grad G1 at rest: at (-pi/2, pi) (balanced) cos th1 = cos(th1 + th2) = 0, rank 3."""
    e = ref.coefficients(balanced)["e"]
    A, b = ref.jacobian(balanced, [-math.pi / 2, math.pi, 0, 0], -e * math.sin(math.pi / 2))
    s = np.linalg.svd(np.column_stack([A, b]), compute_uv=False)
    assert s[-1] / s[0] < 1e-8
    assert art["balanced"]["DF_rank"]["min_ratio_off_E"] < 1e-12
    for name in ("balanced", "ucb"):
        assert art[name]["DF_rank"]["min_ratio_on_E"] > 1e-3
        assert _claim(art[name], "controllability.theorem2_DF_full_rank")["agrees"] is True


def test_zero_dynamics_of_theta1_and_theta2(art):
    """Balanced: theta1/tau zeros +-2 sqrt(5/3) (memo, Section 3.1); theta2/tau numerator e2^T adj(s^2 I - K) bv =
    5/4 s^2 - 10 with K = [[20, -20], [-20, 40]], bv = (-3/4, 5/4) (by hand): zeros +-2 sqrt 2."""
    zd = art["balanced"]["zero_dynamics"]
    got1 = sorted(v["re"] for v in zd["theta1"]["eigenvalues"])
    got2 = sorted(v["re"] for v in zd["theta2"]["eigenvalues"])
    np.testing.assert_allclose(got1, [-2 * math.sqrt(5 / 3), 2 * math.sqrt(5 / 3)], rtol=1e-12)
    np.testing.assert_allclose(got2, [-2 * math.sqrt(2), 2 * math.sqrt(2)], rtol=1e-12)
    assert zd["theta1"]["relative_degree"] == zd["theta2"]["relative_degree"] == 2
    for name in ("balanced", "ucb"):
        assert _claim(art[name], "controllability.theta1_io_feedback_cancels_rhp_zero")["agrees"] is True
        assert _claim(art[name], "controllability.theta2_zero_dynamics_unstable")["agrees"] is True


def test_listing_gravity_is_an_erratum_and_det_scales_with_g_squared(art, ucb):
    """acrobot.m real[]: gr -> 98/100 where Table 1 has 9.8; det W ~ g^2 (det W = -det[bv, L bv]^2, L ~ g), so the
    curve with the listing's g is 100 times smaller; checked here with the reference model at g and g/10."""
    from dataclasses import replace

    c = _claim(art["ucb"], "controllability.listing_parameters")
    assert c["agrees"] is False and c["computed"]["differences [table, listing]"] == {"g": [9.8, 0.98]}
    assert _claim(art["balanced"], "controllability.listing_parameters")["agrees"] is True
    slow = replace(ucb, g=0.98)
    e, e_slow = ref.coefficients(ucb)["e"], ref.coefficients(slow)["e"]
    th1, th2 = -0.3, 0.8
    d_fast = ref.ctrb_det(*ref.jacobian(ucb, [th1, th2, 0, 0], -e * math.sin(th1 + th2)))
    d_slow = ref.ctrb_det(*ref.jacobian(slow, [th1, th2, 0, 0], -e_slow * math.sin(th1 + th2)))
    assert d_fast / d_slow == pytest.approx(100, rel=1e-5)
    ml = art["ucb"]["manifold_listing"]
    assert ml["g"] == 9.8 and ml["g_listing"] == pytest.approx(0.98)
    np.testing.assert_allclose(np.asarray(ml["det_with_listing_g"]) * 100, ml["det"], rtol=1e-9, atol=1e-12)


def test_hanging_component(art):
    assert art["ucb"]["hanging_manifold"]["det_zeros_theta2"] == []
    assert art["balanced"]["hanging_manifold"]["det_zeros_theta2"] == pytest.approx([-math.pi, math.pi])
    # Same det as the inverted curve at the same theta2 (G changes sign under theta1 -> theta1 + pi).
    for name in ("balanced", "ucb"):
        np.testing.assert_allclose(
            art[name]["hanging_manifold"]["det"], art[name]["manifold"]["det"], rtol=1e-9, atol=1e-12
        )
