"""The roa command: region of attraction (filled in by the region-of-attraction issue)."""

from __future__ import annotations

import typer

from acrobotctl.cli.common import err
from acrobotctl.errors import EXIT_STAGE


def register(app: typer.Typer) -> None:
    @app.command("roa", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
    def roa():
        """Region of attraction: the memo's ray bisection (Fig. 10) and dense maps (not implemented yet)."""
        err("error: 'roa' is not implemented yet (issue 4: region of attraction)")
        raise typer.Exit(EXIT_STAGE)
