"""The model (acrobotctl.model.acrobot) against outside references.

Expected values come from (a) the Drake and Gymnasium accelerations in tests/data (two independent
implementations), (b) an Euler-Lagrange derivation written out here from T and V, (c) the memo's
eqs. (1)-(2) in a..e with the corrected eq. (3), and (d) finite differences.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from acrobotctl.model import acrobot as ac
from acrobotctl.model.acrobot import memo_coefficients, theta1, theta1dot, theta2, theta2dot
from acrobotctl.model.linearization import numeric_fields, system_for

DATA = Path(__file__).resolve().parent.parent / "data"

ORACLE_RTOL = 1e-12  # the two oracles agree with each other to ~2e-13 (tests/data/README.md)
ORACLE_ATOL = 1e-11  # accelerations up to ~1e3 rad/s^2
FD_STEP = 1e-6
FD_RTOL = 1e-7  # central differences, O(h^2) truncation plus roundoff ~1e-10 / h


def _rows(name):
    with open(DATA / f"acrobot_xdot_{name}.csv", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_accelerations_match_drake_and_gymnasium(name, request):
    params = request.getfixturevalue(name)
    fields = numeric_fields(system_for(params))
    rows = _rows(name)
    assert len(rows) == 200
    got, drake, gym = [], [], []
    for r in rows:
        x = np.array([float(r[k]) for k in ("theta1", "theta2", "theta1dot", "theta2dot")])
        xdot = fields.rhs(x, float(r["tau"]))
        got.append(xdot[2:])
        drake.append([float(r["drake_theta1ddot"]), float(r["drake_theta2ddot"])])
        gym.append([float(r["gym_theta1ddot"]), float(r["gym_theta2ddot"])])
    np.testing.assert_allclose(got, drake, rtol=ORACLE_RTOL, atol=ORACLE_ATOL, err_msg=f"{name}: vs Drake")
    np.testing.assert_allclose(got, gym, rtol=ORACLE_RTOL, atol=ORACLE_ATOL, err_msg=f"{name}: vs Gymnasium")


def _euler_lagrange():
    """M, (C thetadot), G by Euler-Lagrange from T and V written out by hand (symbolic parameters)."""
    t = sp.Symbol("t")
    q1, q2 = sp.Function("q1")(t), sp.Function("q2")(t)
    l1, l2, m1, m2, g = ac.l1, ac.l2, ac.m1, ac.m2, ac.grav
    # Hip and tip positions, theta1 from the upright vertical, theta2 relative (Fig. 1), y up.
    xh, yh = l1 * sp.sin(q1), l1 * sp.cos(q1)
    xt, yt = xh + l2 * sp.sin(q1 + q2), yh + l2 * sp.cos(q1 + q2)
    T = sp.Rational(1, 2) * m1 * (sp.diff(xh, t) ** 2 + sp.diff(yh, t) ** 2) + sp.Rational(1, 2) * m2 * (
        sp.diff(xt, t) ** 2 + sp.diff(yt, t) ** 2
    )
    V = m1 * g * yh + m2 * g * yt
    L = T - V
    eqs = [sp.diff(sp.diff(L, sp.diff(q, t)), t) - sp.diff(L, q) for q in (q1, q2)]
    a1, a2 = sp.symbols("a1 a2")
    reps = {sp.diff(q1, t, 2): a1, sp.diff(q2, t, 2): a2}
    reps2 = {sp.diff(q1, t): theta1dot, sp.diff(q2, t): theta2dot}
    reps3 = {q1: theta1, q2: theta2}
    eqs = [sp.expand(e.subs(reps).subs(reps2).subs(reps3)) for e in eqs]
    M = sp.Matrix([[e.coeff(a1), e.coeff(a2)] for e in eqs])
    rest = sp.Matrix([e.subs({a1: 0, a2: 0}) for e in eqs])
    G = rest.subs({theta1dot: 0, theta2dot: 0})
    Cqd = rest - G
    return M, Cqd, G


def _zero(expr) -> bool:
    return sp.simplify(sp.expand_trig(expr)) == 0


def test_mcg_match_euler_lagrange():
    M, C, G = ac.lagrangian_terms()
    M_el, Cqd_el, G_el = _euler_lagrange()
    qd = sp.Matrix([theta1dot, theta2dot])
    for i in range(2):
        assert _zero(G[i] - G_el[i]), f"G[{i}]"
        assert _zero((C * qd)[i] - Cqd_el[i]), f"(C thetadot)[{i}]"
        for j in range(2):
            assert _zero(M[i, j] - M_el[i, j]), f"M[{i},{j}]"


def test_mcg_match_memo_eqs_1_2_and_corrected_3():
    """Memo eqs. (1), (2) in a..e; eq. (3) with the second row's sign corrected (G2 = -e sin(th1 + th2))."""
    co = memo_coefficients()
    a, b, c, d, e = (co[k] for k in "abcde")
    s2, c2 = sp.sin(theta2), sp.cos(theta2)
    M_memo = sp.Matrix([[a + b + 2 * c * c2, b + c * c2], [b + c * c2, b]])
    C_memo = sp.Matrix([[-c * s2 * theta2dot, -c * s2 * (theta1dot + theta2dot)], [c * s2 * theta1dot, 0]])
    G_corrected = sp.Matrix([-d * sp.sin(theta1) - e * sp.sin(theta1 + theta2), -e * sp.sin(theta1 + theta2)])
    G_printed = sp.Matrix([-d * sp.sin(theta1) - e * sp.sin(theta1 + theta2), e * sp.sin(theta1 + theta2)])
    M, C, G = ac.lagrangian_terms()
    for i in range(2):
        for j in range(2):
            assert _zero(M[i, j] - M_memo[i, j])
            assert _zero(C[i, j] - C_memo[i, j])
        assert _zero(G[i] - G_corrected[i])
    assert not _zero(G[1] - G_printed[1]), "the printed eq. (3) second row should differ from the derivation"


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_jacobian_linearization_matches_finite_differences(name, request):
    """A = d(f + g u0)/dx at the upright point and at an equilibrium on the manifold, by central differences."""
    params = request.getfixturevalue(name)
    system = system_for(params)
    fields = numeric_fields(system)
    e = float(memo_coefficients(params)["e"])
    d = float(memo_coefficients(params)["d"])
    th2 = 0.7
    th1 = -np.arctan2(e * np.sin(th2), d + e * np.cos(th2))
    for x0 in (np.zeros(4), np.array([th1, th2, 0.0, 0.0])):
        u0 = -e * np.sin(x0[0] + x0[1])
        assert np.max(np.abs(fields.rhs(x0, u0))) < 1e-12, "not an equilibrium"
        A_fd = np.column_stack(
            [
                (fields.rhs(x0 + FD_STEP * ei, u0) - fields.rhs(x0 - FD_STEP * ei, u0)) / (2 * FD_STEP)
                for ei in np.eye(4)
            ]
        )
        A, b = fields.linearization(x0, u0)
        np.testing.assert_allclose(A, A_fd, rtol=FD_RTOL, atol=1e-6)
        # and the sympy route (system.jacobian_linearization) gives the same at the upright point
        if not x0.any():
            As, bs = system.jacobian_linearization({s: 0 for s in system.states}, 0)
            np.testing.assert_allclose(np.array(As, dtype=float), A, rtol=0, atol=1e-12)
            np.testing.assert_allclose(np.array(bs, dtype=float).ravel(), b, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_trim_holds_random_equilibria(name, request):
    """u0 = -e sin(th1 + th2) makes f + g u0 = 0 at th1 = -beta(th2) (and fails with the printed +e sin)."""
    params = request.getfixturevalue(name)
    fields = numeric_fields(system_for(params))
    co = memo_coefficients(params)
    d, e = float(co["d"]), float(co["e"])
    rng = np.random.default_rng(2)
    for th2 in rng.uniform(-3.0, 3.0, 10):
        th1 = -np.arctan2(e * np.sin(th2), d + e * np.cos(th2))
        x = np.array([th1, th2, 0, 0])
        assert np.max(np.abs(fields.rhs(x, -e * np.sin(th1 + th2)))) < 1e-12
        if abs(np.sin(th1 + th2)) > 1e-3:
            assert np.max(np.abs(fields.rhs(x, +e * np.sin(th1 + th2)))) > 1e-3


# ----------------------------------------------------------------- beta and the balancing coordinates
# Oracle: the centre of mass drawn from the link geometry (Fig. 1 and Fig. 14), written out here.

BETA_ATOL = 1e-13  # rad: atan2 of O(100) arguments, a few ulp
BETA_PRIME_RTOL = 1e-7  # central difference, h = 1e-5: O(h^2) truncation plus roundoff ~1e-16 / h


def _centre_of_mass_angle(params, th1, th2):
    """Angle of the centre of mass from the upright vertical (+ toward +x), from the mass positions."""
    l1, l2, m1, m2 = params.l1, params.l2, params.m1, params.m2
    th1, th2 = np.broadcast_arrays(np.asarray(th1, dtype=float), np.asarray(th2, dtype=float))
    hip = np.array([l1 * np.sin(th1), l1 * np.cos(th1)])
    tip = hip + np.array([l2 * np.sin(th1 + th2), l2 * np.cos(th1 + th2)])
    com = (m1 * hip + m2 * tip) / (m1 + m2)
    return np.arctan2(com[0], com[1])


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_beta_is_the_centre_of_mass_angle(name, request):
    """x2 = theta1 + beta(theta2) is the centre-of-mass angle (Section 4.2, Appendix A), for any theta1."""
    params = request.getfixturevalue(name)
    rng = np.random.default_rng(11)
    th1, th2 = rng.uniform(-0.5, 0.5, 200), rng.uniform(-3.0, 3.0, 200)
    d, e = ac.coefficients_d_e(params)
    want = _centre_of_mass_angle(params, th1, th2)
    got = th1 + ac.beta_numeric(th2, d, e)
    np.testing.assert_allclose(got, want, rtol=0, atol=BETA_ATOL, err_msg=f"{name}: theta1 + beta")
    np.testing.assert_allclose(ac.beta_function(params)(th2), ac.beta_numeric(th2, d, e), rtol=0, atol=0)
    scalar = [ac.beta_numeric(float(t), d, e, backend="math") for t in th2]
    np.testing.assert_allclose(scalar, ac.beta_numeric(th2, d, e), rtol=0, atol=BETA_ATOL, err_msg="math backend")


def test_balanced_beta_is_half_theta2(balanced):
    """Table 1 balanced values (d = e): beta = theta2/2, the memo's theta1 + theta2/2 (Section 2, Fig. 9)."""
    th2 = np.linspace(-3.0, 3.0, 61)
    np.testing.assert_allclose(ac.beta_function(balanced)(th2), th2 / 2, rtol=0, atol=BETA_ATOL)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_beta_prime_is_the_derivative_of_the_centre_of_mass_angle(name, request):
    params = request.getfixturevalue(name)
    d, e = ac.coefficients_d_e(params)
    th2, h = np.linspace(-2.5, 2.5, 51), 1e-5
    fd = (_centre_of_mass_angle(params, 0.0, th2 + h) - _centre_of_mass_angle(params, 0.0, th2 - h)) / (2 * h)
    np.testing.assert_allclose(ac.beta_prime_numeric(th2, d, e), fd, rtol=BETA_PRIME_RTOL, atol=1e-9)
    # The memo's slope at 0 (Appendix A): l2 m2 / (l1 m1 + (l1 + l2) m2).
    l1, l2, m1, m2 = params.l1, params.l2, params.m1, params.m2
    np.testing.assert_allclose(ac.beta_prime_numeric(0.0, d, e), l2 * m2 / (l1 * m1 + (l1 + l2) * m2), rtol=1e-14)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_beta_symbolic_and_numeric_agree(name, request):
    """The closed forms (sympy) and the float twins are one beta: same values, same derivative."""
    params = request.getfixturevalue(name)
    d, e = ac.coefficients_d_e(params)
    derivs = ac.beta_derivatives(params, order=1)
    th2 = np.linspace(-2.5, 2.5, 26)
    b0 = sp.lambdify(theta2, derivs[0], "numpy")(th2)
    b1 = sp.lambdify(theta2, derivs[1], "numpy")(th2)
    np.testing.assert_allclose(b0, ac.beta_numeric(th2, d, e), rtol=0, atol=BETA_ATOL)
    np.testing.assert_allclose(b1, ac.beta_prime_numeric(th2, d, e), rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_balancing_coordinates_along_a_motion(name, request):
    """x1 = theta2, x2 = centre-of-mass angle, x3 = x1', x4 = x2' along theta(t); the inverse undoes them."""
    params = request.getfixturevalue(name)
    phi = ac.to_balancing_numeric(params)

    def theta(t):
        return 0.3 * np.sin(1.3 * t) - 0.1, 1.1 * np.cos(0.7 * t) + 0.2

    def thetadot(t):
        return 0.39 * np.cos(1.3 * t), -0.77 * np.sin(0.7 * t)

    t, h = np.linspace(0.0, 5.0, 41), 1e-5
    x = np.array([*theta(t), *thetadot(t)])
    y = phi(x)
    com = _centre_of_mass_angle(params, *theta(t))
    com_rate = (_centre_of_mass_angle(params, *theta(t + h)) - _centre_of_mass_angle(params, *theta(t - h))) / (2 * h)
    np.testing.assert_allclose(y[0], x[1], rtol=0, atol=0)
    np.testing.assert_allclose(y[1], com, rtol=0, atol=BETA_ATOL, err_msg="x2")
    np.testing.assert_allclose(y[2], x[3], rtol=0, atol=0)
    np.testing.assert_allclose(y[3], com_rate, rtol=BETA_PRIME_RTOL, atol=1e-9, err_msg="x4")
    d, e = ac.coefficients_d_e(params)
    back = ac.from_balancing(*y, ac.beta_numeric(y[0], d, e), ac.beta_prime_numeric(y[0], d, e))
    np.testing.assert_allclose(np.array(back), x, rtol=0, atol=1e-14, err_msg="inverse")


def test_balancing_system_is_the_acrobot_in_balancing_coordinates(ucb):
    """d/dt of to_balancing(x) along f + g u equals the balancing system's f + g u at the mapped point."""
    sys_b = ac.balancing_system(ucb)
    fb = sp.lambdify((*sys_b.states, sys_b.u), ac.substitute_beta(sys_b.rhs(), ucb), "numpy")
    fields = numeric_fields(system_for(ucb))
    phi = ac.to_balancing_numeric(ucb)
    rng = np.random.default_rng(5)
    for _ in range(5):
        x, u = rng.uniform(-0.6, 0.6, 4), float(rng.uniform(-2, 2))
        xdot = fields.rhs(x, u)
        h = 1e-6
        ydot_fd = (phi(x + h * xdot) - phi(x - h * xdot)) / (2 * h)
        np.testing.assert_allclose(np.ravel(fb(*phi(x), u)), ydot_fd, rtol=FD_RTOL, atol=1e-8)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_inverted_equilibrium_has_the_centre_of_mass_above_the_bar(name, request):
    params = request.getfixturevalue(name)
    fields = numeric_fields(system_for(params))
    for x1 in (-1.0, 0.0, 0.5, 1.0, 2.0):
        x_e = np.array(ac.inverted_equilibrium(params, x1))
        assert x_e[1] == x1 and x_e[2] == x_e[3] == 0.0
        assert abs(_centre_of_mass_angle(params, x_e[0], x_e[1])) < BETA_ATOL
        u_e = float(ac.trim(params, x_e[0], x_e[1]))
        np.testing.assert_allclose(fields.rhs(x_e, u_e), 0.0, atol=1e-12, err_msg=f"{name}: f + g u_e at x1 = {x1}")


def test_symbolic_upright_linearization_is_the_printed_A_b():
    """Section 3.1's A and b (typed in from the memo; symbolic in l1, l2, m1, m2, g)."""
    A, b = ac.symbolic_upright_linearization()
    l1, l2, m1, m2, g = ac.l1, ac.l2, ac.m1, ac.m2, ac.grav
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
    assert all(sp.simplify(v) == 0 for v in A - A_memo)
    assert all(sp.simplify(v) == 0 for v in b - b_memo)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_symbolic_upright_linearization_matches_the_numeric_model(name, request):
    params = request.getfixturevalue(name)
    A, b = ac.symbolic_upright_linearization()
    subs = ac.param_subs(params)
    A_num, b_num = numeric_fields(system_for(params)).linearization(np.zeros(4), 0.0)
    np.testing.assert_allclose(np.array(A.subs(subs), dtype=float), A_num, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(np.array(b.subs(subs), dtype=float).ravel(), b_num, rtol=1e-13, atol=1e-12)


# ----------------------------------------------------------------- the memo's Table 1, by value


def test_table1_columns_are_recognised_by_their_values(balanced, ucb):
    from dataclasses import replace

    from acrobotctl.model import memo

    assert memo.table1_column(balanced) == "Balanced Value" and memo.is_table1_balanced(balanced)
    assert memo.table1_column(ucb) == "Actual Value" and memo.is_table1_actual(ucb)
    renamed = replace(ucb, name="my-copy")
    assert memo.is_table1_actual(renamed) and not memo.is_table1_balanced(renamed)
    assert memo.table1_column(replace(ucb, g=9.81)) is None
    assert memo.table1_column(replace(balanced, name="ucb", m1=7.0)) is None  # the name decides nothing
    # Table 1 of the memo: l1, l2 [m], m1, m2 [kg], g [m/s^2].
    assert memo.TABLE1_BALANCED == {"l1": 0.5, "l2": 1.0, "m1": 8.0, "m2": 8.0, "g": 10.0}
    assert memo.TABLE1_ACTUAL == {"l1": 0.5, "l2": 0.75, "m1": 7.0, "m2": 8.0, "g": 9.8}
    assert memo.LISTING_BETA_FIT == (0.4397, 0.00108799, -0.0018839)  # approximate.m, schedule.m


def test_claims_summary_lists_every_claim_in_one_style():
    from acrobotctl.artifacts import Claim
    from acrobotctl.summary import WIDTH, claims_summary

    claims = [
        Claim("a", 1, 1, True),
        Claim("b", {"K1": 150.0625}, {"K1": 150.0}, False, note="The memo prints 150.0625. It is a typo." + "x" * 200),
        Claim("c", None, None, False),
        Claim("d", 1, 1, True, kind="check"),
    ]
    text = claims_summary(claims)
    assert text.splitlines()[0] == "  claims: 2 agree, 2 disagree"
    assert "    ✓ a" in text and "    ✓ d" in text
    assert "    ✗ b: The memo prints 150.0625" in text and "    ✗ c: computed none" in text
    assert all(len(line) <= WIDTH for line in text.splitlines())
    assert "{" not in text and "null" not in text and "None" not in text
