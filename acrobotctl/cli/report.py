"""The report command (filled in by the report issue)."""

from __future__ import annotations

import typer

from acrobotctl.cli.common import err
from acrobotctl.errors import EXIT_STAGE


def register(app: typer.Typer) -> None:
    @app.command("report", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
    def report():
        """HTML and PDF report with every figure and table of the memo (not implemented yet)."""
        err("error: 'report' is not implemented yet (issue 5: the report)")
        raise typer.Exit(EXIT_STAGE)
