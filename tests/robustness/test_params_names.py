"""A parameter file's name becomes a folder name (RESULTS/<name>/, reports/<name>/): sanitized, and refused
when nothing usable is left, so no file name can make a stage write outside the results folder."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acrobotctl.config import MAX_NAME, load_params, params_name_for
from acrobotctl.errors import ConfigError
from acrobotctl.pipeline import Store

BALANCED = Path(__file__).resolve().parents[2] / "configs" / "balanced.yaml"


def invoke(*args):
    from acrobotctl.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)


def listing(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


@pytest.mark.parametrize(
    "file_name", ["...yaml", ".yaml", "..yml", "___.yaml", "-.yaml", "²³.yaml", "x" * (MAX_NAME + 1) + ".yaml"]
)
def test_names_that_sanitize_to_nothing_are_refused(tmp_path, monkeypatch, file_name):
    work = tmp_path / "work"
    work.mkdir()
    shutil.copy(BALANCED, work / file_name)
    monkeypatch.chdir(work)
    before = listing(tmp_path)
    for cmd in (("equilibrium", "--samples", "11"), ("report", "--format", "html")):
        res = invoke(*cmd, "--params", f"./{file_name}", "--results", "results")
        assert res.exit_code == 2, res.stderr
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error: ") and file_name[:40] in lines[0], res.stderr
        assert listing(tmp_path) == before  # nothing written, inside or outside the results folder


@pytest.mark.parametrize(
    "file_name, name",
    [
        ("my set.yaml", "my_set"),
        ("<img src=x onerror=alert(1)>.yaml", "_img_src_x_onerror_alert_1__"),
        (".hidden.yml", "hidden"),
        ("v1.2.yaml", "v1.2"),
        ("a..b.yaml", "a..b"),
        ("ünï.yaml", "_n_"),
    ],
)
def test_odd_names_are_sanitized(tmp_path, file_name, name):
    shutil.copy(BALANCED, tmp_path / file_name)
    assert params_name_for(tmp_path / file_name) == name
    p = load_params(str(tmp_path / file_name))
    assert p.name == name
    folder = Store(tmp_path / "results", p.name).folder
    assert folder.parent == tmp_path / "results" and folder.name == name


def test_the_results_path_stays_inside_the_results_folder(tmp_path, monkeypatch):
    """The file of the issue, `...yaml`, used to give RESULTS/../stage.json; a sanitized name stays inside."""
    monkeypatch.chdir(tmp_path)
    shutil.copy(BALANCED, tmp_path / "x...yaml")
    res = invoke("status", "--params", "./x...yaml", "--results", "results", "--json")
    assert res.exit_code == 0, res.stderr
    assert '"params": "x"' in res.stdout and "results/x/equilibrium/" in res.stdout


@pytest.mark.parametrize("bad", ["..", ".", "", "a/b", "../x", "a\\b"])
def test_the_store_refuses_a_name_that_is_not_one_folder(tmp_path, bad):
    with pytest.raises(ConfigError, match="cannot name a folder"):
        Store(tmp_path, bad)


def test_a_file_named_like_a_shipped_set_keeps_its_own_folders(tmp_path, monkeypatch):
    """./ucb.yaml is not the shipped ucb: its folder name carries the file's identity (and says so)."""
    monkeypatch.chdir(tmp_path)
    shutil.copy(BALANCED, tmp_path / "ucb.yaml")
    p = load_params("./ucb.yaml")
    assert p.name.startswith("ucb-") and len(p.name) == len("ucb-") + 8
    assert load_params(str(tmp_path / "ucb.yaml")).name == p.name  # the same file: the same folder
    assert load_params("ucb").name == "ucb"
    res = invoke("status", "--params", "./ucb.yaml", "--results", "results")
    assert res.exit_code == 0 and "is not the shipped set 'ucb'" in res.stderr and p.name in res.stderr
