"""The cached pipeline: reuse, staleness, --force, damaged artifacts, atomic and concurrent writes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
from dataclasses import replace

import pytest

from acrobotctl import pipeline
from acrobotctl.artifacts import content_hash
from acrobotctl.errors import CacheError
from acrobotctl.pipeline import Store, stage_key
from acrobotctl.stages import equilibrium

SMALL = {"samples": 11}  # a fast equilibrium run


@pytest.fixture
def spy(monkeypatch):
    """Count calls of the equilibrium stage function (the pipeline calls module.compute)."""
    calls = []
    real = equilibrium.compute

    def counting(params, *, options, inputs):
        calls.append(options)
        return real(params, options=options, inputs=inputs)

    monkeypatch.setattr(equilibrium, "compute", counting)
    return calls


def _logger():
    lines = []
    return lines, lines.append


def test_fresh_artifact_is_reused(runner_for, balanced, spy, results):
    lines, log = _logger()
    first = runner_for(balanced, log=log).run("equilibrium", SMALL)
    second = runner_for(balanced, log=log).run("equilibrium", SMALL)  # a new runner: no in-memory memo
    assert len(spy) == 1
    assert second == first
    assert any("reused" in m for m in lines)
    path = results / "balanced" / "equilibrium.json"
    on_disk = json.loads(path.read_text())
    assert on_disk["meta"]["key"] == stage_key("equilibrium", balanced, SMALL)
    assert on_disk["meta"]["content_sha256"] == content_hash(on_disk)
    for k in ("stage", "key", "params", "options", "package_version", "seconds", "stage_version"):
        assert k in on_disk["meta"]


def test_parameter_change_makes_it_stale(runner_for, balanced, spy):
    runner_for(balanced).run("equilibrium", SMALL)
    heavier = replace(balanced, m1=9.0)  # same name, so the same file
    lines, log = _logger()
    art = runner_for(heavier, log=log).run("equilibrium", SMALL)
    assert len(spy) == 2
    assert any("stale" in m for m in lines)
    assert art["meta"]["params"]["m1"] == 9.0
    assert stage_key("equilibrium", heavier, SMALL) != stage_key("equilibrium", balanced, SMALL)


def test_option_change_changes_the_key(balanced):
    assert stage_key("equilibrium", balanced, {"samples": 11}) != stage_key("equilibrium", balanced, {"samples": 12})
    # key does not depend on dict order
    a = stage_key("equilibrium", balanced, {"samples": 11, "fit_range": 1.0})
    b = stage_key("equilibrium", balanced, {"fit_range": 1.0, "samples": 11})
    assert a == b


def test_upstream_change_propagates(balanced):
    """controllability's key is chained through the equilibrium key."""
    k1 = stage_key("controllability", balanced, {})
    k2 = stage_key("controllability", replace(balanced, g=9.0), {})
    assert k1 != k2


def test_force_recomputes(runner_for, balanced, spy):
    runner_for(balanced).run("equilibrium", SMALL)
    runner_for(balanced, force=True).run("equilibrium", SMALL)
    assert len(spy) == 2


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "no_meta"])
def test_damaged_artifact_is_recomputed_with_warning(runner_for, balanced, spy, results, damage):
    runner_for(balanced).run("equilibrium", SMALL)
    path = results / "balanced" / "equilibrium.json"
    text = path.read_text()
    path.write_text({"garbage": "not json {", "truncated": text[: len(text) // 2], "empty": "",
                     "no_meta": json.dumps({"inverted": []})}[damage])
    lines, log = _logger()
    art = runner_for(balanced, log=log).run("equilibrium", SMALL)
    assert len(spy) == 2
    assert any(m.startswith("warning:") for m in lines), lines
    assert json.loads(path.read_text()) == art


def test_hand_edited_artifact_is_detected(runner_for, balanced, spy, results):
    runner_for(balanced).run("equilibrium", SMALL)
    path = results / "balanced" / "equilibrium.json"
    data = json.loads(path.read_text())
    data["beta_slope"]["memo"] = 0.123  # valid JSON, meta untouched
    path.write_text(json.dumps(data))
    store = Store(results, "balanced")
    got, problem = store.read("equilibrium")
    assert got is None and "does not match" in problem
    lines, log = _logger()
    art = runner_for(balanced, log=log).run("equilibrium", SMALL)
    assert len(spy) == 2
    assert any("does not match" in m for m in lines)
    assert art["beta_slope"]["memo"] != 0.123


@pytest.mark.parametrize("exc", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_interrupted_write_leaves_no_partial_file(runner_for, balanced, results, monkeypatch, exc):
    store = Store(results, "balanced")
    store.write("equilibrium", {"meta": {"note": "previous good version"}})
    before = store.path("equilibrium").read_text()

    def failing_replace(src, dst):
        raise exc

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(CacheError if isinstance(exc, OSError) else KeyboardInterrupt):
        runner_for(balanced, force=True).run("equilibrium", SMALL)
    monkeypatch.undo()
    assert store.path("equilibrium").read_text() == before, "the old artifact must be untouched"
    leftovers = [p.name for p in store.folder.iterdir() if p.name != "equilibrium.json"]
    assert leftovers == [], leftovers


def test_interrupted_first_write_leaves_nothing(runner_for, balanced, results, monkeypatch):
    def failing_replace(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(KeyboardInterrupt):
        runner_for(balanced).run("equilibrium", SMALL)
    monkeypatch.undo()
    folder = results / "balanced"
    assert not folder.exists() or list(folder.iterdir()) == []


def test_concurrent_thread_writes_leave_a_valid_artifact(results):
    """Many threads replacing the same artifact: the file is always one complete version."""
    store = Store(results, "balanced")
    payloads = [{"meta": {"writer": i}, "values": list(range(i * 1000, i * 1000 + 5000))} for i in range(8)]
    errors = []

    def writer(p):
        try:
            for _ in range(10):
                store.write("equilibrium", p)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(p,)) for p in payloads]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    data = json.loads(store.path("equilibrium").read_text())
    assert data in payloads
    assert [p.name for p in store.folder.iterdir()] == ["equilibrium.json"]


FAKE_STAGE = """
STAGE_VERSION = 1
import time
from acrobotctl.artifacts import StageResult

def compute(params, *, options, inputs):
    time.sleep(0.2)  # widen the window in which both processes are writing
    return StageResult(data={"values": list(range(200000))})
"""

RUN_FAKE = """
import sys
sys.path.insert(0, sys.argv[2])
from pathlib import Path
from acrobotctl import pipeline
from acrobotctl.config import load_params
pipeline.STAGE_MODULES["fake"] = "fake_stage"
p = load_params("balanced")
pipeline.Runner(params=p, store=pipeline.Store(Path(sys.argv[1]), p.name), force=True).run("fake", {})
"""


def test_two_processes_running_the_same_stage(results, tmp_path):
    """Two processes computing and writing the same stage at once leave one valid, trusted artifact.

    A tiny stage stands in for a real one so the test needs no sympy start-up; the runner and the
    store are the real ones.
    """
    (tmp_path / "fake_stage.py").write_text(FAKE_STAGE)
    cmd = [sys.executable, "-c", RUN_FAKE, str(results), str(tmp_path)]
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=120) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], [o[1] for o in outs]
    store = Store(results, "balanced")
    data, problem = store.read("fake")
    assert problem == "" and data is not None
    assert data["values"][-1] == 199999
    assert [p.name for p in store.folder.iterdir()] == ["fake.json"]


def test_two_threads_running_the_real_stage(results, balanced):
    """Two runners (threads) forcing the same real stage at once: the artifact is one complete version."""
    errors = []

    def run():
        try:
            pipeline.Runner(params=balanced, store=Store(results, "balanced"), force=True).run("equilibrium", SMALL)
        except Exception as exc:  # pragma: no cover
            errors.append(exc)

    threads = [threading.Thread(target=run) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    data, problem = Store(results, "balanced").read("equilibrium")
    assert problem == "" and data["meta"]["key"] == stage_key("equilibrium", balanced, SMALL)


def test_status_states(balanced, results):
    store = Store(results, "balanced")
    entries = [("equilibrium", SMALL)]
    assert pipeline.status(balanced, store, entries)[0]["state"] == "missing"
    pipeline.Runner(params=balanced, store=store).run("equilibrium", SMALL)
    assert pipeline.status(balanced, store, entries)[0]["state"] == "fresh"
    assert pipeline.status(replace(balanced, l2=1.1), store, entries)[0]["state"] == "stale"
    store.path("equilibrium").write_text("{")
    assert pipeline.status(balanced, store, entries)[0]["state"] == "damaged"
