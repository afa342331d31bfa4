"""Killed runs leave nothing that the next run keeps: temporaries carry their process's pid, and a run
removes those of dead processes (never a live one's, never a name that is not ours). SIGTERM stops a
command cleanly, like Ctrl-C, with exit 143."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acrobotctl import leftovers
from acrobotctl.pipeline import Store

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
from report_support import shared_results  # noqa: E402


def invoke(*args):
    from acrobotctl.cli import app

    return CliRunner().invoke(app, list(args), catch_exceptions=False)


@pytest.fixture(scope="module")
def pids():
    """(dead pid, live pid): a process that has exited, and one that sleeps until the module is done."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    live = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    assert not leftovers.pid_alive(dead.pid) and leftovers.pid_alive(live.pid)
    yield dead.pid, live.pid
    live.kill()
    live.wait()


def test_pid_alive_is_conservative():
    assert leftovers.pid_alive(os.getpid())
    assert leftovers.pid_alive(0) and leftovers.pid_alive(-1)  # never signal a process group
    assert leftovers.pid_alive(1)  # init: someone else's, still alive


def test_artifact_temporaries_of_dead_processes_are_removed(tmp_path, pids):
    dead, live = pids
    folder = tmp_path / "results" / "balanced"
    folder.mkdir(parents=True)
    planted = {
        f".equilibrium.{dead}.ab12cd_x.tmp": False,  # a SIGKILLed write: 0 bytes, removed
        f".simulate-tracking.{dead}.zz99zz99.tmp": False,
        f".report-stamp.{dead}.abcdefgh.tmp": False,
        f".equilibrium.{live}.ab12cd_x.tmp": True,  # a live process is still writing it: kept
        ".equilibrium.ab12cd_x.tmp": True,  # no pid (not our pattern): kept
        f"equilibrium.{dead}.ab12cd_x.tmp": True,  # not hidden: not ours
        f".equilibrium.{dead}.ab12cd_x.tmp.bak": True,
        "notes.txt": True,
    }
    for name in planted:
        (folder / name).write_bytes(b"")
    (folder / f".dir.{dead}.abcdefgh.tmp").mkdir()  # a folder of that name is not ours either: kept
    Store(tmp_path / "results", "balanced").write("output", "a" * 64, {"meta": {}, "x": 1})
    for name, kept in planted.items():
        assert (folder / name).exists() == kept, name
    assert (folder / f".dir.{dead}.abcdefgh.tmp").is_dir()
    assert json.loads((folder / "output" / f"{'a' * 16}.json").read_text()) == {"meta": {}, "x": 1}
    assert not list(folder.rglob(f".output.{os.getpid()}.*"))  # our own temporary was renamed into place
    assert not list(folder.glob(f".index.{os.getpid()}.*"))


def test_report_temporaries_of_dead_processes_are_removed(pytestconfig, tmp_path, pids):
    dead, live = pids
    results = shared_results(pytestconfig)
    planted = {
        f".rep.tmp-{dead}-abcdefgh": False,  # a killed report's build folder
        f".rep.old-{dead}-abcdefgh": False,  # a killed swap's previous report
        f".rep.tmp-{live}-abcdefgh": True,  # a report being built right now
        ".rep.tmp-abcdefgh": True,  # no pid: not our pattern
        f".other.tmp-{dead}-abcdefgh": True,  # another report's
    }
    for name in planted:
        (tmp_path / name / "figures").mkdir(parents=True)
        (tmp_path / name / "figures" / "a.svg").write_text("<svg/>")
    res = invoke(
        "report", "--params", "ucb", "--results", str(results), "--out", str(tmp_path / "rep"), "--format", "html"
    )
    assert res.exit_code == 0, res.stderr
    for name, kept in planted.items():
        assert (tmp_path / name).exists() == kept, name
    assert f"removed {tmp_path / f'.rep.tmp-{dead}-abcdefgh'}" in res.stderr


def _tmp_folders(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp-" in p.name or ".old-" in p.name)


def test_sigterm_during_report_stops_cleanly_with_143(pytestconfig, tmp_path):
    results = shared_results(pytestconfig)
    warm = invoke(
        "report",
        "--params",
        "ucb",
        "--results",
        str(results),
        "--out",
        str(tmp_path / "warm"),
        "--format",
        "html",
        "--quiet",
    )  # every artifact cached: the run below goes straight to drawing
    assert warm.exit_code == 0, warm.stderr
    out = tmp_path / "rep"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "acrobotctl",
            "report",
            "--params",
            "ucb",
            "--results",
            str(results),
            "--out",
            str(out),
            "--format",
            "html",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 300
    while not _tmp_folders(tmp_path) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    assert _tmp_folders(tmp_path), "the report never started writing"
    time.sleep(0.3)  # inside the drawing of the figures
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "terminated (SIGTERM): stopped cleanly" in err and "Traceback" not in err
    assert _tmp_folders(tmp_path) == [] and not out.exists()  # nothing half-written left behind
    assert not list((results / "ucb").glob(".*.tmp")) and not list((results / "balanced").glob(".*.tmp"))


def test_sigterm_is_handled_like_sigint_in_process(monkeypatch, tmp_path):
    """The handler turns SIGTERM into Terminated (a KeyboardInterrupt), so every clean-up path runs."""
    from acrobotctl.cli import common
    from acrobotctl.errors import Terminated

    @common.handle_errors
    def command(results):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)

    before = signal.getsignal(signal.SIGTERM)
    import typer

    with pytest.raises(typer.Exit) as exc:
        command(results=tmp_path)
    assert exc.value.exit_code == 143
    assert signal.getsignal(signal.SIGTERM) is before  # restored
    assert issubclass(Terminated, KeyboardInterrupt)


def test_sigterm_during_an_import_waits_for_the_import(monkeypatch, tmp_path):
    """A SIGTERM that arrives while a module is being imported must not break the import (an exception
    inside a C extension's initialisation leaves it half-made): the import completes, then the command
    unwinds with 143."""
    import importlib

    import typer

    from acrobotctl.cli import common

    module = tmp_path / "slow_to_import.py"
    module.write_text(
        "import os, signal, time\n"
        "os.kill(os.getpid(), signal.SIGTERM)\n"
        "time.sleep(0.3)\n"  # the handler runs here, inside the import
        "DONE = True\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    finished = []

    @common.handle_errors
    def command(results):
        mod = importlib.import_module("slow_to_import")
        finished.append(mod.DONE)
        time.sleep(5)  # the re-sent signal lands here

    with pytest.raises(typer.Exit) as exc:
        command(results=tmp_path)
    assert exc.value.exit_code == 143
    assert finished == [True]  # the import was not interrupted


def test_a_wrapped_interruption_is_not_called_a_report_bug():
    from acrobotctl.errors import Terminated
    from acrobotctl.report.build import _bug

    try:
        try:
            raise Terminated()
        except KeyboardInterrupt as inner:
            raise ImportError("initialization failed") from inner
    except ImportError as wrapped:
        with pytest.raises(Terminated):
            _bug("a table", wrapped)
    assert "bug in the report" in str(_bug("a table", ValueError("x")))
