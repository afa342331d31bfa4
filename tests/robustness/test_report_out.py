"""`report --out PATH` never deletes what it did not write, and a bad --out / --results is one sentence.

The report replaces its output folder; it may do so only for a folder it wrote itself (it holds the mark
file `.acrobotctl-report`) or an empty one. Everything else is refused with exit 2, one `error:` line on
stderr, before any stage runs, and nothing is touched (compared byte for byte before and after).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acrobotctl.report import build as B

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
from report_support import shared_results  # noqa: E402


def invoke(*args):
    from acrobotctl.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)


def snapshot(root: Path) -> dict:
    """Every path under root with its bytes' hash (folders as None): what 'nothing touched' compares."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for d in dirnames:
            out[os.path.relpath(os.path.join(dirpath, d), root)] = None
        for f in filenames:
            p = os.path.join(dirpath, f)
            out[os.path.relpath(p, root)] = (
                hashlib.sha256(Path(p).read_bytes()).hexdigest() if not os.path.islink(p) else os.readlink(p)
            )
    return out


def refused(res, *words):
    assert res.exit_code == 2, (res.exit_code, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert "Traceback" not in res.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A scratch tree as the current folder; its snapshot must not change in a refused run."""
    root = tmp_path / "work"
    (root / "mydata" / "sub").mkdir(parents=True)
    (root / "mydata" / "thesis.tex").write_text("precious\n")
    (root / "mydata" / "sub" / "fig.png").write_bytes(b"\x89PNG")
    (root / "notes.txt").write_text("notes\n")
    (root / "results" / "balanced").mkdir(parents=True)
    (root / "results" / "balanced" / "equilibrium.json").write_text("{}\n")
    monkeypatch.chdir(root)
    return root


def run_refused(work, *args, words=()):
    before = snapshot(work)
    res = invoke("report", "--format", "html", *args)
    line = refused(res, *words)
    assert snapshot(work) == before, "a refused report changed the file system"
    return line


def test_non_empty_folder_without_the_mark_is_refused(work):
    run_refused(work, "--out", "mydata", "--results", "results", words=("mydata", "not empty", ".acrobotctl-report"))
    assert (work / "mydata" / "thesis.tex").read_text() == "precious\n"


def test_a_file_is_refused(work):
    run_refused(work, "--out", "notes.txt", words=("notes.txt", "is a file"))


def test_a_folder_containing_the_results_is_refused(work):
    (work / "X" / "results" / "balanced").mkdir(parents=True)
    (work / "X" / "results" / "balanced" / "synthesize.json").write_text("{}\n")
    run_refused(work, "--out", "X", "--results", "X/results", words=("contains the results folder",))
    run_refused(work, "--out", str(work), "--results", "X/results")  # the current folder, absolute
    run_refused(work, "--out", "X/results/rep", "--results", "X/results", words=("inside the results folder",))


@pytest.mark.parametrize("out", [".", "..", "./", "mydata/..", "/"])
def test_current_folder_its_parents_and_the_root_are_refused(work, out):
    run_refused(work, "--out", out, "--results", "results")


def test_the_home_folder_is_refused(work, monkeypatch):
    monkeypatch.setenv("HOME", str(work / "mydata"))
    run_refused(work, "--out", str(work / "mydata"), words=("home folder",))


def test_an_empty_folder_mark_of_another_kind_and_links(work):
    (work / "empty").mkdir()
    B.check_out(work / "empty", work / "results")  # empty: allowed
    B.check_out(work / "new" / "deeper", work / "results")  # does not exist yet: allowed
    fake = work / "fake"
    fake.mkdir()
    (fake / ".acrobotctl-report").write_text("not our mark\n")
    run_refused(work, "--out", "fake", words=("not empty",))
    (fake / ".acrobotctl-report").write_text(B.MARK_TEXT)
    B.check_out(fake, work / "results")  # our mark: allowed
    os.symlink(work / "mydata", work / "link")
    run_refused(work, "--out", "link", words=("symbolic link",))


def test_proc_a_file_as_parent_and_unwritable_parents(work):
    run_refused(work, "--out", "/proc/acrobotctl-test/rep", words=("/proc/acrobotctl-test/rep",))
    assert not os.path.exists("/proc/acrobotctl-test")
    run_refused(work, "--out", "notes.txt/rep", words=("not a folder",))


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root may write anywhere")
def test_an_unwritable_parent_is_refused(work):
    locked = work / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        run_refused(work, "--out", "locked/new/rep", words=("permission denied",))
    finally:
        os.chmod(locked, 0o700)


def test_a_folder_that_cannot_be_created_leaves_nothing_behind(pytestconfig, tmp_path, monkeypatch):
    """When making the folder fails after the checks (here mkdtemp, as on a read-only or full file system),
    the command says so in one sentence (exit 2) and removes the parent folders it made for it."""
    results = shared_results(pytestconfig)

    def fail(*a, **k):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(B.tempfile, "mkdtemp", fail)
    res = invoke(
        "report",
        "--params",
        "ucb",
        "--results",
        str(results),
        "--out",
        str(tmp_path / "new" / "deeper" / "rep"),
        "--format",
        "html",
        "--quiet",
    )
    refused(res, "cannot create the report folder", "Read-only file system")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_empty_results_or_out_are_refused(work):
    for args in (("--results", ""), ("--results", " "), ("--out", ""), ("--out", "rep", "--results", "")):
        line = run_refused(work, *args, words=("must not be empty",))
        assert "--results" in line or "--out" in line
    assert not (work / "balanced").exists() and not (work / "reports").exists()
    res = invoke("status", "--results", "")
    refused(res, "--results", "must not be empty")


def test_a_report_is_marked_and_replaced_again(pytestconfig, tmp_path):
    """The report writes the mark into its folder; a folder with the mark (and extra files) is replaced."""
    results = shared_results(pytestconfig)
    out = tmp_path / "rep"
    out.mkdir()  # an empty folder is allowed
    args = ("report", "--params", "ucb", "--results", str(results), "--out", str(out), "--format", "html", "--quiet")
    res = invoke(*args)
    assert res.exit_code == 0, res.stderr
    assert (out / B.MARK_FILE).read_text() == B.MARK_TEXT
    (out / "figures" / "fig01_acrobot.svg").unlink()  # no longer up to date: rebuilt and replaced
    (out / "stray.txt").write_text("inside a report folder\n")
    res = invoke(*args)
    assert res.exit_code == 0, res.stderr
    assert (out / "figures" / "fig01_acrobot.svg").is_file() and not (out / "stray.txt").exists()
    assert (out / B.MARK_FILE).read_text() == B.MARK_TEXT
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no temporary folders left beside it


def test_the_committed_reports_carry_the_mark():
    """reports/balanced and reports/ucb are replaced when regenerated: they must hold the mark."""
    reports = Path(__file__).resolve().parents[2] / "reports"
    for name in ("balanced", "ucb"):
        assert B.has_mark(reports / name), f"reports/{name}/{B.MARK_FILE} is missing"
        assert (reports / name / B.MARK_FILE).read_text() == B.MARK_TEXT


def test_a_results_folder_that_cannot_be_written_is_exit_4_and_no_report(tmp_path):
    """A results-store problem stops the report (exit 4, one sentence) instead of writing a report made of
    failure boxes; nothing is left in the output folder's place."""
    res = invoke(
        "report",
        "--params",
        "balanced",
        "--results",
        "/proc/acrobotctl-test-results",
        "--out",
        str(tmp_path / "rep"),
        "--format",
        "html",
        "--quiet",
    )
    assert res.exit_code == 4, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: cannot write /proc/acrobotctl-test-results/"), res.stderr
    assert list(tmp_path.iterdir()) == []
