"""Registry-wide checks over every claim of every stage (in the spirit of scikit-learn's check_estimator).

For each stage in ``STAGES`` and each parameter set, on the artifact computed once per session:

(a) ``judge(params, options, data)`` re-derives exactly the stored claims from the artifact's data alone;
(b) every claim has a valid ``kind``, and every memo claim a non-empty ``basis`` whose paths exist;
(c) every memo claim can fail: perturbing the values at its basis (a generic set of perturbations, see
    ``perturbations``) flips its verdict for at least one perturbation. A claim that cannot be made to fail
    is a defect of the claim: fix the claim, not this test.

To add a stage: append its name to ``STAGES`` (its module needs ``judge(params, options, data)``, and every
claim ``kind`` and, for memo claims, ``basis``); if it should be checked with non-default options (or several
option sets, e.g. one per simulate scenario), list them in ``STAGE_OPTIONS``.
"""

from __future__ import annotations

import copy
import math
from typing import Any, Callable, Iterator

import pytest

from acrobotctl import pipeline
from acrobotctl.artifacts import CLAIM_KINDS, get_path
from acrobotctl.config import load_params
from acrobotctl.options import OPTIONS

STAGES = ["equilibrium", "controllability", "exact-check", "output", "synthesize", "simulate", "roa"]
# stage -> option sets to check (default [{}]); a callable takes the parameter set and returns the options,
# or None when the case does not exist for that set (e.g. the ucb-only scenarios).
STAGE_OPTIONS: dict[str, list] = {
    "simulate": [lambda p, s=s: _scenario(p, s) for s in ("stability", "tracking", "tracking-fast", "tracking-slow")],
}
PARAM_SETS = ["balanced", "ucb"]
DEFAULT_TOL = 1e-9  # for the additive perturbation when a claim states no numeric tolerance
SHORT = 8  # lists and dicts up to this size are also perturbed item by item


def _scenario(params, name):
    return {"scenario": name} if name in params.scenarios else None


CASES = [
    pytest.param(stage, name, options, id=f"{stage}-{name}" + (f"-{i}" if i else ""))
    for stage in STAGES
    for name in PARAM_SETS
    for i, options in enumerate(STAGE_OPTIONS.get(stage, [{}]))
]


def _artifact(stage_artifact, name, stage, options):
    if callable(options):
        options = options(load_params(name))
        if options is None:
            pytest.skip(f"no such case for {name}")
    return stage_artifact(name, stage, options)


def _data(artifact: dict) -> dict:
    return {k: v for k, v in artifact.items() if k not in ("meta", "claims")}


def _judge(stage: str, name: str, artifact: dict, data: dict) -> list:
    options = OPTIONS[stage].from_stored(artifact["meta"]["options"])
    return pipeline.stage(stage).load().judge(load_params(name), options, data)


# ------------------------------------------------------------------ generic perturbations


def _tolerances(claim: dict) -> list[float]:
    tol = claim.get("tolerance")
    values = tol.values() if isinstance(tol, dict) else [tol]
    found = [abs(float(v)) for v in values if isinstance(v, (int, float)) and not isinstance(v, bool) and v]
    return found or [DEFAULT_TOL]


def _number_maps(tols: list[float]) -> list[Callable[[float], float]]:
    maps = [lambda v, k=k: v * k for k in (0.5, 2.0, 10.0, 1e-3)]
    for t in tols:
        maps += [lambda v, t=t: v + 10 * t, lambda v, t=t: v - 10 * t]
    maps += [lambda v: v + 1, lambda v: v - 1, lambda v: -v, lambda v: 0.0]
    return maps


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _map_leaves(value: Any, fn: Callable[[float], float] | None, flip: bool) -> Any:
    """Apply fn to every number (and flip every boolean if asked), keeping the structure."""
    if isinstance(value, bool):
        return (not value) if flip else value
    if _is_number(value):
        return fn(value) if fn is not None else value
    if value is None:
        return fn(0.0) if fn is not None else None
    if isinstance(value, list):
        return [_map_leaves(v, fn, flip) for v in value]
    if isinstance(value, dict):
        return {k: _map_leaves(v, fn, flip) for k, v in value.items()}
    return value


def perturbations(value: Any, tols: list[float]) -> Iterator[Any]:
    """Perturbed copies of one value: numbers scaled (0.5, 2, 10, 1e-3), shifted (+-10 tol, +-1), negated and
    zeroed; booleans flipped; lists and dicts transformed leaf by leaf (all leaves at once, and each item of a
    short container on its own); lists shortened (first or last item dropped, emptied) and lengthened."""
    maps = _number_maps(tols)
    if isinstance(value, bool):
        yield not value
        return
    if _is_number(value) or value is None:
        for fn in maps:
            yield _map_leaves(value, fn, False)
        return
    if isinstance(value, (list, dict)):
        yield _map_leaves(value, None, True)
        for fn in maps:
            yield _map_leaves(value, fn, False)
    if isinstance(value, list):
        if value:
            yield value[1:]
            yield value[:-1]
            yield []
            yield value + [copy.deepcopy(value[-1])]
        else:
            yield [0.0]
        if len(value) <= SHORT:
            for i, item in enumerate(value):
                for new in perturbations(item, tols):
                    yield value[:i] + [new] + value[i + 1 :]
    elif isinstance(value, dict) and len(value) <= SHORT:
        for k, item in value.items():
            for new in perturbations(item, tols):
                yield {**value, k: new}


def _with_value(data: dict, path: str, value: Any) -> dict:
    """A copy of data with the value at path replaced; containers off the path are shared, not copied."""
    parts = [int(p) if p.lstrip("-").isdigit() else p for p in path.split(".")]
    root = dict(data)
    node = root
    for part in parts[:-1]:
        child = node[part]
        child = dict(child) if isinstance(child, dict) else list(child)
        node[part] = child
        node = child
    node[parts[-1]] = value
    return root


def perturbed_datas(data: dict, basis: tuple, tols: list[float]) -> Iterator[dict]:
    """Each basis path perturbed on its own, then all of them together with the same leaf map."""
    for path in basis:
        for new in perturbations(get_path(data, path), tols):
            yield _with_value(data, path, new)
    if len(basis) > 1:
        joint = [(None, True)] + [(fn, False) for fn in _number_maps(tols)]
        for fn, flip in joint:
            out = data
            for path in basis:
                out = _with_value(out, path, _map_leaves(get_path(data, path), fn, flip))
            yield out


# ------------------------------------------------------------------ the checks


@pytest.mark.parametrize("stage, name, options", CASES)
def test_judge_reproduces_the_stored_claims(stage_artifact, stage, name, options):
    art = _artifact(stage_artifact, name, stage, options)
    data = _data(art)
    before = copy.deepcopy(data)
    claims = _judge(stage, name, art, data)
    assert [c.to_dict() for c in claims] == art["claims"]
    assert data == before, "judge must not modify the data it is given"


@pytest.mark.parametrize("stage, name, options", CASES)
def test_claims_have_kind_and_memo_claims_a_basis(stage_artifact, stage, name, options):
    art = _artifact(stage_artifact, name, stage, options)
    data = _data(art)
    problems = []
    for c in art["claims"]:
        if c.get("kind") not in CLAIM_KINDS:
            problems.append(f"{c['id']}: kind {c.get('kind')!r}")
        if c.get("kind") == "memo" and not c.get("basis"):
            problems.append(f"{c['id']}: memo claim without basis")
        for path in c.get("basis") or []:
            try:
                get_path(data, path)
            except (KeyError, IndexError, TypeError, ValueError):
                problems.append(f"{c['id']}: basis path {path!r} not in the data")
        if not c["agrees"] and not c.get("note"):
            problems.append(f"{c['id']}: disagrees without a note")
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("stage, name, options", CASES)
def test_every_memo_claim_can_fail(stage_artifact, stage, name, options):
    art = _artifact(stage_artifact, name, stage, options)
    data = _data(art)
    stuck = []
    for c in art["claims"]:
        if c["kind"] != "memo":
            continue
        tols = _tolerances(c)
        flipped = False
        for new in perturbed_datas(data, tuple(c["basis"]), tols):
            try:
                again = {k.id: k for k in _judge(stage, name, art, new)}
            except Exception:  # a perturbation the judge cannot read (e.g. lists of unequal length) proves nothing
                continue
            if c["id"] in again and again[c["id"]].agrees != c["agrees"]:
                flipped = True
                break
        if not flipped:
            stuck.append(f"{c['id']} (agrees = {c['agrees']}, basis {c['basis']})")
    assert not stuck, "memo claims whose verdict no perturbation of their basis changes:\n" + "\n".join(stuck)


# ------------------------------------------------------------------ the perturbation machinery itself


def test_perturbations_cover_the_generic_set():
    values = list(perturbations(2.0, [1e-6]))
    for want in (1.0, 4.0, 20.0, 2e-3, 2.0 + 1e-5, 2.0 - 1e-5, 3.0, 1.0, -2.0, 0.0):
        assert any(math.isclose(v, want, rel_tol=1e-12, abs_tol=1e-15) for v in values), want
    assert list(perturbations(True, [1e-9])) == [False]
    lists = list(perturbations([1.0, 2.0, 3.0], [1e-9]))
    assert [2.0, 3.0] in lists and [1.0, 2.0] in lists and [] in lists and [1.0, 2.0, 3.0, 3.0] in lists
    assert [0.0, 2.0, 3.0] in lists  # one item at a time
    assert {"a": False, "b": 1.0} in list(perturbations({"a": True, "b": 1.0}, [1e-9]))


def test_a_claim_that_cannot_fail_is_caught():
    """A constant verdict: no perturbation of the basis flips it (what test_every_memo_claim_can_fail rejects)."""
    data = {"x": 1.0}
    judge_constant = lambda d: True
    judge_real = lambda d: d["x"] > 0.5
    flips = lambda judge: any(judge(new) != judge(data) for new in perturbed_datas(data, ("x",), [1e-9]))
    assert not flips(judge_constant) and flips(judge_real)


def test_with_value_does_not_touch_the_original():
    data = {"a": {"b": [1.0, 2.0]}, "c": [0.0]}
    new = _with_value(data, "a.b.1", 5.0)
    assert new["a"]["b"] == [1.0, 5.0] and data["a"]["b"] == [1.0, 2.0] and new["c"] is data["c"]
