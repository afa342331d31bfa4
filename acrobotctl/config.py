"""Parameter sets: the memo's Table 1 as validated, frozen objects.

A parameter set is a YAML file with the physical parameters ``l1, l2, m1, m2, g``
(SI units), an optional ``description`` and optional named simulation
``scenarios``. ``--params NAME`` looks for ``NAME.yaml`` among the shipped
configs (``configs/`` in a checkout, ``acrobotctl/configs`` when installed);
anything containing a path separator or ending in ``.yaml``/``.yml`` is a file.

Validation collects every problem before raising one :class:`ConfigError`, whose
lines each name the file, the key, the value and the constraint. Values are quoted
shortened (:func:`short_repr`), never in full.

The YAML reader (:class:`ParamsLoader`) is PyYAML's safe loader with three changes:
anchors and aliases are refused (an alias bomb would otherwise expand to gigabytes),
a key given twice in one mapping is an error, and ``1e-3`` is read as the number it
plainly is (YAML 1.1 wants ``1.0e-3`` and would read it as a string).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acrobotctl.errors import ConfigError

PHYSICAL_KEYS = ("l1", "l2", "m1", "m2", "g")
PHYSICAL_UNITS = {"l1": "m", "l2": "m", "m1": "kg", "m2": "kg", "g": "m/s^2"}
# A section per stage, named as the command, holds that stage's options (acrobotctl/options.py).
STAGE_SECTIONS = ("equilibrium", "controllability", "exact-check", "output", "synthesize", "simulate", "roa", "report")
TOP_LEVEL_KEYS = set(PHYSICAL_KEYS) | {"description", "scenarios"} | set(STAGE_SECTIONS)

# The physically meaningful range of each parameter (README, "Limits"): 1 mm to 1 km, 1 g to 10 t,
# a small asteroid to 100 g. Far outside, the floating-point arithmetic itself fails (reproduced:
# OverflowError at m1 = 1e308 and l1 = 1e200; m1 = m2 = 1e-300 and g = 1e-300 underflow to a
# degenerate model in equilibrium). Every stage runs without a crash at the corners of these
# ranges (tests/robustness/test_range_corners.py, marked slow). Inside, the stages' absolute
# tolerances (1e-9 for a singular L_g phi4, 1e-3 rad for "converged", atol 1e-10) are those of a
# desk-sized acrobot, so at the far corners results are computed but the controllers may be
# reported singular or the runs diverged (README, Limits).
PHYSICAL_RANGES: dict[str, tuple[float, float]] = {
    "l1": (1e-3, 1e3),  # 1 mm to 1 km
    "l2": (1e-3, 1e3),
    "m1": (1e-3, 1e4),  # 1 g to 10 t
    "m2": (1e-3, 1e4),
    "g": (1e-2, 1e3),  # a small asteroid to 100 g
}
# Ratios: the shape of the acrobot. Far outside these the equilibrium manifold degenerates (one link
# is a rounding error of the other) and the output-function and controller derivations lose every
# significant digit (reproduced with l2 = 1e-4 with l1 = 0.5, m1 = 1e-6 with m2 = 8).
RATIO_RANGES: dict[tuple[str, str], tuple[float, float]] = {
    ("l2", "l1"): (0.1, 10.0),
    ("m2", "m1"): (0.01, 100.0),
}

# Scenario limits (README, "Limits"); simulate's command-line options obey the same ones.
MAX_T_FINAL = 1e6  # s: about 11.6 days of simulated time; beyond, the step cap ends every run anyway
MIN_DT = 1e-6  # s
MAX_SAMPLES = 100_000  # samples x controllers in one simulate artifact (~230 bytes each: ~23 MB of JSON)
N_CONTROLLERS = 4  # a scenario is run for all four controllers by default
MAX_ANGLE0 = 3.0  # rad: |theta1|, |theta2| of x0 below the simulations' guard (at 3 rad a run is over)
MAX_RATE0 = 100.0  # rad/s: |theta1dot|, |theta2dot| of x0
MAX_REFERENCE = 1e3  # |amplitude|, |omega|, |offset| (rad, rad/s, rad)
MAX_TEXT = 2000  # characters of a description
SCENARIO_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,63}", re.ASCII)  # also a file-name part
FIGURE_LABEL = re.compile(r"[A-Za-z0-9]{0,8}", re.ASCII)  # "9", "11", "12b" or empty
REPR_LIMIT = 60  # characters of a value quoted in a message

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
    sections: dict[str, dict] = field(default_factory=dict)  # stage options from the file, checked

    def physical(self) -> dict[str, float]:
        """The five numbers that define the model; this is what stage keys hash."""
        return {k: float(getattr(self, k)) for k in PHYSICAL_KEYS}


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _is_finite_number(value: Any) -> bool:
    """A number that is finite as a float (a 400-digit integer is not: float() would overflow)."""
    if not _is_number(value):
        return False
    if isinstance(value, int):
        return abs(value) <= 1e300
    return math.isfinite(value)


def short_repr(value: Any, limit: int = REPR_LIMIT) -> str:
    """repr(value) cut to ``limit`` characters, computed without expanding a huge value.

    Containers are summarised by type and length; strings and numbers are cut.

    Parameters
    ----------
    value : Any
        The value to show in a message.
    limit : int
        Maximum length of the text kept from the repr.

    Returns
    -------
    str
        The repr, or a cut repr with ``...``, or a summary such as ``<a list of 12 items>`` or
        ``<an integer of 400 digits>``.
    """
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**40:
        return f"<an integer of {len(str(abs(value))) if value.bit_length() < 20000 else 'many'} digits>"
    if isinstance(value, (dict, list, tuple)):
        try:
            text = repr(value) if len(value) <= 8 and _small(value) else ""
        except RecursionError:
            text = ""
        if not text or len(text) > limit:
            return f"<a {type(value).__name__} of {len(value)} items>"
        return text
    if isinstance(value, str) and len(value) > limit:
        return repr(value[:limit]) + f"... ({len(value)} characters)"
    text = repr(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _small(value, depth: int = 0) -> bool:
    """True when a nested container is small enough to repr (at most 3 levels, 8 items each)."""
    if depth > 3:
        return False
    if isinstance(value, dict):
        return len(value) <= 8 and all(_small(k, depth + 1) and _small(v, depth + 1) for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return len(value) <= 8 and all(_small(v, depth + 1) for v in value)
    if isinstance(value, str):
        return len(value) <= REPR_LIMIT
    return True


def _params_loader():
    """PyYAML's SafeLoader without anchors/aliases and duplicate keys, with 1e-3 read as a float."""
    import yaml
    from yaml.constructor import ConstructorError
    from yaml.events import AliasEvent, CollectionStartEvent, ScalarEvent

    class ParamsLoader(yaml.SafeLoader):
        def compose_node(self, parent, index):
            event = self.peek_event()
            if isinstance(event, AliasEvent):
                raise ConstructorError(
                    None,
                    None,
                    f"alias '*{event.anchor}' is not allowed in a parameter file "
                    "(anchors and aliases are refused: write the value out)",
                    event.start_mark,
                )
            if isinstance(event, (ScalarEvent, CollectionStartEvent)) and event.anchor is not None:
                raise ConstructorError(
                    None,
                    None,
                    f"anchor '&{event.anchor}' is not allowed in a parameter file "
                    "(anchors and aliases are refused: write the value out)",
                    event.start_mark,
                )
            return super().compose_node(parent, index)

        def construct_mapping(self, node, deep=False):
            seen: dict = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    raise ConstructorError(
                        None, None, "merge keys ('<<') are not allowed in a parameter file", key_node.start_mark
                    )
                key = self.construct_object(key_node, deep=True)
                try:
                    hash(key)
                except TypeError:
                    raise ConstructorError(
                        None,
                        None,
                        f"a mapping key must be a plain value, not " f"{type(key).__name__}",
                        key_node.start_mark,
                    ) from None
                if key in seen:
                    raise ConstructorError(
                        None,
                        None,
                        f"duplicate key {short_repr(key)} (first given at line "
                        f"{seen[key] + 1}); each key may appear once",
                        key_node.start_mark,
                    )
                seen[key] = key_node.start_mark.line
            return super().construct_mapping(node, deep=deep)

    # YAML 1.2's float syntax in addition to 1.1's: 1e-3, 2E5, +1e3, .5e-2 (1.1 needs a dot and a sign).
    ParamsLoader.add_implicit_resolver(
        "tag:yaml.org,2002:float",
        re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
        list("-+0123456789."),
    )
    return ParamsLoader


_LOADER = None


def yaml_load(text: str):
    """Parse a parameter file's text with :class:`ParamsLoader` (yaml.YAMLError on bad input).

    Parameters
    ----------
    text : str
        YAML text.

    Returns
    -------
    Any
        The parsed document (None for an empty one).

    Raises
    ------
    yaml.YAMLError
        On a syntax error, a duplicate key, or an anchor or alias (``ConstructorError``).
    """
    import yaml

    global _LOADER
    if _LOADER is None:
        _LOADER = _params_loader()
    return yaml.load(text, Loader=_LOADER)  # noqa: S506 - a SafeLoader subclass


def shipped_config_dirs() -> list[Path]:
    """Where named parameter sets live: the installed package data, then a checkout's configs/.

    Returns
    -------
    list of Path
        The folders that exist, in search order, without duplicates.
    """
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
    """The names of the shipped parameter sets.

    Returns
    -------
    list of str
        File stems of ``*.yaml`` in ``shipped_config_dirs()``, sorted, without duplicates.
    """
    names = set()
    for d in shipped_config_dirs():
        names.update(p.stem for p in d.glob("*.yaml"))
    return sorted(names)


def resolve_params_path(spec: str) -> Path:
    """Turn ``--params`` into a file path: a shipped name or a path to a YAML file.

    Parameters
    ----------
    spec : str
        A shipped set's name (``"balanced"``), or a path: anything with a slash or ending in
        ``.yaml`` / ``.yml``.

    Returns
    -------
    Path

    Raises
    ------
    ConfigError
        When the path is not a file, or the name is not a shipped set (the message lists them).
    """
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
    from acrobotctl.model.lagrangian import shipped_system_dirs  # a shipped Lagrangian system (systems/)

    for d in shipped_system_dirs():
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
    (``...yaml``, ``.yaml``, ``___.yaml``) or longer than MAX_NAME is refused (ConfigError, exit 2).

    Parameters
    ----------
    path : Path
        The parameter file; only its name is used.

    Returns
    -------
    str
        The name, without the ``.yaml`` or ``.yml`` suffix.

    Raises
    ------
    ConfigError
        When no letter or digit is left, or the name is longer than MAX_NAME characters.
    """
    import re

    stem = path.name
    for suffix in (".yaml", ".yml"):
        if stem.endswith(suffix):
            stem = stem[: -len(suffix)]
            break
    name = re.sub(r"[^A-Za-z0-9._-]", "_", stem).strip(".")
    if not re.search(r"[A-Za-z0-9]", name):
        raise ConfigError(
            f"{path}: the file name gives no usable parameter-set name (it names the results and "
            "report folders; use letters or digits, and '-', '_' or '.', e.g. myset.yaml)"
        )
    if len(name) > MAX_NAME:
        raise ConfigError(
            f"{path}: the file name is too long for a parameter-set name ({len(name)} characters; "
            f"at most {MAX_NAME})"
        )
    return name


def load_params(spec: str = "balanced") -> Params:
    """Load and validate a parameter set by name or path; raise ConfigError listing every problem.

    Parameters
    ----------
    spec : str
        A shipped set's name or a path to a YAML file (see ``resolve_params_path``).

    Returns
    -------
    Params
        Named after the file (a user's file named like a shipped set gets a suffix from its path).

    Raises
    ------
    ConfigError
        When the file cannot be found or read, is not valid YAML for a parameter file, or fails
        ``validate_params``; ``problems`` holds every message.
    NeedsTable1Model
        When the file is a Lagrangian system file (``model: lagrangian``; a shipped system's name, such as
        ``pendubot``, resolves to one): exit 3.
    """
    path = resolve_params_path(spec)
    raw = read_yaml_file(path)
    if isinstance(raw, dict) and raw.get("model") == "lagrangian":
        from acrobotctl.errors import NeedsTable1Model
        from acrobotctl.model.lagrangian import table1_parameters, validate_system

        acrobot = table1_parameters(validate_system(raw, where=str(path)))
        if acrobot is not None:  # the memo's acrobot written as a Lagrangian: the acrobot pipeline runs it
            as_params = {"description": raw.get("description", ""), **acrobot}
            if "scenarios" in raw:
                as_params["scenarios"] = raw["scenarios"]
            return validate_params(as_params, name=_folder_name(path), where=str(path))

        raise NeedsTable1Model(
            f"{path} is a Lagrangian system file (model: lagrangian): this command needs the acrobot model of "
            "Table 1 (l1, l2, m1, m2, g); every command but 'status' works on a system file"
        )
    return validate_params(raw, name=_folder_name(path), where=str(path))


def read_yaml_file(path: Path) -> Any:
    """Read and parse a parameter or system file with :class:`ParamsLoader` (no aliases, no duplicate keys).

    Parameters
    ----------
    path : Path
        The file.

    Returns
    -------
    Any
        The parsed document, not yet validated.

    Raises
    ------
    ConfigError
        When the file cannot be read, nests too deeply, or is not valid YAML for a parameter file (one
        line naming the file, the line and column, and the problem).
    """
    import yaml

    where = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{where}: cannot read the file ({exc})") from None
    try:
        raw = yaml_load(text)
    except RecursionError:
        raise ConfigError(f"{where}: the YAML nests too deeply to be a parameter file") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        problem = problem if len(problem) <= 200 else problem[:200] + "..."
        what = "not allowed" if isinstance(exc, yaml.constructor.ConstructorError) else "YAML syntax error"
        raise ConfigError(f"{where}: {what}{at}: {problem}") from None
    return raw


def is_shipped(path: Path) -> bool:
    """A parameter file shipped with the tool (configs/).

    Parameters
    ----------
    path : Path
        A parameter file.

    Returns
    -------
    bool
        True when its folder is one of ``shipped_config_dirs()``; False also when it cannot be resolved.
    """
    try:
        return path.resolve().parent in {d.resolve() for d in shipped_config_dirs()}
    except OSError:
        return False


def _folder_name(path: Path) -> str:
    """The set's name; a user's file named like a shipped set (``./ucb.yaml``) gets the file's identity
    appended (``ucb-<8 hex of its absolute path>``), so it never shares the shipped set's results and
    report folders."""
    import hashlib

    name = params_name_for(path)
    if name in available_params() and not is_shipped(path):
        name = f"{name}-{hashlib.sha256(str(path.resolve()).encode()).hexdigest()[:8]}"
    return name


def _fmt_range(lo: float, hi: float) -> str:
    return f"[{lo:g}, {hi:g}]"


def validate_params(raw: Any, *, name: str, where: str = "<params>") -> Params:
    """Check a parsed YAML mapping against the schema and build a Params.

    Parameters
    ----------
    raw : Any
        The parsed file: a mapping with l1, l2 [m], m1, m2 [kg], g [m/s^2], and optionally
        ``description``, ``scenarios`` and stage sections.
    name : str
        The set's name.
    where : str
        Prefix of every message (the file's path).

    Returns
    -------
    Params
        With ``source`` set to ``where``.

    Raises
    ------
    ConfigError
        Listing every problem at once: unknown keys, missing or non-numeric values, values or
        ratios outside the supported ranges, bad scenarios or stage options.
    """
    problems: list[str] = []
    if not isinstance(raw, dict):
        got = "an empty file" if raw is None else type(raw).__name__
        raise ConfigError(f"{where}: expected a mapping with keys {', '.join(PHYSICAL_KEYS)}; got {got}")
    for key in sorted(set(map(str, raw)) - TOP_LEVEL_KEYS):
        allowed = ", ".join(sorted(TOP_LEVEL_KEYS))
        problems.append(f"{where}: unknown key {short_repr(key)} (allowed: {allowed})")
    values: dict[str, float] = {}
    for key in PHYSICAL_KEYS:
        lo, hi = PHYSICAL_RANGES[key]
        unit = PHYSICAL_UNITS[key]
        if key not in raw:
            problems.append(f"{where}: missing key '{key}' (a number in {_fmt_range(lo, hi)} {unit})")
            continue
        value = raw[key]
        shown = short_repr(value)
        if not _is_number(value):
            hint = ""
            if isinstance(value, str) and _looks_numeric(value):
                hint = " (it was read as text: remove the quotes)"
            problems.append(f"{where}: key '{key}' = {shown} must be a number in {unit}{hint}")
        elif isinstance(value, int) and value > hi:  # also a 400-digit integer (no float conversion)
            problems.append(
                f"{where}: key '{key}' = {shown} is outside the supported range "
                f"{_fmt_range(lo, hi)} {unit} (see README, Limits)"
            )
        elif not _is_finite_number(value) or value <= 0:
            problems.append(
                f"{where}: key '{key}' = {shown} must be positive and finite ({unit}), " f"in {_fmt_range(lo, hi)}"
            )
        elif not lo <= value <= hi:
            problems.append(
                f"{where}: key '{key}' = {shown} is outside the supported range "
                f"{_fmt_range(lo, hi)} {unit} (see README, Limits)"
            )
        else:
            values[key] = float(value)
    for (num, den), (lo, hi) in RATIO_RANGES.items():
        if num in values and den in values:
            ratio = values[num] / values[den]
            if not lo <= ratio <= hi:
                problems.append(
                    f"{where}: keys '{num}' = {values[num]:g} and '{den}' = {values[den]:g}: the ratio "
                    f"{num}/{den} = {ratio:.3g} is outside the supported range {_fmt_range(lo, hi)} "
                    "(see README, Limits)"
                )
    description = raw.get("description", "")
    if not isinstance(description, str):
        problems.append(f"{where}: key 'description' = {short_repr(description)} must be a string")
        description = ""
    elif len(description) > MAX_TEXT:
        problems.append(f"{where}: key 'description' = {short_repr(description)} is longer than {MAX_TEXT} characters")
        description = ""
    scenarios = _validate_scenarios(raw.get("scenarios", {}), where, problems)
    sections = _validate_sections(raw, where, problems)
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in {where}", problems)
    return Params(name=name, description=description, source=where, scenarios=scenarios, sections=sections, **values)


def _validate_sections(raw: dict, where: str, problems: list[str]) -> dict[str, dict]:
    """The stage sections, each checked against its options class (every problem at once)."""
    from acrobotctl.options import OPTIONS

    out = {}
    for stage in STAGE_SECTIONS:
        if stage not in raw:
            continue
        section = raw[stage]
        if section is None:
            continue
        if not isinstance(section, dict):
            problems.append(
                f"{where}: key '{stage}' must be a mapping of {stage} options "
                f"(e.g. {stage}: {{...}}); got {short_repr(section)}"
            )
            continue
        OPTIONS[stage].parse({str(k): (v, f"{where}: {stage}.{k}") for k, v in section.items()}, problems)
        out[stage] = {str(k): v for k, v in section.items()}
    return out


def _looks_numeric(text: str) -> bool:
    try:
        float(text.replace("_", ""))
    except ValueError:
        return False
    return True


def scenario_problems(fields: dict, key: str) -> list[str]:
    """What is wrong with one scenario's numeric fields (x0, amplitude, omega, offset, t_final, dt).

    ``key`` prefixes each message (``"<file>: key 'scenarios.NAME"`` for a file, ``"--"`` style for the
    CLI). Shared by the file loader and simulate's options, so both obey the same limits.

    Parameters
    ----------
    fields : dict
        ``x0`` (4 numbers [rad, rad, rad/s, rad/s]), ``amplitude``, ``omega``, ``offset``,
        ``t_final`` [s] and ``dt`` [s]; missing fields are reported.
    key : str
        Message prefix; each message continues it with ``.<field>'``.

    Returns
    -------
    list of str
        One message per problem; empty when the scenario is valid.
    """
    problems = []
    x0 = fields.get("x0")
    if not (isinstance(x0, (list, tuple)) and len(x0) == 4 and all(_is_finite_number(v) for v in x0)):
        problems.append(
            f"{key}.x0' = {short_repr(x0)} must be a list of 4 finite numbers " "(theta1, theta2, theta1dot, theta2dot)"
        )
    else:
        if max(abs(x0[0]), abs(x0[1])) >= MAX_ANGLE0:
            problems.append(
                f"{key}.x0' = {short_repr(x0)}: |theta1| and |theta2| must be below {MAX_ANGLE0:g} rad "
                "(the simulations' guard)"
            )
        if max(abs(x0[2]), abs(x0[3])) > MAX_RATE0:
            problems.append(
                f"{key}.x0' = {short_repr(x0)}: |theta1dot| and |theta2dot| must be at most " f"{MAX_RATE0:g} rad/s"
            )
    ok = {}
    for k in ("amplitude", "omega", "offset", "t_final", "dt"):
        v = fields.get(k)
        if not _is_finite_number(v):
            problems.append(f"{key}.{k}' = {short_repr(v)} must be a finite number")
        elif k in ("amplitude", "omega", "offset") and abs(v) > MAX_REFERENCE:
            problems.append(f"{key}.{k}' = {short_repr(v)} must be in [-{MAX_REFERENCE:g}, {MAX_REFERENCE:g}]")
        elif k == "t_final" and not 0 < v <= MAX_T_FINAL:
            problems.append(f"{key}.t_final' = {short_repr(v)} must be in (0, {MAX_T_FINAL:g}] s")
        elif k == "dt" and not MIN_DT <= v:
            problems.append(f"{key}.dt' = {short_repr(v)} must be at least {MIN_DT:g} s")
        else:
            ok[k] = float(v)
    if "t_final" in ok and "dt" in ok:
        if ok["dt"] > ok["t_final"]:
            problems.append(f"{key}.dt' = {ok['dt']:g} s is longer than t_final = {ok['t_final']:g} s")
        elif ok["t_final"] / ok["dt"] + 1 > MAX_SAMPLES // N_CONTROLLERS:
            problems.append(
                f"{key}.dt' = {ok['dt']:g} s gives {ok['t_final'] / ok['dt'] + 1:.6g} samples over t_final = "
                f"{ok['t_final']:g} s; at most {MAX_SAMPLES // N_CONTROLLERS} per controller "
                f"({MAX_SAMPLES} in one artifact; see README, Limits)"
            )
    return problems


def _validate_scenarios(raw: Any, where: str, problems: list[str]) -> dict[str, Scenario]:
    if raw in (None, {}):
        return {}
    if not isinstance(raw, dict):
        problems.append(f"{where}: key 'scenarios' = {short_repr(raw)} must be a mapping of name to scenario")
        return {}
    out = {}
    for sname, spec in raw.items():
        key = f"scenarios.{sname}"
        shown_key = short_repr(key).strip("'\"") if isinstance(sname, str) else short_repr(key)
        if not (isinstance(sname, str) and SCENARIO_NAME.fullmatch(sname)):
            problems.append(
                f"{where}: scenario name {short_repr(sname)} must be 1 to 64 ASCII letters, digits, '_', "
                "'-', '.', '+', starting with a letter or digit (it becomes part of a file name)"
            )
            continue
        if not isinstance(spec, dict):
            problems.append(f"{where}: key '{shown_key}' = {short_repr(spec)} must be a mapping")
            continue
        for k in sorted(set(map(str, spec)) - set(SCENARIO_DEFAULTS)):
            problems.append(
                f"{where}: unknown key '{shown_key}.{short_repr(k).strip(chr(39))}' "
                f"(allowed: {', '.join(sorted(SCENARIO_DEFAULTS))})"
            )
        fields = {**SCENARIO_DEFAULTS, **spec}
        found = scenario_problems(fields, f"{where}: key '{shown_key}")
        for k in ("description", "figure"):
            v = fields[k]
            if k == "figure" and _is_number(v) and isinstance(v, int) and 0 <= v < 10**8:
                v = fields[k] = str(v)  # figure: 9 means "9"
            if not isinstance(v, str):
                found.append(f"{where}: key '{shown_key}.{k}' = {short_repr(v)} must be a string")
            elif k == "figure" and not FIGURE_LABEL.fullmatch(v):
                found.append(
                    f"{where}: key '{shown_key}.figure' = {short_repr(v)} must be a memo figure number: up to "
                    '8 ASCII letters and digits (e.g. "9", "11") or empty'
                )
            elif len(v) > MAX_TEXT:
                found.append(f"{where}: key '{shown_key}.{k}' = {short_repr(v)} is longer than {MAX_TEXT} characters")
        problems.extend(found)
        if not found:
            x0 = fields["x0"]
            out[sname] = Scenario(
                name=sname,
                x0=tuple(float(v) for v in x0),
                amplitude=float(fields["amplitude"]),
                omega=float(fields["omega"]),
                offset=float(fields["offset"]),
                t_final=float(fields["t_final"]),
                dt=float(fields["dt"]),
                description=fields["description"],
                figure=fields["figure"],
            )
    return out
