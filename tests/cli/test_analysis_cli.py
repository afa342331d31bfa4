"""The analysis commands and `status` through the real CLI (typer's CliRunner, and a subprocess for imports)."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

SUBCOMMANDS = ["equilibrium", "controllability", "exact-check", "output", "synthesize", "simulate", "roa", "report"]


def test_help_lists_every_subcommand(cli):
    res = cli("--help", results=False)
    assert res.exit_code == 0
    for name in SUBCOMMANDS + ["status"]:
        assert name in res.stdout, name


@pytest.mark.parametrize("name", SUBCOMMANDS + ["status"])
def test_help_of_each_command(cli, name):
    res = cli(name, "--help", results=False)
    assert res.exit_code == 0 and "Usage" in res.stdout


def test_help_does_not_import_sympy_or_matplotlib():
    code = (
        "import sys\n"
        "sys.argv = ['acrobotctl', '--help']\n"
        "from acrobotctl.cli import main\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"
        "heavy = sorted(m for m in ('sympy', 'matplotlib', 'scipy', 'mpmath') if m in sys.modules)\n"
        "sys.stderr.write('HEAVY=' + ','.join(heavy) + '\\n')\n"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "equilibrium" in res.stdout
    line = [ln for ln in res.stderr.splitlines() if ln.startswith("HEAVY=")]
    assert line == ["HEAVY="], res.stderr


def test_help_importtime_has_no_sympy():
    res = subprocess.run(
        [sys.executable, "-X", "importtime", "-m", "acrobotctl", "--help"], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 0
    imported = {ln.split("|")[-1].strip() for ln in res.stderr.splitlines() if ln.startswith("import time:")}
    assert "acrobotctl.cli" in imported
    assert not {m for m in imported if m.split(".")[0] in ("sympy", "matplotlib")}


def _state(status_json, stage):
    return next(r["state"] for r in status_json["stages"] if r["stage"] == stage)


def test_status_missing_fresh_stale(cli, tmp_path):
    st = cli.json("status", "--params", "balanced")
    assert st["params"] == "balanced"
    assert {r["state"] for r in st["stages"]} == {"missing"}
    assert {r["stage"] for r in st["stages"]} >= {"equilibrium", "controllability", "exact-check", "output"}

    res = cli("equilibrium", "--params", "balanced")
    assert res.exit_code == 0, res.stderr
    assert "computing" in res.stderr
    st = cli.json("status", "--params", "balanced")
    assert _state(st, "equilibrium") == "fresh"
    assert _state(st, "controllability") == "missing"

    text = cli("status", "--params", "balanced")
    assert text.exit_code == 0
    assert any(line.split()[:2] == ["equilibrium", "fresh"] for line in text.stdout.splitlines())

    # The same parameter-set name with a different mass: the stored artifact is stale for it.
    mine = tmp_path / "cfg" / "mine.yaml"
    mine.parent.mkdir()
    mine.write_text("l1: 0.5\nl2: 1.0\nm1: 8.0\nm2: 8.0\ng: 10.0\n")
    assert cli("equilibrium", "--params", str(mine), "-q").exit_code == 0
    assert _state(cli.json("status", "--params", str(mine)), "equilibrium") == "fresh"
    mine.write_text("l1: 0.5\nl2: 1.0\nm1: 9.0\nm2: 8.0\ng: 10.0\n")
    st = cli.json("status", "--params", str(mine))
    assert _state(st, "equilibrium") == "stale"
    # A file named like a shipped set keeps its own folder: nothing of the shipped set's is stale for it.
    named = tmp_path / "cfg2" / "balanced.yaml"
    named.parent.mkdir()
    named.write_text("l1: 0.5\nl2: 1.0\nm1: 9.0\nm2: 8.0\ng: 10.0\n")
    assert _state(cli.json("status", "--params", str(named)), "equilibrium") == "missing"


def test_stage_json_reuse_and_force(cli):
    first = cli("equilibrium", "--params", "ucb", "--json")
    assert first.exit_code == 0, first.stderr
    art = json.loads(first.stdout)
    assert art["meta"]["stage"] == "equilibrium" and art["meta"]["params_name"] == "ucb"
    assert {"inverted", "hanging", "theta1_range", "beta", "beta_slope", "beta_fit", "claims"} <= set(art)
    second = cli("equilibrium", "--params", "ucb", "--json")
    assert "reused" in second.stderr and json.loads(second.stdout) == art
    third = cli("equilibrium", "--params", "ucb", "--json", "--force")
    assert "computing" in third.stderr
    assert json.loads(third.stdout)["meta"]["key"] == art["meta"]["key"]
    quiet = cli("equilibrium", "--params", "ucb", "-q")
    assert quiet.stderr == "" and "equilibrium set (ucb)" in quiet.stdout


def test_controllability_command_prints_the_memo_matrices(cli):
    res = cli("controllability", "--params", "balanced")
    assert res.exit_code == 0, res.stderr
    out = res.stdout
    assert "A =" in out and "theta1/tau" in out
    art = cli.json("controllability", "--params", "balanced")
    assert art["A"][2] == [20.0, -20.0, 0.0, 0.0] and art["A"][3] == [-20.0, 40.0, 0.0, 0.0]
    assert art["b"] == [0.0, 0.0, -0.75, 1.25]
    assert art["transfer_function"]["den"] == [1.0, 0.0, -60.0, 0.0, 400.0]


def test_exact_check_command(cli):
    art = cli.json("exact-check", "--params", "balanced")
    assert art["linearizable"] is False
    assert [0.1, 0.2, 0.3, 0.4] in [p["x"] for p in art["points"]]


def test_damaged_artifact_through_cli(cli, results):
    assert cli("equilibrium", "--params", "balanced", "-q").exit_code == 0
    (path,) = (results / "balanced" / "equilibrium").glob("*.json")
    path.write_text(path.read_text()[:100])
    st = cli.json("status", "--params", "balanced")
    assert _state(st, "equilibrium") == "damaged"
    res = cli("equilibrium", "--params", "balanced")
    assert res.exit_code == 0 and "warning:" in res.stderr
    json.loads(path.read_text())


def test_fit_range_option(cli, results):
    art = cli.json("equilibrium", "--params", "ucb", "--samples", "11", "--fit-range", "1.5")
    assert art["beta_fit"]["range"] == [-1.5, 1.5] and art["meta"]["options"]["fit_range"] == 1.5
    bad = cli("equilibrium", "--params", "ucb", "--fit-range", "5")
    assert bad.exit_code == 2 and "fit_range" in bad.stderr and "Traceback" not in bad.output
