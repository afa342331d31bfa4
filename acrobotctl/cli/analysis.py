"""Commands for Sections 2-4.3 (equilibrium, controllability, exact-check, output) and the store (status, gc)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import List, Optional

import typer

from acrobotctl.cli.common import (
    ForceOpt,
    JsonOpt,
    ParamsOpt,
    QuietOpt,
    ResultsOpt,
    SetOpt,
    err,
    handle_errors,
    make_config,
    run_stage_command,
)
from acrobotctl.errors import EXIT_CHECK_FAILED


@handle_errors
def equilibrium(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
    quiet: bool = QuietOpt,
    set_: Optional[List[str]] = SetOpt,
    samples: Optional[int] = typer.Option(
        None, "--samples", metavar="N", help="Number of theta2 samples on [-pi, pi] (default 361)."
    ),
    fit_range: Optional[float] = typer.Option(
        None,
        "--fit-range",
        metavar="RAD",
        help="Fit beta on [-R, R] (default: the range closest to the listing's alphas).",
    ),
):
    """Equilibrium set (Section 2, Figs. 3-4) and balancing coordinates (Section 4.2, Appendix A).
    For a Lagrangian system file: its equilibrium manifold (not cached)."""
    from acrobotctl.cli.systems import run_system_stage, system_file

    path = system_file(params)
    if path is not None:
        return run_system_stage("equilibrium", path, json_, set_, samples, {"--fit-range": fit_range})
    run_stage_command(
        "equilibrium", params, results, force, json_, quiet, set_, {"samples": samples, "fit_range": fit_range}
    )


@handle_errors
def controllability(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
    quiet: bool = QuietOpt,
    set_: Optional[List[str]] = SetOpt,
    export_mat: Optional[Path] = typer.Option(
        None,
        "--export-mat",
        metavar="FILE",
        help="Also write A, B, C, D of the upright linearization (output h of Section 4.3) to FILE: "
        ".npz (numpy) or .mat (MATLAB). An existing file is replaced only if acrobotctl wrote it.",
    ),
):
    """Jacobian linearization at the upright point, transfer function, and the controllability
    determinant along the inverted equilibrium manifold (Section 3.1, Fig. 6). For a Lagrangian system
    file: the same at its upright point and along its equilibrium manifold (not cached)."""
    from acrobotctl.cli.systems import run_system_stage, system_file
    from acrobotctl.export import check_target, export_linearization

    path = system_file(params)
    if path is not None:
        return run_system_stage("controllability", path, json_, set_, None, {"--export-mat": export_mat})

    if export_mat is not None:
        check_target(export_mat)  # before any work: a user's file there is never overwritten
    run_stage_command("controllability", params, results, force, json_, quiet, set_)
    if export_mat is not None:
        from acrobotctl import __version__
        from acrobotctl.config import load_params
        from acrobotctl.model.linearization import linearization_on_manifold

        p = load_params(params)
        written = export_linearization(
            export_mat, linearization_on_manifold(p, 0.0), params_name=p.name, version=__version__
        )
        if not quiet:
            sys.stderr.write(f"controllability: A, B, C, D written to {written} (x1 = 0)\n")


@handle_errors
def exact_check(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
    quiet: bool = QuietOpt,
    set_: Optional[List[str]] = SetOpt,
):
    """Involutivity check for exact (input/state) linearization, eq. (8) (Section 3.2, exact.m). For a
    Lagrangian system file: the same test about its upright point (not cached)."""
    from acrobotctl.cli.systems import run_system_stage, system_file

    path = system_file(params)
    if path is not None:
        return run_system_stage("exact-check", path, json_, set_, None, {})
    run_stage_command("exact-check", params, results, force, json_, quiet, set_)


@handle_errors
def output(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
    quiet: bool = QuietOpt,
    set_: Optional[List[str]] = SetOpt,
):
    """The artificial output function h of Section 4.3 (output.m). For a Lagrangian system file: the
    coefficients of eq. (14) along its equilibrium manifold and the relative degree at upright (not cached)."""
    from acrobotctl.cli.systems import run_system_stage, system_file

    path = system_file(params)
    if path is not None:
        return run_system_stage("output", path, json_, set_, None, {})
    run_stage_command("output", params, results, force, json_, quiet, set_)


@handle_errors
def status(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    json_: bool = JsonOpt,
    set_: Optional[List[str]] = SetOpt,
    check: bool = typer.Option(
        False,
        "--check",
        help="Exit 1 when anything the configuration needs is stale, missing " "or damaged (for CI gates).",
    ),
):
    """List what the configuration needs (every stage, simulate per scenario) as fresh, stale, missing or
    damaged, and the other variants stored."""
    from acrobotctl.pipeline import Store
    from acrobotctl.pipeline import status as pipeline_status

    config = make_config(params, set_)
    rows = pipeline_status(config, Store(Path(results), config.params.name))
    needed = [r for r in rows if r["state"] != "other variant"]
    bad = [r for r in needed if r["state"] != "fresh"]
    if json_:
        sys.stdout.write(
            json.dumps({"params": config.params.name, "results": str(results), "stages": rows}, indent=1) + "\n"
        )
    else:
        width = max(len(r["artifact"]) for r in rows)
        for r in rows:
            detail = f"  ({r['detail']})" if r.get("detail") else ""
            typer.echo(f"{r['artifact']:<{width}}  {r['state']}{detail}")
    if check and bad:
        err(
            f"status --check: {len(bad)} of {len(needed)} needed artifact(s) not fresh: "
            + ", ".join(f"{r['artifact']} ({r['state']})" for r in bad)
        )
        raise typer.Exit(EXIT_CHECK_FAILED)


@handle_errors
def gc(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    set_: Optional[List[str]] = SetOpt,
    dry_run: bool = typer.Option(False, "--dry-run", help="List what would be removed; remove nothing."),
):
    """Remove the artifacts of this parameter set that the configuration no longer reaches (other
    variants, earlier versions). Only artifact files this tool wrote are removed."""
    from acrobotctl.pipeline import Store, garbage

    config = make_config(params, set_)
    store = Store(Path(results), config.params.name)
    doomed = garbage(config, store)
    for path in doomed:
        if not dry_run:
            store.remove(path)
        typer.echo(str(path))
    err(f"gc: {'would remove' if dry_run else 'removed'} {len(doomed)} artifact(s) from {store.folder}")


COMMANDS = {
    "equilibrium": equilibrium,
    "controllability": controllability,
    "exact-check": exact_check,
    "output": output,
    "status": status,
    "gc": gc,
}


def register(app: typer.Typer) -> None:
    """Add these commands to the application."""
    for name, command in COMMANDS.items():
        app.command(name)(command)
