"""The cached pipeline: keys, a store that keeps variants, reuse, staleness, --force, damaged artifacts,
atomic and concurrent writes, status and gc."""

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
from acrobotctl.options import resolve
from acrobotctl.pipeline import Store, stage_key
from acrobotctl.stages import equilibrium

SMALL = {"samples": 11}  # a fast equilibrium run


def key_of(params, stage, options=None):
    config = resolve(params)
    return stage_key(stage, config.with_options(stage, **options) if options else config)


@pytest.fixture
def spy(monkeypatch):
    """Count calls of the equilibrium stage function (the registry calls module.compute)."""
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


def _path(results, params, options=SMALL):
    return Store(results, params.name).path("equilibrium", key_of(params, "equilibrium", options))


def test_fresh_artifact_is_reused(runner_for, balanced, spy, results):
    lines, log = _logger()
    first = runner_for(balanced, log=log).run("equilibrium", SMALL)
    second = runner_for(balanced, log=log).run("equilibrium", SMALL)  # a new runner: no in-memory memo
    assert len(spy) == 1
    assert second == first
    assert any("reused" in m for m in lines)
    path = _path(results, balanced)
    assert path.parent == results / "balanced" / "equilibrium"
    on_disk = json.loads(path.read_text())
    assert on_disk["meta"]["key"] == key_of(balanced, "equilibrium", SMALL)
    assert on_disk["meta"]["content_sha256"] == content_hash(on_disk)
    assert on_disk["meta"]["options"] == {"samples": 11, "fit_range": None}  # the resolved options
    for k in ("stage", "key", "params", "options", "package_version", "seconds", "stage_version"):
        assert k in on_disk["meta"]


def test_variants_are_kept_side_by_side(runner_for, balanced, spy, results):
    """A run with other options never overwrites (or makes stale) another variant."""
    runner_for(balanced).run("equilibrium", SMALL)
    runner_for(balanced).run("equilibrium", {"samples": 13})
    assert len(spy) == 2
    runner_for(balanced).run("equilibrium", SMALL)
    runner_for(balanced).run("equilibrium", {"samples": 13})
    assert len(spy) == 2, "both variants must be reused"
    files = sorted(p.name for p in (results / "balanced" / "equilibrium").iterdir())
    assert len(files) == 2
    index = json.loads((results / "balanced" / "index.json").read_text())
    assert index["artifacts"]["equilibrium"]["key"] == key_of(balanced, "equilibrium", {"samples": 13})


def test_parameter_change_gives_a_new_key(runner_for, balanced, spy):
    runner_for(balanced).run("equilibrium", SMALL)
    heavier = replace(balanced, m1=9.0)  # same name, so the same folder
    art = runner_for(heavier).run("equilibrium", SMALL)
    assert len(spy) == 2
    assert art["meta"]["params"]["m1"] == 9.0
    assert key_of(heavier, "equilibrium", SMALL) != key_of(balanced, "equilibrium", SMALL)


def test_option_change_changes_the_key(balanced):
    assert key_of(balanced, "equilibrium", {"samples": 11}) != key_of(balanced, "equilibrium", {"samples": 12})
    a = key_of(balanced, "equilibrium", {"samples": 11, "fit_range": 1.0})
    b = key_of(balanced, "equilibrium", {"fit_range": 1.0, "samples": 11})
    assert a == b


def test_upstream_options_come_from_the_configuration(balanced):
    """roa's key follows synthesize.poles (its upstream runs with the configuration's poles), and the
    simulate key follows them too."""
    base = resolve(balanced)
    other = resolve(balanced, sets=["synthesize.poles=[-2, -3, -4, -5]"])
    assert stage_key("roa", base) != stage_key("roa", other)
    sim = base.with_options("simulate", scenario="stability")
    sim2 = other.with_options("simulate", scenario="stability")
    assert stage_key("simulate", sim) != stage_key("simulate", sim2)
    assert sim2.resolved("simulate").modified and not sim.resolved("simulate").modified
    # an option of roa itself does not change synthesize's key
    assert stage_key("synthesize", base) == stage_key("synthesize", base.with_options("roa", grid=41))


def test_upstream_change_propagates(balanced):
    """controllability's key is chained through the equilibrium key."""
    assert key_of(balanced, "controllability") != key_of(replace(balanced, g=9.0), "controllability")
    assert stage_key("controllability", resolve(balanced)) != stage_key(
        "controllability", resolve(balanced, sets=["equilibrium.samples=101"])
    )


def test_force_recomputes(runner_for, balanced, spy):
    runner_for(balanced).run("equilibrium", SMALL)
    runner_for(balanced, force=True).run("equilibrium", SMALL)
    assert len(spy) == 2


@pytest.mark.parametrize("damage", ["garbage", "truncated", "empty", "no_meta", "foreign_keys"])
def test_damaged_artifact_is_recomputed_with_warning(runner_for, balanced, spy, results, damage):
    runner_for(balanced).run("equilibrium", SMALL)
    path = _path(results, balanced)
    text = path.read_text()
    foreign = json.loads(text)
    foreign["not_an_equilibrium_key"] = 1
    foreign["meta"]["content_sha256"] = content_hash(foreign)  # intact hash, wrong shape
    path.write_text(
        {
            "garbage": "not json {",
            "truncated": text[: len(text) // 2],
            "empty": "",
            "no_meta": json.dumps({"inverted": []}),
            "foreign_keys": json.dumps(foreign),
        }[damage]
    )
    lines, log = _logger()
    art = runner_for(balanced, log=log).run("equilibrium", SMALL)
    assert len(spy) == 2
    assert any(m.startswith("warning:") for m in lines), lines
    assert json.loads(path.read_text()) == art


def test_hand_edited_artifact_is_detected(runner_for, balanced, spy, results):
    runner_for(balanced).run("equilibrium", SMALL)
    path = _path(results, balanced)
    data = json.loads(path.read_text())
    data["beta_slope"]["memo"] = 0.123  # valid JSON, meta untouched
    path.write_text(json.dumps(data))
    got, problem = Store(results, "balanced").read("equilibrium", key_of(balanced, "equilibrium", SMALL))
    assert got is None and "does not match" in problem
    lines, log = _logger()
    art = runner_for(balanced, log=log).run("equilibrium", SMALL)
    assert len(spy) == 2
    assert any("does not match" in m for m in lines)
    assert art["beta_slope"]["memo"] != 0.123


@pytest.mark.parametrize("exc", [OSError(28, "No space left on device"), KeyboardInterrupt()])
def test_interrupted_write_leaves_no_partial_file(runner_for, balanced, results, monkeypatch, exc):
    runner_for(balanced).run("equilibrium", SMALL)
    path = _path(results, balanced)
    before = path.read_text()

    def failing_replace(src, dst):
        raise exc

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(CacheError if isinstance(exc, OSError) else KeyboardInterrupt):
        runner_for(balanced, force=True).run("equilibrium", SMALL)
    monkeypatch.undo()
    assert path.read_text() == before, "the old artifact must be untouched"
    assert [p.name for p in path.parent.iterdir()] == [path.name]
    assert sorted(p.name for p in path.parent.parent.iterdir()) == ["equilibrium", "index.json"]


def test_interrupted_first_write_leaves_nothing(runner_for, balanced, results, monkeypatch):
    def failing_replace(src, dst):
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "replace", failing_replace)
    with pytest.raises(KeyboardInterrupt):
        runner_for(balanced).run("equilibrium", SMALL)
    monkeypatch.undo()
    folder = results / "balanced"
    assert not folder.exists() or all(p.is_dir() and not list(p.iterdir()) for p in folder.iterdir())


def test_concurrent_thread_writes_leave_a_valid_artifact(results):
    """Many threads replacing the same artifact: the file is always one complete version."""
    store = Store(results, "balanced")
    key = "f" * 64
    payloads = [{"meta": {"writer": i}, "values": list(range(i * 1000, i * 1000 + 5000))} for i in range(8)]
    errors = []

    def writer(p):
        try:
            for _ in range(10):
                store.write("equilibrium", key, p)
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=writer, args=(p,)) for p in payloads]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    data = json.loads(store.path("equilibrium", key).read_text())
    assert data in payloads
    assert [p.name for p in (store.folder / "equilibrium").iterdir()] == [f"{key[:16]}.json"]
    assert json.loads((store.folder / "index.json").read_text())["artifacts"]["equilibrium"]["key"] == key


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
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar
from acrobotctl import pipeline
from acrobotctl.artifacts import Artifact
from acrobotctl.config import load_params
from acrobotctl.options import ControllabilityOptions

@dataclass(frozen=True)
class Fake(Artifact):
    STAGE: ClassVar[str] = "fake"
    values: Any

pipeline.STAGES["fake"] = pipeline.Stage("fake", "fake_stage", "compute", {}, "a test stage",
                                         ControllabilityOptions, Fake)
p = load_params("balanced")
pipeline.Runner(params=p, store=pipeline.Store(Path(sys.argv[1]), p.name), force=True).run(
    "fake", ControllabilityOptions())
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
    folder = results / "balanced" / "fake"
    files = list(folder.iterdir())
    assert len(files) == 1
    data, problem = Store(results, "balanced").read_path(files[0])
    assert problem == "" and data is not None
    assert data["values"][-1] == 199999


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
    key = key_of(balanced, "equilibrium", SMALL)
    data, problem = Store(results, "balanced").read("equilibrium", key)
    assert problem == "" and data["meta"]["key"] == key


def test_status_states(balanced, results):
    store = Store(results, "balanced")
    config = resolve(balanced).with_options("equilibrium", **SMALL)
    entries = [("equilibrium", config)]
    assert pipeline.status(config, store, entries)[0]["state"] == "missing"
    pipeline.Runner(config=config, store=store).run("equilibrium")
    assert pipeline.status(config, store, entries)[0]["state"] == "fresh"
    other = resolve(replace(balanced, l2=1.1)).with_options("equilibrium", **SMALL)
    assert pipeline.status(other, store, [("equilibrium", other)])[0]["state"] == "stale"
    store.path("equilibrium", key_of(balanced, "equilibrium", SMALL)).write_text("{")
    assert pipeline.status(config, store, entries)[0]["state"] == "damaged"


def test_status_lists_the_other_variants(balanced, results):
    store = Store(results, "balanced")
    pipeline.Runner(params=balanced, store=store).run("equilibrium", SMALL)
    rows = pipeline.status(resolve(balanced), store)
    assert {r["stage"]: r["state"] for r in rows if r["stage"] == "equilibrium" and r["key"]} == {
        "equilibrium": "stale"
    }
    assert [r for r in rows if r["state"] == "other variant" and r["stage"] == "equilibrium"]


def test_gc_removes_only_unreached_artifacts_of_ours(balanced, results):
    store = Store(results, "balanced")
    config = resolve(balanced).with_options("equilibrium", **SMALL)
    pipeline.Runner(config=config, store=store).run("equilibrium")
    pipeline.Runner(config=config.with_options("equilibrium", samples=13), store=store).run("equilibrium")
    (store.folder / "equilibrium" / "notes.json").write_text('{"mine": true}')  # a user's file
    (store.folder / "equilibrium" / "README.txt").write_text("mine")
    old_layout = store.folder / "equilibrium.json"  # an artifact of the earlier flat layout
    old_layout.write_text(json.dumps({"meta": {"stage": "equilibrium"}}))
    doomed = pipeline.garbage(config, store)
    kept = store.path("equilibrium", stage_key("equilibrium", config))
    assert kept not in doomed
    assert sorted(p.name for p in doomed) == sorted(
        [store.path("equilibrium", key_of(balanced, "equilibrium", {"samples": 13})).name, "equilibrium.json"]
    )
    for p in doomed:
        store.remove(p)
    assert kept.exists()
    assert (store.folder / "equilibrium" / "notes.json").exists()
    assert (store.folder / "equilibrium" / "README.txt").exists()
    with pytest.raises(CacheError):
        store.remove(results / "elsewhere.json")
