"""No text read from a results folder is ever executed.

The synthesize artifact keeps each controller's generated closed-loop module as documentation. Its hashes
are unkeyed (anyone can recompute them), so a tampered artifact is indistinguishable from a genuine one;
`simulate` and `roa` must therefore execute code regenerated from the parameters, never the artifact's text.
Each test plants code in the artifact, fixes up both hashes so that the pipeline trusts it as fresh, runs a
stage that uses the controllers, and shows that the planted code did not run and the numbers are unchanged.
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
import roa_support as sup  # noqa: E402

from acrobotctl.artifacts import content_hash
from acrobotctl.config import load_params
from acrobotctl.model import codegen
from acrobotctl.options import resolve
from acrobotctl.pipeline import Store, stage_key


def invoke(*args):
    from acrobotctl.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)


@pytest.fixture(scope="module")
def clean(request):
    """A results folder with balanced's synthesize artifact and its upstream ones (shared with the roa tests
    through pytest's cache, so a second session derives nothing)."""
    sup.balanced_synth(sup.results_dir_for(request))
    return load_params("balanced"), Path(sup.synth_results_folder())


def copy(clean_results: Path, dest: Path) -> Path:
    """An untampered copy (only the synthesize artifact and its upstream ones)."""
    shutil.copytree(clean_results, dest, ignore=shutil.ignore_patterns("roa", "simulate", ".*"))
    return dest


def tampered_copy(clean_results: Path, dest: Path, marker: Path) -> Path:
    """A copy of the results folder whose synthesize.json runs `touch MARKER` if its source is executed."""
    copy(clean_results, dest)
    p = load_params("balanced")
    key = stage_key("synthesize", resolve(p))
    path = Store(dest, "balanced").path("synthesize", key)
    art = json.loads(path.read_text(encoding="utf-8"))
    payload = f"import os\nos.system({f'touch {marker}'!r})\n"
    for ctrl in art["controllers"].values():
        ctrl["source"] = payload + ctrl["source"]
        ctrl["source_sha256"] = codegen.source_sha256(ctrl["source"])
    art["meta"]["content_sha256"] = content_hash(art)  # the meta key is untouched, so it stays valid
    path.write_text(json.dumps(art), encoding="utf-8")
    # The pipeline cannot tell: the artifact reads as intact and fresh.
    read, problem = Store(dest, "balanced").read("synthesize", key)
    assert problem == "" and read["meta"]["key"] == key
    assert all(c["source"].startswith("import os") for c in read["controllers"].values())
    return dest


def test_the_payload_would_run_if_executed(tmp_path):
    """The planted text is live code (so the tests below can fail): executing it creates the marker."""
    marker = tmp_path / "MARKER"
    exec(compile(f"import os\nos.system({f'touch {marker}'!r})\n", "<payload>", "exec"), {})
    assert marker.exists()


def test_simulate_never_executes_the_artifacts_source(clean, tmp_path):
    _, clean_results = clean
    args = (
        "simulate",
        "--params",
        "balanced",
        "--scenario",
        "stability",
        "--controller",
        "linear,schedule",
        "--json",
        "--quiet",
    )
    reference = invoke(*args, "--results", str(copy(clean_results, tmp_path / "reference")))
    assert reference.exit_code == 0, reference.stderr
    marker = tmp_path / "MARKER"
    results = tampered_copy(clean_results, tmp_path / "tampered", marker)
    res = invoke(*args[:-1], "--results", str(results))
    assert res.exit_code == 0, res.stderr
    assert "synthesize: reused" in res.stderr  # the tampered artifact was trusted as fresh ...
    assert not marker.exists(), "code from synthesize.json was executed"  # ... and its text was not run
    got, want = json.loads(res.stdout), json.loads(reference.stdout)
    for name in ("linear", "schedule"):
        assert got["controllers"][name]["x"] == want["controllers"][name]["x"]
        assert got["controllers"][name]["u"] == want["controllers"][name]["u"]


def test_roa_never_executes_the_artifacts_source(clean, tmp_path):
    _, clean_results = clean
    args = ("roa", "--params", "balanced", "--controller", "linear", "--method", "rays", "--json", "--quiet")
    marker = tmp_path / "MARKER"
    results = tampered_copy(clean_results, tmp_path / "tampered", marker)
    res = invoke(*args, "--results", str(results))
    assert res.exit_code == 0, res.stderr
    assert not marker.exists(), "code from synthesize.json was executed"
    reference = invoke(*args, "--results", str(copy(clean_results, tmp_path / "reference")))
    assert reference.exit_code == 0, reference.stderr
    assert json.loads(res.stdout)["rays"] == json.loads(reference.stdout)["rays"]


def test_the_executable_source_cannot_be_taken_from_an_artifact(clean):
    from acrobotctl.model import controllers as C

    p, results = clean
    art, _ = Store(results, p.name).read("synthesize", stage_key("synthesize", resolve(p)))
    with pytest.raises(TypeError, match="never taken from an artifact"):
        C.closed_loop_source(art, "linear")
    assert C.closed_loop_source(p, "linear") == art["controllers"]["linear"]["source"]  # same text, derived


def test_the_code_cache_is_private_and_ignored_when_others_can_write_it(tmp_path, monkeypatch):
    """Between processes the derived text is cached in a folder of our own (never a results folder), 0600 in a
    0700 folder; an entry anyone else could have written, or whose text does not match its hash, is not used."""
    from acrobotctl.model import controllers as C

    p = load_params("balanced")
    derived = []

    def derive(key, name):  # stands in for the derivation (tens of seconds); counts how often it runs
        derived.append(name)
        return f"CONTROLLER = {name!r}\n"

    cache = tmp_path / "code-cache"
    monkeypatch.setenv("ACROBOTCTL_CODE_CACHE", str(cache))
    monkeypatch.setattr(C, "_source_cached", derive)
    monkeypatch.setattr(C, "_SOURCES", {})
    want = C.closed_loop_source(p, "linear")
    assert derived == ["linear"]
    (entry,) = cache.glob("cl_*.json")
    assert (cache.stat().st_mode & 0o777) == 0o700 and (entry.stat().st_mode & 0o777) == 0o600
    monkeypatch.setattr(C, "_SOURCES", {})  # a new process: the cache serves it, nothing is derived
    assert C.closed_loop_source(p, "linear") == want and derived == ["linear"]

    planted = json.loads(entry.read_text())
    planted["source"] = "import os\n" + planted["source"]  # hash not fixed up: refused
    entry.write_text(json.dumps(planted))
    assert C._read_code_cache(C._code_key(p, "linear")) is None
    planted["source_sha256"] = codegen.source_sha256(planted["source"])
    entry.write_text(json.dumps(planted))
    assert C._read_code_cache(C._code_key(p, "linear")) == planted["source"]  # consistent and private: used
    os.chmod(entry, 0o666)  # writable by others: refused
    assert C._read_code_cache(C._code_key(p, "linear")) is None
    os.chmod(entry, 0o600)
    os.chmod(cache, 0o777)  # a folder others can write into: no cache at all
    assert C.code_cache_dir() is None and C._read_code_cache(C._code_key(p, "linear")) is None
    monkeypatch.setattr(C, "_SOURCES", {})
    assert C.closed_loop_source(p, "linear") == want and derived == ["linear", "linear"]  # derived again
    # The key covers what the text is derived from: another set or controller is another entry.
    assert C._code_key(p, "linear") != C._code_key(p, "schedule") != C._code_key(load_params("ucb"), "schedule")


def test_the_design_cache_is_data_kept_privately_and_derived_again_when_unusable(tmp_path, monkeypatch):
    """synthesize's pole-independent part (h, the controllers' coordinates as text, the upright linearization)
    is derived once per parameter set and kept as JSON data in the same private folder; an entry that is not
    ours, names another key, or lacks a key of the layout is not used: the data is derived again."""
    from acrobotctl.model import controllers as C
    from acrobotctl.stages import controller as S

    p = load_params("balanced")
    derived = []

    def derive(params):  # stands in for the sympy derivation; a well-formed entry that counts its calls
        derived.append(params.name)
        entry = {k: {} for k in S._DESIGN_KEYS}
        entry["entries"] = {n: {"coordinates": "balancing"} for n in C.KNOWN_CONTROLLERS}
        entry["linearization"] = {"A0": [[0.0] * 4] * 4, "b0": [0.0] * 4, "c0": [1.0, 0.0, 0.0, 0.0]}
        return entry

    cache = tmp_path / "code-cache"
    monkeypatch.setenv("ACROBOTCTL_CODE_CACHE", str(cache))
    monkeypatch.setattr(S, "derive_design_data", derive)
    monkeypatch.setattr(S, "_DESIGNS", {})
    want = S.design_data(p)
    assert derived == ["balanced"]
    (entry,) = cache.glob("design_*.json")
    assert (entry.stat().st_mode & 0o777) == 0o600
    monkeypatch.setattr(S, "_DESIGNS", {})  # a new process: read from the cache, not derived
    assert S.design_data(p) == want and derived == ["balanced"]

    def refused(edit):
        stored = json.loads(entry.read_text())
        edit(stored)
        entry.write_text(json.dumps(stored))
        monkeypatch.setattr(S, "_DESIGNS", {})
        n = len(derived)
        S.design_data(p)
        return len(derived) == n + 1

    assert refused(lambda e: e["data"].pop("linear_gain"))  # not the layout
    assert refused(lambda e: e["data"]["entries"].pop("lqr"))
    assert refused(lambda e: e.update(key="0" * 64))  # another key
    assert refused(lambda e: e["data"]["linearization"]["c0"].__setitem__(0, "1"))  # deep inside: the digest
    assert refused(lambda e: e["data"]["entries"]["linear"].clear())
    os.chmod(entry, 0o666)  # writable by others
    monkeypatch.setattr(S, "_DESIGNS", {})
    n = len(derived)
    S.design_data(p)
    assert len(derived) == n + 1
    # The key covers what the data is derived from: another parameter set is another entry.
    assert S._design_key(p) != S._design_key(load_params("ucb"))


def test_the_cached_design_data_is_the_derivation_itself(balanced, tmp_path, monkeypatch):
    """What a cache hit returns (JSON read back) equals the derivation, float for float."""
    from acrobotctl.stages import controller as S

    monkeypatch.setenv("ACROBOTCTL_CODE_CACHE", str(tmp_path / "code-cache"))
    monkeypatch.setattr(S, "_DESIGNS", {})
    derived = S.derive_design_data(balanced)
    monkeypatch.setattr(S, "_DESIGNS", {})
    S.design_data(balanced)  # derives (an empty cache) and writes the entry
    monkeypatch.setattr(S, "_DESIGNS", {})
    assert S.design_data(balanced) == derived
    assert json.loads(json.dumps(derived)) == derived  # nothing in it changes through JSON
