"""The simulate stage: trajectories against an independent integration, the Section 5 claims with margins,
diverged runs, metrics and their stability under tighter tolerances, options and artifact names."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from acrobotctl.errors import ConfigError
from acrobotctl.stages import simulation as S

X_ATOL = 1e-6  # two adaptive integrations (rtol 1e-10 vs 1e-11) over 5 s; finite-difference A0 in the reference
METRIC_RTOL = 5e-5  # the summary prints 4 significant digits


@pytest.fixture(scope="module")
def sims(tmp_path_factory):
    from acrobotctl.config import load_params
    from acrobotctl.pipeline import Runner, Store

    p = load_params("balanced")
    runner = Runner(params=p, store=Store(tmp_path_factory.mktemp("sim"), p.name))
    return p, runner, {s: runner.run("simulate", {"scenario": s}).to_dict() for s in ("stability", "tracking")}


def test_stability_linear_trajectory_matches_an_independent_integration(sims):
    from scipy.integrate import solve_ivp
    from test_controller import _independent_linear_law  # the memo's equations and linear.m, written in the tests

    params, _, arts = sims
    run = arts["stability"]["controllers"]["linear"]
    assert run["status"] == "ok"
    u, field = _independent_linear_law(params)
    K = [150.0625, 171.5, 73.5, 14.0]
    sol = solve_ivp(
        lambda t, x: field(x, u(t, x, 0.0, 1.0, 0.0, K)),
        (0, 5),
        [0.0, 0.2, 0.0, 0.0],
        method="RK45",
        rtol=1e-11,
        atol=1e-13,
        t_eval=run["t"],
    )
    np.testing.assert_allclose(np.array(run["x"]), sol.y, atol=X_ATOL)


def test_output_is_the_memos_h(sims):
    # Balanced: y = x1 + (6 + 4 cos x1) x2 with x1 = theta2, x2 = theta1 + theta2 / 2 (Section 4.3).
    _, _, arts = sims
    for run in arts["tracking"]["controllers"].values():
        th1, th2 = np.array(run["x"][0]), np.array(run["x"][1])
        np.testing.assert_allclose(run["y"], th2 + (6 + 4 * np.cos(th2)) * (th1 + th2 / 2), atol=1e-12)
        np.testing.assert_allclose(run["y_d"], np.sin(np.array(run["t"])), atol=1e-15)


def test_tracking_nonlinear_controllers_track_better(sims):
    """Section 5.2: 'significantly better'. Measured ratios are 7-16; require 3 for a margin."""
    _, _, arts = sims
    runs = arts["tracking"]["controllers"]
    lin = runs["linear"]["metrics"]["rms_error"]
    for name in ("schedule", "nonlinear", "nonlinear-listing"):
        assert runs[name]["status"] == "ok"
        assert lin / runs[name]["metrics"]["rms_error"] > 3.0, name
    claim = next(c for c in arts["tracking"]["claims"] if c["id"] == "simulate.tracking.nonlinear_better")
    assert claim["agrees"] is True


def test_stability_linear_converges_more_slowly(sims):
    """Section 5.1 / Fig. 9: linear is slower. Measured 2 % settling of x1: linear 3.7 s, schedule 2.6 s,
    nonlinear 2.2 s, listing 2.8 s; require 0.3 s of margin."""
    _, _, arts = sims
    runs = arts["stability"]["controllers"]
    for name in ("schedule", "nonlinear", "nonlinear-listing"):
        for coord in ("x1", "x2"):
            assert runs["linear"]["settling_time"][coord] > runs[name]["settling_time"][coord] + 0.3, (name, coord)


def test_a_diverged_run_is_recorded_not_raised(sims):
    """From theta2 = 1 at rest every controller leaves |theta| < 3: a diverged run is data, not an exception."""
    params, runner, _ = sims
    art = runner.run("simulate", {"x0": [0.0, 1.0, 0.0, 0.0], "t_final": 5.0}).to_dict()
    assert art["claims"] == []  # not a memo scenario: nothing is judged
    for name in ("linear", "nonlinear"):
        run = art["controllers"][name]
        assert run["status"] == "diverged" and run["diverged"] is True and "guard" in run["reason"]
        assert 0 < run["t_end"] < 5 and len(run["x_end"]) == 4 and run["reason"]
        assert run["metrics"]["rms_error"] is None and run["metrics"]["max_error"] is None
        assert len(run["t"]) == len(run["x"][0]) == len(run["u"]) and run["t"][-1] <= run["t_end"] + 1e-12
    json.dumps(art, allow_nan=False)


def test_fig9_all_three_memo_controllers_converge_and_linear_is_slowest(sims):
    """Fig. 9 (balanced, x0 = (0, 0.2, 0, 0)): the memo shows linear, gain-scheduled and nonlinear converging,
    the linear one more slowly; the claim judges exactly that sentence."""
    _, _, arts = sims
    runs = arts["stability"]["controllers"]
    for name in ("linear", "schedule", "nonlinear"):
        assert runs[name]["status"] == "ok" and max(abs(v) for v in runs[name]["x_end"][:2]) < 1e-3, name
    claim = next(c for c in arts["stability"]["claims"] if c["id"] == "simulate.stability.linear_slower")
    assert claim["agrees"] is True and claim["kind"] == "memo"


def test_stability_claim_fails_when_a_memo_controller_diverges(sims):
    """'performance similar for all three' cannot hold if one of the three diverged (whatever the others do)."""
    import copy

    params, _, arts = sims
    data = copy.deepcopy({k: v for k, v in arts["stability"].items() if k not in ("meta", "claims")})
    data["controllers"]["nonlinear"]["diverged"] = True
    claim = next(c for c in S.judge(params, {}, data) if c.id == "simulate.stability.linear_slower")
    assert claim.agrees is False


def test_theorem3_tracking_error_scales_like_omega_squared(sims):
    """Theorem 3: for y_d = sin(omega t), eps ~ omega, so the approximate-linearization controllers' RMS error
    falls by about 4 (slope 2) each time omega halves; the linear controller's error (no trim) does not."""
    _, _, arts = sims
    st = arts["tracking"]["omega_study"]
    assert st["omega"] == [1.0, 0.5, 0.25, 0.125]
    for name in ("schedule", "nonlinear"):
        rms = st["rms_error"][name]
        assert all(rms[k + 1] < rms[k] / 3.0 for k in range(1, 3)), (name, rms)
    lin = st["rms_error"]["linear"]
    assert min(lin[1:]) > 0.5 * max(lin[1:])


def test_corollary_3_1_constant_reference(sims):
    """y_d = 0.3 from rest: the (17)-type controllers settle at h(x) = 0.3; the balanced manifold point with
    h = x1 + (6 + 4 cos x1) x2 = 0.3 and x2 = 0 is theta2 = 0.3, theta1 = -0.15 (beta = theta2/2)."""
    _, _, arts = sims
    cr = arts["stability"]["constant_reference"]
    for name in ("schedule", "nonlinear"):
        np.testing.assert_allclose(cr["runs"][name]["x_end"], [-0.15, 0.3, 0.0, 0.0], atol=1e-9)
    assert cr["runs"]["linear"]["final_error"] > 1e-4  # no trim: a steady error


def test_the_guard_stops_a_run_at_three_radians(sims):
    from acrobotctl.model.controllers import load_closed_loop

    params, runner, _ = sims
    synth = runner.run("synthesize", {})
    g = synth.gains
    run = S.simulate_closed_loop(
        load_closed_loop(params, "linear"),
        x0=[0.0, 0.8, 0.0, 0.0],
        ref=(0.0, 1.0, 0.0, g["K1"], g["K2"], g["K3"], g["K4"]),
        t_final=5.0,
        dt=0.02,
    )
    assert run["status"] == "diverged" and "guard" in run["reason"]
    assert max(abs(run["x_end"][0]), abs(run["x_end"][1])) == pytest.approx(3.0, abs=1e-8)
    assert np.max(np.abs(run["x"][:2])) < 3.0


def test_nan_derivative_is_diverged():
    def rhs(t, x, ref, out):
        for i in range(4):
            out[i] = math.nan if t > 0.5 else -x[i]

    run = S.simulate_closed_loop({"rhs": rhs}, x0=[0.1, 0.1, 0, 0], ref=(), t_final=2.0, dt=0.1)
    assert run["status"] == "diverged" and "non-finite" in run["reason"] and run["t_end"] <= 0.5


def test_metrics_are_the_window_rms_and_max(sims):
    _, _, arts = sims
    run = arts["tracking"]["controllers"]["schedule"]
    t, e = np.array(run["t"]), np.array(run["y"]) - np.array(run["y_d"])
    sel = t >= 10.0 - 1e-12
    assert run["metrics"]["window"] == [10.0, 20.0]
    assert run["metrics"]["rms_error"] == pytest.approx(float(np.sqrt(np.mean(e[sel] ** 2))), rel=1e-12)
    assert run["metrics"]["max_error"] == pytest.approx(float(np.max(np.abs(e[sel]))), rel=1e-12)


def test_printed_metric_digits_are_stable_under_tighter_tolerances(sims):
    params, runner, arts = sims
    tight = runner.run("simulate", {"scenario": "tracking", "rtol": 1e-12, "atol": 1e-14}).to_dict()
    for name, run in arts["tracking"]["controllers"].items():
        for key in ("rms_error", "max_error"):
            assert run["metrics"][key] == pytest.approx(tight["controllers"][name]["metrics"][key], rel=METRIC_RTOL), (
                name,
                key,
            )


def _resolved(params, **options):
    from acrobotctl.options import resolve

    return resolve(params).with_options("simulate", **options).resolved("simulate")


def test_scenario_options_and_names(balanced):
    """Scenario fields come from the parameter file (configs/balanced.yaml: tracking is y_d = sin t for
    20 s from rest); a changed field, other controllers or no scenario give other labels."""
    opts = _resolved(balanced, scenario="tracking")
    assert opts.x0 == [0.0, 0.0, 0.0, 0.0] and opts.amplitude == 1.0 and opts.t_final == 20.0
    assert S.label(opts) == "simulate-tracking" and opts.window == [10.0, 20.0] and not opts.modified
    changed = _resolved(balanced, scenario="tracking", t_final=4.0)
    assert S.label(changed).startswith("simulate-tracking-") and changed.modified
    one = _resolved(balanced, scenario="tracking", controllers="linear")
    assert S.label(one) == "simulate-tracking-linear"
    custom = _resolved(balanced, x0=[0, 0.1, 0, 0], amplitude=0, omega=1, offset=0, t_final=1, dt=0.1)
    assert S.label(custom).startswith("simulate-custom-")
    with pytest.raises(ConfigError, match="unknown scenario 'nope'"):
        _resolved(balanced, scenario="nope")
    with pytest.raises(ConfigError, match="at least --x0"):
        _resolved(balanced)
    # Without a scenario, everything but x0 takes the documented defaults (config.SCENARIO_DEFAULTS).
    defaulted = _resolved(balanced, x0=[0, 0, 0, 0])
    assert (defaulted.amplitude, defaulted.omega, defaulted.offset, defaulted.t_final, defaulted.dt) == (
        0.0,
        1.0,
        0.0,
        10.0,
        0.02,
    )
    with pytest.raises(ConfigError, match="unknown controller"):
        _resolved(balanced, scenario="tracking", controllers="pid")
    with pytest.raises(ConfigError, match="must be positive"):
        _resolved(balanced, scenario="tracking", t_final=0.0)
    with pytest.raises(ConfigError, match="must be a finite number"):
        _resolved(balanced, scenario="tracking", omega=float("nan"))
    with pytest.raises(ConfigError, match="must be 4 comma-separated numbers"):
        _resolved(balanced, scenario="tracking", x0="1,2")


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["stability", "tracking", "tracking-fast", "tracking-slow"])
def test_ucb_scenarios_claims_and_digit_stability(tmp_path, ucb, scenario):
    """Every ucb scenario: the claims are present with numbers, and the metrics keep their printed digits
    under tolerances 100 times tighter."""
    from acrobotctl.pipeline import Runner, Store

    runner = Runner(params=ucb, store=Store(tmp_path, ucb.name))
    art = runner.run("simulate", {"scenario": scenario}).to_dict()
    tight = runner.run("simulate", {"scenario": scenario, "rtol": 1e-12, "atol": 1e-14}).to_dict()
    assert art["claims"] and all(c["computed"] for c in art["claims"])
    for name, run in art["controllers"].items():
        assert run["status"] == tight["controllers"][name]["status"], name
        if run["status"] != "ok":
            continue
        for key in ("rms_error", "max_error"):
            assert run["metrics"][key] == pytest.approx(tight["controllers"][name]["metrics"][key], rel=METRIC_RTOL), (
                name,
                key,
            )
    if scenario.startswith("tracking"):
        lin = art["controllers"]["linear"]["metrics"]["rms_error"]
        assert all(lin > art["controllers"][n]["metrics"]["rms_error"] for n in ("schedule", "nonlinear"))


def test_a_math_error_in_rhs_is_diverged():
    def rhs(t, x, ref, out):
        if t > 0.3:
            math.sin(math.inf)  # ValueError: math domain error, as for a state that blew up in a trial stage
        for i in range(4):
            out[i] = -x[i]

    run = S.simulate_closed_loop({"rhs": rhs}, x0=[0.1, 0.1, 0, 0], ref=(), t_final=2.0, dt=0.1)
    assert run["status"] == "diverged" and "non-finite" in run["reason"] and run["t_end"] <= 0.3
