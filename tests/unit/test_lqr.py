"""The LQR baseline of ``synthesize``: Drake's gain, the tracking law written out independently, options.

Expected values: Drake's LQR gain for the balanced set with Q = I, R = 1, in the state order theta1, theta2,
theta1dot, theta2dot, u = -K x (printed to 2 decimals as K = [-1603.62, -801.83, -561.28, -320.71]; the digits
below were computed with pydrake 1.51.1: ``AcrobotPlant`` with m1 = m2 = 8, l1 = lc1 = 0.5, lc2 = 1, Ic1 = Ic2 = 0,
b1 = b2 = 0, gravity 10, ``Linearize`` at the state (pi, 0, 0, 0) with input 0, then
``LinearQuadraticRegulator(A, B, eye(4), eye(1))``; Drake's theta1 is ours + pi, which leaves the deviations
and so K unchanged); the tracking law u = u_d - K (x - x_d) written here from its definition on an
independent upright linearization (``reference_acrobot``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from acrobotctl.errors import ConfigError
from acrobotctl.options import parse
from tests.unit import reference_acrobot as ref_model

DRAKE_K_BALANCED = [-1603.6226578639, -801.8269508798, -561.2816476336, -320.7092678434]  # pydrake (above)


@pytest.fixture(scope="module")
def synth_balanced(stage_artifact):
    return stage_artifact("balanced", "synthesize")


def test_gain_agrees_with_drake(synth_balanced):
    K = synth_balanced["controllers"]["lqr"]["lqr"]["K"]
    assert np.allclose(K, DRAKE_K_BALANCED, rtol=1e-6, atol=0)


def test_gain_solves_the_riccati_equation_of_an_independent_linearization(balanced, synth_balanced):
    A, b = ref_model.jacobian(balanced, np.zeros(4), 0.0)
    P = scipy.linalg.solve_continuous_are(A, b.reshape(4, 1), np.eye(4), np.eye(1))
    K_ref = (b.reshape(1, 4) @ P).ravel()
    K = np.array(synth_balanced["controllers"]["lqr"]["lqr"]["K"])
    assert np.allclose(K, K_ref, rtol=1e-6, atol=0)


def _tracking_law(A, b, c0, K, t, x, amplitude, omega, offset):
    """u = u_d - K (x - x_d), x_d = T^-1 (y_d, y_d', y_d'', y_d'''), u_d from z4' = c0 A^4 x + c0 A^3 b u."""
    T = np.vstack([c0 @ np.linalg.matrix_power(A, k) for k in range(4)])
    s, c = math.sin(omega * t), math.cos(omega * t)
    Yd = np.array([amplitude * s + offset, amplitude * omega * c, -amplitude * omega**2 * s, -amplitude * omega**3 * c])
    yd4 = amplitude * omega**4 * s
    x_d = np.linalg.solve(T, Yd)
    gamma = float(c0 @ np.linalg.matrix_power(A, 3) @ b)
    u_d = (yd4 - float(c0 @ np.linalg.matrix_power(A, 4) @ x_d)) / gamma
    return u_d - float(K @ (np.asarray(x) - x_d))


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_generated_controller_is_the_lqr_tracking_law(stage_artifact, name):
    from acrobotctl.artifact_types import ControllerSet
    from acrobotctl.config import load_params
    from acrobotctl.model.controllers import load_closed_loop

    p = load_params(name)
    synth = ControllerSet.from_dict(stage_artifact(name, "synthesize"))
    A, b = ref_model.jacobian(p, np.zeros(4), 0.0)
    c0 = np.array(synth.linearization["c0"])  # the output's gradient at the upright point (output stage)
    K = np.array(synth.controllers["lqr"]["lqr"]["K"])
    ns = load_closed_loop(p, "lqr")
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = rng.uniform(-0.3, 0.3, 4)
        t = float(rng.uniform(0, 10))
        amplitude, omega, offset = float(rng.uniform(0, 1)), float(rng.uniform(0.2, 2)), float(rng.uniform(-0.2, 0.2))
        ref = (amplitude, omega, offset, *synth.gains_for("lqr"))
        u = ns["control"](t, list(x), ref)
        want = _tracking_law(A, b, c0, K, t, x, amplitude, omega, offset)
        # A from central differences (h = 1e-6): ~1e-9 relative; the law amplifies it through T^-1.
        assert u == pytest.approx(want, rel=1e-5, abs=1e-6)


def test_lqr_is_not_in_all_but_on_request():
    assert "lqr" not in parse("simulate", {}).controller_names
    assert parse("roa", {"controllers": "linear,lqr"}).controller_names == ["linear", "lqr"]
    assert parse("roa", {"controllers": "all,lqr"}).controller_names[-1] == "lqr"


@pytest.mark.parametrize(
    "raw, words",
    [
        ({"Q": [[1, 2], [3, 4]]}, "4 numbers"),
        ({"Q": [1, -1, 1, 1]}, "positive semi-definite"),
        ({"Q": [[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}, "symmetric"),
        ({"Q": [1, 1, 1, float("inf")]}, "finite"),
        ({"R": 0}, "(0, "),
        ({"R": -1}, "(0, "),
    ],
)
def test_bad_weights_are_refused(raw, words):
    with pytest.raises(ConfigError) as err:
        parse("synthesize", raw)
    assert words in str(err.value)


def test_diagonal_and_full_q_are_the_same_option():
    assert parse("synthesize", {"Q": [1, 2, 3, 4]}) == parse(
        "synthesize", {"Q": [[1, 0, 0, 0], [0, 2, 0, 0], [0, 0, 3, 0], [0, 0, 0, 4]]}
    )


def test_cli_rejects_a_bad_q_in_one_line(cli):
    r = cli("synthesize", "--params", "balanced", "--set", "synthesize.Q=[1,-1,1,1]")
    assert r.exit_code == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "synthesize.Q" in lines[0] and "Traceback" not in r.stderr
