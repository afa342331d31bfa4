"""Shared fixtures: parameter sets, a runner on a temporary results directory, and the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from acrobotctl.config import load_params

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def balanced():
    return load_params("balanced")


@pytest.fixture(scope="session")
def ucb():
    return load_params("ucb")


@pytest.fixture
def results(tmp_path) -> Path:
    return tmp_path / "results"


def dict_runner(**kwargs):
    """A pipeline Runner whose run() returns the artifact's JSON form (``to_dict()``): what the tests check
    is the stored and printed interface."""
    from acrobotctl.pipeline import Runner

    class DictRunner(Runner):
        def run(self, name, options=None, *, force=None):
            return super().run(name, options, force=force).to_dict()

    return DictRunner(**kwargs)


@pytest.fixture
def runner_for(results):
    """runner_for(params) -> a pipeline Runner writing into a fresh temporary results directory
    (run() returns the artifact as a dict, as stored)."""
    from acrobotctl.pipeline import Store

    def make(params, force=False, log=None):
        return dict_runner(params=params, store=Store(results, params.name), force=force, log=log or (lambda m: None))

    return make


class Cli:
    """Run the real CLI in-process: cli("output", "--params", "ucb", "--json")."""

    def __init__(self, results: Path):
        self.results = results

    def __call__(self, *args: str, results: bool = True):
        from acrobotctl.cli import app

        argv = list(args)
        if results and argv and argv[0] not in ("--help", "-h"):
            argv += ["--results", str(self.results)]
        return CliRunner().invoke(app, argv, catch_exceptions=False)

    def json(self, *args: str):
        res = self(*args, "--json")
        assert res.exit_code == 0, res.stderr if hasattr(res, "stderr") else res.output
        return json.loads(res.stdout)


@pytest.fixture
def cli(results) -> Cli:
    return Cli(results)


@pytest.fixture(scope="session")
def stage_artifact(pytestconfig, tmp_path_factory):
    """stage_artifact(params_name, stage, options=None) -> the artifact, computed once per test session.

    One Runner per parameter set on the results directory the report tests use (pytest's cache folder,
    so CI's golden-table step reuses it too; keys carry the stage versions, so nothing stale is reused),
    so upstream artifacts are shared across stages and test modules. The returned dicts (the artifact's
    ``to_dict()``) are shared: do not mutate them.
    """
    from acrobotctl.pipeline import Store

    cache = getattr(pytestconfig, "cache", None)
    root = Path(cache.mkdir("acrobotctl-report-results")) if cache is not None else tmp_path_factory.mktemp("results")
    runners = {}
    cache_: dict = {}

    def get(name: str, stage: str, options: dict | None = None) -> dict:
        if name not in runners:
            runners[name] = dict_runner(params=load_params(name), store=Store(root, name))
        key = (name, stage, repr(sorted((options or {}).items())))
        if key not in cache_:
            cache_[key] = runners[name].run(stage, options or {})
        return cache_[key]

    return get
