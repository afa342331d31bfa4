"""Parameter sets: the memo's Table 1 as validated, frozen objects.

A parameter set is a YAML file with the physical parameters ``l1, l2, m1, m2, g``
(SI units), an optional ``description`` and optional named simulation
``scenarios``. ``--params NAME`` looks for ``NAME.yaml`` among the shipped
configs (``configs/`` in a checkout, ``acrobotctl/configs`` when installed);
anything containing a path separator or ending in ``.yaml``/``.yml`` is a file.

Validation collects every problem before raising one :class:`ConfigError`, whose
lines each name the file, the key, the value and the constraint.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acrobotctl.errors import ConfigError

PHYSICAL_KEYS = ("l1", "l2", "m1", "m2", "g")
PHYSICAL_UNITS = {"l1": "m", "l2": "m", "m1": "kg", "m2": "kg", "g": "m/s^2"}
TOP_LEVEL_KEYS = set(PHYSICAL_KEYS) | {"description", "scenarios"}

# Fields of a scenario with their defaults; x0 is (theta1, theta2, theta1dot, theta2dot).
SCENARIO_DEFAULTS: dict[str, Any] = {
    "x0": [0.0, 0.0, 0.0, 0.0],
    "amplitude": 0.0,
    "omega": 1.0,
    "offset": 0.0,
    "t_final": 10.0,
    "dt": 0.02,
    "description": "",
    "figure": "",
}


@dataclass(frozen=True)
class Scenario:
    """A closed-loop simulation: initial state and reference y_d = amplitude sin(omega t) + offset."""

    name: str
    x0: tuple[float, float, float, float]
    amplitude: float
    omega: float
    offset: float
    t_final: float
    dt: float
    description: str = ""
    figure: str = ""

    def canonical(self) -> dict:
        return {
            "name": self.name,
            "x0": list(self.x0),
            "amplitude": self.amplitude,
            "omega": self.omega,
            "offset": self.offset,
            "t_final": self.t_final,
            "dt": self.dt,
        }


@dataclass(frozen=True)
class Params:
    """One parameter set (Table 1). Lengths in m, masses in kg, g in m/s^2."""

    name: str
    l1: float
    l2: float
    m1: float
    m2: float
    g: float
    description: str = ""
    source: str = ""
    scenarios: dict[str, Scenario] = field(default_factory=dict)

    def physical(self) -> dict[str, float]:
        """The five numbers that define the model; this is what stage keys hash."""
        return {k: float(getattr(self, k)) for k in PHYSICAL_KEYS}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def shipped_config_dirs() -> list[Path]:
    """Where named parameter sets live: the installed package data, then a checkout's configs/."""
    here = Path(__file__).resolve().parent
    dirs = [here / "configs", here.parent / "configs"]
    try:  # an editable install maps acrobotctl.configs onto the checkout's configs/
        from importlib.resources import files

        dirs.insert(0, Path(str(files("acrobotctl.configs"))))
    except (ModuleNotFoundError, TypeError, ValueError):
        pass
    unique = []
    for d in dirs:
        if d.is_dir() and d not in unique:
            unique.append(d)
    return unique


def available_params() -> list[str]:
    names = set()
    for d in shipped_config_dirs():
        names.update(p.stem for p in d.glob("*.yaml"))
    return sorted(names)


def resolve_params_path(spec: str) -> Path:
    """Turn ``--params`` into a file path: a shipped name or a path to a YAML file."""
    looks_like_path = "/" in spec or "\\" in spec or spec.endswith((".yaml", ".yml"))
    if looks_like_path:
        path = Path(spec)
        if not path.is_file():
            raise ConfigError(f"--params: no such file '{spec}'")
        return path
    for d in shipped_config_dirs():
        candidate = d / f"{spec}.yaml"
        if candidate.is_file():
            return candidate
    known = ", ".join(available_params()) or "none found"
    raise ConfigError(f"--params: unknown parameter set '{spec}' (shipped: {known}; or give a path to a .yaml file)")


MAX_NAME = 100  # characters of a set's name (it names RESULTS/<name>/ and reports/<name>/)


def params_name_for(path: Path) -> str:
    """The set's name, from its file name: the folder name under the results and reports folders.

    Every character other than ASCII letters, digits, ``-``, ``_`` and ``.`` becomes ``_``, and leading and
    trailing dots are dropped (no hidden folder, no ``.`` or ``..``). A name with no letter or digit left
    (``...yaml``, ``.yaml``, ``___.yaml``) or longer than MAX_NAME is refused (ConfigError, exit 2)."""
    import re

    stem = path.name
    for suffix in (".yaml", ".yml"):
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    name = re.sub(r"[^A-Za-z0-9._-]", "_", stem).strip(".")
    if not re.search(r"[A-Za-z0-9]", name):
        raise ConfigError(f"{path}: the file name gives no usable parameter-set name (it names the results and "
                          "report folders; use letters or digits, and '-', '_' or '.', e.g. myset.yaml)")
    if len(name) > MAX_NAME:
        raise ConfigError(f"{path}: the file name is too long for a parameter-set name ({len(name)} characters; "
                          f"at most {MAX_NAME})")
    return name


def load_params(spec: str = "balanced") -> Params:
    """Load and validate a parameter set by name or path; raise ConfigError listing every problem."""
    import yaml

    path = resolve_params_path(spec)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: cannot read the file ({exc})") from None
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{where}: YAML syntax error{at}: {problem}") from None
    return validate_params(raw, name=params_name_for(path), where=where)


def validate_params(raw: Any, *, name: str, where: str = "<params>") -> Params:
    """Check a parsed YAML mapping against the schema and build a Params."""
    problems: list[str] = []
    if not isinstance(raw, dict):
        got = "an empty file" if raw is None else type(raw).__name__
        raise ConfigError(f"{where}: expected a mapping with keys {', '.join(PHYSICAL_KEYS)}; got {got}")
    for key in sorted(set(map(str, raw)) - TOP_LEVEL_KEYS):
        allowed = ", ".join(sorted(TOP_LEVEL_KEYS))
        problems.append(f"{where}: unknown key '{key}' (allowed: {allowed})")
    values: dict[str, float] = {}
    for key in PHYSICAL_KEYS:
        if key not in raw:
            problems.append(f"{where}: missing key '{key}' (a positive number in {PHYSICAL_UNITS[key]})")
            continue
        value = raw[key]
        if not _is_number(value):
            problems.append(f"{where}: key '{key}' = {value!r} must be a number in {PHYSICAL_UNITS[key]}")
        elif not math.isfinite(value) or value <= 0:
            problems.append(f"{where}: key '{key}' = {value!r} must be positive and finite ({PHYSICAL_UNITS[key]})")
        else:
            values[key] = float(value)
    description = raw.get("description", "")
    if not isinstance(description, str):
        problems.append(f"{where}: key 'description' = {description!r} must be a string")
        description = ""
    scenarios = _validate_scenarios(raw.get("scenarios", {}), where, problems)
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in {where}", problems)
    return Params(name=name, description=description, source=where, scenarios=scenarios, **values)


def _validate_scenarios(raw: Any, where: str, problems: list[str]) -> dict[str, Scenario]:
    if raw in (None, {}):
        return {}
    if not isinstance(raw, dict):
        problems.append(f"{where}: key 'scenarios' = {raw!r} must be a mapping of name to scenario")
        return {}
    out = {}
    for sname, spec in raw.items():
        key = f"scenarios.{sname}"
        if not isinstance(spec, dict):
            problems.append(f"{where}: key '{key}' = {spec!r} must be a mapping")
            continue
        for k in sorted(set(map(str, spec)) - set(SCENARIO_DEFAULTS)):
            problems.append(f"{where}: unknown key '{key}.{k}' (allowed: {', '.join(sorted(SCENARIO_DEFAULTS))})")
        fields = {**SCENARIO_DEFAULTS, **spec}
        ok = True
        x0 = fields["x0"]
        if not (isinstance(x0, list) and len(x0) == 4 and all(_is_number(v) and math.isfinite(v) for v in x0)):
            problems.append(f"{where}: key '{key}.x0' = {x0!r} must be a list of 4 finite numbers (theta1, theta2, theta1dot, theta2dot)")
            ok = False
        for k in ("amplitude", "omega", "offset", "t_final", "dt"):
            v = fields[k]
            if not _is_number(v) or not math.isfinite(v):
                problems.append(f"{where}: key '{key}.{k}' = {v!r} must be a finite number")
                ok = False
            elif k in ("t_final", "dt") and v <= 0:
                problems.append(f"{where}: key '{key}.{k}' = {v!r} must be positive")
                ok = False
        if ok:
            out[str(sname)] = Scenario(
                name=str(sname), x0=tuple(float(v) for v in x0),
                amplitude=float(fields["amplitude"]), omega=float(fields["omega"]),
                offset=float(fields["offset"]), t_final=float(fields["t_final"]), dt=float(fields["dt"]),
                description=str(fields["description"]), figure=str(fields["figure"]),
            )
    return out
