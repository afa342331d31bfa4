"""Hostile or extreme input that once crashed or misled (the 'Safety' list): YAML bombs, duplicate keys,
1e-3, extreme parameters, damaged-by-nesting artifacts, scenario fields, roa --controller ',', the
simulation step cap and the roa per-trajectory step cap.

Each test fails on the code before the fix; all of them are fast (nothing expensive is computed).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
import types
from pathlib import Path

import numpy as np
import pytest

from acrobotctl import config
from acrobotctl.config import load_params, validate_params
from acrobotctl.errors import ConfigError

GOOD = "l1: 0.5\nl2: 1.0\nm1: 8.0\nm2: 8.0\ng: 10.0\n"


def _write(tmp_path: Path, text: str, name: str = "set.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _bomb(levels: int) -> str:
    lines = ["a: &a [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    prev = "a"
    for name in "bcdefghijk"[: levels - 1]:
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 9) + "]")
        prev = name
    return "\n".join(lines) + f"\nl1: *{prev}\nl2: 1.0\nm1: 8.0\nm2: 8.0\ng: 10.0\n"


# ----------------------------------------------------------------------------- item 3: YAML bombs


def test_alias_bomb_is_refused_without_expanding(tmp_path):
    path = _write(tmp_path, _bomb(5))  # 9^5 = 59049 items if expanded
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    msg = str(info.value)
    assert len(msg) < 300, msg[:400]
    assert str(path) in msg and "anchor" in msg and "not allowed" in msg


def test_alias_without_anchor_value_is_refused(tmp_path):
    # An anchor on a plain scalar, used once: still refused (aliases are never needed in a parameter file).
    path = _write(tmp_path, "l1: &len 0.5\nl2: *len\nm1: 8\nm2: 8\ng: 10\n")
    with pytest.raises(ConfigError, match="anchor '&len' is not allowed"):
        load_params(str(path))


def test_full_alias_bomb_in_a_memory_limited_process(tmp_path):
    """Nine levels of 9x aliases (3 GB when expanded): refused at once, under a 1 GB address-space cap."""
    path = _write(tmp_path, _bomb(9))
    code = textwrap.dedent(f"""
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))
        from acrobotctl.cli import app
        from typer.testing import CliRunner
        res = CliRunner().invoke(app, ["equilibrium", "--params", {str(path)!r}, "--results", {str(tmp_path / 'r')!r}])
        sys.stderr.write(res.stderr)
        sys.exit(res.exit_code)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "Traceback" not in proc.stderr and "MemoryError" not in proc.stderr
    assert "not allowed" in proc.stderr and str(path) in proc.stderr


@pytest.mark.parametrize(
    "value",
    [
        list(range(10**5)),
        "x" * 10**6,
        10**400,
        {str(i): i for i in range(1000)},
        [[[[[[[[1]]]]]]]],
        1.0e308,
    ],
)
def test_short_repr_is_bounded(value):
    assert len(config.short_repr(value)) <= 60 + 30


def test_messages_quote_values_shortened(tmp_path):
    path = _write(tmp_path, GOOD.replace("m1: 8.0", "m1: " + "[" + ", ".join(["1"] * 5000) + "]"))
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    assert len(info.value.problems) == 1 and len(info.value.problems[0]) < 300
    assert "'m1'" in info.value.problems[0] and "list of 5000 items" in info.value.problems[0]


def test_deeply_nested_yaml_is_a_config_error(tmp_path):
    path = _write(tmp_path, "l1: " + "[" * 100000 + "]" * 100000 + "\n")
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    assert str(path) in str(info.value)


# ----------------------------------------------------------------------------- item 9: duplicate keys, 1e-3


@pytest.mark.parametrize(
    "text, line",
    [
        (GOOD + "m1: 9.0\n", 6),
        (GOOD + "scenarios:\n  s:\n    dt: 0.1\n    dt: 0.2\n", 9),
        (GOOD + "scenarios:\n  s: {dt: 0.1}\n  s: {dt: 0.2}\n", 8),
    ],
)
def test_duplicate_keys_are_an_error(tmp_path, text, line):
    path = _write(tmp_path, text)
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    msg = str(info.value)
    assert "duplicate key" in msg and f"line {line}" in msg and str(path) in msg, msg


@pytest.mark.parametrize(
    "text, key, value",
    [
        ("1e-3", "l1", 1e-3),
        ("1E+1", "g", 10.0),
        ("8e0", "m1", 8.0),
        (".5e1", "g", 5.0),
        ("-1e-2", "x0", -0.01),
    ],
)
def test_exponent_without_dot_is_a_number(tmp_path, text, key, value):
    if key == "x0":
        path = _write(tmp_path, GOOD + f"scenarios:\n  s:\n    x0: [0, {text}, 0, 0]\n")
        assert load_params(str(path)).scenarios["s"].x0[1] == value
        return
    base = GOOD.replace("l2: 1.0", "l2: 0.005") if key == "l1" else GOOD
    path = _write(
        tmp_path, base.replace(f"{key}: {'0.5' if key == 'l1' else '8.0' if key == 'm1' else '10.0'}", f"{key}: {text}")
    )
    assert getattr(load_params(str(path)), key) == value


def test_quoted_number_is_refused_with_the_reason(tmp_path):
    path = _write(tmp_path, GOOD.replace("g: 10.0", 'g: "9.81"'))
    with pytest.raises(ConfigError, match=r"'g' = '9.81' must be a number .*read as text"):
        load_params(str(path))


# ----------------------------------------------------------------------------- item 5: parameter ranges


@pytest.mark.parametrize(
    "replace, key",
    [
        (("m1: 8.0", "m1: 1.0e+308"), "m1"),
        (("l1: 0.5", "l1: 1.0e+200"), "l1"),
        (("g: 10.0", "g: 1.0e-300"), "g"),
        (("l2: 1.0", "l2: 1.0e-4"), "l2"),
        (("m1: 8.0", "m1: 1.0e-6"), "m1"),
        (("m2: 8.0", "m2: " + "9" * 400), "m2"),
        (("l1: 0.5", "l1: 1.0e-3"), "l2/l1"),  # in range, but l2/l1 = 1000
        (("m2: 8.0", "m2: 1000.0"), "m2/m1"),  # in range, but m2/m1 = 125
    ],
)
def test_extreme_parameters_are_refused(tmp_path, replace, key):
    path = _write(tmp_path, GOOD.replace(*replace))
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    assert len(info.value.problems) == 1, info.value.problems
    msg = info.value.problems[0]
    assert str(path) in msg and key in msg and ("range" in msg), msg
    assert len(msg) < 300


def test_both_masses_tiny_report_both(tmp_path):
    path = _write(tmp_path, GOOD.replace("m1: 8.0", "m1: 1.0e-300").replace("m2: 8.0", "m2: 1.0e-300"))
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    assert [("'m1'" in p, "'m2'" in p) for p in info.value.problems] == [(True, False), (False, True)]


def test_range_ends_are_accepted():
    for key, (lo, hi) in config.PHYSICAL_RANGES.items():
        for v in (lo, hi):
            raw = {"l1": 1.0, "l2": 1.0, "m1": 1.0, "m2": 1.0, "g": 10.0}
            if key in ("l1", "l2"):
                raw["l1"] = raw["l2"] = v
            elif key in ("m1", "m2"):
                raw["m1"] = raw["m2"] = v
            else:
                raw["g"] = v
            assert validate_params(raw, name="t").physical()[key] == v
    for (num, _den), (lo, hi) in config.RATIO_RANGES.items():
        for r in (lo, hi):
            raw = {"l1": 1.0, "l2": 1.0, "m1": 1.0, "m2": 1.0, "g": 10.0, num: r}
            validate_params(raw, name="t")


def test_numeric_failure_inside_a_stage_is_a_stage_error(cli, results, monkeypatch):
    """The last line of defence: an unexpected OverflowError in a stage is exit 3 with a sentence."""
    from acrobotctl.stages import equilibrium

    def boom(params, *, options, inputs):
        return math.exp(1e6)

    monkeypatch.setattr(equilibrium, "compute", boom)
    res = cli("equilibrium", "--params", "balanced")
    assert res.exit_code == 3, res.output
    errors = [line for line in res.stderr.splitlines() if line.startswith("error: ")]
    assert len(errors) == 1 and "equilibrium" in errors[0] and "OverflowError" in errors[0], res.stderr
    assert "Traceback" not in res.output
    assert not list(results.rglob("*.json"))


# ----------------------------------------------------------------------------- item 8: scenario fields


@pytest.mark.parametrize(
    "scenario, key, fragment",
    [
        ("  s:\n    dt: 20\n    t_final: 10\n", "scenarios.s.dt", "longer than t_final"),
        ("  s:\n    t_final: 1e300\n", "scenarios.s.t_final", "(0, 1e+06]"),
        ("  s:\n    t_final: .inf\n", "scenarios.s.t_final", "finite"),
        ("  s:\n    dt: 1.0e-7\n", "scenarios.s.dt", "at least"),
        ("  s:\n    t_final: 1000\n    dt: 0.001\n", "scenarios.s.dt", "per controller"),
        ('  s:\n    figure: "\u00b2"\n', "scenarios.s.figure", "memo figure number"),
        ('  s:\n    figure: "../x"\n', "scenarios.s.figure", "memo figure number"),
        ("  s:\n    x0: [0, 3.5, 0, 0]\n", "scenarios.s.x0", "guard"),
        ("  s:\n    x0: [0, 0, 1000, 0]\n", "scenarios.s.x0", "rad/s"),
        ("  s:\n    omega: 1e9\n", "scenarios.s.omega", "[-1000, 1000]"),
        ("  s:\n    description: 12\n", "scenarios.s.description", "string"),
        ("  ../x:\n    dt: 0.1\n", "../x", "scenario name"),
        ("  a/b:\n    dt: 0.1\n", "a/b", "scenario name"),
        ("  ..:\n    dt: 0.1\n", "..", "scenario name"),
        ('  "":\n    dt: 0.1\n', "''", "scenario name"),
        ("  7:\n    dt: 0.1\n", "7", "scenario name"),
    ],
)
def test_scenario_fields_are_checked_on_load(tmp_path, scenario, key, fragment):
    path = _write(tmp_path, GOOD + "scenarios:\n" + scenario)
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    assert len(info.value.problems) == 1, info.value.problems
    msg = info.value.problems[0]
    assert str(path) in msg and key in msg and fragment in msg, msg
    assert "--" not in msg.replace(str(path), ""), msg  # no CLI flag the user never gave


def test_every_scenario_problem_at_once(tmp_path):
    path = _write(tmp_path, GOOD + 'scenarios:\n  a:\n    dt: 20\n  b:\n    figure: "\u00b2"\n  c/d: {}\n')
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    assert len(info.value.problems) == 3


def test_shipped_scenarios_still_load(balanced, ucb):
    assert set(balanced.scenarios) == {"stability", "tracking"}
    assert ucb.scenarios["tracking-slow"].t_final == 80.0 and ucb.scenarios["tracking-slow"].figure == "13"


# ----------------------------------------------------------------------------- item 7: deeply nested artifacts


def test_status_reports_a_deeply_nested_artifact_as_damaged(cli, results, balanced):
    from acrobotctl.options import resolve
    from acrobotctl.pipeline import Store, stage_key

    store, config = Store(results, "balanced"), resolve(balanced)
    for stage, text in (("output", "[" * 200000), ("equilibrium", '{"meta": ' + "[" * 200000 + "]" * 200000 + "}")):
        path = store.path(stage, stage_key(stage, config))
        path.parent.mkdir(parents=True)
        path.write_text(text)
    res = cli("status", "--params", "balanced")
    assert res.exit_code == 0, res.output
    rows = {line.split()[0]: line for line in res.stdout.splitlines()}
    assert "damaged" in rows["output"] and "nested too deeply" in rows["output"]
    assert "damaged" in rows["equilibrium"]


def test_a_deeply_nested_artifact_is_recomputed(tmp_path, balanced, monkeypatch):
    from dataclasses import dataclass
    from typing import Any

    from acrobotctl import pipeline
    from acrobotctl.artifacts import Artifact, StageResult
    from acrobotctl.options import ControllabilityOptions, resolve

    @dataclass(frozen=True)
    class Toy(Artifact):
        answer: Any

    Toy.STAGE = "toy"

    toy = types.ModuleType("acrobotctl_toy_stage")
    toy.STAGE_VERSION = 1
    toy.compute = lambda params, *, options, inputs: StageResult(data={"answer": 42})
    monkeypatch.setitem(sys.modules, toy.__name__, toy)
    monkeypatch.setitem(
        pipeline.STAGES, "toy", pipeline.Stage("toy", toy.__name__, "compute", {}, "a toy", ControllabilityOptions, Toy)
    )
    store = pipeline.Store(tmp_path, balanced.name)
    path = store.path("toy", pipeline.stage_key("toy", resolve(balanced), ControllabilityOptions()))
    path.parent.mkdir(parents=True)
    for damaged in ("[" * 200000, '{"meta": {}, "x": ' + "[" * 100000 + "]" * 100000 + "}"):
        path.write_text(damaged)
        log: list[str] = []
        art = pipeline.Runner(params=balanced, store=store, log=log.append).run("toy", ControllabilityOptions())
        assert art.answer == 42
        assert any(m.startswith("warning:") and "recomputing" in m for m in log), log
        assert json.loads(path.read_text())["answer"] == 42


# ----------------------------------------------------------------------------- item 10: roa --controller ,


@pytest.mark.parametrize("spec", [",", "", " , ,", []])
def test_roa_controller_list_naming_nothing_is_an_error(spec):
    from acrobotctl.options import parse

    with pytest.raises(ConfigError, match="names no controller"):
        parse("roa", {"controllers": spec})


def test_roa_cli_controller_comma_is_exit_2(cli, results):
    res = cli("roa", "--params", "balanced", "--controller", ",")
    assert res.exit_code == 2 and "names no controller" in res.stderr, res.output
    assert not results.exists() or not list(results.rglob("*"))


# ----------------------------------------------------------------------------- item 11: the simulation step cap


def _decay_namespace():
    def rhs(t, x, ref, out):
        for i in range(4):
            out[i] = -x[i]

    return {"rhs": rhs}


def test_simulation_stopped_at_the_step_cap_after_converging_is_not_diverged():
    from acrobotctl.stages.simulation import simulate_closed_loop

    run = simulate_closed_loop(
        _decay_namespace(), x0=[0.0, 0.2, 0.0, 0.0], ref=(), t_final=1e6, dt=1000.0, max_steps=400
    )
    assert run["status"] == "step-cap", run["status"]
    assert run["t_end"] < 1e6 and run["n_steps"] == 400
    assert "step" in run["reason"] and "converged to the upright point" in run["reason"], run["reason"]


def test_simulation_reaching_t_final_at_the_cap_is_ok():
    from acrobotctl.stages.simulation import simulate_closed_loop

    first = simulate_closed_loop(_decay_namespace(), x0=[0.0, 0.2, 0.0, 0.0], ref=(), t_final=2.0, dt=0.5)
    again = simulate_closed_loop(
        _decay_namespace(), x0=[0.0, 0.2, 0.0, 0.0], ref=(), t_final=2.0, dt=0.5, max_steps=first["n_steps"]
    )
    assert first["status"] == again["status"] == "ok"


def _sim_opts(**kw):
    base = {"x0": [0.0, 0.2, 0.0, 0.0], "amplitude": 0.0, "omega": 1.0, "offset": 0.0, "t_final": 10.0, "dt": 0.02}
    return {**base, **kw}


@pytest.mark.parametrize(
    "kw, fragment",
    [
        ({"t_final": 1e5, "dt": 0.1}, "exceeds the cap"),  # 10^6 samples x 4 controllers: ~0.9 GB
        ({"t_final": 1e5, "dt": 1.0, "controllers": "linear,schedule"}, "exceeds the cap"),
        ({"t_final": 2e6, "dt": 100.0}, "--t-final"),
        ({"t_final": 1.0, "dt": 1e-8}, "minimum"),
        ({"x0": [0.0, 3.0, 0.0, 0.0]}, "--x0"),
        ({"omega": 1e6}, "--omega"),
    ],
)
def test_simulate_option_caps(kw, fragment, balanced):
    with pytest.raises(ConfigError) as info:
        _sim_resolved(balanced, _sim_opts(**kw))
    text = " ".join(getattr(info.value, "problems", None) or [str(info.value)])
    assert fragment in text, text


def _sim_resolved(params, raw):
    from acrobotctl.options import SynthesizeOptions, parse

    return parse("simulate", raw).resolve(params, SynthesizeOptions())


def test_simulate_cap_allows_the_memo_runs(ucb):
    for name in ucb.scenarios:
        assert _sim_resolved(ucb, {"scenario": name}).t_final <= 80.0
    assert _sim_resolved(ucb, {"x0": [0, 0.2, 0, 0], "t_final": 1e6, "dt": 100.0}).t_final == 1e6


# ----------------------------------------------------------------------------- item 12: the roa step cap


def test_roa_step_cap_is_undecided_not_diverged():
    from acrobotctl.integrate import STATUS_FINISHED, STATUS_GUARD, STATUS_MAX_STEPS
    from acrobotctl.stages import roa

    status = np.array([STATUS_MAX_STEPS, STATUS_FINISHED, STATUS_FINISHED, STATUS_GUARD])
    x = np.array([[0.0] * 4, [0.0] * 4, [0.5] * 4, [3.0] * 4])
    assert roa.classify(status, x).tolist() == [
        roa.STATUS_UNDECIDED,
        roa.STATUS_CONVERGED,
        roa.STATUS_UNDECIDED,
        roa.STATUS_DIVERGED,
    ]


def test_roa_runs_use_the_per_trajectory_cap(monkeypatch):
    import roa_support as sup

    from acrobotctl.stages import roa

    assert roa.MAX_STEPS <= 5_000
    runner = roa.ClosedLoopRunner(sup.TOY_SOURCE, [0.0] * 7, rtol=1e-8, atol=1e-10)
    assert runner._kwargs()["max_steps"] == roa.MAX_STEPS
    monkeypatch.setattr(roa, "MAX_STEPS", 5)  # every toy run is then stopped early: undecided
    runner = roa.ClosedLoopRunner(sup.TOY_SOURCE, [0.0] * 7, rtol=1e-8, atol=1e-10)
    classes = runner.run(np.array([[0.1, 0.1, 0.0, 0.0], [0.2, -0.1, 0.0, 0.0]]))[0]
    assert classes.tolist() == [roa.STATUS_UNDECIDED] * 2
    assert runner.exit_counts == {"max-steps": 2}


def test_roa_says_how_long_a_long_grid_will_take(monkeypatch):
    import roa_support as sup

    from acrobotctl.stages import roa

    notices: list[str] = []
    monkeypatch.setattr(roa, "PILOT_RUNS", 8)
    monkeypatch.setattr(roa, "ESTIMATE_NOTICE_SECONDS", 0.0)
    token = roa.NOTICE.set(notices.append)
    try:
        data = roa.estimate_region_of_attraction({"toy": sup.TOY_SOURCE}, {"toy": [0.0] * 7}, method="grid", grid=9)
    finally:
        roa.NOTICE.reset(token)
    assert len(notices) == 1, notices
    assert "grid for toy: 73 more runs" in notices[0] and "pilot of 8 runs" in notices[0], notices
    # The pilot runs first, but every point is computed once and the map is the same as without it.
    monkeypatch.setattr(roa, "PILOT_RUNS", 10**6)
    again = roa.estimate_region_of_attraction({"toy": sup.TOY_SOURCE}, {"toy": [0.0] * 7}, method="grid", grid=9)
    assert np.array_equal(np.asarray(data["grid"]["status"]["toy"]), np.asarray(again["grid"]["status"]["toy"]))
    assert data["runs"]["toy"]["trajectories"] == again["runs"]["toy"]["trajectories"] == 81


def test_a_scenario_the_file_accepts_simulate_accepts(tmp_path):
    """The file's per-scenario sample limit and simulate's artifact cap agree at the boundary."""
    n = config.MAX_SAMPLES // config.N_CONTROLLERS  # samples per controller, t = 0 included
    ok = _write(tmp_path, GOOD + f"scenarios:\n  s:\n    t_final: {float(n - 1)}\n    dt: 1.0\n", "ok.yaml")
    assert len(_sim_resolved(load_params(str(ok)), {"scenario": "s"}).controller_names) == config.N_CONTROLLERS
    over = _write(tmp_path, GOOD + f"scenarios:\n  s:\n    t_final: {float(n)}\n    dt: 1.0\n", "over.yaml")
    with pytest.raises(ConfigError, match="per controller"):
        load_params(str(over))
