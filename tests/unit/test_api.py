"""The Python interface returns what the command line writes, from the same cache."""

from __future__ import annotations

import pytest

from acrobotctl import api
from acrobotctl.artifact_types import EquilibriumManifold
from acrobotctl.errors import ConfigError


def test_run_reads_what_the_cli_wrote(cli, results):
    printed = cli.json("equilibrium", "--params", "balanced", "--set", "equilibrium.samples=21")
    lines = []
    art = api.run(
        "equilibrium", api.load("balanced", overrides={"equilibrium.samples": 21}), results=results, log=lines.append
    )
    assert isinstance(art, EquilibriumManifold)
    assert any("reused" in m for m in lines) and not any("computing" in m for m in lines), lines
    assert art.to_dict() == printed
    assert art.inverted["theta2"] == printed["inverted"]["theta2"] and len(art.inverted["theta2"]) == 21


def test_run_options_for_one_run_and_a_name_for_the_config(results):
    art = api.run("equilibrium", "ucb", results=results, samples=11)
    assert art.meta["options"]["samples"] == 11 and art.meta["params_name"] == "ucb"


def test_load_validates_overrides():
    assert api.load("ucb", overrides={"roa.grid": 41}).of("roa").grid == 41
    with pytest.raises(ConfigError, match="roa.grid"):
        api.load("ucb", overrides={"roa.grid": 1})
    with pytest.raises(ConfigError, match="STAGE.KEY"):
        api.load("ucb", overrides={"grid": 41})


def test_stages_lists_the_registry():
    names = [name for name, _ in api.stages()]
    assert names[0] == "equilibrium" and names[-2:] == ["roa", "report"] and len(names) == 8
