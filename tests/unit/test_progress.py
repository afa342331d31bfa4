"""The report's progress display, driven by a fake terminal and a fake clock (no timing, no threads)."""

from __future__ import annotations

import io

from acrobotctl.progress import Progress, duration


class FakeTTY(io.StringIO):
    def isatty(self) -> bool:
        return True


class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def _progress(stream=None, **kw):
    clock = Clock()
    return Progress(stream if stream is not None else FakeTTY(), clock=clock, ticker=False, **kw), clock


def test_off_when_the_stream_is_not_a_terminal():
    stream = io.StringIO()
    p, _ = _progress(stream)
    p.plan(3)
    p.stage("balanced/equilibrium")
    p.roa(0.5, "grid linear")
    p.close()
    assert stream.getvalue() == ""


def test_stage_by_stage_on_one_line_ended_at_the_end():
    p, clock = _progress()
    p.plan(9)
    p.stage("balanced/equilibrium")
    clock.now += 3
    p.stage("balanced/controllability")
    p.close()
    out = p.stream.getvalue()
    assert "\n" not in out[:-1] and out.endswith("\n")  # redrawn in place, one line ended once
    assert "stage 1/9 balanced/equilibrium" in out and "stage 2/9 balanced/controllability" in out


def test_roa_shows_runs_done_of_total_and_an_estimate_of_the_time_left():
    p, clock = _progress()
    p.plan(9)
    p.stage("balanced/roa")
    p.runs(4000)
    p.roa(0.0, "compiling")
    clock.now += 10
    p.roa(0.25, "grid linear")
    line = p.line()
    assert "1000/4000 runs" in line and "25%" in line
    assert "ETA 30 s" in line  # a quarter in 10 s: three quarters in 30 s


def test_the_line_keeps_moving_while_a_batch_runs():
    p, clock = _progress()
    p.stage("balanced/roa")
    p.runs(4000)
    p.roa(0.0, "compiling")
    clock.now += 10
    p.roa(0.25, "grid linear")
    before = p.stream.getvalue()
    clock.now += 12  # no report from the stage: the ticker redraws
    p.tick()
    after = p.stream.getvalue()[len(before) :]
    assert after.startswith("\r") and "ETA 18 s" in after and "22 s" in after


def test_messages_get_their_own_line_and_the_bar_is_drawn_again_below():
    p, clock = _progress()
    p.stage("balanced/roa")
    p.message("roa: grid for linear: about 3 min")
    out = p.stream.getvalue()
    assert "roa: grid for linear: about 3 min\n" in out
    assert out.rstrip("\x1b[K").endswith(p.line())


def test_finished_roa_says_done():
    p, clock = _progress()
    p.stage("ucb/roa")
    p.roa(0.0, "rays")
    clock.now += 5
    p.roa(1.0, "grid schedule")
    assert "done" in p.line() and "100%" in p.line()


def test_duration_words():
    assert duration(4.4) == "4 s"
    assert duration(185) == "3 min 05 s"
    assert duration(3720) == "1 h 02 min"


def _fake_build(seen):
    """A stand-in for build_report that drives the progress display as a run does."""
    from types import SimpleNamespace

    from acrobotctl.stages import roa as roa_stage

    def build(*, out, results, force, log, config, progress):
        seen["progress"] = progress
        if progress is not None:
            progress.plan(2)
            progress.stage("balanced/equilibrium")
        log("  balanced/equilibrium: reused")
        if progress is not None:
            progress.stage("balanced/roa")
        runs, bar = roa_stage.RUNS.get(), roa_stage.PROGRESS.get()
        if runs is not None:
            runs(100)
        if bar is not None:
            bar(0.0, "compiling")
            bar(0.5, "grid linear")
        return SimpleNamespace(
            out=out, outcomes=[], failed=[], unavailable_items=lambda: [], figures=[], tables=[], any_failure=False
        )

    return build


def _run_report(monkeypatch, tmp_path, stream, *extra):
    import sys

    import pytest

    from acrobotctl.cli import app
    from acrobotctl.report import build

    seen: dict = {}
    monkeypatch.setattr(build, "build_report", _fake_build(seen))
    monkeypatch.setattr(sys, "stderr", stream)
    with pytest.raises(SystemExit) as exc:
        app(
            [
                "report",
                "--params",
                "balanced",
                "--out",
                str(tmp_path / "rep"),
                "--results",
                str(tmp_path / "res"),
                *extra,
            ]
        )
    assert exc.value.code == 0
    return seen, stream.getvalue()


def test_report_shows_one_progress_line_on_a_terminal(monkeypatch, tmp_path):
    seen, err = _run_report(monkeypatch, tmp_path, FakeTTY())
    assert seen["progress"] is not None
    assert "\r" in err and "stage 2/2 balanced/roa" in err and "50/100 runs" in err and "ETA" in err
    # the cache message is a line of its own, the progress line is ended before the summary lines
    assert "  balanced/equilibrium: reused\n" in err
    assert "\nwrote " in err


def test_report_progress_is_off_with_quiet_and_off_a_terminal(monkeypatch, tmp_path):
    seen, err = _run_report(monkeypatch, tmp_path, FakeTTY(), "--quiet")
    assert seen["progress"] is None and err == ""
    seen, err = _run_report(monkeypatch, tmp_path, io.StringIO())
    assert seen["progress"] is None and "\r" not in err and "stage 1/" not in err
    assert "balanced/equilibrium: reused" in err  # the messages are still there, as plain lines
