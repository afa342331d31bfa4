"""Every row of the stage registry (pipeline.STAGES), checked the same way (in the spirit of scikit-learn's
check_estimator): an unknown option is rejected, the output is deterministic, the typed artifact round-trips
through its dict, the stage and its classes have docstrings, and its artifact page in docs/artifacts/ is
generated from the class and up to date.

Determinism recomputes each stage once more with cheap options where a stage has them (the full-size
recomputation of the slow stages is marked slow).
"""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest

from acrobotctl import pipeline
from acrobotctl.artifact_types import ARTIFACTS, document
from acrobotctl.config import load_params
from acrobotctl.errors import ConfigError
from acrobotctl.options import OPTIONS, resolve

STAGES = list(pipeline.STAGES)
CACHED = pipeline.cached_stages()  # every row but the report, which renders and stores nothing
DOCS = Path(__file__).resolve().parents[2] / "docs" / "artifacts"
# Options for a quick determinism run (None: the stage's defaults).
QUICK = {
    "equilibrium": {"samples": 31},
    "output": {"samples": 31},
    "exact-check": {"points": [[0.1, 0.2, 0.3, 0.4]], "dps": 30},
    "simulate": {"scenario": "stability", "controllers": "linear", "t_final": 1.0},
    "roa": {"method": "rays", "controllers": "linear"},
}
SLOW = {"synthesize", "controllability"}  # tens of seconds per recomputation (full-size only)


def test_the_registry_is_the_pipeline_order_and_complete():
    assert STAGES == [
        "equilibrium",
        "controllability",
        "exact-check",
        "output",
        "synthesize",
        "simulate",
        "roa",
        "report",
    ]
    assert CACHED == STAGES[:-1]
    for name, st in pipeline.STAGES.items():
        assert st.options is OPTIONS[name] and st.artifact is ARTIFACTS.get(name)
        for up in st.inputs.values():
            assert STAGES.index(up) < STAGES.index(name), (name, up)


@pytest.mark.parametrize("stage", STAGES)
def test_unknown_option_is_rejected(stage, balanced):
    with pytest.raises(ConfigError, match=f"unknown option '{stage}.no_such_option'"):
        resolve(balanced, sets=[f"{stage}.no_such_option=1"])


@pytest.mark.parametrize("stage", STAGES)
def test_docstrings(stage):
    st = pipeline.stage(stage)
    mod = st.load()
    assert (mod.__doc__ or "").strip(), f"{st.module} has no module docstring"
    assert (getattr(mod, st.function).__doc__ or "").strip(), f"{st.module}.{st.function} has no docstring"
    assert (st.options.__doc__ or "").strip()
    assert st.artifact is None or (st.artifact.__doc__ or "").strip()
    assert st.summary and (not st.cached or isinstance(mod.STAGE_VERSION, int))


@pytest.mark.parametrize("stage", CACHED)
def test_documented_artifact(stage):
    cls = ARTIFACTS[stage]
    page = DOCS / f"{stage}.md"
    assert page.read_text(encoding="utf-8") == document(
        cls
    ), f"{page} is stale: run python -m acrobotctl.artifact_types docs/artifacts"
    doc = cls.__doc__
    for name in cls.field_names():
        assert f"`{name}`" in doc or f"`{name}." in doc, f"{cls.__name__}.{name} is not documented"


@pytest.mark.parametrize("stage", [pytest.param(s, marks=pytest.mark.slow) if s in SLOW else s for s in CACHED])
def test_round_trip_and_determinism(stage, stage_artifact, tmp_path):
    from acrobotctl.pipeline import Runner, Store

    options = QUICK.get(stage)
    config = resolve(load_params("balanced"))
    if options:
        config = config.with_options(stage, **options)
    runner = Runner(config=config, store=Store(tmp_path, "balanced"))
    for up in pipeline.stage(stage).inputs.values():  # upstream from the shared session cache
        shared = stage_artifact("balanced", up, None)
        cls = ARTIFACTS[up]
        runner._memo[shared["meta"]["key"]] = cls.from_dict(shared)
    first = runner.run(stage)
    again = Runner(config=config, store=Store(tmp_path / "again", "balanced"), _memo=dict(runner._memo))
    again._memo.pop(first.key)
    second = again.run(stage, force=True)
    cls = ARTIFACTS[stage]
    assert cls.from_dict(first.to_dict()) == first
    assert cls.from_dict(first.to_dict()).to_dict() == first.to_dict()
    a, b = first.to_dict(), second.to_dict()
    a["meta"].pop("seconds"), b["meta"].pop("seconds")
    assert a == b, f"{stage}: two runs on the same inputs differ"
    assert inspect.isclass(cls)
