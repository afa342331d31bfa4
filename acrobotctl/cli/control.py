"""Commands for Section 5: synthesize and simulate (filled in by the controllers issue)."""

from __future__ import annotations

import typer

from acrobotctl.cli.common import err
from acrobotctl.errors import EXIT_STAGE


def register(app: typer.Typer) -> None:
    @app.command("synthesize", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
    def synthesize():
        """Linear, gain-scheduled and approximate-linearization controllers (Section 5) (not implemented yet)."""
        err("error: 'synthesize' is not implemented yet (issue 3: controllers and closed-loop simulation)")
        raise typer.Exit(EXIT_STAGE)

    @app.command("simulate", context_settings={"ignore_unknown_options": True, "allow_extra_args": True})
    def simulate():
        """Closed-loop stability and tracking simulations (Figs. 9, 11-13) (not implemented yet)."""
        err("error: 'simulate' is not implemented yet (issue 3: controllers and closed-loop simulation)")
        raise typer.Exit(EXIT_STAGE)
