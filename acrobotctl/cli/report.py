"""The report command: read every artifact the report needs (cached stages), write reports/<set>/.

Import-light: matplotlib, jinja2 and WeasyPrint are imported inside the command only.

Exit codes: 0 when the report was written, also when some stages are not implemented
yet (their sections show "not available" and stderr lists them); 3 when a stage failed
for a real reason (the report is still written, with the failure in its box); 2 for a
bad option or parameter file (nothing written).

A Lagrangian system file (``--params pendubot`` or a file with ``model: lagrangian``) gets its own report
(acrobotctl.report.system_report, through acrobotctl.cli.systems.run_system_report): the four generic summaries
and the controllers when available, in reports/<system name>/ by default (``<name>-system`` when a shipped
parameter set has that name). Nothing is cached: ``--force`` has no effect (a note says so) and ``--results``
only keeps the report folder out of the results folder; ``--set`` is refused (exit 2: the stage options are the
acrobot pipeline's). Exit 3 when a summary failed (the report is still written, its section says why).
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from acrobotctl.cli.common import (
    ForceOpt,
    ParamsOpt,
    QuietOpt,
    ResultsOpt,
    SetOpt,
    err,
    folder_arg,
    handle_errors,
    make_config,
)
from acrobotctl.errors import EXIT_OK, EXIT_STAGE


def _is_table1_acrobot(path: Path) -> bool:
    from acrobotctl.model.lagrangian import load_system_spec, table1_parameters

    return table1_parameters(load_system_spec(path)) is not None


def register(app: typer.Typer) -> None:
    @app.command("report")
    @handle_errors
    def report(
        params: str = ParamsOpt,
        out: Optional[Path] = typer.Option(
            None,
            "--out",
            parser=folder_arg,
            metavar="DIR",
            help="Output folder (default reports/<params-name>/). An existing "
            "folder is replaced only when it is empty or an earlier "
            "report (it holds .acrobotctl-report).",
        ),
        formats: Optional[str] = typer.Option(
            None,
            "--format",
            metavar="LIST",
            help="Comma-separated: html, pdf (default both; figures/ and "
            "tables/ are always written). Same as --set report.formats=...",
        ),
        results: Path = ResultsOpt,
        force: bool = ForceOpt,
        quiet: bool = QuietOpt,
        set_: Optional[List[str]] = SetOpt,
    ):
        """HTML and PDF report with every figure and table of the memo, and its errata; for a Lagrangian system
        file (--params pendubot, ...), a report of the generic findings (reports/<system name>/; --set refused)."""
        from acrobotctl.cli.systems import run_system_report, system_file

        path = system_file(params)
        if path is not None and not _is_table1_acrobot(path):  # the memo's acrobot gets the memo's report
            return run_system_report(
                path, out=out, formats=formats, results=results, force=force, quiet=quiet, sets=set_
            )
        from acrobotctl.report.build import build_report, check_out

        config = make_config(params, set_, flags={"report": {"formats": formats}}, quiet=quiet)
        p = config.params
        fmt = tuple(config.of("report").formats)
        check_out(out if out is not None else Path("reports") / p.name, results)  # refused: nothing runs
        import sys

        from acrobotctl.progress import Progress
        from acrobotctl.stages import roa as roa_stage

        # One progress line on a terminal (stage by stage; the region of attraction's runs with an estimate of
        # the time left); off with --quiet or when stderr is not a terminal. Messages go above it.
        progress = Progress(sys.stderr, enabled=not quiet and sys.stderr.isatty())
        log = (lambda m: None) if quiet else (progress.message if progress.enabled else err)
        log(f"report {p.name}: running stages (results in {results})")
        tokens = [
            (roa_stage.NOTICE, roa_stage.NOTICE.set(None if quiet else log)),  # the time estimate before a long grid
            (roa_stage.PROGRESS, roa_stage.PROGRESS.set(progress if progress.enabled else None)),
            (roa_stage.RUNS, roa_stage.RUNS.set(progress.runs if progress.enabled else None)),
        ]
        try:
            result = build_report(
                out=out,
                results=results,
                force=force,
                log=log,
                config=config,
                progress=progress if progress.enabled else None,
            )
        finally:
            progress.close()
            for var, token in reversed(tokens):
                var.reset(token)
        computed = sum(o.state == "computed" for o in result.outcomes)
        reused = sum(o.state == "reused" for o in result.outcomes)
        failed = result.failed
        not_impl = [o for o in result.outcomes if o.state == "not implemented"]
        unavailable = result.unavailable_items()
        if not quiet:
            for item_id, u in unavailable:
                err(f"  missing: {item_id} ({'FAILED' if u.failed else 'not available'}: {u.what})")
            wrote = ", ".join(["report.html"] * ("html" in fmt) + ["report.pdf"] * ("pdf" in fmt))
            err(
                f"wrote {result.out}/ ({wrote + '; ' if wrote else ''}{len(result.figures)} figures, "
                f"{len(result.tables)} tables)"
            )
            err(
                f"{computed} stages computed, {reused} reused from cache, {len(not_impl)} not implemented, "
                f"{len(failed)} failed; {len(unavailable)} figures/tables not available"
            )
        # Data on stdout: the documents written, one path per line (for scripts: `open "$(acrobotctl report)"`).
        for name in ["report.html"] * ("html" in fmt) + ["report.pdf"] * ("pdf" in fmt):
            if (result.out / name).is_file():
                typer.echo(str(result.out / name))
        if result.any_failure:
            for o in failed:
                err(f"error: {o.params_name}/{o.artifact_name}: {o.reason}")
            for item_id, u in unavailable:
                if u.failed and not failed:
                    err(f"error: {item_id}: {u.reason}")
            raise typer.Exit(EXIT_STAGE)
        raise typer.Exit(EXIT_OK)
