"""The parameter ranges' corners (config.PHYSICAL_RANGES, config.RATIO_RANGES) through every stage.

Inside the ranges no stage may crash: each command ends with exit 0 (ok), 1 (a check failed) or 3 (a
stage failure, with a sentence), never a traceback. Results at the far corners need not be meaningful
(the README's Limits say why), only clean. Slow (the symbolic stages take minutes per set): run with
``python -m pytest -q -m slow tests/robustness/test_range_corners.py``.
"""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from acrobotctl import config

L_LO, L_HI = config.PHYSICAL_RANGES["l1"]
M_LO, M_HI = config.PHYSICAL_RANGES["m1"]
G_LO, G_HI = config.PHYSICAL_RANGES["g"]
(LR_LO, LR_HI), (MR_LO, MR_HI) = config.RATIO_RANGES[("l2", "l1")], config.RATIO_RANGES[("m2", "m1")]

CORNERS = {
    "tiny": (L_LO, L_LO, M_LO, M_LO, G_LO),
    "tiny-fast": (L_LO, L_LO, M_LO, M_LO, G_HI),
    "huge": (L_HI, L_HI, M_HI, M_HI, G_HI),
    "huge-slow": (L_HI, L_HI, M_HI, M_HI, G_LO),
    "short-tip": (1.0, LR_LO, 1.0, 1.0, 10.0),
    "long-tip": (0.1, 0.1 * LR_HI, 1.0, 1.0, 10.0),
    "tip-100x-lighter": (0.5, 1.0, 1.0 / MR_LO, 1.0, 10.0),
    "tip-100x-heavier": (0.5, 1.0, 1.0, MR_HI, 10.0),
}

COMMANDS = [
    ["equilibrium"],
    ["controllability"],
    ["exact-check"],
    ["output"],
    ["synthesize"],
    ["simulate", "--scenario", "stability"],
    ["roa", "--method", "rays"],
]


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CORNERS))
def test_every_stage_is_clean_at_a_corner(name, tmp_path):
    from acrobotctl.cli import app

    l1, l2, m1, m2, g = CORNERS[name]
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        f"l1: {l1!r}\nl2: {l2!r}\nm1: {m1!r}\nm2: {m2!r}\ng: {g!r}\nscenarios:\n  stability:\n"
        "    x0: [0.0, 0.2, 0.0, 0.0]\n    t_final: 5.0\n    dt: 0.02\n"
    )
    config.load_params(str(path))  # inside the ranges
    for command in COMMANDS:
        res = CliRunner().invoke(
            app, [*command, "--params", str(path), "--results", str(tmp_path / "r"), "-q"], catch_exceptions=True
        )
        assert res.exception is None or isinstance(res.exception, SystemExit), (command, repr(res.exception))
        assert res.exit_code in (0, 1, 3), (command, res.exit_code, res.stderr[-1000:])
        assert "Traceback" not in res.stderr
        if res.exit_code == 3:
            errors = [line for line in res.stderr.splitlines() if line.startswith("error: ")]
            assert errors and all(len(e) < 600 for e in errors), res.stderr
