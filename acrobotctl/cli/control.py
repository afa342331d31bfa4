"""Commands for Section 5: synthesize (the controllers) and simulate (closed-loop runs)."""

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
    handle_errors,
    make_runner,
    print_artifact,
    run_stage_command,
    wrap_lines,
)
from acrobotctl.errors import ConfigError
from acrobotctl.options import KNOWN_CONTROLLERS

CSV_COLUMNS = ("t", "theta1", "theta2", "theta1dot", "theta2dot", "x1", "x2", "x3", "x4", "u", "y", "y_d", "error")

PolesOpt = typer.Option(
    None,
    "--poles",
    metavar="P1,P2,P3,P4",
    help="Closed-loop poles, comma-separated, e.g. '-3.5,-3.5,-3.5,-3.5' (default) or '-2+1j,-2-1j,-3,-4'. "
    "Four poles, all with negative real part, complex ones in conjugate pairs.",
)


def time_series_csv(artifact, controller: str) -> str:
    """One controller's run as CSV (header row, one row per sample, full precision)."""
    run = artifact.controllers[controller]
    x, xb = run["x"], run["x_balancing"]
    lines = [",".join(CSV_COLUMNS)]
    for i, t in enumerate(run["t"]):
        y, yd = run["y"][i], run["y_d"][i]
        err = None if y is None or yd is None else y - yd
        row = [t, *(x[k][i] for k in range(4)), *(xb[k][i] for k in range(4)), run["u"][i], y, yd, err]
        lines.append(",".join("nan" if v is None else repr(float(v)) for v in row))
    return "\n".join(lines) + "\n"


@handle_errors
def synthesize(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
    quiet: bool = QuietOpt,
    poles: Optional[str] = PolesOpt,
    set_: Optional[List[str]] = SetOpt,
):
    """Linear, gain-scheduled and approximate-linearization controllers (Section 5; linear.m, schedule.m,
    approximate.m), with generated closed-loop code and pole checks along the equilibrium manifold. For a
    Lagrangian system file: the same three controllers in its coordinates, with the pole check at upright
    (not cached)."""
    from acrobotctl.cli.systems import run_system_synthesize, system_file

    path = system_file(params)
    if path is not None:
        return run_system_synthesize(path, json_, poles, set_, {})
    run_stage_command("synthesize", params, results, force, json_, quiet, set_, {"poles": poles})


@handle_errors
def simulate(
    params: str = ParamsOpt,
    results: Path = ResultsOpt,
    force: bool = ForceOpt,
    json_: bool = JsonOpt,
    quiet: bool = QuietOpt,
    controller: Optional[str] = typer.Option(
        None,
        "--controller",
        "-c",
        metavar="NAMES",
        help="linear, schedule, nonlinear, nonlinear-listing, lqr (the baseline), a comma list, "
        "or all (default: the memo's four).",
    ),
    scenario: Optional[str] = typer.Option(
        None,
        "--scenario",
        "-s",
        metavar="NAME",
        help="A scenario of the parameter file (balanced: stability, tracking; "
        "ucb also tracking-fast, tracking-slow).",
    ),
    x0: Optional[str] = typer.Option(
        None,
        "--x0",
        metavar="T1,T2,T1DOT,T2DOT",
        help="Initial state theta1,theta2,theta1dot,theta2dot [rad, rad/s].",
    ),
    amplitude: Optional[float] = typer.Option(None, "--amplitude", metavar="RAD", help="Reference amplitude [rad]."),
    omega: Optional[float] = typer.Option(None, "--omega", metavar="RAD/S", help="Reference frequency [rad/s]."),
    offset: Optional[float] = typer.Option(None, "--offset", metavar="RAD", help="Reference offset [rad]."),
    t_final: Optional[float] = typer.Option(None, "--t-final", metavar="S", help="Length of the run [s]."),
    dt: Optional[float] = typer.Option(None, "--dt", metavar="S", help="Output sample step [s]."),
    poles: Optional[str] = PolesOpt,
    csv: bool = typer.Option(False, "--csv", help="Print one controller's time series as CSV on stdout."),
    set_: Optional[List[str]] = SetOpt,
):
    """Closed-loop stability and tracking runs (Figs. 9, 11-13; stability.m, tracking.m): status, t_end and
    the RMS and maximum output error per controller. Without --scenario or --x0, every scenario of the
    parameter file is run, with any other field given changed in each (--json then prints
    {scenario: artifact}). For a Lagrangian system file: its three controllers from --x0 (default 0.2 off
    upright in the manifold parameter), regulation to upright unless a reference is given (not cached)."""
    from acrobotctl.cli.systems import run_system_simulate, system_file
    from acrobotctl.stages import simulation

    path = system_file(params)
    if path is not None:
        return run_system_simulate(
            path,
            json_,
            controller,
            x0,
            t_final,
            dt,
            (amplitude, omega, offset),
            poles,
            set_,
            {"--scenario": scenario, "--csv": csv or None},
        )

    if csv and json_:
        raise ConfigError("--csv and --json: choose one")
    fields = {"x0": x0, "amplitude": amplitude, "omega": omega, "offset": offset, "t_final": t_final, "dt": dt}
    flags = {
        "simulate": {"controllers": controller, "scenario": scenario, **fields},
        "synthesize": {"poles": poles},
    }  # --poles is shorthand for synthesize.poles
    runner = make_runner(params, results, force, quiet, set_, flags)
    base = runner.config.of("simulate")
    if base.scenario is None and base.x0 is None:  # every scenario (other fields changed in each)
        if csv:
            raise ConfigError("--csv prints one run: choose it with --scenario NAME (and --controller NAME)")
        names = list(runner.params.scenarios)
        if not names:
            raise ConfigError(
                f"simulate: parameter set '{runner.params.name}' has no scenarios; give --x0 "
                "theta1,theta2,theta1dot,theta2dot for a run of your own"
            )
        configs = {n: runner.config.with_options("simulate", scenario=n) for n in names}
        for cfg in configs.values():
            cfg.resolved("simulate")  # every scenario is checked before the first one runs
        arts = {n: runner.run("simulate", cfg.of("simulate")) for n, cfg in configs.items()}
        if json_:
            sys.stdout.write(json.dumps({n: a.to_dict() for n, a in arts.items()}, indent=1, allow_nan=False) + "\n")
        else:
            sys.stdout.write(
                wrap_lines("\n\n".join(simulation.summarize(a).rstrip("\n") for a in arts.values())) + "\n"
            )
        return
    opts = runner.config.resolved("simulate")  # an unknown scenario or a cap fails before anything runs
    if csv and len(opts.controller_names) != 1:
        raise ConfigError(
            "--csv prints one controller's time series: choose one with --controller NAME "
            f"(one of {', '.join(KNOWN_CONTROLLERS)})"
        )
    artifact = runner.run("simulate")
    if csv:
        sys.stdout.write(time_series_csv(artifact, opts.controller_names[0]))
        return
    print_artifact(artifact, json_, simulation.summarize)


COMMANDS = {
    "synthesize": synthesize,
    "simulate": simulate,
}


def register(app: typer.Typer) -> None:
    """Add these commands to the application."""
    for name, command in COMMANDS.items():
        app.command(name)(command)
