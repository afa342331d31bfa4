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
