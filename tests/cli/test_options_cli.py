"""Options in the parameter file and --set, their precedence and validation; variants, status --check and gc."""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
import roa_support as sup  # noqa: E402

from acrobotctl.config import load_params  # noqa: E402
from acrobotctl.errors import ConfigError  # noqa: E402
from acrobotctl.options import resolve  # noqa: E402

BALANCED = Path(__file__).resolve().parents[2] / "configs" / "balanced.yaml"


def _params_file(tmp_path: Path, sections: str, name: str = "mine.yaml") -> Path:
    path = tmp_path / name
    path.write_text(BALANCED.read_text() + sections)
    return path


# ----------------------------------------------------------------------------- resolution (no stage runs)


def test_precedence_flag_over_set_over_file_over_default(tmp_path):
    p = load_params(str(_params_file(tmp_path, "roa: {grid: 41, method: grid}\nequilibrium: {samples: 101}\n")))
    assert resolve(p).of("roa").grid == 41 and resolve(p).of("roa").method == "grid"  # file over default
    assert resolve(p).of("roa").rtol == 1e-8  # untouched key: the default
    assert resolve(p, sets=["roa.grid=31"]).of("roa").grid == 31  # --set over file
    assert resolve(p, sets=["roa.grid=31"], flags={"roa": {"grid": "21"}}).of("roa").grid == 21  # flag over --set
    assert resolve(p, flags={"roa": {"grid": None}}).of("roa").grid == 41  # a flag not given changes nothing
    assert resolve(load_params("balanced")).of("roa").grid == 101  # the default


def test_set_values_are_yaml(balanced):
    c = resolve(
        balanced,
        sets=[
            "synthesize.poles=[-2, -3, -4, -5]",
            "roa.window=[-1, 1, -2, 2]",
            "simulate.controllers=linear,nonlinear",
        ],
    )
    assert c.of("synthesize").poles == [[-5.0, 0.0], [-4.0, 0.0], [-3.0, 0.0], [-2.0, 0.0]]
    assert c.of("roa").window == [-1.0, 1.0, -2.0, 2.0]
    assert c.of("simulate").controllers == ["linear", "nonlinear"]


def test_every_problem_at_once_with_where_it_came_from(tmp_path, balanced):
    path = _params_file(tmp_path, "roa: {grid: 1, colour: red}\nsynthesize: {poles: [1, 2]}\n")
    with pytest.raises(ConfigError) as info:
        load_params(str(path))
    problems = info.value.problems
    assert len(problems) == 3, problems
    assert any(f"{path}: roa.grid = 1" in p and "[2, 1001]" in p for p in problems), problems
    assert any("unknown option 'roa.colour'" in p for p in problems), problems
    assert any(f"{path}: synthesize.poles" in p and "exactly 4" in p for p in problems), problems
    with pytest.raises(ConfigError) as info:
        resolve(balanced, sets=["roa.grid=abc", "nosuch.x=1", "roa.method"], flags={"roa": {"rtol": "big"}})
    problems = info.value.problems
    assert len(problems) == 4, problems
    assert any(p.startswith("--set roa.grid = 'abc'") for p in problems), problems
    assert any("unknown stage 'nosuch'" in p for p in problems), problems
    assert any("STAGE.KEY=VALUE" in p for p in problems), problems
    assert any(p.startswith("--rtol: option 'rtol' = 'big'") for p in problems), problems


def test_a_section_that_is_not_a_mapping(tmp_path):
    with pytest.raises(ConfigError, match="key 'roa' must be a mapping"):
        load_params(str(_params_file(tmp_path, "roa: 41\n")))


def test_the_roa_grid_reaches_the_computation_from_the_file(tmp_path):
    """File -> options object -> stage: the stage reads options.grid; nothing in between copies it."""
    p = load_params(str(_params_file(tmp_path, "roa: {grid: 7}\n")))
    assert resolve(p).resolved("roa").grid == 7
    assert resolve(p).resolved("roa").to_dict()["grid"] == 7  # what enters the key and meta.options


# ----------------------------------------------------------------------------- through the CLI


def test_bad_set_is_exit_2_with_one_line_per_problem(cli, results):
    res = cli("equilibrium", "--set", "equilibrium.samples=2", "--set", "equilibrium.bogus=1")
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 2 and all(line.startswith("error: ") for line in lines), lines
    assert "Traceback" not in res.output and not results.exists()


def test_file_options_are_written_into_meta(cli, tmp_path):
    path = _params_file(tmp_path, "equilibrium: {samples: 21}\n")
    art = cli.json("equilibrium", "--params", str(path))
    assert art["meta"]["options"] == {"samples": 21, "fit_range": None}
    assert len(art["inverted"]["theta2"]) == 21
    art = cli.json("equilibrium", "--params", str(path), "--set", "equilibrium.samples=31", "--samples", "41")
    assert art["meta"]["options"]["samples"] == 41


@pytest.fixture
def seeded(request, results):
    """A results folder holding balanced's synthesize artifact (so nothing is derived here)."""
    sup.balanced_synth(sup.results_dir_for(request))
    shutil.copytree(sup.synth_results_folder() / "balanced" / "synthesize", results / "balanced" / "synthesize")
    return results


def test_variants_do_not_make_each_other_stale(cli, seeded, tmp_path):
    """roa --method rays, then roa: the second recomputes nothing once both exist; status --check is 0."""
    path = _params_file(tmp_path, "roa: {grid: 5, controllers: linear}\n", name="balanced.yaml")
    first = cli("roa", "--params", str(path))
    assert first.exit_code == 0, first.stderr
    rays = cli("roa", "--params", str(path), "--method", "rays")
    assert rays.exit_code == 0 and "computing" in rays.stderr, rays.stderr
    again = cli("roa", "--params", str(path))
    assert again.exit_code == 0 and "computing" not in again.stderr and "reused" in again.stderr, again.stderr
    again_rays = cli("roa", "--params", str(path), "--method", "rays")
    assert "computing" not in again_rays.stderr
    st = cli("status", "--params", str(path), "--check")
    # controllability, simulate, ... were never run: --check fails and names them
    assert st.exit_code == 1 and "controllability (missing)" in st.stderr and "roa-linear (" not in st.stderr, st.stderr
    rows = json.loads(cli("status", "--params", str(path), "--json").stdout)["stages"]
    states = {r["artifact"]: r["state"] for r in rows}
    assert states["roa-linear"] == "fresh" and states["synthesize"] == "fresh"
    assert any(r["state"] == "other variant" and r["stage"] == "roa" for r in rows)


def test_status_check_is_zero_when_everything_needed_is_fresh(cli, results, monkeypatch):
    """A configuration whose needs are all stored: status --check exits 0 (a stand-in registry of one stage
    keeps this fast; the rule is the same for the real one)."""
    from acrobotctl import pipeline

    monkeypatch.setattr(pipeline, "STAGES", {"equilibrium": pipeline.STAGES["equilibrium"]})
    assert cli("status", "--params", "balanced", "--check").exit_code == 1
    assert cli("equilibrium", "--params", "balanced", "-q").exit_code == 0
    ok = cli("status", "--params", "balanced", "--check")
    assert ok.exit_code == 0, ok.stderr


def test_gc_keeps_what_the_configuration_reaches(cli, results):
    assert cli("equilibrium", "--params", "balanced", "--samples", "11", "-q").exit_code == 0
    assert cli("equilibrium", "--params", "balanced", "-q").exit_code == 0
    folder = results / "balanced" / "equilibrium"
    assert len(list(folder.glob("*.json"))) == 2
    (folder / "mine.txt").write_text("a user's file")
    dry = cli("gc", "--params", "balanced", "--dry-run")
    assert dry.exit_code == 0 and len(dry.stdout.splitlines()) == 1 and len(list(folder.glob("*.json"))) == 2
    res = cli("gc", "--params", "balanced")
    assert res.exit_code == 0 and "removed 1 artifact" in res.stderr
    assert len(list(folder.glob("*.json"))) == 1 and (folder / "mine.txt").exists()
    assert "reused" in cli("equilibrium", "--params", "balanced").stderr  # the default one was kept
