"""`acrobotctl roa` through the real CLI: bad inputs (exit 2, one line, nothing written), a small run
with --json, cache reuse independent of --workers, Ctrl-C (exit 130, no partial artifact), and the
progress bar (only on a terminal)."""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
import roa_support as sup  # noqa: E402


@pytest.mark.parametrize(
    "args, message",
    [
        (["--grid", "0"], "--grid"),
        (["--grid", "100000"], "--grid"),
        (["--grid", "ten"], "--grid"),
        (["--window", "-3.5,3,-3,3"], "outside [-3, 3]"),
        (["--window", "0,1"], "4 comma-separated numbers"),
        (["--window", "1,-1,-1,1"], "theta1min"),
        (["--controller", "pid"], "unknown controller 'pid'"),
        (["--method", "spiral"], "--method"),
        (["--workers", "0"], "--workers"),
        (["--workers", "two"], "--workers"),
        (["--rtol", "tight"], "--rtol"),
        (["--rtol", "1"], "--rtol"),
        (["--params", "nosuchset"], "unknown parameter set"),
    ],
)
def test_bad_inputs_exit_2_with_one_line(cli, results, args, message):
    res = cli("roa", *args)
    assert res.exit_code == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], res.stderr
    assert "Traceback" not in res.stderr
    assert not (results / "balanced" / "roa").exists()


@pytest.fixture
def seeded_results(request, results):
    """A results folder that already holds a fresh synthesize artifact (so the test does not redo it)."""
    sup.balanced_synth(sup.results_dir_for(request))
    shutil.copytree(sup.synth_results_folder() / "balanced" / "synthesize", results / "balanced" / "synthesize")
    return results


def test_small_run_json_and_reuse(cli, seeded_results):
    res = cli("roa", "--method", "both", "--grid", "11", "--controller", "linear,nonlinear", "--json")
    assert res.exit_code == 0, res.stderr
    art = json.loads(res.stdout)
    assert art["controllers"] == ["linear", "nonlinear"]
    assert len(art["rays"]["radius"]["linear"]) == 16
    assert len(art["grid"]["status"]["nonlinear"]) == 11
    assert "synthesize: reused" in res.stderr and "\r" not in res.stderr  # not a terminal: no bar
    # --workers does not enter the key: the same artifact is reused
    again = cli("roa", "--method", "both", "--grid", "11", "--controller", "linear,nonlinear", "--workers", "1")
    assert again.exit_code == 0 and "roa-linear+nonlinear: reused" in again.stderr
    assert "area" in again.stdout and "roa.small_decrease" in again.stdout
    # --quiet: nothing on stderr
    quiet = cli("roa", "--method", "both", "--grid", "11", "--controller", "linear,nonlinear", "--quiet")
    assert quiet.exit_code == 0 and quiet.stderr == ""


def test_ctrl_c_stops_cleanly(cli, seeded_results, monkeypatch):
    from acrobotctl.stages import roa

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(roa, "grid_map", interrupted)
    res = cli("roa", "--method", "grid", "--grid", "5", "--controller", "linear")
    assert res.exit_code == 130
    assert "interrupted" in res.stderr and "no partial artifact" in res.stderr
    assert not list((seeded_results / "balanced").rglob("roa*/*.json"))
    assert not [p for p in (seeded_results / "balanced").rglob(".roa*")]


def test_progress_line_text():
    from acrobotctl.progress import Progress

    now = [0.0]
    buf = io.StringIO()
    bar = Progress(buf, enabled=True, clock=lambda: now[0], ticker=False)
    bar.plan(1)
    bar.stage("roa")
    bar.runs(200)
    bar(0.0, "rays")
    now[0] = 10.0
    bar(0.5, "grid linear")  # half the runs in 10 s: 10 s left
    line = bar.line()
    assert "[" + "#" * 12 + "-" * 12 + "]" in line and "100/200 runs" in line and "ETA 10 s" in line
    now[0] = 20.0
    bar(1.0, "done")
    bar.close()
    assert buf.getvalue().endswith("\n") and "done" in buf.getvalue().splitlines()[-1]


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
def test_progress_bar_on_a_terminal(seeded_results):
    master, slave = os.openpty()
    try:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "acrobotctl",
                "roa",
                "--method",
                "rays",
                "--controller",
                "linear",
                "--results",
                str(seeded_results),
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=slave,
            timeout=300,
        )
        os.close(slave)
        slave = None
        chunks = []
        while True:
            try:
                data = os.read(master, 65536)
            except OSError:
                break
            if not data:
                break
            chunks.append(data)
    finally:
        if slave is not None:
            os.close(slave)
        os.close(master)
    err = b"".join(chunks).decode(errors="replace")
    assert proc.returncode == 0, err
    assert "\rstage 1/1 roa [" in err and "100%" in err and "ETA" in err
