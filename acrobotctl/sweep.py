"""Sweeps: a study file, the product of its axes, every point run through the cached pipeline, a table.

A study (YAML, read like a parameter file: anchors, aliases and duplicate keys refused) names

* ``params``: the base parameter set (a shipped name or a file, relative to the study file);
* ``axes``: ``KEY: [values]``, where KEY is any ``--set`` key (``synthesize.poles``, ``simulate.omega``,
  ``roa.grid``), a physical parameter (``l1``, ``l2``, ``m1``, ``m2``, ``g``) or ``params`` (the
  parameter set itself); the points are the product of the axes, the first axis varying slowest;
* ``controllers`` (optional): the controllers every run computes (``roa.controllers`` and
  ``simulate.controllers``) and the values of ``{controller}`` in the metrics;
* ``stages``: the runs made at every point, ``NAME: {stage: STAGE, set: {KEY: VALUE}}`` (or a list of
  stage names), each an ordinary stage run with that configuration;
* ``metrics``: ``NAME: RUN.PATH`` into a run's artifact (``roa.rays.polygon_area.{controller}``).

Every point is an ordinary cached artifact of the results store, under the key a single run of the
same configuration has (``acrobotctl roa --params ucb --set synthesize.poles=[...]``): an interrupted
sweep resumes, a point computed by hand is reused. The table has one row per point (per point and
controller when the metrics name ``{controller}``), its axes and metrics, numbers formatted by
:func:`acrobotctl.report.formatting.format_float` (6 significant digits), so the same artifacts give
the same bytes whichever way the points were computed.

Points run as Dask tasks (:func:`run_points`): on a ``LocalCluster`` of one single-threaded worker
process per core by default, on an existing scheduler by address, or in this process. A task sets
the integrator's thread count and numba's (distributed sets neither) and returns only numbers; the
artifacts go to the shared results folder, written atomically.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from acrobotctl.config import PHYSICAL_KEYS, short_repr
from acrobotctl.errors import AcrobotctlError, ConfigError, StageError

MAX_STUDY_BYTES = 1_000_000  # a study file is a page of YAML; a larger one is refused before parsing
MAX_AXIS_VALUES = 1000  # values of one axis
MAX_POINTS = 10_000  # points of a study (the product of the axes), checked before any is built
MAX_PROBLEM_LINES = 20  # point problems listed one per line; the rest are counted
TOP_KEYS = ("description", "params", "axes", "controllers", "stages", "metrics")
NAME = re.compile(r"[A-Za-z][A-Za-z0-9_+-]{0,63}", re.ASCII)  # run and metric names (no '.': paths, CSV headers)
PLACEHOLDER = "{controller}"
SIG = 6  # significant digits of the table's numbers (STYLE.md section 9)


# ------------------------------------------------------------------------------------ the study


@dataclass(frozen=True)
class Run:
    """One stage run made at every point: its name in the metrics, the stage, its own options."""

    name: str
    stage: str
    options: dict


@dataclass(frozen=True)
class Metric:
    """A named path into one run's artifact (``{controller}`` substituted per row)."""

    name: str
    run: str
    path: tuple[str, ...]

    @property
    def per_controller(self) -> bool:
        return PLACEHOLDER in self.path


@dataclass(frozen=True)
class Point:
    """One point of the product: its index, its axis values (as given) and what a task needs to run it."""

    index: int
    values: tuple  # one per axis, as the study gives it
    params_spec: str  # a shipped name or an absolute path
    physical: dict  # physical parameters changed by the axes
    sets: dict  # {stage: {key: value}} set by the axes


@dataclass(frozen=True)
class Study:
    """A validated study: its axes, runs, controllers and metrics, and the points of the product."""

    name: str
    source: str
    description: str
    params: str
    axes: tuple[tuple[str, tuple], ...]
    controllers: tuple[str, ...]
    runs: tuple[Run, ...]
    metrics: tuple[Metric, ...]
    points: tuple[Point, ...] = ()

    @property
    def per_controller(self) -> bool:
        return any(m.per_controller for m in self.metrics)

    @property
    def axis_names(self) -> list[str]:
        return [k for k, _ in self.axes]


def study_name(path: Path) -> str:
    """The study's name from its file name (the default output folder sweeps/<name>/).

    Parameters
    ----------
    path : Path
        The study file.

    Returns
    -------
    str
        The name (as a parameter file's name is derived from its file name).
    """
    from acrobotctl.config import params_name_for

    return params_name_for(path)


def load_study(path: str | Path) -> Study:
    """Read and validate a study file; raise ConfigError (exit 2) with every problem, one line each.

    Parameters
    ----------
    path : str or Path
        The study's YAML file.

    Returns
    -------
    Study
        The study with every point built and its configuration validated.
    """
    import yaml

    from acrobotctl.config import yaml_load

    path = Path(path)
    where = str(path)
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise ConfigError(f"{where}: cannot read the study file ({exc.strerror or exc})") from None
    if size > MAX_STUDY_BYTES:
        raise ConfigError(f"{where}: the study file has {size} bytes; at most {MAX_STUDY_BYTES} (a study is a page)")
    try:
        text = path.read_text(encoding="utf-8")
        raw = yaml_load(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: cannot read the study file ({exc})") from None
    except RecursionError:
        raise ConfigError(f"{where}: the YAML nests too deeply to be a study") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = (getattr(exc, "problem", None) or str(exc).splitlines()[0])[:200]
        what = "not allowed" if isinstance(exc, yaml.constructor.ConstructorError) else "YAML syntax error"
        raise ConfigError(f"{where}: {what}{at}: {problem}") from None
    return validate_study(raw, where=where, base_dir=path.resolve().parent, name=study_name(path))


def _problems_error(problems: list[str], where: str) -> ConfigError:
    return ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in {where}", problems)


def validate_study(raw: Any, *, where: str, base_dir: Path, name: str) -> Study:
    """Check a parsed study against the schema, then build and check every point (all problems at once).

    Parameters
    ----------
    raw : Any
        The parsed YAML.
    where : str
        The file, for messages.
    base_dir : Path
        The folder relative paths of parameter files are resolved against.
    name : str
        The study's name.

    Returns
    -------
    Study
        The study with every point built.

    Raises
    ------
    ConfigError
        Listing every problem found.
    """
    from acrobotctl.options import OPTIONS
    from acrobotctl.options import controllers as check_controllers
    from acrobotctl.pipeline import cached_stages

    problems: list[str] = []
    if not isinstance(raw, dict):
        got = "an empty file" if raw is None else type(raw).__name__
        raise ConfigError(f"{where}: expected a mapping with keys params, axes, stages, metrics; got {got}")
    for key in sorted(set(map(str, raw)) - set(TOP_KEYS)):
        problems.append(f"{where}: unknown key {short_repr(key)} (allowed: {', '.join(TOP_KEYS)})")
    for key in ("params", "axes", "stages", "metrics"):
        if key not in raw:
            problems.append(f"{where}: missing key '{key}'")

    description = raw.get("description", "")
    if not isinstance(description, str) or len(description) > 2000:
        problems.append(
            f"{where}: key 'description' = {short_repr(description)} must be a string of at most 2000 characters"
        )
        description = ""

    params = raw.get("params", "balanced")
    if not isinstance(params, str) or not params.strip():
        problems.append(
            f"{where}: key 'params' = {short_repr(params)} must name a parameter set (balanced, ucb or a file)"
        )
        params = "balanced"
    params = _params_spec(params, base_dir)
    try:
        from acrobotctl.config import load_params

        load_params(params)
    except ConfigError as exc:
        problems.extend(f"{where}: params: {line.removeprefix('--params: ')}" for line in exc.problems)

    controllers: tuple[str, ...] = ()
    if raw.get("controllers") is not None:
        value = raw["controllers"]
        if isinstance(value, list) and len(value) > MAX_AXIS_VALUES:
            problems.append(f"{where}: key 'controllers' has {len(value)} items; at most {MAX_AXIS_VALUES}")
        else:
            try:
                names = check_controllers(value)
                if names == ["all"]:
                    raise ValueError("must list the controllers by name (not all): they name the table's rows")
                controllers = tuple(names)
            except ValueError as exc:
                problems.append(f"{where}: key 'controllers' = {short_repr(value)} {exc}")

    axes = _validate_axes(raw.get("axes"), where, params, problems)
    runs = _validate_runs(raw.get("stages"), where, cached_stages(), OPTIONS, problems)
    metrics = _validate_metrics(raw.get("metrics"), where, runs, bool(controllers), problems)
    for axis, _ in axes:  # an axis and a run's own option must not both set one key
        stage, _, key = axis.partition(".")
        for run in runs:
            if run.stage == stage and key in run.options:
                problems.append(
                    f"{where}: stages.{run.name}.set.{key} is also the axis '{axis}' (set it in one place only)"
                )
    if problems:
        raise _problems_error(problems, where)
    study = Study(
        name=name,
        source=where,
        description=description,
        params=params,
        axes=axes,
        controllers=controllers,
        runs=runs,
        metrics=metrics,
    )
    points = _build_points(study, problems)
    if problems:
        shown = problems[:MAX_PROBLEM_LINES]
        if len(problems) > MAX_PROBLEM_LINES:
            shown.append(f"{where}: ... and {len(problems) - MAX_PROBLEM_LINES} more problems at other points")
        raise ConfigError(
            shown[0] if len(problems) == 1 else f"{len(problems)} problems in the points of {where}", shown
        )
    return dataclasses.replace(study, points=tuple(points))


def _params_spec(spec: str, base_dir: Path) -> str:
    """A set name as is; a file relative to the study file's folder, made absolute (tasks run elsewhere)."""
    if "/" in spec or "\\" in spec or spec.endswith((".yaml", ".yml")):
        p = Path(spec)
        return str(p if p.is_absolute() else (base_dir / p).resolve())
    return spec


def _validate_axes(raw, where, params, problems) -> tuple[tuple[str, tuple], ...]:
    from acrobotctl.config import load_params
    from acrobotctl.options import OPTIONS

    if raw is None:
        return ()
    if not isinstance(raw, dict) or not raw:
        problems.append(f"{where}: key 'axes' = {short_repr(raw)} must be a mapping of KEY to a list of values")
        return ()
    out = []
    total = 1
    for key, values in raw.items():
        at = f"{where}: axes.{short_repr(key).strip(chr(39))}"
        if not isinstance(values, list) or not values:
            problems.append(f"{at} = {short_repr(values)} must be a non-empty list of values")
            continue
        if len(values) > MAX_AXIS_VALUES:
            problems.append(f"{at} has {len(values)} values; at most {MAX_AXIS_VALUES} per axis")
            continue
        if not isinstance(key, str):
            problems.append(f"{at}: the axis must be a key (params, {', '.join(PHYSICAL_KEYS)}, or STAGE.KEY)")
            continue
        total *= len(values)
        ok = True
        if key == "params":
            for i, v in enumerate(values):
                if not isinstance(v, str):
                    problems.append(f"{at}[{i}] = {short_repr(v)} must name a parameter set")
                    ok = False
                    continue
                try:
                    load_params(_params_spec(v, Path(where).resolve().parent))
                except ConfigError as exc:
                    problems.extend(f"{at}[{i}]: {line}" for line in exc.problems)
                    ok = False
        elif key in PHYSICAL_KEYS:
            for i, v in enumerate(values):
                if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                    problems.append(f"{at}[{i}] = {short_repr(v)} must be a positive finite number")
                    ok = False
        else:
            stage, dot, option = key.partition(".")
            if not dot or stage not in OPTIONS or stage == "report":
                stages = ", ".join(s for s in OPTIONS if s != "report")
                problems.append(
                    f"{at}: unknown axis (use params, {', '.join(PHYSICAL_KEYS)}, or STAGE.KEY with STAGE one of {stages})"
                )
                continue
            cls = OPTIONS[stage]
            if option not in cls.keys():
                problems.append(f"{at}: unknown option '{key}' (allowed: {', '.join(cls.keys()) or 'none'})")
                continue
            for i, v in enumerate(values):
                found: list[str] = []
                cls.parse({option: (v, f"{at}[{i}]")}, found)
                problems.extend(found)
                ok = ok and not found
        if ok:
            seen = {}
            for i, v in enumerate(values):
                canon = _canonical_value(key, v)
                if canon in seen:
                    problems.append(f"{at}[{i}] = {short_repr(v)} repeats value [{seen[canon]}] (each value once)")
                seen.setdefault(canon, i)
        out.append((key, tuple(values)))
    if total > MAX_POINTS:
        sizes = " x ".join(str(len(v)) for v in raw.values() if isinstance(v, list))
        problems.append(
            f"{where}: axes: the product has {total} points ({sizes}); at most {MAX_POINTS} "
            "(split the study, or use fewer values per axis)"
        )
    return tuple(out)


def _canonical_value(key: str, value) -> str:
    """The value as it enters the configuration (poles sorted, numbers as floats), for duplicate detection."""
    from acrobotctl.artifacts import canonical_json
    from acrobotctl.options import OPTIONS

    stage, dot, option = key.partition(".")
    if dot and stage in OPTIONS:
        field_ = {f.name: f for f in dataclasses.fields(OPTIONS[stage])}[option]
        try:
            value = field_.metadata["check"](value)
        except ValueError:
            pass
    elif key in PHYSICAL_KEYS:
        value = float(value)
    return canonical_json(value)


def _validate_runs(raw, where, stages, OPTIONS, problems) -> tuple[Run, ...]:
    if raw is None:
        return ()
    if isinstance(raw, list):  # the short form: a list of stage names
        raw = {s: {} if isinstance(s, str) else s for s in raw} if all(isinstance(s, str) for s in raw) else raw
    if not isinstance(raw, dict) or not raw:
        problems.append(
            f"{where}: key 'stages' = {short_repr(raw)} must map run names to {{stage, set}} (or list stages)"
        )
        return ()
    out = []
    for name, spec in raw.items():
        at = f"{where}: stages.{short_repr(name).strip(chr(39))}"
        if not (isinstance(name, str) and NAME.fullmatch(name)):
            problems.append(
                f"{at}: a run name must be 1 to 64 ASCII letters, digits, '_', '+', '-', starting with a letter"
            )
            continue
        spec = {} if spec is None else spec
        if not isinstance(spec, dict):
            problems.append(f"{at} = {short_repr(spec)} must be a mapping with 'stage' and optional 'set'")
            continue
        for k in sorted(set(map(str, spec)) - {"stage", "set"}):
            problems.append(f"{at}: unknown key {short_repr(k)} (allowed: stage, set)")
        stage = spec.get("stage", name)
        if stage not in stages:
            problems.append(f"{at}.stage = {short_repr(stage)} must be a stage: {', '.join(stages)}")
            continue
        options = spec.get("set") or {}
        if not isinstance(options, dict):
            problems.append(f"{at}.set = {short_repr(options)} must be a mapping of {stage} options")
            continue
        cls = OPTIONS[stage]
        found: list[str] = []
        cls.parse({str(k): (v, f"{at}.set.{k}") for k, v in options.items()}, found)
        problems.extend(found)
        out.append(Run(name, stage, {str(k): v for k, v in options.items()}))
    return tuple(out)


def _validate_metrics(raw, where, runs, has_controllers, problems) -> tuple[Metric, ...]:
    from acrobotctl.artifact_types import ARTIFACTS

    if raw is None:
        return ()
    if not isinstance(raw, dict) or not raw:
        problems.append(f"{where}: key 'metrics' = {short_repr(raw)} must map metric names to RUN.PATH")
        return ()
    by_name = {r.name: r for r in runs}
    out = []
    for name, path in raw.items():
        at = f"{where}: metrics.{short_repr(name).strip(chr(39))}"
        if not (isinstance(name, str) and NAME.fullmatch(name)):
            problems.append(
                f"{at}: a metric name must be 1 to 64 ASCII letters, digits, '_', '+', '-', starting with a letter"
            )
            continue
        if name in ("point", "controller"):
            problems.append(f"{at}: '{name}' is a column of the table already; choose another name")
            continue
        if not isinstance(path, str) or "." not in path or len(path) > 500:
            problems.append(f"{at} = {short_repr(path)} must be RUN.PATH, e.g. roa.grid.area.{{controller}}")
            continue
        parts = tuple(path.split("."))
        if any(not p for p in parts) or any(("{" in p or "}" in p) and p != PLACEHOLDER for p in parts):
            problems.append(f"{at} = {short_repr(path)}: each part is a key, an index or {PLACEHOLDER}")
            continue
        run = by_name.get(parts[0])
        if run is None:
            problems.append(
                f"{at} = {short_repr(path)}: no run named {short_repr(parts[0])} (runs: {', '.join(by_name)})"
            )
            continue
        fields = [f.name for f in dataclasses.fields(ARTIFACTS[run.stage])]
        if parts[1] not in fields:
            problems.append(
                f"{at} = {short_repr(path)}: the {run.stage} artifact has no key {short_repr(parts[1])} "
                f"(keys: {', '.join(sorted(fields))})"
            )
            continue
        if PLACEHOLDER in parts and not has_controllers:
            problems.append(f"{at} = {short_repr(path)} names {PLACEHOLDER}: give the study a 'controllers' list")
            continue
        out.append(Metric(name, parts[0], parts[1:]))
    return tuple(out)


def _build_points(study: Study, problems: list[str]) -> list[Point]:
    """Every point of the product, its configuration resolved and each run's key computable."""
    points = []
    names = study.axis_names
    for index, values in enumerate(itertools.product(*(v for _, v in study.axes))):
        spec, physical, sets = study.params, {}, {}
        for key, value in zip(names, values, strict=True):
            if key == "params":
                spec = _params_spec(value, Path(study.source).resolve().parent)
            elif key in PHYSICAL_KEYS:
                physical[key] = float(value)
            else:
                stage, _, option = key.partition(".")
                sets.setdefault(stage, {})[option] = value
        point = Point(index, tuple(values), spec, physical, sets)
        try:
            for run in study.runs:
                _run_config(point, run, study.controllers)
        except AcrobotctlError as exc:
            lines = getattr(exc, "problems", None) or [str(exc)]
            label = ", ".join(f"{k}={short_repr(v)}" for k, v in zip(names, values, strict=True))
            problems.extend(f"{study.source}: point {index} ({label}): {line}" for line in lines)
        points.append(point)
    return points


_PARAMS: dict = {}


def _point_params(point: Point):
    """The point's parameter set: the base set with the axes' physical parameters (validated)."""
    from acrobotctl.config import load_params, validate_params

    if point.params_spec not in _PARAMS:
        _PARAMS[point.params_spec] = load_params(point.params_spec)
    base = _PARAMS[point.params_spec]
    if not point.physical:
        return base
    values = {**base.physical(), **point.physical}
    validate_params(values, name=base.name, where=f"{base.source} with {', '.join(point.physical)} from the axes")
    return dataclasses.replace(base, **values)


def point_config(point: Point):
    """The point's configuration: its parameter set, every stage's options with the axes' values.

    Parameters
    ----------
    point : Point
        A point of the study.

    Returns
    -------
    Config
        The configuration (the axes' values validated like ``--set``).
    """
    from acrobotctl.options import resolve

    config = resolve(_point_params(point), flags={})
    for stage, changes in point.sets.items():
        config = config.with_options(stage, **changes)
    return config


def run_options(run: Run, controllers: tuple[str, ...]) -> dict:
    """The run's own options: its ``set``, and the study's controllers where the stage has that option.

    Parameters
    ----------
    run : Run
        A stage run of the study.
    controllers : tuple of str
        The study's controllers; empty means the stage's default.

    Returns
    -------
    dict
        Option name -> raw value, for ``Runner.run``.
    """
    from acrobotctl.options import OPTIONS

    options = dict(run.options)
    if controllers and "controllers" in OPTIONS[run.stage].keys() and "controllers" not in options:
        options["controllers"] = list(controllers)
    return options


def _run_config(point: Point, run: Run, controllers: tuple[str, ...]):
    """The configuration one run of a point uses (what ``Runner.run(stage, options)`` makes of it)."""
    config = point_config(point)
    options = run_options(run, controllers)
    if options:
        config = config.with_options(run.stage, **options)
    config.resolved(run.stage)  # simulate: the scenario exists, the limits hold
    return config


# ------------------------------------------------------------------------------------- a point


@dataclass
class PointResult:
    """What a task sends back: the metric values of its rows and what the runner did."""

    index: int
    values: dict  # {metric: value} or {controller: {metric: value}}
    computed: int = 0
    reused: int = 0
    seconds: float = 0.0


@dataclass
class SweepResult:
    """Every point's result in point order; stage runs computed and reused in all; wall time [s]."""

    points: list[PointResult]
    computed: int
    reused: int
    seconds: float


def metric_value(artifact: dict, path: tuple[str, ...], where: str) -> float:
    """The number at ``path`` in an artifact's JSON (null: nan; a bool: 0 or 1).

    Parameters
    ----------
    artifact : dict
        An artifact's JSON data.
    path : tuple of str
        Keys, or list indices as digits (negative from the end).
    where : str
        The metric, for messages.

    Returns
    -------
    float
        The value; nan for null, 0.0 or 1.0 for a bool.

    Raises
    ------
    StageError
        If the path is not in the artifact or the value is not a number.
    """
    node: Any = artifact
    for i, part in enumerate(path):
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.lstrip("-").isdigit() and -len(node) <= int(part) < len(node):
            node = node[int(part)]
        else:
            have = (
                ", ".join(sorted(map(str, node))[:12])
                if isinstance(node, dict)
                else f"a list of {len(node)}"
                if isinstance(node, list)
                else short_repr(node)
            )
            raise StageError(f"{where}: no {'.'.join(path[: i + 1])} in the artifact (there: {have})")
    if node is None:
        return math.nan
    if isinstance(node, bool):
        return float(node)
    if isinstance(node, (int, float)):
        return float(node)
    raise StageError(f"{where}: {'.'.join(path)} is {short_repr(node)}, not a number")


def run_point(study: Study, point: Point, results: str | Path, *, threads: int | None = None) -> PointResult:
    """Run every stage run of one point through the cached pipeline and read its metrics.

    Parameters
    ----------
    study : Study
        The validated study.
    point : Point
        The point.
    results : str or Path
        The results directory.
    threads : int, optional
        Threads for the integrator and numba in this process; None leaves them.

    Returns
    -------
    PointResult
        The metric values, the stage runs computed and reused, and the wall time [s].

    Raises
    ------
    AcrobotctlError
        If a stage fails or a metric cannot be read.
    """
    from acrobotctl.pipeline import Runner, Store

    if threads is not None:
        set_threads(threads)
    started = time.perf_counter()
    config = point_config(point)
    runner = Runner(config=config, store=Store(Path(results), config.params.name))  # one memo for the runs
    artifacts = {run.name: runner.run(run.stage, run_options(run, study.controllers)).to_dict() for run in study.runs}
    computed, reused = len(runner.computed), len(runner.reused)
    where = f"{study.source}: point {point.index}"

    def read(metric: Metric, controller: str | None) -> float:
        path = tuple(controller if p == PLACEHOLDER else p for p in metric.path)
        return metric_value(artifacts[metric.run], path, f"{where}: metric {metric.name}")

    if study.per_controller:
        values = {c: {m.name: read(m, c) for m in study.metrics} for c in study.controllers}
    else:
        values = {m.name: read(m, None) for m in study.metrics}
    return PointResult(point.index, values, computed, reused, time.perf_counter() - started)


def set_threads(threads: int) -> None:
    """The integrator's threads and numba's for this process (a Dask worker: distributed sets neither).

    Parameters
    ----------
    threads : int
        Threads (numba's capped at what it was started with).
    """
    from acrobotctl.integrate import set_workers

    set_workers(threads)
    try:
        import numba

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    except (ImportError, ValueError):
        pass


def _task(study: Study, point: Point, results: str, threads: int, after: list) -> PointResult:
    """A Dask task: one point (module level, so a worker process imports it by name); ``after``: the
    results of the shared upstream tasks it waits for."""
    return run_point(study, point, results, threads=threads)


def _upstream_task(
    study: Study, point: Point, stage: str, options: dict, results: str, threads: int, after: list
) -> tuple[int, int]:
    """A Dask task: one stage run shared by several points, computed once before them."""
    from acrobotctl.pipeline import Runner, Store

    set_threads(threads)
    config = point_config(point)
    runner = Runner(config=config, store=Store(Path(results), config.params.name))
    runner.run(stage, options)
    return len(runner.computed), len(runner.reused)


def shared_runs(study: Study) -> list[tuple[str, str, Point, dict, list[tuple[str, str]]]]:
    """Stage runs that two or more points share (an upstream ``synthesize``, or a run no axis changes),
    in pipeline order: (stage, key, a point that uses it, the run's options, the shared (stage, key) it
    needs). Computed first, once each, so that two workers do not compute one artifact at the same time
    (which would be safe, only wasted).

    Parameters
    ----------
    study : Study
        The validated study.

    Returns
    -------
    list of (str, str, Point, dict, list of (str, str))
        The shared runs in pipeline order, then by key.
    """
    from acrobotctl.pipeline import STAGES, stage_key

    users: dict[tuple[str, str], set[int]] = {}
    first: dict[tuple[str, str], tuple[Point, dict]] = {}
    needs: dict[tuple[str, str], list[tuple[str, str]]] = {}

    def visit(name: str, config, point: Point, options: dict) -> tuple[str, str]:
        key = (name, stage_key(name, config))
        ups = [visit(up, config, point, {}) for up in STAGES[name].inputs.values()]
        if key not in needs:
            needs[key], first[key] = ups, (point, options)
        users.setdefault(key, set()).add(point.index)
        return key

    for point in study.points:
        for run in study.runs:
            visit(run.stage, _run_config(point, run, study.controllers), point, run_options(run, study.controllers))
    order = list(STAGES)
    shared = sorted((k for k, u in users.items() if len(u) >= 2), key=lambda k: (order.index(k[0]), k[1]))
    keep = set(shared)
    return [(st, key, *first[(st, key)], [n for n in needs[(st, key)] if n in keep]) for st, key in shared]


def _point_needs(study: Study, point: Point, shared: dict) -> list:
    """The shared runs' tasks one point waits for."""
    from acrobotctl.pipeline import STAGES, stage_key

    out, seen = [], set()

    def visit(name, config):
        key = (name, stage_key(name, config))
        if key in shared and key not in seen:
            seen.add(key)
            out.append(shared[key])
        for up in STAGES[name].inputs.values():
            visit(up, config)

    for run in study.runs:
        visit(run.stage, _run_config(point, run, study.controllers))
    return out


# ------------------------------------------------------------------------------------ execution


@dataclass
class Progress:
    """Points done / total and an ETA, redrawn on one stderr line (off when not a terminal)."""

    total: int
    write: Callable[[str], None] | None
    started: float = field(default_factory=time.perf_counter)
    done: int = 0
    shown: bool = False

    def step(self, n: int = 1) -> None:
        """Count points done and redraw the line.

        Parameters
        ----------
        n : int, default 1
            Points just finished.
        """
        self.done += n
        if self.write is None:
            return
        elapsed = time.perf_counter() - self.started
        eta = elapsed / self.done * (self.total - self.done) if self.done else math.nan
        eta_text = _clock(eta) if math.isfinite(eta) else "--:--"
        self.write(f"\rsweep: {self.done}/{self.total} points  {_clock(elapsed)} elapsed  ETA {eta_text} ")
        self.shown = True

    def close(self) -> None:
        if self.write is not None and self.shown:
            self.write("\n")


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60:02d}:{s % 60:02d}"


def scheduler_address(scheduler: str | None) -> str:
    """'none' (in process), 'local' (a LocalCluster) or an address; None: $DASK_SCHEDULER_ADDRESS or local.

    Parameters
    ----------
    scheduler : str or None
        ``none``, ``local`` or a scheduler's address; None or blank means ``$DASK_SCHEDULER_ADDRESS``, else ``local``.

    Returns
    -------
    str
        The stripped choice.
    """
    if scheduler is None or not str(scheduler).strip():
        scheduler = os.environ.get("DASK_SCHEDULER_ADDRESS", "").strip() or "local"
    return str(scheduler).strip()


def run_points(
    study: Study,
    results: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[str], None] | None = None,
    log: Callable[[str], None] = lambda m: None,
) -> SweepResult:
    """Run every point; the points' results in point order, and what was computed or reused.

    Parameters
    ----------
    study : Study
        From :func:`load_study`.
    results : str or Path
        The results folder (shared by every worker).
    scheduler : str, optional
        ``none``: in this process; ``local``: a new ``LocalCluster`` of ``workers`` single-threaded
        worker processes (default: one per core); an address (``tcp://host:8786``): that cluster.
        Default: ``$DASK_SCHEDULER_ADDRESS``, else ``local``.
    workers : int, optional
        Worker processes of the LocalCluster.
    progress : callable, optional
        Receives the progress line (None: no progress).

    Raises
    ------
    StageError
        When points failed (each one line); the other points are finished and cached first.
    """
    address = scheduler_address(scheduler)
    results = str(Path(results).resolve())
    started = time.perf_counter()
    bar = Progress(len(study.points), progress)
    tally = [0, 0]  # stage runs computed, reused by the shared tasks
    out: dict[int, PointResult] = {}
    failures: list[str] = []
    try:
        if address == "none":
            for point in study.points:
                try:
                    out[point.index] = run_point(study, point, results)
                except (AcrobotctlError, ArithmeticError, ValueError) as exc:
                    failures.append(f"point {point.index}: {exc}")
                bar.step()
        else:
            _run_dask(study, results, address, workers, bar, out, failures, log, tally)
    finally:
        bar.close()
    if failures:
        raise _failed(failures, study)
    points = [out[p.index] for p in study.points]
    return SweepResult(
        points=points,
        computed=tally[0] + sum(r.computed for r in points),
        reused=tally[1] + sum(r.reused for r in points),
        seconds=time.perf_counter() - started,
    )


def _failed(failures: list[str], study: Study) -> StageError:
    exc = StageError(
        f"{len(failures)} of {len(study.points)} points failed (the others are cached; no table written): "
        + "; ".join(failures[:5])
        + (f"; ... and {len(failures) - 5} more" if len(failures) > 5 else "")
    )
    return exc


def _run_dask(study, results, address, workers, bar, out, failures, log, tally) -> None:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError as exc:  # pragma: no cover - a dependency
        raise ConfigError(
            f"--scheduler {address}: Dask distributed is not importable ({exc}); use --scheduler none"
        ) from None
    from acrobotctl.integrate import default_workers

    cluster = None
    try:
        if address == "local":
            n = workers or default_workers()
            cluster = LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=50
            )
            client = Client(cluster)
            log(f"sweep: a local Dask cluster of {n} worker process(es), 1 thread each")
        else:
            try:
                client = Client(address, timeout="10s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise ConfigError(f"--scheduler {address}: cannot connect to a Dask scheduler there ({exc})") from None
            log(f"sweep: Dask scheduler {address}")
        with client:
            # One task per worker thread, so each task's integrator and numba use one thread: the cluster
            # is sized by its workers and threads, and no task oversubscribes the cores.
            per_task = 1
            tag = f"acrobotctl-sweep-{study.name}-{os.getpid()}-{time.time_ns()}"
            lite = dataclasses.replace(study, points=())  # what a task needs: not every other point
            shared: dict[tuple[str, str], Any] = {}
            for stage, key, point, options, needs in shared_runs(study):
                shared[(stage, key)] = client.submit(
                    _upstream_task,
                    lite,
                    point,
                    stage,
                    options,
                    results,
                    per_task,
                    [shared[n] for n in needs],
                    key=f"{tag}-{stage}-{key[:16]}",
                    pure=False,
                )
            futures = {}
            for point in study.points:
                fut = client.submit(
                    _task,
                    lite,
                    point,
                    results,
                    per_task,
                    _point_needs(study, point, shared),
                    key=f"{tag}-point-{point.index}",
                    pure=False,
                )
                futures[fut] = point.index
            for fut in as_completed(futures):
                index = futures[fut]
                try:
                    out[index] = fut.result()
                except (AcrobotctlError, ArithmeticError, ValueError) as exc:
                    failures.append(f"point {index}: {exc}")
                except Exception as exc:  # a worker lost (KilledWorker), a task cancelled: that point failed
                    failures.append(f"point {index}: {type(exc).__name__}: {str(exc)[:200]}")
                bar.step()
            for fut in shared.values():
                if fut.status == "finished":
                    computed, reused = fut.result()
                    tally[0] += computed
                    tally[1] += reused
    finally:
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------------------------- table


def format_cell(value: Any, key: str = "") -> str:
    """A table cell: numbers by format_float (6 significant digits), poles as a+bj, lists space-separated.

    Parameters
    ----------
    value : Any
        A raw cell value; None prints as ``nan``.
    key : str, optional
        The column's key; one ending in ``.poles`` is read as a list of poles.

    Returns
    -------
    str
        The cell text.
    """
    from acrobotctl.report.formatting import format_float

    if key.endswith(".poles"):
        from acrobotctl.options import poles

        return " ".join(_fmt_pole(re_, im) for re_, im in poles(value))
    if value is None:
        return "nan"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return format_float(value, sig=SIG)
    if isinstance(value, (list, tuple)):
        return " ".join(format_cell(v) for v in value)
    return str(value)


def _fmt_pole(re_: float, im: float) -> str:
    from acrobotctl.report.formatting import format_float

    if im == 0:
        return format_float(re_, sig=SIG)
    return f"{format_float(re_, sig=SIG)}{'+' if im > 0 else '-'}{format_float(abs(im), sig=SIG)}j"


def table_rows(study: Study, results: list[PointResult]) -> tuple[list[str], list[list[Any]]]:
    """(header, rows of raw values): point, the axes, controller (when per controller), the metrics.

    Parameters
    ----------
    study : Study
        The validated study.
    results : list of PointResult
        The points' results, in point order.

    Returns
    -------
    (list of str, list of list)
        The header and one row per point (per point and controller when the study is per controller).
    """
    header = (
        ["point", *study.axis_names]
        + (["controller"] if study.per_controller else [])
        + [m.name for m in study.metrics]
    )
    rows = []
    for point, res in zip(study.points, results, strict=True):
        if study.per_controller:
            for c in study.controllers:
                rows.append([point.index, *point.values, c, *(res.values[c][m.name] for m in study.metrics)])
        else:
            rows.append([point.index, *point.values, *(res.values[m.name] for m in study.metrics)])
    return header, rows


def to_csv(study: Study, header: list[str], rows: list[list[Any]]) -> str:
    """The tidy CSV: a header, one line per row, '\\n' endings, fixed number formatting.

    Parameters
    ----------
    study : Study
        The validated study.
    header : list of str
        The column names (see `table_rows`).
    rows : list of list
        The rows of raw values.

    Returns
    -------
    str
        The CSV text.
    """
    import csv
    import io

    from acrobotctl.report.tables import csv_text_cell

    keys = (
        ["point", *study.axis_names]
        + (["controller"] if study.per_controller else [])
        + [m.name for m in study.metrics]
    )
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([csv_text_cell(h) for h in header])
    for row in rows:
        writer.writerow(
            [
                csv_text_cell(format_cell(v, k)) if isinstance(v, str) else format_cell(v, k)
                for v, k in zip(row, keys, strict=True)
            ]
        )
    return buf.getvalue()


def pyarrow_available() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def to_parquet_bytes(study: Study, header: list[str], rows: list[list[Any]]) -> bytes:
    """The same table as Parquet: axes as the CSV's text, metrics as float64, point as int64.

    Parameters
    ----------
    study : Study
        The validated study.
    header : list of str
        The column names (see `table_rows`).
    rows : list of list
        The rows of raw values.

    Returns
    -------
    bytes
        A zstd-compressed Parquet file.
    """
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    n_axes = 1 + len(study.axes) + (1 if study.per_controller else 0)
    keys = ["point", *study.axis_names] + (["controller"] if study.per_controller else [])
    columns = {}
    for j, name in enumerate(header):
        col = [r[j] for r in rows]
        if j == 0:
            columns[name] = pa.array(col, type=pa.int64())
        elif j < n_axes:
            columns[name] = pa.array([format_cell(v, keys[j]) for v in col], type=pa.string())
        else:
            columns[name] = pa.array(col, type=pa.float64())
    buf = io.BytesIO()
    pq.write_table(pa.table(columns), buf, compression="zstd")
    return buf.getvalue()


# ---------------------------------------------------------------------------------- the outputs

MARK_FILE = ".acrobotctl-sweep"
MARK_TEXT = (
    "This folder was written by `acrobotctl sweep`. The command rewrites its own files here (table.csv,\n"
    "table.parquet, report.html, report.pdf, figures/) and never removes anything else.\n"
)
OUTPUT_FILES = ("table.csv", "table.parquet", "report.html", "report.pdf")


def check_out(out: Path) -> None:
    """Refuse (ConfigError, exit 2) an output folder that is a file, or holds files but not our mark.

    Parameters
    ----------
    out : Path
        The output folder (``--out``).

    Raises
    ------
    ConfigError
        If ``out`` is a file, cannot be listed, or holds sweep output files without the mark.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: is a file, not a folder")
    if out.is_dir() and not (out / MARK_FILE).is_file():
        try:
            entries = [e for e in os.listdir(out) if not e.startswith(".")]
        except OSError as exc:
            raise ConfigError(f"--out {out}: cannot list the folder ({exc.strerror or exc})") from None
        ours = [e for e in entries if e in OUTPUT_FILES or e == "figures"]
        if ours:
            raise ConfigError(
                f"--out {out}: holds {', '.join(sorted(ours))} not written by acrobotctl sweep (no {MARK_FILE}); "
                "the sweep would overwrite them: choose a new or empty folder"
            )


def _write(path: Path, data: str | bytes) -> None:
    """Atomic: a temporary beside the target (named after this process), then a rename."""
    import tempfile

    from acrobotctl import leftovers
    from acrobotctl.errors import CacheError

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.{leftovers.tag()}.", suffix=".tmp", dir=path.parent)
        try:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
            with os.fdopen(fd, "wb") as fh:
                fh.write(data.encode("utf-8") if isinstance(data, str) else data)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise
    except OSError as exc:
        raise CacheError(f"cannot write {path}: {exc.strerror or exc}") from None


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", text)


def _numeric_axis(study: Study, key: str) -> bool:
    values = dict(study.axes)[key]
    return not key.endswith(".poles") and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def figure(study: Study, header: list[str], rows: list[list[Any]], metric: str, axis: str):
    """One metric against one axis: a marker per row, a line per controller (and set) through the points.

    Parameters
    ----------
    study : Study
        The validated study.
    header : list of str
        The column names (see `table_rows`).
    rows : list of list
        The rows of raw values.
    metric : str
        The metric's column.
    axis : str
        The axis' column.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    import numpy as np

    from acrobotctl.report.figures import controller_style, new_figure

    j_axis, j_metric = header.index(axis), header.index(metric)
    values = dict(study.axes)[axis]
    labels = [format_cell(v, axis) for v in values]
    numeric = _numeric_axis(study, axis)
    position = {lab: (float(v) if numeric else float(i)) for i, (lab, v) in enumerate(zip(labels, values, strict=True))}
    j_ctrl = header.index("controller") if study.per_controller else None
    controllers = list(study.controllers)
    others = [k for k, vals in study.axes if k != axis and len(vals) > 1]  # one value: not a distinction
    height = 2.6 if numeric or max(len(lab) for lab in labels) < 12 else 3.4
    fig, axes = new_figure(height)
    ax = axes[0][0]
    series: dict[tuple, list[tuple[float, float]]] = {}
    for row in rows:
        key = (row[j_ctrl] if j_ctrl is not None else "", *(format_cell(row[header.index(k)], k) for k in others))
        series.setdefault(key, []).append((position[format_cell(row[j_axis], axis)], row[j_metric]))
    rank = {c: i for i, c in enumerate(controllers)}
    for n, (key, pts) in enumerate(sorted(series.items(), key=lambda kv: (rank.get(kv[0][0], -1), kv[0][1:]))):
        pts.sort()
        x = np.array([p[0] for p in pts])
        y = np.array([p[1] for p in pts], dtype=float)
        style = controller_style(key[0], controllers) if key[0] else {"color": "#444444", "linestyle": "-"}
        label = (
            ", ".join([key[0]] * bool(key[0]) + [f"{k}={v}" for k, v in zip(others, key[1:], strict=True)]) or metric
        )
        ax.plot(
            x,
            y,
            marker="os^vD<>"[n % 7] if len(series) <= 12 else "o",
            markersize=3.5,
            color=style["color"],
            linestyle=style["linestyle"],
            linewidth=1.0,
            label=label if len(series) <= 12 else None,
        )
    if not numeric:
        ax.set_xticks([position[lab] for lab in labels])
        ax.set_xticklabels(
            labels, rotation=45 if height > 2.6 else 0, ha="right" if height > 2.6 else "center", fontsize=7
        )
    ax.set_xlabel(axis)
    ax.set_ylabel(metric)
    if len(series) > 1 and len(series) <= 12:
        ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), frameon=False, fontsize=7)
    return fig


def write_outputs(
    study: Study, results: list[PointResult] | SweepResult, out: Path, *, formats: tuple[str, ...] = ("html", "pdf")
) -> list[Path]:
    """The table (CSV; Parquet when pyarrow is importable), one figure per metric and axis, the report.

    Every file is written atomically; nothing in ``out`` is removed. Returns the paths written.

    Parameters
    ----------
    study : Study
        The validated study.
    results : list of PointResult or SweepResult
        The points' results, in point order.
    out : Path
        The output folder (created if missing).
    formats : tuple of str, default ("html", "pdf")
        Documents to write; empty writes only the tables.

    Returns
    -------
    list of Path
        The files written (not the mark, not the figures).

    Raises
    ------
    ConfigError
        If ``out`` is refused (see `check_out`).
    CacheError
        If a file cannot be written.
    """
    out = Path(out)
    check_out(out)
    results = results.points if isinstance(results, SweepResult) else results
    header, rows = table_rows(study, results)
    written = []
    out.mkdir(parents=True, exist_ok=True)
    if not (out / MARK_FILE).is_file():
        _write(out / MARK_FILE, MARK_TEXT)
    _write(out / "table.csv", to_csv(study, header, rows))
    written.append(out / "table.csv")
    if pyarrow_available():
        _write(out / "table.parquet", to_parquet_bytes(study, header, rows))
        written.append(out / "table.parquet")
    if not formats:
        return written
    import io

    from acrobotctl.report.figures import save_svg

    figures = []
    for metric in study.metrics:
        for axis in [k for k, vals in study.axes if len(vals) > 1]:  # an axis of one value has nothing to show
            fig = figure(study, header, rows, metric.name, axis)
            buf = io.BytesIO()
            save_svg(fig, buf)
            name = f"figures/{_slug(metric.name)}--{_slug(axis)}.svg"
            _write(out / name, buf.getvalue())
            figures.append({"file": name, "metric": metric.name, "axis": axis})
    html = render_html(study, header, rows, results, figures)
    if "html" in formats:
        _write(out / "report.html", html)
        written.append(out / "report.html")
    if "pdf" in formats:
        _write_pdf(out, html)
        written.append(out / "report.pdf")
    return written


def render_html(study: Study, header, rows, results, figures) -> str:
    """The sweep's HTML report.

    Parameters
    ----------
    study : Study
        The validated study.
    header : list of str
        The column names (see `table_rows`).
    rows : list of list
        The rows of raw values.
    results : list of PointResult
        The points' results, in point order.
    figures : list of dict
        ``file``, ``metric`` and ``axis`` of each figure written.

    Returns
    -------
    str
        The HTML document.
    """
    from acrobotctl import __version__
    from acrobotctl.report.render import environment, source_date

    env = environment()
    css = env.loader.get_source(env, "report.css")[0]
    keys = (
        ["point", *study.axis_names]
        + (["controller"] if study.per_controller else [])
        + [m.name for m in study.metrics]
    )
    cells = [[format_cell(v, k) for v, k in zip(row, keys, strict=True)] for row in rows]
    return env.get_template("sweep.html.j2").render(
        css=css,
        study=study,
        header=header,
        cells=cells,
        figures=figures,
        metrics=[(m.name, ".".join((m.run, *m.path))) for m in study.metrics],
        runs=[(r.name, r.stage, ", ".join(f"{k}={format_cell(v)}" for k, v in r.options.items())) for r in study.runs],
        axes=[(k, ", ".join(format_cell(v, k) for v in vals)) for k, vals in study.axes],
        n_points=len(study.points),
        version=__version__,
        source_date=source_date(),
    )


def _write_pdf(out: Path, html: str) -> None:
    """WeasyPrint from a temporary HTML beside the report (figures resolve relative to it), renamed into place."""
    import tempfile

    from acrobotctl import leftovers
    from acrobotctl.report.render import write_pdf

    fd, tmp_html = tempfile.mkstemp(prefix=f".report.html.{leftovers.tag()}.", suffix=".tmp", dir=out)
    os.close(fd)
    fd, tmp_pdf = tempfile.mkstemp(prefix=f".report.pdf.{leftovers.tag()}.", suffix=".tmp", dir=out)
    os.close(fd)
    try:
        Path(tmp_html).write_text(html, encoding="utf-8", newline="\n")
        write_pdf(Path(tmp_html), Path(tmp_pdf))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp_pdf, 0o666 & ~umask)
        os.replace(tmp_pdf, out / "report.pdf")
    finally:
        for t in (tmp_html, tmp_pdf):
            if os.path.exists(t):
                os.unlink(t)
