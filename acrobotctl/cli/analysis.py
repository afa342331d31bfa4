"""Commands for Sections 2-4.3: equilibrium, controllability, exact-check, output, and status."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import typer

from acrobotctl.cli.common import ForceOpt, JsonOpt, ParamsOpt, QuietOpt, ResultsOpt, handle_errors, run_stage_command


def register(app: typer.Typer) -> None:
    @app.command("equilibrium")
    @handle_errors
    def equilibrium(params: str = ParamsOpt, results: Path = ResultsOpt, force: bool = ForceOpt,
                    json_: bool = JsonOpt, quiet: bool = QuietOpt,
                    samples: int = typer.Option(361, "--samples", help="Number of theta2 samples on [-pi, pi]."),
                    fit_range: float = typer.Option(None, "--fit-range",
                                                    help="Fit beta on [-R, R] (default: the range closest to the listing's alphas).")):
        """Equilibrium set (Section 2, Figs. 3-4) and balancing coordinates (Section 4.2, Appendix A)."""
        options = {"samples": samples}
        if fit_range is not None:
            options["fit_range"] = fit_range
        run_stage_command("equilibrium", params, results, force, json_, quiet, options)

    @app.command("controllability")
    @handle_errors
    def controllability(params: str = ParamsOpt, results: Path = ResultsOpt, force: bool = ForceOpt,
                        json_: bool = JsonOpt, quiet: bool = QuietOpt):
        """Jacobian linearization at the upright point, transfer function, and the controllability
        determinant along the inverted equilibrium manifold (Section 3.1, Fig. 6)."""
        run_stage_command("controllability", params, results, force, json_, quiet)

    @app.command("exact-check")
    @handle_errors
    def exact_check(params: str = ParamsOpt, results: Path = ResultsOpt, force: bool = ForceOpt,
                    json_: bool = JsonOpt, quiet: bool = QuietOpt):
        """Involutivity check for exact (input/state) linearization, eq. (8) (Section 3.2, exact.m)."""
        run_stage_command("exact-check", params, results, force, json_, quiet)

    @app.command("output")
    @handle_errors
    def output(params: str = ParamsOpt, results: Path = ResultsOpt, force: bool = ForceOpt,
               json_: bool = JsonOpt, quiet: bool = QuietOpt):
        """The artificial output function h of Section 4.3 (output.m)."""
        run_stage_command("output", params, results, force, json_, quiet)

    @app.command("status")
    @handle_errors
    def status(params: str = ParamsOpt, results: Path = ResultsOpt, json_: bool = JsonOpt):
        """List every stage's artifact as fresh, stale, missing or damaged."""
        from acrobotctl.config import load_params
        from acrobotctl.pipeline import STAGE_MODULES, Store, status as pipeline_status, stage_module

        p = load_params(params)
        entries = []
        for name in STAGE_MODULES:
            mod = stage_module(name)
            for opts in getattr(mod, "status_entries", lambda prm: [{}])(p):
                entries.append((name, opts))
        rows = pipeline_status(p, Store(Path(results), p.name), entries)
        if json_:
            sys.stdout.write(json.dumps({"params": p.name, "results": str(results), "stages": rows}, indent=1) + "\n")
            return
        width = max(len(r["artifact"]) for r in rows)
        for r in rows:
            detail = f"  ({r['detail']})" if r.get("detail") else ""
            typer.echo(f"{r['artifact']:<{width}}  {r['state']}{detail}")
