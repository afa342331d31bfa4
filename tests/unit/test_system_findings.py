"""The involutivity test and the output of eq. (14) for system files, against derivations written here and
against the acrobot's own, separately derived stages (acrobotctl.model.acrobot, not the Lagrangian route).

Feedback invariance used below: under u = alpha(x) + beta(x) v (beta != 0) the input field becomes
g_v = beta g and every column of det [g, ad_f g, ad_f^2 g, [X_i, X_j]] becomes beta^k times the old one plus
terms in the span of the earlier columns (ad_{f + g alpha} g = ad_f g - (L_g alpha) g, ...): the three
generators scale by beta each and the bracket [beta g, beta ad_f g + ...] by beta^2, so
d_u = d_v / beta^5. A hand computation in the partially linearized form (input v = acceleration of the
actuated coordinate) therefore gives the determinant of the original system exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from acrobotctl.config import load_params
from acrobotctl.errors import StageError
from acrobotctl.model import acrobot as ac
from acrobotctl.model.involution import involutivity_of
from acrobotctl.model.lagrangian import load_system, validate_system
from acrobotctl.model.linearization import system_for
from acrobotctl.model.output import output_closed_form
from acrobotctl.model.system_findings import exact_check_summary, output_coefficients, output_summary, sample_states

RTOL_DET = 1e-9  # 50-digit evaluation of the code against float64 formulas of O(1) relative size
TOL_C = 1e-9  # double-precision null vectors of O(10) coefficients


@pytest.fixture(scope="module")
def systems():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_system(name)
        return cache[name]

    return get


@pytest.fixture(scope="module")
def checks(systems):
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = exact_check_summary(systems(name))
        return cache[name]

    return get


# ---------------------------------------------------------------- exact-check


def test_cart_pole_d1_is_the_hand_derived_one(checks):
    """Cart-pole (Gymnasium, uniform pole of half-length l): with v = x'' the pole obeys
    theta'' = k (g sin theta - v cos theta), k = 3 / (4 l), so in z = (x, theta, x', theta')
    f_v = (x', theta', 0, k g sin theta), g_v = (0, 0, 1, -k cos theta). By hand:
    ad g = (-1, k c, 0, k s theta'), [g, ad g] = (0, 0, 0, -2 k^2 s c), ad^2 g = (0, -2 k s theta', 0, ..),
    and det [g, ad g, ad^2 g, [g, ad g]] = (-2 k^2 s c)(2 k s theta') = -4 k^3 s^2 c theta'.
    The force is F = beta v + .. with beta = mt - mp l k cos^2 theta (cart equation with theta'' substituted).
    """
    mc, mp, half = 1.0, 0.1, 0.5  # g drops out of d1
    k = 3 / (4 * half)
    data = checks("cart-pole")
    assert data["determinants"]["d1"] == "det [g, ad_f g, ad_f^2 g, [g, ad_f g]]"
    for p in data["points"]:
        _, theta, _, theta_dot = p["x"]
        beta = mc + mp - mp * half * k * math.cos(theta) ** 2
        expected = -4 * k**3 * math.sin(theta) ** 2 * math.cos(theta) * theta_dot / beta**5
        assert p["d1"] == pytest.approx(expected, rel=RTOL_DET, abs=1e-300), p["x"]
    assert not data["involutive"] and not data["linearizable"] and data["full_rank_upright"]
    assert max(abs(p["d1_rel"]) for p in data["points"]) > 1e-4  # the samples do see it


def test_ball_and_beam_d1_is_the_hand_derived_one(checks):
    """Ball and beam (Hauser, Sastry & Kokotovic 1992, eq. (2.1)): with v = theta'' and B = M / (Jb/R^2 + M),
    z = (r, theta, r', theta'): f_v = (r', theta', B (r theta'^2 - g sin theta), 0), g_v = e4. By hand:
    ad g = -(0, 1, 2 B r theta', 0), [g, ad g] = (0, 0, -2 B r, 0), ad^2 g = (2 B r theta', 0, .., 0) and
    det [e4, ad g, ad^2 g, [g, ad g]] = 4 B^2 r^2 theta'. The torque is tau = (M r^2 + J + Jb) v + ..: beta.
    Not involutive near upright, as the paper says (the reason it turns to approximate linearization).
    """
    M, R, Jb, J = 0.05, 0.01, 2.0e-6, 0.02
    B = M / (Jb / R**2 + M)
    data = checks("ball-and-beam")
    for p in data["points"]:
        r, _, _, theta_dot = p["x"]
        expected = 4 * B**2 * r**2 * theta_dot / (M * r**2 + J + Jb) ** 5
        assert p["d1"] == pytest.approx(expected, rel=RTOL_DET, abs=1e-300), p["x"]
    assert not data["linearizable"]
    # the symbolic determinant (short enough here) is the same function
    r, theta_dot = sp.symbols("r theta_dot", real=True)
    symbolic = sp.sympify(data["symbolic"]["d1"], locals={"r": r, "theta_dot": theta_dot})
    beta = sp.Rational(1, 20) * r**2 + sp.Rational(20002, 10**6)
    assert sp.simplify(symbolic - 4 * sp.Rational(5, 7) ** 2 * r**2 * theta_dot / beta**5) == 0


def test_reaction_wheel_is_exactly_linearizable(checks):
    """Reaction-wheel pendulum (Spong, Corke & Lozano 2001): M is constant, the unactuated equation is
    d11 q1'' + I2 q2'' + phi(q1) = 0, so y = d11 q1 + I2 q2 has y'' = -phi(q1), y''' = -phi'(q1) q1' and
    y'''' = -phi'' q1'^2 - phi' q1'' with q1'' depending on u (det M != 0, I2 != 0): relative degree 4 where
    phi'(q1) = -(m1 lc1 + m2 l1) g cos q1 != 0, e.g. at upright. An output of relative degree n exists iff
    the system is input/state linearizable (Isidori, Lemma 4.2.1 / Theorem 4.2.3), so every d vanishes."""
    data = checks("reaction-wheel")
    assert data["full_rank_upright"] and data["involutive"] and data["linearizable"]
    assert data["symbolic"] == {"d1": "0", "d2": "0", "d3": "0"}
    assert all(v == "zero" for p in data["points"] for v in p["verdict"].values())


def test_acrobot_ucb_file_matches_the_acrobot_exact_check(systems, checks):
    """The memo's result (Section 3.2): the acrobot is not input/state linearizable; d2 (with
    [ad_f g, ad_f^2 g]) is the nonzero determinant. The system file's f, g (Euler-Lagrange from T, V) and the
    acrobot model of Table 1 (acrobotctl.model.acrobot, eq. (1)) are derived separately: their determinants
    must agree point by point."""
    data = checks("acrobot-ucb")
    points = sample_states(systems("acrobot-ucb"))
    reference = involutivity_of(system_for(load_params("ucb")), points=points)
    assert not data["linearizable"] and not reference["linearizable"]
    assert data["largest"]["determinant"] == "d2"
    assert reference["nonzero"] == {"d1": False, "d2": True, "d3": False}
    for mine, theirs in zip(data["points"], reference["points"], strict=True):
        assert mine["verdict"] == theirs["verdict"]
        for lab in ("d1", "d2", "d3"):
            assert mine[f"{lab}_rel"] == pytest.approx(theirs[f"{lab}_rel"], rel=1e-9, abs=1e-30), (lab, mine["x"])


def test_the_samples_are_seeded_and_near_upright(systems):
    system = systems("pendubot")
    first, again = sample_states(system, seed=3), sample_states(system, seed=3)
    assert first == again and first != sample_states(system, seed=4)
    assert first[0] == [0.0, 0.0, 0.0, 0.0]
    assert all(abs(v) <= 0.3 for p in first for v in p)


# ---------------------------------------------------------------- output (eq. (14))


def _c_at(system, values):
    return [p["c"] for p in output_coefficients(system, values)]


def test_reaction_wheel_output_is_the_flat_output(systems):
    """x1 = q2 (the wheel), x2 = q1 (upright for every q2): h = q2 + (d11 / I2) q1 is the relative-degree-4
    output above, divided by I2; d11 = m1 lc1^2 + I1 + m2 l1^2 + I2."""
    m1, lc1, I1, l1, m2, I2 = 0.2, 0.15, 0.0015, 0.3, 0.1, 0.0005
    expected = [1.0, (m1 * lc1**2 + I1 + m2 * l1**2 + I2) / I2, 0.0, 0.0]
    for c in _c_at(systems("reaction-wheel"), [-2.0, 0.0, 1.3]):
        np.testing.assert_allclose(c, expected, rtol=TOL_C, atol=TOL_C)


def test_cart_pole_output(systems):
    """Linearized at theta = 0: x'' + (4/3) l theta'' = g theta (pole equation over mp l), so y = x + (4l/3) theta
    has y'' = g theta and y'''' = g theta'', which holds the force: c = (1, 4 l / 3, 0, 0) for every x."""
    for c in _c_at(systems("cart-pole"), [-1.0, 0.0, 2.5]):
        np.testing.assert_allclose(c, [1.0, 4 * 0.5 / 3, 0.0, 0.0], rtol=TOL_C, atol=TOL_C)


def test_ball_and_beam_output_is_the_ball_position(systems):
    """Linearized at (r, 0): r'' = -B g theta and theta'' = (tau - M g r)/(M r^2 + J + Jb): y = r has
    y'''' = -B g theta'', which holds tau, so c = (1, 0, 0, 0) at every r."""
    for c in _c_at(systems("ball-and-beam"), [-0.5, 0.0, 0.8]):
        np.testing.assert_allclose(c, [1.0, 0.0, 0.0, 0.0], atol=TOL_C)


def test_acrobot_ucb_output_matches_the_acrobot_output_stage(systems):
    """The acrobot's h is derived symbolically in balancing coordinates with beta (acrobotctl.model.output);
    the system file's c comes from SVDs in (theta2, theta1 - theta1_e(theta2), ...): same coordinates."""
    h = output_closed_form(load_params("ucb"))
    closed = sp.lambdify(ac.x1, [sp.diff(h, xi) for xi in (ac.x2, ac.x3, ac.x4)], "numpy")
    values = [-2.5, -1.0, 0.0, 0.7, 2.0, 3.0]
    for x1, c in zip(values, _c_at(systems("acrobot-ucb"), values), strict=True):
        expected = [1.0, *[float(v) for v in closed(x1)]]
        np.testing.assert_allclose(c, expected, rtol=TOL_C, atol=TOL_C, err_msg=f"x1 = {x1}")


def test_pendubot_has_no_output_where_link_two_decouples(systems):
    """At q1 = +-pi/2 on the manifold (q2 = -q1: link 1 horizontal, link 2 straight up), cos q2 = 0 removes the
    coupling m2 l1 lc2 cos q2 q1'' from the passive equation; linearized, the absolute angle phi = q1 + q2
    obeys (I2 + m2 lc2^2) phi'' = g m2 lc2 phi, free of the input. The rows of phi and phi' are then two
    independent left null vectors of W: eq. (14) does not determine c there, and nowhere else."""
    data = output_summary(systems("pendubot"), samples=61)
    where = sorted(p["parameter"] for p in data["not_solvable"])
    assert where == pytest.approx([-math.pi / 2, math.pi / 2], abs=1e-12)
    assert all("rank < 3" in p["reason"] for p in data["not_solvable"])
    assert data["solvable"] == 59


@pytest.mark.parametrize(
    "name", ["acrobot-ucb", "acrobot-spong", "pendubot", "cart-pole", "reaction-wheel", "ball-and-beam"]
)
def test_relative_degree_four_at_upright(systems, name):
    """Controllable at upright (det [b, Ab, A^2 b, A^3 b] != 0, the controllability findings) and c W = 0 with
    c != 0: c A^k b = 0 for k < 3 and c A^3 b != 0 (else c would annihilate the full controllability matrix)."""
    system = systems(name)
    assert abs(float(system.controllability_determinant_upright())) > 0
    up = output_summary(system, samples=3)["upright"]
    assert up["relative_degree"] == 4
    assert max(up["markov_relative"][:3]) < 1e-9 < up["markov_relative"][3]


DECOUPLED = {
    "model": "lagrangian",
    "name": "decoupled",
    "source": "a test: two decoupled bodies",
    "coordinates": ["a", "b"],
    "parameters": {},
    "kinetic": "a_dot**2 / 2 + b_dot**2 / 2",
    "potential": "cos(b)",
    "input": [1, 0],
    "upright": [0, 0],
    "manifold_parameter": "a",
}


def test_output_that_never_applies_is_a_stage_error():
    """Two decoupled bodies, the input on the first only: the second's rows are null vectors of W everywhere."""
    from acrobotctl.model.lagrangian import derive

    system = derive(validate_system(dict(DECOUPLED)))
    with pytest.raises(StageError, match=r"eq\. \(14\) has no solution anywhere"):
        output_summary(system, samples=5)


@pytest.mark.parametrize("damping, zero", [([0, 0], True), ([0.1, 0.1], False)])
def test_velocity_coefficients_vanish_exactly_without_damping(damping, zero):
    """Without damping the linearization at rest is A = [[0, I], [K, 0]], so A b = (v, 0) and A^2 b = (0, K v)
    with v = M^-1 B: c b = 0 and c A^2 b = 0 make the velocity part of c orthogonal to v and K v, which span R^2
    where the point is controllable, hence c3 = c4 = 0 (the acrobot output stage's argument, any inertia).
    Viscous damping puts -M^-1 D in A's velocity block and breaks it."""
    from pathlib import Path

    from acrobotctl.config import read_yaml_file
    from acrobotctl.model.lagrangian import derive

    raw = read_yaml_file(Path(__file__).resolve().parents[2] / "systems" / "acrobot-spong.yaml")
    raw["damping"] = damping
    c = output_coefficients(derive(validate_system(raw)), [0.0, 1.0])
    velocity = max(abs(v) for p in c for v in p["c"][2:])
    assert (velocity < TOL_C) is zero, velocity


def test_rank_condition_fails_for_decoupled_bodies():
    """f = (a', b', 0, sin b), g = e_a' (a'' = u, b'' = sin b): ad_f g = -(df/da') = -e_a and ad_f^2 g =
    -(df/da)(-1) = 0, so {g, .., ad_f^3 g} has rank 2 at upright: condition (i) fails, not linearizable, and
    condition (ii) is not evaluated."""
    from acrobotctl.model.lagrangian import derive

    data = exact_check_summary(derive(validate_system(dict(DECOUPLED))), count=2)
    assert data["rank_upright"] == 2 and not data["full_rank_upright"]
    assert data["involutive"] is None and not data["linearizable"] and data["points"] == []
