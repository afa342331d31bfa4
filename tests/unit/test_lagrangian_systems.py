"""The shipped Lagrangian systems (systems/*.yaml) against independent formulations of their dynamics.

For each system the derived x' = f(x) + g(x) u is compared, at seeded random states and inputs, with the
textbook equations of motion of that system written out by hand below in numpy (each cited, in the
source's own coordinates, mapped to the file's). The Jacobian linearization at ``upright`` is compared with
python-control's ``control.linearize`` and a central-difference Jacobian of that independent right-hand
side; the equilibrium manifold, the transfer functions and the controllability determinant along the
manifold are checked against the same independent right-hand side.

acrobot-ucb is in addition compared with acrobotctl.model.acrobot (the Table 1 model of configs/ucb.yaml,
same angle convention: theta1 from the upright vertical, so the coordinates map one to one) and with the
accelerations computed by Drake and Gymnasium in /work/shared/oracles (copied to tests/data).
"""

from __future__ import annotations

import csv
from math import pi
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from acrobotctl.model.lagrangian import available_systems, load_system

DATA = Path(__file__).resolve().parents[1] / "data"


# ---------------------------------------------------------------- independent equations of motion
# Each returns qddot (2,) for configuration q, velocity qd and input u, in the FILE's coordinates.


def drake_acrobot(p):
    """Drake's AcrobotPlant (examples/acrobot/acrobot_plant.cc: MassMatrix, DynamicsBiasTerm), theta1 from
    hanging down: theta1_drake = theta1 + pi; theta2, the rates and the elbow torque unchanged."""

    def qdd(q, qd, u):
        t1, t2 = q[0] + pi, q[1]
        I1 = p["Ic1"] + p["m1"] * p["lc1"] ** 2
        I2 = p["Ic2"] + p["m2"] * p["lc2"] ** 2
        m2l1lc2 = p["m2"] * p["l1"] * p["lc2"]
        c2, s1, s2, s12 = np.cos(t2), np.sin(t1), np.sin(t2), np.sin(t1 + t2)
        m12 = I2 + m2l1lc2 * c2
        M = np.array([[I1 + I2 + p["m2"] * p["l1"] ** 2 + 2 * m2l1lc2 * c2, m12], [m12, I2]])
        bias = np.array(
            [
                -2 * m2l1lc2 * s2 * qd[1] * qd[0] - m2l1lc2 * s2 * qd[1] ** 2,
                m2l1lc2 * s2 * qd[0] ** 2,
            ]
        )
        bias += [
            p["g"] * p["m1"] * p["lc1"] * s1 + p["g"] * p["m2"] * (p["l1"] * s1 + p["lc2"] * s12),
            p["g"] * p["m2"] * p["lc2"] * s12,
        ]
        bias += [p["b1"] * qd[0], p["b2"] * qd[1]]
        return np.linalg.solve(M, np.array([0.0, u]) - bias)

    return qdd


def spong_block_pendubot(p):
    """Spong & Block (1995): D(q) q'' + C(q, q') q' + g(q) = (tau, 0) with theta1 = m1 lc1^2 + m2 l1^2 + I1,
    theta2 = m2 lc2^2 + I2, theta3 = m2 l1 lc2, theta4 = m1 lc1 + m2 l1, theta5 = m2 lc2, q1 from the
    horizontal, counter-clockwise. The file measures q1 from the upright vertical toward +x (clockwise):
    q_SB = (pi/2 - q1, -q2), so q'_SB = -q', q''_SB = -q'' and tau_SB = -u."""
    th1 = p["m1"] * p["lc1"] ** 2 + p["m2"] * p["l1"] ** 2 + p["I1"]
    th2 = p["m2"] * p["lc2"] ** 2 + p["I2"]
    th3 = p["m2"] * p["l1"] * p["lc2"]
    th4 = p["m1"] * p["lc1"] + p["m2"] * p["l1"]
    th5 = p["m2"] * p["lc2"]
    g = p["g"]

    def qdd(q, qd, u):
        q1, q2 = pi / 2 - q[0], -q[1]
        v1, v2 = -qd[0], -qd[1]
        tau = -u
        D = np.array([[th1 + th2 + 2 * th3 * np.cos(q2), th2 + th3 * np.cos(q2)], [th2 + th3 * np.cos(q2), th2]])
        C = np.array(
            [
                [-th3 * np.sin(q2) * v2, -th3 * np.sin(q2) * v2 - th3 * np.sin(q2) * v1],
                [th3 * np.sin(q2) * v1, 0.0],
            ]
        )
        G = np.array([th4 * g * np.cos(q1) + th5 * g * np.cos(q1 + q2), th5 * g * np.cos(q1 + q2)])
        acc_sb = np.linalg.solve(D, np.array([tau, 0.0]) - C @ np.array([v1, v2]) - G)
        return -acc_sb

    return qdd


def gym_cart_pole(p):
    """Gymnasium CartPole-v1's step (Florian 2007's corrected Barto-Sutton-Anderson equations, no friction):
    temp = (F + mp l theta'^2 sin theta) / (mc + mp),
    theta'' = (g sin theta - cos theta temp) / (l (4/3 - mp cos^2 theta / (mc + mp))),
    x'' = temp - mp l theta'' cos theta / (mc + mp). Same coordinates as the file."""

    def qdd(q, qd, u):
        theta, theta_dot = q[1], qd[1]
        total = p["mc"] + p["mp"]
        temp = (u + p["mp"] * p["l"] * theta_dot**2 * np.sin(theta)) / total
        theta_acc = (p["g"] * np.sin(theta) - np.cos(theta) * temp) / (
            p["l"] * (4.0 / 3.0 - p["mp"] * np.cos(theta) ** 2 / total)
        )
        x_acc = temp - p["mp"] * p["l"] * theta_acc * np.cos(theta) / total
        return np.array([x_acc, theta_acc])

    return qdd


def spong_reaction_wheel(p):
    """Spong, Corke & Lozano (2001), eq. (1)-(2): d11 q1'' + d12 q2'' + phi(q1) = 0, d21 q1'' + d22 q2'' = tau,
    d11 = m1 lc1^2 + m2 l1^2 + I1 + I2, d12 = d21 = d22 = I2, phi(q1) = -mbar g sin q1 with the angle from the
    upright (mbar = m1 lc1 + m2 l1). Same coordinates as the file."""
    d11 = p["m1"] * p["lc1"] ** 2 + p["m2"] * p["l1"] ** 2 + p["I1"] + p["I2"]
    d12 = p["I2"]
    mbar = p["m1"] * p["lc1"] + p["m2"] * p["l1"]

    def qdd(q, qd, u):
        D = np.array([[d11, d12], [d12, d12]])
        return np.linalg.solve(D, np.array([mbar * p["g"] * np.sin(q[0]), u]))

    return qdd


def hsk_ball_and_beam(p):
    """Hauser, Sastry & Kokotovic (1992), eq. (2.1):
    0 = (Jb/R^2 + M) r'' + M g sin theta - M r theta'^2,
    tau = (M r^2 + J + Jb) theta'' + 2 M r r' theta' + M g r cos theta."""

    def qdd(q, qd, u):
        r, theta = q
        r_dot, theta_dot = qd
        M = p["M"]
        r_acc = (M * r * theta_dot**2 - M * p["g"] * np.sin(theta)) / (p["Jb"] / p["R"] ** 2 + M)
        theta_acc = (u - 2 * M * r * r_dot * theta_dot - M * p["g"] * r * np.cos(theta)) / (M * r**2 + p["J"] + p["Jb"])
        return np.array([r_acc, theta_acc])

    return qdd


def memo_acrobot(p):
    """The memo's eq. (1)-(3) with a = (m1 + m2) l1^2, b = m2 l2^2, c = m2 l1 l2, d = g (m1 + m2) l1,
    e = g m2 l2 (Section 2), with G2 = -e sin(th1 + th2) (acrobotctl/model/acrobot.py explains the printed
    sign): M = [[a + b + 2c cos th2, b + c cos th2], [b + c cos th2, b]],
    C q' = (-c sin th2 (2 th1' th2' + th2'^2), c sin th2 th1'^2), G = (-d sin th1 - e sin(th1 + th2), -e sin(th1 + th2))."""
    a = (p["m1"] + p["m2"]) * p["l1"] ** 2
    b = p["m2"] * p["l2"] ** 2
    c = p["m2"] * p["l1"] * p["l2"]
    d = p["g"] * (p["m1"] + p["m2"]) * p["l1"]
    e = p["g"] * p["m2"] * p["l2"]

    def qdd(q, qd, u):
        t1, t2 = q
        M = np.array([[a + b + 2 * c * np.cos(t2), b + c * np.cos(t2)], [b + c * np.cos(t2), b]])
        Cq = np.array([-c * np.sin(t2) * (2 * qd[0] * qd[1] + qd[1] ** 2), c * np.sin(t2) * qd[0] ** 2])
        G = np.array([-d * np.sin(t1) - e * np.sin(t1 + t2), -e * np.sin(t1 + t2)])
        return np.linalg.solve(M, np.array([0.0, u]) - Cq - G)

    return qdd


# The textbook parameters, written here from the sources (not read from the files).
INDEPENDENT = {
    "acrobot-ucb": memo_acrobot({"l1": 0.5, "l2": 0.75, "m1": 7.0, "m2": 8.0, "g": 9.8}),
    "acrobot-spong": drake_acrobot(
        {
            "m1": 1.0,
            "m2": 1.0,
            "l1": 1.0,
            "lc1": 0.5,
            "lc2": 1.0,
            "Ic1": 0.083,
            "Ic2": 0.33,
            "b1": 0.1,
            "b2": 0.1,
            "g": 9.81,
        }
    ),
    "pendubot": spong_block_pendubot(
        {"m1": 1.0, "m2": 1.0, "l1": 1.0, "lc1": 0.5, "lc2": 0.5, "I1": 0.083, "I2": 0.083, "g": 9.81}
    ),
    "cart-pole": gym_cart_pole({"mc": 1.0, "mp": 0.1, "l": 0.5, "g": 9.8}),
    "reaction-wheel": spong_reaction_wheel(
        {"m1": 0.2, "lc1": 0.15, "I1": 0.0015, "l1": 0.3, "m2": 0.1, "I2": 0.0005, "g": 9.81}
    ),
    "ball-and-beam": hsk_ball_and_beam({"M": 0.05, "R": 0.01, "Jb": 2.0e-6, "J": 0.02, "g": 9.81}),
}
SYSTEMS = sorted(INDEPENDENT)


def independent_rhs(name):
    qdd = INDEPENDENT[name]
    return lambda x, u: np.concatenate([x[2:], qdd(x[:2], x[2:], u)])


@pytest.fixture(scope="module")
def loaded():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_system(name)
        return cache[name]

    return get


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-pi, pi, (n, 2)), rng.uniform(-5, 5, (n, 2))])
    return x, rng.uniform(-3, 3, n)


def test_every_shipped_system_has_an_independent_check():
    assert set(available_systems()) == set(SYSTEMS)


@pytest.mark.parametrize("name", SYSTEMS)
def test_f_and_g_equal_the_independent_equations_of_motion(name, loaded):
    system = loaded(name)
    rhs = independent_rhs(name)
    states, inputs = random_states(40, seed=20260101)
    for x, u in zip(states, inputs, strict=True):
        expected = rhs(x, u)
        got = system.numeric.f(x) + system.numeric.g(x) * u
        scale = 1 + np.max(np.abs(expected))
        assert np.max(np.abs(got - expected)) <= 1e-11 * scale, (name, x, u, got, expected)
        # g alone: the input's column, from the difference of two inputs
        g_expected = rhs(x, u + 1.0) - rhs(x, u)
        assert np.allclose(system.numeric.g(x), g_expected, rtol=1e-9, atol=1e-9 * scale)


def central_jacobian(fun, z, h=1e-6):
    z = np.asarray(z, dtype=float)
    cols = []
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = h
        cols.append((fun(z + dz) - fun(z - dz)) / (2 * h))
    return np.column_stack(cols)


@pytest.mark.parametrize("name", SYSTEMS)
def test_the_linearization_at_upright_equals_python_control_on_the_independent_rhs(name, loaded):
    control = pytest.importorskip("control")
    system = loaded(name)
    rhs = independent_rhs(name)
    x0 = np.array(list(system.spec.upright) + [0.0, 0.0])
    u0 = float(system.upright_trim)
    A, b = system.linearize()
    A, b = np.array(A, dtype=float), np.array(b, dtype=float).ravel()
    plant = control.nlsys(lambda t, x, u, params: rhs(x, u[0]), None, inputs=1, states=4, outputs=4)
    lin = control.linearize(plant, x0, [u0])
    scale = 1 + np.max(np.abs(A))
    assert np.allclose(A, lin.A, rtol=1e-5, atol=1e-5 * scale)
    assert np.allclose(b, np.ravel(lin.B), rtol=1e-5, atol=1e-5 * scale)
    fd = central_jacobian(lambda x: rhs(x, u0), x0)
    assert np.allclose(A, fd, rtol=1e-6, atol=1e-6 * scale)


@pytest.mark.parametrize("name", SYSTEMS)
def test_upright_is_an_equilibrium_of_the_independent_rhs(name, loaded):
    system = loaded(name)
    x0 = np.array(list(system.spec.upright) + [0.0, 0.0])
    assert np.allclose(independent_rhs(name)(x0, float(system.upright_trim)), 0.0, atol=1e-12)


@pytest.mark.parametrize("name", SYSTEMS)
def test_manifold_points_are_equilibria_of_the_independent_rhs(name, loaded):
    system = loaded(name)
    values = np.linspace(-0.8, 0.8, 9)
    x_e, u_e = system.manifold_points(values)
    rhs = independent_rhs(name)
    assert np.all(np.isfinite(x_e)) and np.all(np.isfinite(u_e))
    for i in range(values.size):
        xdot = rhs(x_e[:, i], u_e[i])
        assert np.allclose(xdot, 0.0, atol=1e-9), (name, values[i], xdot)
    k = system.spec.coordinates.index(system.spec.manifold_parameter)
    assert np.allclose(x_e[k], values)


@pytest.mark.parametrize("name", SYSTEMS)
def test_controllability_along_the_manifold_equals_the_independent_one(name, loaded):
    system = loaded(name)
    values = np.array([-0.6, 0.0, 0.4])
    det = system.controllability_along_manifold(values)
    x_e, u_e = system.manifold_points(values)
    rhs = independent_rhs(name)
    for i in range(values.size):
        A = central_jacobian(lambda x, i=i: rhs(x, u_e[i]), x_e[:, i])
        b = rhs(x_e[:, i], u_e[i] + 1.0) - rhs(x_e[:, i], u_e[i])
        W = np.column_stack([b, A @ b, A @ A @ b, A @ A @ A @ b])
        expected = np.linalg.det(W)
        assert det[i] == pytest.approx(expected, rel=1e-4, abs=1e-8 * np.abs(W).max() ** 4)


@pytest.mark.parametrize("name", SYSTEMS)
def test_the_closed_form_determinant_on_the_manifold_equals_the_independent_one(name, loaded):
    system = loaded(name)
    expr = system.controllability_determinant_on_manifold()
    assert expr is not None  # every shipped system's manifold has a closed form
    (parameter,) = expr.free_symbols or {system.manifold.parameter}
    values = np.array([-0.6, 0.0, 0.4])
    x_e, u_e = system.manifold_points(values)
    rhs = independent_rhs(name)
    for i, value in enumerate(values):
        A = central_jacobian(lambda x, i=i: rhs(x, u_e[i]), x_e[:, i])
        b = rhs(x_e[:, i], u_e[i] + 1.0) - rhs(x_e[:, i], u_e[i])
        W = np.column_stack([b, A @ b, A @ A @ b, A @ A @ A @ b])
        got = float(expr.subs(parameter, float(value)))
        assert got == pytest.approx(np.linalg.det(W), rel=1e-4, abs=1e-8 * np.abs(W).max() ** 4)


@pytest.mark.parametrize("name", SYSTEMS)
def test_transfer_functions_equal_those_of_the_independent_linearization(name, loaded):
    from scipy.signal import ss2tf

    system = loaded(name)
    rhs = independent_rhs(name)
    x0 = np.array(list(system.spec.upright) + [0.0, 0.0])
    u0 = float(system.upright_trim)
    A = central_jacobian(lambda x: rhs(x, u0), x0, h=1e-5)
    b = (rhs(x0, u0 + 1.0) - rhs(x0, u0)).reshape(4, 1)
    tfs = system.transfer_functions()
    for i, coordinate in enumerate(system.spec.coordinates):
        c = np.zeros((1, 4))
        c[0, i] = 1.0
        num, den = ss2tf(A, b, c, np.zeros((1, 1)))
        num = np.trim_zeros(np.where(np.abs(num[0]) < 1e-6 * np.abs(num).max(), 0.0, num[0]), "f")
        got_num = np.array([float(v) for v in tfs[coordinate][0]])
        got_den = np.array([float(v) for v in tfs[coordinate][1]])
        assert got_den == pytest.approx(den, rel=1e-5, abs=1e-5 * np.abs(den).max())
        assert got_num == pytest.approx(num, rel=1e-5, abs=1e-5 * np.abs(num).max())


# ---------------------------------------------------------------- closed forms of the manifold


def test_acrobot_ucb_manifold_is_the_memos_minus_beta(loaded):
    """theta1 = -beta(theta2), beta = atan2(e sin th2, d + e cos th2) (memo eq. (20), d = 73.5, e = 58.8)."""
    system = loaded("acrobot-ucb")
    d, e = 9.8 * 15 * 0.5, 9.8 * 8 * 0.75
    th2 = np.linspace(-3, 3, 13)
    x_e, u_e = system.manifold_points(th2)
    assert np.allclose(x_e[0], -np.arctan2(e * np.sin(th2), d + e * np.cos(th2)), atol=1e-13)
    # the trim: u_e = G2 = -e sin(th1 + th2)
    assert np.allclose(u_e, -e * np.sin(x_e[0] + th2), atol=1e-12)


def test_pendubot_manifold_keeps_link_2_upright(loaded):
    """With the torque at the shoulder, the elbow is at rest only with link 2's centre of mass straight
    above the elbow: q1 + q2 = 0, held by u_e = -g (m1 lc1 + m2 l1) sin q1."""
    system = loaded("pendubot")
    q1 = np.linspace(-1.2, 1.2, 7)
    x_e, u_e = system.manifold_points(q1)
    assert np.allclose(x_e[1], -q1, atol=1e-13)
    assert np.allclose(u_e, -9.81 * (0.5 + 1.0) * np.sin(q1), atol=1e-12)


def test_ball_and_beam_manifold_is_the_level_beam(loaded):
    system = loaded("ball-and-beam")
    assert system.manifold.other_closed_form == 0
    x_e, u_e = system.manifold_points(np.array([-0.3, 0.2]))
    assert np.allclose(u_e, 0.05 * 9.81 * np.array([-0.3, 0.2]), atol=1e-15)  # tau = M g r


# ---------------------------------------------------------------- acrobot-ucb against the Table 1 model


def test_acrobot_ucb_equals_the_table_1_model_of_configs_ucb():
    """The file's f, g are acrobotctl.model.acrobot's for configs/ucb.yaml (same angles: theta1 from the
    upright vertical, theta2 relative; the file's theta1_dot is the model's theta1dot)."""
    from acrobotctl.config import load_params
    from acrobotctl.model import acrobot
    from acrobotctl.model.linearization import numeric_fields

    reference = numeric_fields(acrobot.acrobot_system(load_params("ucb")))
    system = load_system("acrobot-ucb")
    states, _ = random_states(60, seed=7)
    for x in states:
        assert np.max(np.abs(system.numeric.f(x) - reference.f(x))) <= 1e-12 * (1 + np.abs(reference.f(x)).max())
        assert np.max(np.abs(system.numeric.g(x) - reference.g(x))) <= 1e-12 * (1 + np.abs(reference.g(x)).max())
    # and symbolically at the upright point: the model's exact A, b
    A_ref, b_ref = acrobot.vector_fields(*acrobot.mcg(load_params("ucb"))).jacobian_linearization(
        dict.fromkeys((acrobot.theta1, acrobot.theta2, acrobot.theta1dot, acrobot.theta2dot), 0), 0
    )
    A, b = system.linearize()
    assert sp.simplify(A - A_ref) == sp.zeros(4, 4)
    assert sp.simplify(b - b_ref) == sp.zeros(4, 1)


def test_acrobot_ucb_reproduces_drake_and_gymnasium():
    """The accelerations Drake's AcrobotPlant and Gymnasium's Acrobot-v1 compute for 200 states of the ucb
    set (tests/data/acrobot_xdot_ucb.csv, a copy of /work/shared/oracles; its README gives the mapping)."""
    system = load_system("acrobot-ucb")
    with open(DATA / "acrobot_xdot_ucb.csv", newline="") as fh:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]
    assert len(rows) == 200
    for row in rows:
        x = np.array([row["theta1"], row["theta2"], row["theta1dot"], row["theta2dot"]])
        xdot = system.rhs(x, row["tau"])
        for source in ("drake", "gym"):
            expected = np.array([row[f"{source}_theta1ddot"], row[f"{source}_theta2ddot"]])
            assert np.allclose(xdot[2:], expected, rtol=1e-10, atol=1e-10), (source, row)


def test_acrobot_ucb_controllability_along_the_manifold_equals_the_table_1_model():
    """det [b, Ab, A^2 b, A^3 b] at x_e(x1) = (-beta(x1), x1, 0, 0) with the trim u_e = -e sin(th1 + th2), as the
    controllability stage computes it from acrobotctl.model (Fig. 6 of the memo)."""
    from acrobotctl.config import load_params
    from acrobotctl.model import acrobot
    from acrobotctl.model.linearization import ctrb_det, numeric_fields

    params = load_params("ucb")
    reference = numeric_fields(acrobot.acrobot_system(params))
    x1 = np.linspace(-2.5, 2.5, 11)
    got = load_system("acrobot-ucb").controllability_along_manifold(x1)
    for value, det in zip(x1, got, strict=True):
        x_e = acrobot.inverted_equilibrium(params, float(value))
        u_e = float(acrobot.trim(params, x_e[0], x_e[1]))
        A, b = reference.linearization(x_e, u_e)
        assert det == pytest.approx(ctrb_det(A, b), rel=1e-9)
