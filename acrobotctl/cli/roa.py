"""The roa command: region of attraction by attraction.m's ray bisection and by a dense grid (Fig. 10)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import List, Optional

import typer

from acrobotctl.cli.common import ForceOpt, JsonOpt, ParamsOpt, QuietOpt, ResultsOpt, SetOpt, handle_errors
from acrobotctl.errors import ConfigError
from acrobotctl.progress import Progress


def _set_workers(workers_text: Optional[str]) -> None:
    if workers_text is None:
        return
    try:
        workers = int(workers_text)
    except ValueError:
        raise ConfigError(f"--workers: must be an integer >= 1; got {workers_text!r}") from None
    if workers < 1:
        raise ConfigError(f"--workers: must be >= 1; got {workers}")
    from acrobotctl.integrate import set_workers

    set_workers(workers)


def register(app: typer.Typer) -> None:
    @app.command("roa")
    @handle_errors
    def roa(
        params: str = ParamsOpt,
        controller: Optional[str] = typer.Option(
            None,
            "--controller",
            "-c",
            metavar="NAMES",
            help="Controller(s): linear, schedule, nonlinear, nonlinear-listing, lqr (the baseline) "
            "(comma-separated) or all (default: the memo's four).",
        ),
        method: Optional[str] = typer.Option(
            None,
            "--method",
            "-m",
            metavar="rays|grid|both|montecarlo",
            help="rays (attraction.m), grid, or both (default): the theta-dot = 0 slice; montecarlo: the 4-D "
            "volume in a box (roa.box), by uniform sampling.",
        ),
        samples: Optional[str] = typer.Option(
            None, "--samples", metavar="N", help="montecarlo: initial states per controller (default 100000)."
        ),
        seed: Optional[str] = typer.Option(None, "--seed", metavar="N", help="montecarlo: seed (default 0)."),
        grid: Optional[str] = typer.Option(
            None, "--grid", "-n", metavar="N", help="Grid points per axis (2 to 1001; default 101)."
        ),
        window: Optional[str] = typer.Option(
            None,
            "--window",
            metavar="T1MIN,T1MAX,T2MIN,T2MAX",
            help="Grid window in rad, within +-3 (default -3,3,-3,3).",
        ),
        rtol: Optional[str] = typer.Option(
            None, "--rtol", metavar="TOL", help="Integrator relative tolerance (default 1e-8)."
        ),
        atol: Optional[str] = typer.Option(
            None, "--atol", metavar="TOL", help="Integrator absolute tolerance (default 1e-10)."
        ),
        workers: Optional[str] = typer.Option(
            None,
            "--workers",
            "-j",
            metavar="N",
            help="Threads for the integrator (default: all cores). " "Does not change results or the cache key.",
        ),
        results: Path = ResultsOpt,
        force: bool = ForceOpt,
        json_: bool = JsonOpt,
        quiet: bool = QuietOpt,
        set_: Optional[List[str]] = SetOpt,
    ):
        """Region of attraction (theta-dot = 0 slice): attraction.m's 16-ray bisection and an N x N map
        (Sections 5.1, 5.4; Fig. 10); or its 4-D volume by Monte-Carlo sampling (--method montecarlo).
        Ctrl-C stops cleanly without writing a partial artifact."""
        from acrobotctl.cli.common import make_runner, print_artifact
        from acrobotctl.cli.systems import run_system_roa, system_file
        from acrobotctl.stages import roa as stage

        path = system_file(params)
        if path is not None:
            return run_system_roa(
                path,
                json_,
                controller,
                grid,
                window,
                method,
                quiet,
                set_,
                {"--rtol": rtol, "--atol": atol, "--samples": samples, "--seed": seed, "--workers": workers},
            )

        flags = {
            "controllers": controller,
            "method": method,
            "grid": grid,
            "window": window,
            "rtol": rtol,
            "atol": atol,
            "samples": samples,
            "seed": seed,
        }
        # Bad options fail here, before anything is computed or compiled.
        runner = make_runner(params, results, force, quiet, set_, {"roa": flags})
        _set_workers(workers)
        # The report's progress line: the runs done / total, the elapsed time and an estimate of the rest,
        # redrawn between batches; notices on lines of their own above it.
        progress = Progress(sys.stderr, enabled=not quiet and sys.stderr.isatty())
        progress.plan(1)
        progress.stage("roa")
        tokens = [
            (stage.PROGRESS, stage.PROGRESS.set(progress if progress.enabled else None)),
            (stage.RUNS, stage.RUNS.set(progress.runs if progress.enabled else None)),
            (stage.NOTICE, stage.NOTICE.set(None if quiet else progress.message)),
        ]
        try:
            artifact = runner.run("roa")
        finally:
            for var, token in tokens:
                var.reset(token)
            progress.close()
        print_artifact(artifact, json_, stage.summarize)
