"""The controllers of Section 5 for a Lagrangian system file (acrobotctl.model.generic_control).

Expected values come from independent derivations:

* for ``acrobot-ucb`` the three laws are compared with the acrobot pipeline's symbolic derivation in the
  memo's balancing coordinates (sympy Lie derivatives with beta abstract, printed to code): ``linear`` and
  ``schedule`` with the shipped controllers (linear.m, schedule.m), ``nonlinear`` with schedule.m's phi and
  exact L_f phi4, L_g phi4 built here from ``controllers.derive_schedule`` and ``lie_along``;
* for every system the closed loop linearized at upright (central differences of f + g u) must have the
  poles asked for (distinct poles, so the eigenvalues are well conditioned), and K1..K4 are the
  coefficients of prod (s - p_i) written out by hand.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from acrobotctl.errors import StageError
from acrobotctl.model import generic_control as gc
from acrobotctl.model.lagrangian import load_system

SYSTEMS_FAST = ("reaction-wheel", "cart-pole", "pendubot")
SYSTEMS_ALL = (*SYSTEMS_FAST, "ball-and-beam", "acrobot-spong", "acrobot-ucb")
MEMO_GAINS = {"K1": 150.0625, "K2": 171.5, "K3": 73.5, "K4": 14.0}  # the listings' gains for poles -3.5 (x4)


@pytest.fixture(scope="module")
def ucb_design():
    return gc.design(load_system("acrobot-ucb"))


def _states(seed: int, n: int = 20, radius: float = 0.3):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(0, 5), rng.uniform(-radius, radius, 4)) for _ in range(n)]


def _worst(law_a, law_b, ref3) -> float:
    ref7 = (*ref3, *MEMO_GAINS.values())
    worst = 0.0
    for t, x in _states(11):
        a, b = law_a(t, list(x), ref7), law_b(t, x, ref3)
        worst = max(worst, abs(a - b) / max(1.0, abs(a)))
    return worst


def test_memo_gains(ucb_design):
    assert ucb_design.gains == MEMO_GAINS  # (s + 3.5)^4 = s^4 + 14 s^3 + 73.5 s^2 + 171.5 s + 150.0625


@pytest.mark.parametrize("name", ["linear", "schedule"])
def test_acrobot_ucb_laws_equal_the_symbolic_derivation(ucb_design, name):
    from acrobotctl.config import load_params
    from acrobotctl.model.controllers import load_closed_loop

    ns = load_closed_loop(load_params("ucb"), name)
    assert _worst(ns["control"], ucb_design.controllers[name].law, (0.5, 1.0, 0.1)) < 1e-8


def test_acrobot_ucb_nonlinear_equals_first_order_phi_with_exact_last_step(ucb_design):
    from acrobotctl.config import load_params
    from acrobotctl.model import acrobot as ac
    from acrobotctl.model import codegen
    from acrobotctl.model import controllers as C
    from acrobotctl.model.output import output_expression

    params = load_params("ucb")
    bal = ac.balancing_system(params)
    h = output_expression(params)
    schedule = C.derive_schedule(bal.f, bal.g, h)
    reference = dataclasses.replace(
        schedule,
        name="first-order-phi-exact-last-step",
        Lf_phi4=C.lie_along(schedule.phi[3], bal.f),
        Lg_phi4=C.lie_along(schedule.phi[3], bal.g),
    )
    ns = codegen.exec_source(C.closed_loop_module_source(params, reference, h), functions=("control",))
    assert _worst(ns["control"], ucb_design.controllers["nonlinear"].law, (0.5, 1.0, 0.1)) < 1e-8
    # and it is not the acrobot's own nonlinear controller (which keeps x2 inside sin and cos)
    own = C.load_closed_loop(params, "nonlinear")
    assert _worst(own["control"], ucb_design.controllers["nonlinear"].law, (0.5, 1.0, 0.1)) > 1e-3


def _poles_at_upright(name: str, poles):
    system = load_system(name)
    d = gc.design(system, poles)
    x0 = np.array([float(v) for v in system.spec.upright] + [0.0, 0.0])
    k = system.q.index(system.manifold.parameter)
    out = {}
    for controller in gc.CONTROLLERS:
        J = gc.closed_loop_jacobian(system, d.controllers[controller], x0, (0.0, 0.0, float(x0[k])))
        out[controller] = np.sort(np.linalg.eigvals(J).real)
    return d, out


def _check_poles(name):
    d, eig = _poles_at_upright(name, (-2.0, -3.0, -4.0, -5.0))
    # (s + 2)(s + 3)(s + 4)(s + 5) = s^4 + 14 s^3 + 71 s^2 + 154 s + 120
    assert d.gains == {"K1": 120.0, "K2": 154.0, "K3": 71.0, "K4": 14.0}
    for controller, values in eig.items():
        assert np.allclose(values, [-5.0, -4.0, -3.0, -2.0], atol=1e-4), (name, controller, values)
    assert all(c["ok"] for c in d.checks)


@pytest.mark.parametrize("name", SYSTEMS_FAST)
def test_closed_loop_has_the_poles_at_upright(name):
    _check_poles(name)


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in SYSTEMS_ALL if n not in SYSTEMS_FAST])
def test_closed_loop_has_the_poles_at_upright_slow(name):
    _check_poles(name)


def test_pole_check_can_fail(ucb_design):
    broken = dataclasses.replace(ucb_design, poles=(-1.0, -3.5, -3.5, -3.5))  # poles the gains were not made for
    x0 = np.zeros(4)
    assert not gc._pole_check(broken.system, broken, "linear", x0)["ok"]


def test_the_generic_coordinates_slope_matches_the_closed_form(ucb_design):
    # o_e = theta1_e(theta2) = -beta(theta2); the fitted slope against the exact implicit derivative
    from acrobotctl.model.system_findings import _coordinate_slope

    system = ucb_design.system
    values = np.linspace(-3.0, 3.0, 13)
    x_e, _ = system.manifold_points(values)
    exact = _coordinate_slope(system)(x_e[0], x_e[1])
    assert np.max(np.abs(ucb_design.o_e1(values) - exact)) < 1e-9


def test_runs_regulate_and_stop_outside_the_design_interval():
    system = load_system("reaction-wheel")
    d = gc.design(system)
    for name in gc.CONTROLLERS:
        run = gc.simulate(system, d, name, t_final=8.0)
        assert run["status"] == "ok" and np.max(np.abs(run["x"][:, -1])) < 1e-6, name
    pendubot = load_system("pendubot")
    dp = gc.design(pendubot)
    lo, hi = dp.domain
    assert -np.pi / 2 < lo < hi < np.pi / 2  # eq. (14) fails at q1 = +-pi/2 (test_system_findings)
    run = gc.simulate(pendubot, dp, "schedule", x0=[hi + 0.05, -(hi + 0.05), 0.0, 0.0])
    assert run["status"] == "left the domain" and run["t_end"] == 0.0


def test_no_design_where_eq14_fails_at_upright(tmp_path):
    # the pendubot balanced with link 1 horizontal (q1 = pi/2, link 2 upright): an equilibrium where eq. (14)
    # has no solution (c1 = 0), so the artificial output of Section 4.3 does not exist there
    text = (Path(__file__).resolve().parents[2] / "systems" / "pendubot.yaml").read_text()
    lines = [
        "upright: [1.5707963267948966, -1.5707963267948966]" if line.startswith("upright:") else line
        for line in text.splitlines()
        if not line.startswith("input_limit:")  # holding link 1 horizontal needs more torque than the limit
    ]
    path = tmp_path / "pendubot-sideways.yaml"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(StageError, match="no solution at upright"):
        gc.design(load_system(path))


@pytest.fixture(scope="module")
def wheel():
    system = load_system("reaction-wheel")
    return system, gc.design(system)


def test_roa_grid_agrees_with_adaptive_runs(wheel):
    # every point of a coarse grid classified by the fixed-step batch integrator must agree with an adaptive
    # scipy run (rtol 1e-9) of the same state, judged by the same criterion
    system, d = wheel
    window = (-0.8, 0.8, -0.8, 0.8)
    r = gc.roa_grid(system, d, "linear", window=window, points=5)
    assert r["step_changed"] == 0
    for i, q2 in enumerate(r["q2"]):
        for j, q1 in enumerate(r["q1"]):
            run = gc.simulate(system, d, "linear", x0=[q1, q2, 0.0, 0.0], t_final=gc.HORIZON)
            final = np.max(np.abs(run["x"][:, -1]))
            left = np.max(np.abs(run["x"][:2]), axis=1).max() >= gc.GUARD
            expected = gc.DIVERGED if (run["status"] != "ok" or left) else (gc.CONVERGED if final < 1e-3 else 0)
            assert r["status"][i, j] == expected, (q1, q2, run["status"], final)


def test_roa_grid_is_symmetric_and_contains_upright(wheel):
    # with y_d = 0 the closed loop of the reaction wheel is odd (sin q1 in V, linear law), so its region of
    # attraction is symmetric under q -> -q; upright itself converges
    system, d = wheel
    r = gc.roa_grid(system, d, "nonlinear", window=(-1.0, 1.0, -1.0, 1.0), points=7)
    s = r["status"]
    assert s[3, 3] == gc.CONVERGED
    assert np.array_equal(s, s[::-1, ::-1])
    assert r["area"] == pytest.approx(r["counts"]["converged"] * (2 / 6) ** 2)


def test_a_point_that_changes_class_at_half_the_step_is_undecided(wheel, monkeypatch):
    system, d = wheel
    axes = np.array([-1.0, 0.0, 1.0])
    by_step = {
        0.01: np.array([[1, 1, -1], [1, 1, 1], [-1, 0, 1]]),
        0.005: np.array([[1, -1, -1], [1, 1, 1], [1, 0, 1]]),
    }

    def runs(system, d, name, *, window, points, step):
        return {"q1": axes, "q2": axes, "status": by_step[step]}

    monkeypatch.setattr(gc, "_roa_runs", runs)
    r = gc.roa_grid(system, d, "linear", points=3, step=0.01)
    assert r["step_changed"] == 2
    assert r["status"].tolist() == [[1, 0, -1], [1, 1, 1], [0, 0, 1]]
    assert r["counts"] == {"converged": 5, "undecided": 3, "diverged": 1} and r["area"] == 5.0


def test_the_python_api_designs_from_a_name():
    from acrobotctl import api

    d = api.design("reaction-wheel", poles=(-2, -3, -4, -5))
    assert d.gains == {"K1": 120.0, "K2": 154.0, "K3": 71.0, "K4": 14.0}  # (s+2)(s+3)(s+4)(s+5)
    assert all(c["ok"] for c in d.checks)
