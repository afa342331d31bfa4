"""The acrobotctl command line: a thin shell over the pipeline (one module per command group)."""

from __future__ import annotations

import typer

from acrobotctl.cli import analysis, control, report, roa, sweep

app = typer.Typer(
    add_completion=True,
    rich_markup_mode=None,  # plain click help: flags show no metavar, values show the ones given below
    no_args_is_help=True,
    help=(
        "Reproduce and check Murray & Hauser (1991), 'A Case Study in Approximate Linearization: "
        "The Acrobot Example'. Each stage reads a parameter set, reuses cached upstream artifacts "
        "from the results directory and writes its own. Data goes to stdout, messages to stderr. "
        "Exit codes: 0 ok, 1 check failed, 2 usage or parameter error, 3 stage failure, 4 results-store error, "
        "130 interrupted (SIGINT), 143 terminated (SIGTERM)."
    ),
    context_settings={"help_option_names": ["-h", "--help"]},
)


def _version(value: bool) -> None:
    if value:
        from acrobotctl import __version__

        typer.echo(f"acrobotctl {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Reproduce and check Murray & Hauser (1991), 'A Case Study in Approximate Linearization: The Acrobot
    Example'. Each stage reads a parameter set, reuses cached upstream artifacts from the results directory and
    writes its own. Data goes to stdout, messages to stderr. Exit codes: 0 ok, 1 check failed, 2 usage or
    parameter error, 3 stage failure, 4 results-store error, 130 interrupted (SIGINT), 143 terminated (SIGTERM)."""


analysis.register(app)
control.register(app)
roa.register(app)
report.register(app)
sweep.register(app)


def main() -> None:
    app()
