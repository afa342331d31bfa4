"""`acrobotctl report` through the real CLI: progress and tally on stderr, the formats as a report option,
bad options (exit 2, one line, nothing written), and the exit code when a stage fails or a figure cannot
be drawn."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
from report_support import shared_results  # noqa: E402


def invoke(*args):
    from acrobotctl.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)


def test_help_lists_the_options():
    res = invoke("report", "--help")
    assert res.exit_code == 0
    for opt in ("--params", "--out", "--format", "--results", "--force", "--quiet"):
        assert opt in res.stdout


def test_report_progress_tally_and_quiet(pytestconfig, tmp_path):
    results = shared_results(pytestconfig)
    out = tmp_path / "rep"
    res = invoke("report", "--params", "ucb", "--results", str(results), "--out", str(out), "--format", "html")
    assert res.exit_code == 0, res.stderr
    err = res.stderr
    assert "ucb/equilibrium:" in err and "balanced/controllability:" in err  # per stage, both sets
    assert "stages computed" in err and "reused from cache" in err  # the closing tally
    assert f"wrote {out}/" in err
    assert (out / "report.html").is_file() and not (out / "report.pdf").exists()
    again = invoke("report", "--params", "ucb", "--results", str(results), "--out", str(out), "--format", "html")
    assert again.exit_code == 0
    assert "12 reused from cache" in again.stderr and f"wrote {out}/" in again.stderr  # drawn again from the cache
    quiet = invoke(
        "report", "--params", "ucb", "--results", str(results), "--out", str(out), "--format", "html", "--quiet"
    )
    assert quiet.exit_code == 0 and quiet.stderr == ""  # --quiet: nothing on stderr
    assert quiet.stdout.splitlines() == [str(out / "report.html")]  # data on stdout: the document written


def test_the_formats_are_a_report_option(pytestconfig, tmp_path):
    """--set report.formats=... is the same option as --format (the report's row of the registry)."""
    out = tmp_path / "rep"
    res = invoke(
        "report",
        "--params",
        "ucb",
        "--results",
        str(shared_results(pytestconfig)),
        "--out",
        str(out),
        "--set",
        "report.formats=[html]",
        "--quiet",
    )
    assert res.exit_code == 0, res.stderr
    assert (out / "report.html").is_file() and not (out / "report.pdf").exists()


def test_a_drawing_bug_is_one_line_and_exit_3(monkeypatch, pytestconfig, tmp_path):
    from acrobotctl.report import figures as F

    def broken(*a, **k):
        raise ValueError("x and y must have same first dimension (test)")

    monkeypatch.setattr(F, "fig_beta", broken)
    out = tmp_path / "rep"
    res = invoke(
        "report",
        "--params",
        "ucb",
        "--results",
        str(shared_results(pytestconfig)),
        "--out",
        str(out),
        "--format",
        "html",
        "--quiet",
    )
    assert res.exit_code == 3
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: report: figure fig15_beta "), res.stderr
    assert "ValueError: x and y must have same first dimension (test)" in lines[0]
    assert "Traceback" not in res.stderr and not out.exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--format", "docx"], "--format: option 'formats' = 'docx' is not a format"),
        (["--params", "nosuchset"], "unknown parameter set 'nosuchset'"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, args, message):
    out = tmp_path / "rep"
    res = invoke("report", "--results", str(tmp_path / "results"), "--out", str(out), *args)
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert lines[-1].startswith("error: ") and message in lines[-1]
    assert "Traceback" not in res.stderr
    assert not out.exists()


def test_a_failed_stage_still_writes_the_report_and_exits_3(monkeypatch, pytestconfig, tmp_path):
    from acrobotctl.errors import StageError
    from acrobotctl.pipeline import Runner

    real_run = Runner.run

    def run(self, name, options=None, **kw):
        if name == "output":
            raise StageError("output: W singular at every sample (test)")
        return real_run(self, name, options, **kw)

    monkeypatch.setattr(Runner, "run", run)
    out = tmp_path / "rep"
    res = invoke(
        "report",
        "--params",
        "ucb",
        "--results",
        str(shared_results(pytestconfig)),
        "--out",
        str(out),
        "--format",
        "html",
    )
    assert res.exit_code == 3
    assert "error: ucb/output: output: W singular at every sample (test)" in res.stderr
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "W singular at every sample (test)" in html
    assert (out / "tables" / "table01_parameters.csv").is_file()
