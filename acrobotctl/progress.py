"""One progress display for a long command (``report``): stage by stage, and the region of attraction's runs.

A single line on a terminal, redrawn in place (``\\r``): which stage of how many is running, for how
long, and during the region of attraction a bar with the trajectories done / total and an estimated time
left. Messages (cache notes, the region of attraction's time estimate) are written on lines of their own
above it. The line ends (``\\n``) when the run ends. Off (nothing written) when the stream is not a terminal.

A stage reports progress only between its batches of trajectories; a background ticker redraws the line
twice a second in between, so the elapsed time runs and the estimate counts down instead of freezing.
The clock and the ticker are injectable: the tests drive the display with a fake stream and clock.
"""

from __future__ import annotations

import threading
import time
from typing import Callable, TextIO

BAR_WIDTH = 24
TICK_SECONDS = 0.5
MIN_REDRAW_SECONDS = 0.1


def duration(seconds: float) -> str:
    """'42 s', '3 min 05 s', '1 h 02 min'.

    Parameters
    ----------
    seconds : float
        A duration [s]; negative counts as 0.

    Returns
    -------
    str
        The duration rounded to whole seconds (whole minutes from one hour on).
    """
    s = max(0, int(round(seconds)))
    if s < 60:
        return f"{s} s"
    if s < 3600:
        return f"{s // 60} min {s % 60:02d} s"
    return f"{s // 3600} h {(s % 3600) // 60:02d} min"


class Progress:
    """The display. ``stage(name)`` when a stage starts, ``roa(fraction, label)`` from the region of
    attraction (its PROGRESS callback), ``runs(total)`` for the number of trajectories it will run,
    ``message(text)`` for a line of its own, ``close()`` at the end. Does nothing when not ``enabled``."""

    def __init__(
        self,
        stream: TextIO,
        *,
        enabled: bool | None = None,
        clock: Callable[[], float] = time.monotonic,
        ticker: bool = True,
        width: int = 100,
    ):
        self.stream = stream
        self.enabled = bool(stream.isatty()) if enabled is None else enabled
        self.clock = clock
        self.width = width
        self.total_stages = 0
        self.n_stage = 0
        self.stage_name = ""
        self.stage_started = clock()
        self.fraction: float | None = None  # of the region of attraction, while it runs
        self.roa_label = ""
        self.roa_runs = 0
        self.roa_started = 0.0
        self.roa_updated = 0.0
        self.eta_at_update: float | None = None
        self.shown = False
        self.last_draw = -1e9
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        if self.enabled and ticker:
            self._thread = threading.Thread(target=self._tick_loop, name="acrobotctl-progress", daemon=True)
            self._thread.start()

    # ------------------------------------------------------------------ events

    def plan(self, total_stages: int) -> None:
        """Set the number of stages the run will report.

        Parameters
        ----------
        total_stages : int
            The number of `stage` calls to come (shown as ``k/total``).
        """
        self.total_stages = total_stages

    def stage(self, name: str) -> None:
        """A stage starts: count it, restart its clock and drop the region of attraction's bar.

        Parameters
        ----------
        name : str
            The stage as shown, e.g. ``"balanced/roa"``.
        """
        with self._lock:
            self.n_stage += 1
            self.stage_name = name
            self.stage_started = self.clock()
            self.fraction = None
            self.roa_runs = 0
            self._draw(force=True)

    def runs(self, total: int) -> None:
        """The region of attraction is about to run ``total`` trajectories.

        Parameters
        ----------
        total : int
            The number of trajectories.
        """
        with self._lock:
            self.roa_runs = int(total)

    def roa(self, fraction: float, label: str) -> None:
        """The region of attraction's progress: update the bar and the estimated time left.

        Parameters
        ----------
        fraction : float
            The fraction done, clipped to [0, 1].
        label : str
            What it is running, shown beside the bar.
        """
        with self._lock:
            now = self.clock()
            if self.fraction is None:
                self.roa_started = now
            self.fraction = min(max(float(fraction), 0.0), 1.0)
            self.roa_label = label
            self.roa_updated = now
            elapsed = now - self.roa_started
            self.eta_at_update = elapsed * (1 - self.fraction) / self.fraction if self.fraction > 0 else None
            self._draw(force=self.fraction >= 1.0)

    __call__ = roa  # the region of attraction's PROGRESS callback: (fraction, label)

    def message(self, text: str) -> None:
        """A line of its own, above the progress line (which is drawn again below it).

        Parameters
        ----------
        text : str
            The line; it is written also when the display is off.
        """
        with self._lock:
            if self.enabled and self.shown:
                self.stream.write("\r\x1b[K")
            self.stream.write(text + "\n")
            self.stream.flush()
            if self.enabled and self.shown:
                self._draw(force=True)

    def tick(self) -> None:
        """Redraw with the time now (the ticker calls this between the stage's own reports)."""
        with self._lock:
            self._draw(force=True)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        with self._lock:
            if self.enabled and self.shown:
                self._draw(force=True)  # the last state (a report within the redraw interval was not drawn)
                self.stream.write("\n")
                self.stream.flush()
                self.shown = False
            self.enabled = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ drawing

    def line(self) -> str:
        """The progress line as it would be drawn now (without the carriage return)."""
        now = self.clock()
        of = f"/{self.total_stages}" if self.total_stages else ""
        head = f"stage {self.n_stage}{of} {self.stage_name}"
        if self.fraction is None:
            return f"{head}  {duration(now - self.stage_started)}"
        filled = int(round(self.fraction * BAR_WIDTH))
        bar = "#" * filled + "-" * (BAR_WIDTH - filled)
        points = ""
        if self.roa_runs:
            points = f" {int(round(self.fraction * self.roa_runs))}/{self.roa_runs} runs"
        if self.fraction >= 1.0:
            eta = "done"
        elif self.eta_at_update is None:
            eta = "ETA …"
        else:
            eta = f"ETA {duration(max(0.0, self.eta_at_update - (now - self.roa_updated)))}"
        label = f" {self.roa_label}" if self.roa_label else ""
        return f"{head} [{bar}] {100 * self.fraction:3.0f}%{points}{label}  {duration(now - self.roa_started)}  {eta}"

    def _draw(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = self.clock()
        if not force and now - self.last_draw < MIN_REDRAW_SECONDS:
            return
        self.last_draw = now
        text = self.line()
        if len(text) > self.width - 1:
            text = text[: self.width - 2] + "…"
        self.stream.write("\r" + text + "\x1b[K")
        self.stream.flush()
        self.shown = True

    def _tick_loop(self) -> None:
        while not self._stop.wait(TICK_SECONDS):
            try:
                self.tick()
            except Exception:  # a closed stream (the terminal went away): stop drawing, never fail the run
                return
