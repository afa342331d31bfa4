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
    T = sp.Rational(1, 2) * m1 * (sp.diff(xh, t) ** 2 + sp.diff(yh, t) ** 2) \
        + sp.Rational(1, 2) * m2 * (sp.diff(xt, t) ** 2 + sp.diff(yt, t) ** 2)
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
        A_fd = np.column_stack([(fields.rhs(x0 + FD_STEP * ei, u0) - fields.rhs(x0 - FD_STEP * ei, u0)) / (2 * FD_STEP)
                                for ei in np.eye(4)])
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
