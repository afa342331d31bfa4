"""``--params SYSTEM`` with a Lagrangian system file: equilibrium, controllability, exact-check and output print
the generic results; every other command exits 3 with one line saying it needs the acrobot model of Table 1."""

from __future__ import annotations

import json
import shutil
from math import sin
from pathlib import Path

import numpy as np
import pytest

SYSTEMS = Path(__file__).resolve().parents[2] / "systems"


def stderr_of(res) -> str:
    try:
        return res.stderr
    except ValueError:
        return res.output


def test_equilibrium_of_the_pendubot(cli, results):
    res = cli("equilibrium", "--params", "pendubot", "--json", "--samples", "11")
    assert res.exit_code == 0, stderr_of(res)
    data = json.loads(res.stdout)
    assert data["manifold_parameter"] == "q1" and len(data["points"]) == 11
    for point in data["points"]:
        q1, q2 = point["q"]
        assert q2 == pytest.approx(-q1, abs=1e-12)  # link 2 straight up above the elbow
        # the shoulder torque holds link 1: u_e = -g (m1 lc1 + m2 l1) sin q1 = -9.81 * 1.5 sin q1
        assert point["u_e"] == pytest.approx(-9.81 * 1.5 * sin(q1), abs=1e-12)
    assert not any(Path(results).glob("**/*.json"))  # nothing is cached for a system file


def test_the_human_summary_writes_mathematics_not_sympy(cli):
    res = cli("equilibrium", "--params", "pendubot", "--samples", "11")
    assert res.exit_code == 0, stderr_of(res)
    formulas = [line for line in res.stdout.splitlines() if line.lstrip().startswith(("equation:", "q2 =", "u_e ="))]
    assert len(formulas) == 3 and "sin(q1 + q2)" in formulas[0]
    assert not any("*" in line for line in formulas), formulas  # 981*sin(...), x**2: sympy's spelling
    assert "*" in cli.json("equilibrium", "--params", "pendubot", "--samples", "11")["equation"]  # --json keeps it


def test_controllability_of_the_cart_pole(cli):
    data = cli.json("controllability", "--params", "cart-pole")
    # Gymnasium's CartPole equations linearized at theta = 0 by hand (mt = mc + mp, l = half the pole length):
    # theta'' = (g theta - F/mt) / (l (4/3 - mp/mt)),  x'' = F/mt - mp l theta'' / mt
    mc, mp, half, g = 1.0, 0.1, 0.5, 9.8
    mt = mc + mp
    den = half * (4 / 3 - mp / mt)
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1
    A[3, 1] = g / den
    A[2, 1] = -mp * half * A[3, 1] / mt
    b = np.array([0, 0, 1 / mt + mp * half / (mt * mt * den), -1 / (mt * den)])
    assert np.allclose(data["A"], A, rtol=1e-12, atol=1e-12)
    assert np.allclose(data["b"], b, rtol=1e-12, atol=1e-12)
    # theta/u = b4 s^2 / (s^4 - A41 s^2): the cart position is a double integrator
    tf = data["transfer_functions"]["theta"]
    assert np.allclose(tf["den"], [1, 0, -g / den, 0, 0])
    assert np.allclose(tf["num"], [b[3], 0, 0])
    W = np.column_stack([b, A @ b, A @ A @ b, A @ A @ A @ b])
    assert data["det_upright"] == pytest.approx(np.linalg.det(W), rel=1e-12)


def test_the_summary_is_printed_without_json(cli):
    res = cli("controllability", "--params", "ball-and-beam")
    assert res.exit_code == 0, stderr_of(res)
    assert "Jacobian linearization at upright" in res.stdout and "theta/u" in res.stdout


def test_a_user_system_file_is_read(cli, tmp_path):
    path = tmp_path / "wheel.yaml"
    shutil.copy(SYSTEMS / "reaction-wheel.yaml", path)
    data = cli.json("equilibrium", "--params", str(path), "--samples", "3")
    assert [p["q"][0] for p in data["points"]] == [0.0, 0.0, 0.0]  # the pendulum upright for every wheel angle


@pytest.mark.parametrize("command", ["status"])
def test_every_other_stage_exits_3_with_one_sentence(cli, command):
    res = cli(command, "--params", "acrobot-spong")
    assert res.exit_code == 3
    lines = [line for line in stderr_of(res).splitlines() if line.strip()]
    assert len(lines) == 1 and "needs the acrobot model of Table 1" in lines[0], lines


@pytest.mark.parametrize("args, word", [(["--fit-range", "1"], "--fit-range"), (["--set", "roa.grid=41"], "--set")])
def test_acrobot_only_options_are_refused(cli, args, word):
    res = cli("equilibrium", "--params", "pendubot", *args)
    assert res.exit_code == 2 and word in stderr_of(res)


def test_an_invalid_system_file_lists_its_problems(cli, tmp_path):
    text = (SYSTEMS / "pendubot.yaml").read_text().replace("input: [1, 0]", "input: [1, 0, 0]")
    text = text.replace('potential: "g *', 'potential: "gg *')
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    res = cli("controllability", "--params", str(path))
    assert res.exit_code == 2
    err = stderr_of(res)
    assert "key 'input'" in err and "unknown symbol 'gg'" in err


def test_exact_check_of_the_reaction_wheel(cli, results):
    # M constant: y = d11 q1 + I2 q2 has relative degree 4 (see tests/unit/test_system_findings.py), so yes.
    res = cli("exact-check", "--params", "reaction-wheel")
    assert res.exit_code == 0, stderr_of(res)
    assert "exactly feedback-linearizable about upright: yes" in res.stdout
    assert "rank 4" in res.stdout and "condition (ii): holds" in res.stdout
    assert not any(Path(results).glob("**/*.json"))  # nothing is cached for a system file


def test_exact_check_json_of_the_cart_pole(cli):
    # d1 = -4 k^3 sin^2(theta) cos(theta) theta_dot / beta^5 != 0 off rest (the unit test derives it).
    data = cli.json("exact-check", "--params", "cart-pole")
    assert data["linearizable"] is False and data["involutive"] is False and data["full_rank_upright"] is True
    assert abs(data["largest"]["relative"]) > 1e-4 and len(data["largest"]["x"]) == 4


def test_output_of_the_cart_pole(cli):
    # linearized: y = x + (4 l / 3) theta has relative degree 4 (l = 0.5): c2 = 2/3, c3 = c4 = 0
    data = cli.json("output", "--params", "cart-pole")
    assert data["solvable"] == len(data["points"]) == 61 and data["not_solvable"] == []
    for point in data["points"]:
        assert point["c"] == pytest.approx([1.0, 2 / 3, 0.0, 0.0], abs=1e-9)
    assert data["upright"]["relative_degree"] == 4


def test_output_summary_names_where_eq14_has_no_solution(cli):
    # the pendubot's link 2 decouples from the input at q1 = +-pi/2 (derived in the unit test)
    res = cli("output", "--params", "pendubot")
    assert res.exit_code == 0, stderr_of(res)
    assert "eq. (14) has no solution at x1 = -1.5708, 1.5708" in res.stdout
    assert "relative degree 4" in " ".join(res.stdout.split())  # the summary is wrapped at 100 characters


def test_output_exits_3_where_eq14_never_applies(cli, tmp_path):
    path = tmp_path / "decoupled.yaml"
    path.write_text(
        "model: lagrangian\nname: decoupled\nsource: two decoupled bodies\ncoordinates: [a, b]\n"
        "parameters: {}\nkinetic: a_dot**2 / 2 + b_dot**2 / 2\npotential: cos(b)\ninput: [1, 0]\n"
        "upright: [0, 0]\nmanifold_parameter: a\n"
    )
    res = cli("output", "--params", str(path))
    assert res.exit_code == 3
    lines = [line for line in stderr_of(res).splitlines() if line.strip()]
    assert len(lines) == 1 and "eq. (14) has no solution anywhere" in lines[0], lines


@pytest.mark.parametrize("command", ["exact-check", "output"])
def test_set_is_refused_for_a_system_file(cli, command):
    res = cli(command, "--params", "ball-and-beam", "--set", "output.samples=5")
    assert res.exit_code == 2 and "--set" in stderr_of(res)


def test_exact_check_exits_3_where_the_fields_are_not_defined_near_upright(cli, tmp_path):
    # M11 = sqrt(1 - 100 a^2) is real only for |a| <= 0.1, inside the sampled box |a| <= 0.3
    path = tmp_path / "narrow.yaml"
    path.write_text(
        "model: lagrangian\nname: narrow\nsource: a test\ncoordinates: [a, b]\nparameters: {}\n"
        "kinetic: sqrt(1 - 100*a**2) * a_dot**2 / 2 + b_dot**2 / 2 + a_dot * b_dot / 4\n"
        "potential: cos(a) + cos(b)\ninput: [0, 1]\nupright: [0, 0]\nmanifold_parameter: b\n"
    )
    res = cli("exact-check", "--params", str(path))
    assert res.exit_code == 3
    lines = [line for line in stderr_of(res).splitlines() if line.strip()]
    assert len(lines) == 1 and "cannot be evaluated within 0.3 of upright" in lines[0], lines


def test_synthesize_and_simulate_run_on_a_system_file(cli):
    data = cli.json("synthesize", "--params", "reaction-wheel", "--poles", "-2,-3,-4,-5")
    assert [c["ok"] for c in data["checks"]] == [True, True, True]
    # K1..K4: the coefficients of (s + 2)(s + 3)(s + 4)(s + 5) = s^4 + 14 s^3 + 71 s^2 + 154 s + 120
    assert data["gains"] == {"K1": 120.0, "K2": 154.0, "K3": 71.0, "K4": 14.0}
    res = cli("synthesize", "--params", "reaction-wheel")
    assert "K1 = 150.0625, K2 = 171.5, K3 = 73.5, K4 = 14" in res.stdout  # (s + 3.5)^4, printed exactly
    res = cli("simulate", "--params", "reaction-wheel", "--controller", "linear,nonlinear", "--t-final", "6")
    assert res.exit_code == 0, stderr_of(res)
    assert "linear: ok at t = 6 s" in res.stdout and "nonlinear: ok at t = 6 s" in res.stdout


@pytest.mark.parametrize(
    "args, word",
    [
        (["--controller", "lqr"], "--controller"),
        (["--scenario", "stability"], "--scenario"),
        (["--x0", "0,0,0"], "--x0"),
        (["--x0", "0,0,nan,0"], "--x0"),
        (["--t-final", "0"], "--t-final"),
        (["--poles", "1,-2,-3,-4"], "--poles"),
    ],
)
def test_simulate_on_a_system_file_refuses_bad_options_in_one_line(cli, args, word):
    res = cli("simulate", "--params", "reaction-wheel", *args)
    lines = [line for line in stderr_of(res).splitlines() if line.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and word in lines[0], lines


def test_a_run_that_starts_outside_the_design_interval_exits_3(cli):
    # the pendubot's eq. (14) fails at q1 = +-pi/2, so its design interval lies inside (-pi/2, pi/2)
    res = cli("simulate", "--params", "pendubot", "--x0", "1.6,-1.6,0,0", "--controller", "schedule")
    lines = [line for line in stderr_of(res).splitlines() if line.strip()]
    assert res.exit_code == 3 and len(lines) == 1 and "left the domain" in lines[0], lines


def test_roa_on_a_system_file(cli):
    data = cli.json("roa", "--params", "reaction-wheel", "--grid", "5", "--controller", "linear")
    run = data["controllers"]["linear"]
    assert data["grid"] == 5 and len(run["status"]) == 5 and run["status"][2][2] == 1  # upright converges
    assert sum(run["counts"].values()) == 25
    for args, word in ((["--method", "rays"], "--method"), (["--rtol", "1e-6"], "--rtol"), (["--grid", "1"], "--grid")):
        res = cli("roa", "--params", "reaction-wheel", *args)
        lines = [line for line in stderr_of(res).splitlines() if line.strip()]
        assert res.exit_code == 2 and len(lines) == 1 and word in lines[0], lines
