"""The sweep command: help, a refused study (exit 2, every problem), a run in process writing the table and
the report, an output folder that is not ours refused."""

from __future__ import annotations

import csv
import io
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
import sweep_support  # noqa: E402

seeded_store, seeded, small_study = sweep_support.seeded_store, sweep_support.seeded, sweep_support.small_study


def invoke(*args):
    from acrobotctl.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)


def test_help():
    res = invoke("sweep", "--help")
    assert res.exit_code == 0
    for flag in ("--scheduler", "--workers", "--out", "--format", "--results", "--quiet"):
        assert flag in res.stdout


def test_a_bad_study_exits_2_with_every_problem(tmp_path):
    study = tmp_path / "bad.yaml"
    study.write_text(
        "params: nosuchset\naxes: {roa.grid: [1]}\nstages: [roa]\nmetrics: {a: roa.grid.n, b: x.y}\n", encoding="utf-8"
    )
    res = invoke("sweep", str(study), "--results", str(tmp_path / "r"), "--scheduler", "none")
    assert res.exit_code == 2
    lines = [line for line in res.stderr.splitlines() if line.startswith("error: ")]
    assert len(lines) >= 2, res.stderr
    assert any("axes.roa.grid[0] = 1 must be an integer in [2, 1001]" in line for line in lines), res.stderr
    assert any("no run named 'x'" in line for line in lines), res.stderr
    assert not (tmp_path / "r").exists(), "nothing runs for a refused study"


def test_a_run_in_process_writes_the_table_and_the_report(small_study, seeded, tmp_path):
    out = tmp_path / "out"
    res = invoke(
        "sweep",
        str(small_study),
        "--results",
        str(seeded),
        "--scheduler",
        "none",
        "--out",
        str(out),
        "--format",
        "html",
    )
    assert res.exit_code == 0, res.stderr
    printed = res.stdout.split()
    assert str(out / "table.csv") in printed and str(out / "report.html") in printed
    rows = list(csv.DictReader(io.StringIO((out / "table.csv").read_text())))
    assert len(rows) == 8 and set(rows[0]) == {
        "point",
        "roa.grid",
        "simulate.omega",
        "controller",
        "roa_area_grid",
        "rms",
        "max_error",
    }
    html = (out / "report.html").read_text()
    assert html.count("<img ") == 3 * 2, "each metric against each axis"
    assert "stage runs computed" in res.stderr and "\r" not in res.stderr, "no progress line when not a terminal"
    quiet = invoke(
        "sweep",
        str(small_study),
        "--results",
        str(seeded),
        "--scheduler",
        "none",
        "--out",
        str(out),
        "--format",
        "",
        "-q",
    )
    assert quiet.exit_code == 0 and quiet.stderr == ""
    from acrobotctl.sweep import pyarrow_available

    assert quiet.stdout.split() == [str(out / "table.csv")] + [str(out / "table.parquet")] * pyarrow_available()


@pytest.mark.slow
def test_the_pdf_is_written_and_stable(small_study, seeded, tmp_path):
    pdfs = []
    for name in ("a", "b"):
        out = tmp_path / name
        res = invoke("sweep", str(small_study), "--results", str(seeded), "--scheduler", "none", "--out", str(out))
        assert res.exit_code == 0, res.stderr
        pdfs.append((out / "report.pdf").read_bytes())
    assert pdfs[0].startswith(b"%PDF") and pdfs[0] == pdfs[1]
    assert not [p for p in (tmp_path / "a").iterdir() if p.name.endswith(".tmp")]


def test_an_output_folder_with_a_users_files_is_refused(small_study, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.html").write_text("my own report")
    res = invoke("sweep", str(small_study), "--results", str(tmp_path / "r"), "--scheduler", "none", "--out", str(out))
    assert res.exit_code == 2 and "not written by acrobotctl sweep" in res.stderr
    assert (out / "report.html").read_text() == "my own report"
    assert not (tmp_path / "r").exists()
