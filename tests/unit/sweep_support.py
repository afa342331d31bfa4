"""Shared by the sweep tests: a small study, and a results folder seeded with the balanced set's
``output`` and ``synthesize`` artifacts (the memo's poles), computed once per machine into pytest's
cache folder (the report tests' results folder) and copied into each test's own results folder."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

SMALL_STUDY = """\
description: "a small study for the tests"
params: balanced
axes:
  roa.grid: [3, 5]
  simulate.omega: [1.0, 0.5]
controllers: [linear, nonlinear]
stages:
  roa: {stage: roa, set: {method: grid}}
  track: {stage: simulate, set: {scenario: tracking, t_final: 4}}
metrics:
  roa_area_grid: roa.grid.area.{controller}
  rms: track.controllers.{controller}.metrics.rms_error
  max_error: track.controllers.{controller}.metrics.max_error
"""


@pytest.fixture(scope="session")
def seeded_store(pytestconfig, tmp_path_factory) -> Path:
    """A results folder holding balanced/output and balanced/synthesize for the default options."""
    from acrobotctl.config import load_params
    from acrobotctl.pipeline import Runner, Store

    cache = getattr(pytestconfig, "cache", None)
    root = Path(cache.mkdir("acrobotctl-report-results")) if cache is not None else tmp_path_factory.mktemp("results")
    p = load_params("balanced")
    Runner(params=p, store=Store(root, p.name)).run("synthesize")
    return root


@pytest.fixture
def seeded(seeded_store, tmp_path) -> Path:
    """This test's own results folder, with the seeded upstream artifacts copied in."""
    results = tmp_path / "results"
    for stage in ("output", "synthesize"):
        shutil.copytree(seeded_store / "balanced" / stage, results / "balanced" / stage)
    return results


@pytest.fixture
def small_study(tmp_path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_STUDY, encoding="utf-8")
    return path
