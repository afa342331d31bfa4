"""The sweep command: a study's points on Dask (or in process), the tidy table and the sweep report.

Import-light: Dask, matplotlib and WeasyPrint are imported inside the command only.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Optional

import typer

from acrobotctl.cli.common import QuietOpt, ResultsOpt, err, folder_arg, handle_errors


def _positive_int(text: Optional[str], flag: str) -> Optional[int]:
    from acrobotctl.errors import ConfigError

    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        raise ConfigError(f"{flag}: must be an integer >= 1; got {text!r}") from None
    if value < 1:
        raise ConfigError(f"{flag}: must be an integer >= 1; got {value}")
    return value


def register(app: typer.Typer) -> None:
    @app.command("sweep")
    @handle_errors
    def sweep(
        study_file: Path = typer.Argument(
            ..., metavar="STUDY.yaml", help="The study: base set, axes, stages, metrics."
        ),
        out: Optional[Path] = typer.Option(
            None,
            "--out",
            parser=folder_arg,
            metavar="DIR",
            help="Output folder (default sweeps/<study-name>/): table.csv (and table.parquet when pyarrow "
            "is installed), report.html, report.pdf, figures/. Files of its own are rewritten, nothing removed.",
        ),
        scheduler: Optional[str] = typer.Option(
            None,
            "--scheduler",
            metavar="ADDRESS|local|none",
            envvar="DASK_SCHEDULER_ADDRESS",
            help="Where the points run: a Dask scheduler address (e.g. tcp://host:8786; default "
            "$DASK_SCHEDULER_ADDRESS), local (a new local cluster, the default) or none (in this process). "
            "Workers elsewhere must see the same results folder.",
        ),
        workers: Optional[str] = typer.Option(
            None, "--workers", "-j", metavar="N", help="Worker processes of the local cluster (default: one per core)."
        ),
        formats: str = typer.Option(
            "html,pdf",
            "--format",
            metavar="LIST",
            help="Report formats: html, pdf (comma-separated; empty: table only).",
        ),
        results: Path = ResultsOpt,
        quiet: bool = QuietOpt,
    ):
        """Run a study: every point of the product of its axes through the cached stages, then a tidy
        table of its metrics and a report plotting each metric against each axis."""
        from acrobotctl import sweep as S
        from acrobotctl.errors import ConfigError
        from acrobotctl.options import report_formats

        n_workers = _positive_int(workers, "--workers")
        try:
            fmt = tuple(report_formats(formats)) if formats.strip() else ()
        except ValueError as exc:
            raise ConfigError(f"--format: {formats!r} {exc}") from None
        study = S.load_study(study_file)
        out_dir = out if out is not None else Path("sweeps") / study.name
        S.check_out(out_dir)  # refused: nothing runs
        log = (lambda m: None) if quiet else err
        log(f"sweep {study.name}: {len(study.points)} points x {len(study.runs)} runs (results in {results})")
        progress = None
        if not quiet and sys.stderr.isatty():

            def progress(text: str) -> None:
                sys.stderr.write(text)
                sys.stderr.flush()

        done = S.run_points(study, results, scheduler=scheduler, workers=n_workers, progress=progress, log=log)
        written = S.write_outputs(study, done, out_dir, formats=fmt)
        log(
            f"{len(done.points)} points in {done.seconds:.1f} s: {done.computed} stage runs computed, "
            f"{done.reused} reused from cache"
        )
        for path in written:
            typer.echo(str(path))
