"""Stage options: one typed, frozen options object per stage, and the resolved configuration.

Every option has its default written once, here, next to its constraint. Values come from four
places, in this order of precedence (the first that gives a key wins):

1. the command's own flag (``acrobotctl roa --grid 41``), a shorthand for the key ``roa.grid``;
2. ``--set STAGE.KEY=VALUE`` (repeatable; VALUE is read as YAML: ``--set synthesize.poles=[-3,-3,-4,-4]``);
3. the parameter file's section named as the command (``roa: {grid: 41}``);
4. the default below.

:func:`resolve` validates all of them at once: every problem becomes one line naming where the
value came from (the flag, ``--set``, or the file and key), the value and the constraint, and one
:class:`ConfigError` (exit 2) carries them all. The result is a :class:`Config`: the parameter set
and the options of every stage, so a stage's upstream runs with the options the same configuration
gives it (``roa`` with ``synthesize.poles`` set uses those poles).

This module is light (no numpy, no sympy): the command line validates options before anything is
computed or compiled.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import MISSING, dataclass, field, fields, replace
from typing import Any, Callable, ClassVar

from acrobotctl.config import (
    MAX_ANGLE0,
    MAX_RATE0,
    MAX_REFERENCE,
    MAX_SAMPLES,
    MAX_T_FINAL,
    MIN_DT,
    SCENARIO_DEFAULTS,
    Params,
    short_repr,
)
from acrobotctl.errors import ConfigError

CONTROLLERS = ("linear", "schedule", "nonlinear", "nonlinear-listing")  # the memo's, and what "all" means
BASELINES = ("lqr",)  # not in the memo: on request only (--controller lqr), so "all" stays the memo's runs
KNOWN_CONTROLLERS = CONTROLLERS + BASELINES
GUARD = 3.0  # rad: |theta1| or |theta2| at or beyond this, a run is over (the listings' exit(3))


class Invalid(ValueError):
    """A value breaks its option's constraint; the text is the constraint."""


def option(default, check: Callable[[Any], Any], doc: str, *, flag: str = "") -> Any:
    """A field of an options class: its default, the check that normalizes a value (or raises
    :class:`Invalid` with the constraint), and one line of documentation.

    Parameters
    ----------
    default : Any
        The default value; a list or dict default is copied for each instance.
    check : callable
        ``check(value) -> normalized value``, raising :class:`Invalid`.
    doc : str
        One line for the options table.
    flag : str
        The command-line flag that sets it (``"--poles"``), if any.

    Returns
    -------
    dataclasses.Field
    """
    kwargs = {"default_factory": lambda: default} if isinstance(default, (list, dict)) else {"default": default}
    return field(metadata={"check": check, "doc": doc, "flag": flag}, **kwargs)


# ------------------------------------------------------------------------------------- checks


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def integer(lo: int, hi: int) -> Callable[[Any], int]:
    """A check for an integer in [lo, hi] (a whole float or a flag's digits are accepted).

    Parameters
    ----------
    lo, hi : int
        Inclusive bounds.

    Returns
    -------
    callable
        ``check(v) -> int``, raising :class:`Invalid`.
    """

    def check(v):
        if isinstance(v, str) and v.strip().lstrip("+-").isdigit():  # a flag's text
            v = int(v)
        if not (_is_number(v) and math.isfinite(v) and float(v).is_integer()) or not lo <= v <= hi:
            raise Invalid(f"must be an integer in [{lo}, {hi}]")
        return int(v)

    return check


def _as_float(v) -> float:
    """A finite float from a number or a flag's text; Invalid otherwise."""
    if isinstance(v, str):
        try:
            v = float(v)
        except ValueError:
            raise Invalid("must be a number") from None
    if not _is_number(v):
        raise Invalid("must be a number")
    v = float(v)
    if not math.isfinite(v):
        raise Invalid("must be a finite number")
    return v


def number(
    lo: float, hi: float, *, open_lo: bool = False, open_hi: bool = False, text: str = ""
) -> Callable[[Any], float]:
    """A check for a finite number in an interval (a flag's text is accepted).

    Parameters
    ----------
    lo, hi : float
        Bounds.
    open_lo, open_hi : bool
        Exclude the bound.
    text : str
        The interval as written in messages; by default ``[lo, hi]`` with the brackets of the bounds.

    Returns
    -------
    callable
        ``check(v) -> float``, raising :class:`Invalid`.
    """
    text = text or f"{'(' if open_lo else '['}{lo:g}, {hi:g}{')' if open_hi else ']'}"

    def check(v):
        try:
            v = _as_float(v)
        except Invalid as exc:
            raise Invalid(f"{exc} in {text}") from None
        if (v <= lo if open_lo else v < lo) or (v >= hi if open_hi else v > hi):
            raise Invalid(f"must be a number in {text}")
        return v

    return check


def duration(v) -> float:
    """t_final: positive, at most the cap of README, Limits.

    Parameters
    ----------
    v : Any
        A number or a flag's text [s].

    Returns
    -------
    float

    Raises
    ------
    Invalid
        When not a finite positive number, or longer than MAX_T_FINAL.
    """
    v = _as_float(v)
    if not v > 0:
        raise Invalid(f"must be positive (got {v:g} s)")
    if v > MAX_T_FINAL:
        raise Invalid(f"{v:g} s is longer than the cap of {MAX_T_FINAL:g} s (see README, Limits)")
    return v


def sample_step(v) -> float:
    """dt: positive, at least MIN_DT.

    Parameters
    ----------
    v : Any
        A number or a flag's text [s].

    Returns
    -------
    float

    Raises
    ------
    Invalid
        When not a finite positive number, or below MIN_DT.
    """
    v = _as_float(v)
    if not v > 0:
        raise Invalid(f"must be positive (got {v:g} s)")
    if v < MIN_DT:
        raise Invalid(f"{v:g} s is below the minimum of {MIN_DT:g} s")
    return v


def optional(check: Callable[[Any], Any]) -> Callable[[Any], Any]:
    """A check that lets None through and applies ``check`` to anything else.

    Parameters
    ----------
    check : callable
        The check of a value that is given.

    Returns
    -------
    callable
    """

    def wrapped(v):
        return None if v is None else check(v)

    return wrapped


def one_of(*choices: str) -> Callable[[Any], str]:
    """A check for one of the given strings.

    Parameters
    ----------
    *choices : str
        The allowed values.

    Returns
    -------
    callable
        ``check(v) -> str``, raising :class:`Invalid`.
    """

    def check(v):
        if v not in choices:
            raise Invalid(f"must be one of {', '.join(choices)}")
        return v

    return check


def controllers(v) -> list[str]:
    """'all' (the memo's four), one name, a comma list or a list -> names in the canonical order, or ["all"].

    Parameters
    ----------
    v : Any
        A str (comma-separated) or a list of names; ``all`` may be combined with a baseline (``all,lqr``).

    Returns
    -------
    list of str
        ``["all"]``, or names of KNOWN_CONTROLLERS in its order, without duplicates.

    Raises
    ------
    Invalid
        When no name is given, or a name is unknown.
    """
    known = ", ".join(KNOWN_CONTROLLERS)
    items = v.split(",") if isinstance(v, str) else v
    if not isinstance(items, (list, tuple)):
        raise Invalid(f"must name controllers: {known} (comma-separated) or all")
    items = [str(s).strip() for s in items if str(s).strip()]
    if not items:
        raise Invalid(f"names no controller (use one or more of {known}, comma-separated, or all)")
    if "all" in items and len(items) == 1:
        return ["all"]
    unknown = [s for s in items if s not in KNOWN_CONTROLLERS and s != "all"]
    if unknown:
        raise Invalid(f"unknown controller {short_repr(unknown[0])} (known: {known}, or all)")
    if "all" in items:  # all,lqr: the memo's four and a baseline
        items = [*CONTROLLERS, *items]
    return [c for c in KNOWN_CONTROLLERS if c in items]


def weight_matrix(v) -> list[list[float]]:
    """The LQR state weight Q: four numbers (a diagonal) or a 4 x 4 matrix, symmetric positive
    semi-definite, finite -> the full matrix as lists.

    Parameters
    ----------
    v : Any
        Four numbers (the diagonal) or four rows of four numbers.

    Returns
    -------
    list of list of float
        The 4 x 4 matrix.

    Raises
    ------
    Invalid
        When the shape is wrong, an entry is not finite or larger than MAX_WEIGHT, or the matrix is not
        symmetric or not positive semi-definite.
    """
    rows = v
    if isinstance(v, (list, tuple)) and len(v) == 4 and all(_is_number(q) for q in v):
        rows = [[float(v[i]) if i == j else 0.0 for j in range(4)] for i in range(4)]
    if not (
        isinstance(rows, (list, tuple))
        and len(rows) == 4
        and all(isinstance(r, (list, tuple)) and len(r) == 4 and all(_is_number(q) for q in r) for r in rows)
    ):
        raise Invalid("must be 4 numbers (a diagonal) or a 4 x 4 matrix")
    Q = [[float(q) for q in r] for r in rows]
    if not all(math.isfinite(q) and abs(q) <= MAX_WEIGHT for r in Q for q in r):
        raise Invalid(f"must have finite entries of size at most {MAX_WEIGHT:g}")
    if any(Q[i][j] != Q[j][i] for i in range(4) for j in range(i)):
        raise Invalid("must be symmetric")
    if min(_eigvalsh(Q)) < -1e-12 * max(1.0, max(abs(q) for r in Q for q in r)):
        raise Invalid("must be positive semi-definite")
    return Q


def _eigvalsh(Q) -> list[float]:
    import numpy as np  # light enough here: only when a Q is given

    return [float(e) for e in np.linalg.eigvalsh(np.array(Q, dtype=float))]


def vector(n: int, what: str, name: str = "") -> Callable[[Any], list[float]]:
    """A check for exactly ``n`` finite numbers, as a list or comma-separated text.

    Parameters
    ----------
    n : int
        Required length.
    what : str
        What the numbers are, for messages (``"theta1,theta2,theta1dot,theta2dot"``).
    name : str
        Name of the item in messages (``box[2]``); ``item`` by default.

    Returns
    -------
    callable
        ``check(v) -> list of float``, raising :class:`Invalid`.
    """

    def check(v):
        items = v.split(",") if isinstance(v, str) else v
        if not isinstance(items, (list, tuple)):
            raise Invalid(f"must be {n} comma-separated numbers {what}")
        if len(items) != n:
            raise Invalid(f"must be {n} comma-separated numbers {what}; got {len(items)}")
        out = []
        for i, x in enumerate(items):
            try:
                out.append(_as_float(x.strip() if isinstance(x, str) else x))
            except Invalid as exc:
                raise Invalid(f"has {name or 'item'}[{i}] = {short_repr(x)}, which {exc}") from None
        return out

    return check


def _pole(value) -> complex:
    if isinstance(value, dict) and set(value) == {"re", "im"}:
        value = [value["re"], value["im"]]
    if isinstance(value, (list, tuple)) and len(value) == 2 and all(_is_number(v) for v in value):
        return complex(float(value[0]), float(value[1]))
    if _is_number(value):
        return complex(float(value))
    if isinstance(value, str):
        try:
            return complex(value.strip().replace(" ", "").replace("i", "j").replace("jj", "j"))
        except ValueError:
            pass
    raise Invalid(f"cannot read {short_repr(value)} as a number (use e.g. -3.5 or -2+1j)")


def _fmt_complex(p: complex) -> str:
    return f"{p.real:g}" if p.imag == 0 else f"{p.real:g}{p.imag:+g}j"


def poles(v) -> list[list[float]]:
    """Exactly four poles (n = 4), finite with negative real part (Hurwitz), complex ones in conjugate
    pairs (the gains must be real); canonical order (by real, then imaginary part) as [re, im] pairs,
    so the key does not depend on how the list was written.

    Parameters
    ----------
    v : Any
        Comma-separated text or a list; each pole a number, ``[re, im]``, ``{re, im}`` or text such as
        ``-2+1j``.

    Returns
    -------
    list of [float, float]
        Four ``[re, im]`` pairs, sorted by real then imaginary part.

    Raises
    ------
    Invalid
        When a pole cannot be read or is not finite, there are not four, one has a non-negative real
        part, or a complex pole lacks its conjugate.
    """
    items = v.split(",") if isinstance(v, str) else v
    if not isinstance(items, (list, tuple)):
        raise Invalid("must be four poles, e.g. -3.5,-3.5,-3.5,-3.5 or -2+1j,-2-1j,-3,-4")
    ps = [_pole(p) for p in items]
    if any(not cmath.isfinite(p) for p in ps):
        raise Invalid("has a pole that is not finite")
    if len(ps) != 4:
        raise Invalid(f"needs exactly 4 poles (the relative degree n = 4); got {len(ps)}")
    bad = [p for p in ps if not p.real < 0]
    if bad:
        raise Invalid(
            f"has pole {_fmt_complex(bad[0])}, not in the open left half plane "
            "(the closed-loop polynomial (18) must be Hurwitz)"
        )
    for p in ps:
        if p.imag != 0 and sum(abs(q - p.conjugate()) <= 1e-9 * max(1.0, abs(p)) for q in ps) < sum(
            abs(q - p) <= 1e-9 * max(1.0, abs(p)) for q in ps
        ):
            raise Invalid("needs complex poles in conjugate pairs (e.g. -2+1j,-2-1j) so the gains are real")
    ps.sort(key=lambda p: (p.real, p.imag))
    return [[p.real + 0.0, p.imag + 0.0] for p in ps]


def state_points(v) -> list[list[float]]:
    """A non-empty list of states (theta1, theta2, theta1dot, theta2dot).

    Parameters
    ----------
    v : Any
        A list of lists of four finite numbers [rad, rad, rad/s, rad/s].

    Returns
    -------
    list of list of float

    Raises
    ------
    Invalid
        When ``v`` is not such a list.
    """
    ok = (
        isinstance(v, (list, tuple))
        and len(v) > 0
        and all(
            isinstance(p, (list, tuple)) and len(p) == 4 and all(_is_number(x) and math.isfinite(x) for x in p)
            for p in v
        )
    )
    if not ok:
        raise Invalid("must be a non-empty list of states, 4 finite numbers each")
    return [[float(x) for x in p] for p in v]


MC_SAMPLES = 100_000  # per controller: a 95 % interval of about +-1 % of the volume at the shipped sets' fractions
MAX_MC_SAMPLES = 10_000_000
MC_BOX = [1.0, 1.0, 2.0, 2.0]  # rad, rad, rad/s, rad/s: holds the slice's core and the rates that return to it


def box4(v) -> list[float]:
    """Four half-widths: positive, finite, the angles inside the guard (|theta| < 3).

    Parameters
    ----------
    v : Any
        Four numbers (list or comma-separated text): theta1, theta2 [rad], theta1dot, theta2dot [rad/s].

    Returns
    -------
    list of float

    Raises
    ------
    Invalid
        When not four finite positive numbers, an angle half-width is not below GUARD, or a rate
        half-width exceeds MAX_RATE_BOX.
    """
    vals = vector(4, "theta1,theta2,theta1dot,theta2dot", "box")(v)
    if not all(x > 0 for x in vals):
        raise Invalid("must have four positive half-widths")
    if max(vals[:2]) >= GUARD:
        raise Invalid(f"must keep the angles inside the guard (half-widths < {GUARD:g} rad)")
    if max(vals[2:]) > MAX_RATE_BOX:
        raise Invalid(f"must have rate half-widths of at most {MAX_RATE_BOX:g} rad/s")
    return vals


MAX_RATE_BOX = 50.0  # rad/s


def window4(v) -> list[float]:
    """The grid window (theta1min, theta1max, theta2min, theta2max) inside the guard.

    Parameters
    ----------
    v : Any
        Four numbers [rad] (list or comma-separated text).

    Returns
    -------
    list of float

    Raises
    ------
    Invalid
        When not four finite numbers, one is outside [-GUARD, GUARD], or a minimum is not below its
        maximum.
    """
    vals = vector(4, "theta1min,theta1max,theta2min,theta2max", "window")(v)
    for x in vals:
        if abs(x) > GUARD:
            raise Invalid(f"has {x:g}, outside [-{GUARD:g}, {GUARD:g}] rad (beyond the guard every run is diverged)")
    if not vals[0] < vals[1]:
        raise Invalid(f"needs theta1min {vals[0]:g} < theta1max {vals[1]:g}")
    if not vals[2] < vals[3]:
        raise Invalid(f"needs theta2min {vals[2]:g} < theta2max {vals[3]:g}")
    return vals


def scenario_name(v):
    """A scenario's name (``config.SCENARIO_NAME``).

    Parameters
    ----------
    v : Any
        The name.

    Returns
    -------
    str

    Raises
    ------
    Invalid
        When ``v`` is not a str of the allowed form.
    """
    from acrobotctl.config import SCENARIO_NAME

    if not isinstance(v, str) or not SCENARIO_NAME.fullmatch(v):
        raise Invalid("must be a scenario name (letters, digits, '_', '-', '.', '+')")
    return v


def time_window(v):
    """The plotted time window (t_start, t_end).

    Parameters
    ----------
    v : Any
        Two numbers [s] (list or comma-separated text).

    Returns
    -------
    list of float

    Raises
    ------
    Invalid
        When not two finite numbers.
    """
    return vector(2, "t_start,t_end [s]", "window")(v)


# ------------------------------------------------------------------------------ options classes


@dataclass(frozen=True)
class StageOptions:
    """Base of the options classes: parse from raw values, the dict that enters the key."""

    STAGE: ClassVar[str] = ""

    @classmethod
    def keys(cls) -> list[str]:
        return [f.name for f in fields(cls)]

    @classmethod
    def parse(cls, raw: dict[str, tuple[Any, str]], problems: list[str]) -> "StageOptions":
        """Options from ``{key: (value, where)}``; each problem is appended as one line.

        Parameters
        ----------
        raw : dict of str to (Any, str)
            Each key's value and where it came from (the message prefix: ``"FILE: stage.key"``,
            ``"--set stage.key"`` or a flag).
        problems : list of str
            Appended to in place: unknown keys, values that fail their check, broken relations.

        Returns
        -------
        StageOptions
            Defaults in place of the keys that were not given or failed their check.
        """
        known = {f.name: f for f in fields(cls)}
        values = {}
        for key, (value, where) in raw.items():
            if key not in known:
                allowed = ", ".join(known) or "none"
                problems.append(f"{where}: unknown option '{cls.STAGE}.{key}' (allowed: {allowed})")
                continue
            try:
                values[key] = known[key].metadata["check"](value)
            except Invalid as exc:
                shown = f"{value:g}" if isinstance(value, float) else short_repr(value)
                if where.startswith("--") and not where.startswith("--set"):  # a flag: name the key too
                    problems.append(f"{where}: option '{key}' = {shown} {exc}")
                else:  # 'FILE: stage.key' or '--set stage.key'
                    problems.append(f"{where} = {shown} {exc}")
        out = cls(**values)
        for line in out.relations():
            problems.append(line)
        return out

    @classmethod
    def from_stored(cls, data: dict) -> "StageOptions":
        """Back from an artifact's ``meta.options`` (already valid: written by this code).

        Parameters
        ----------
        data : dict
            ``meta.options``; keys that are not fields of this class are ignored.

        Returns
        -------
        StageOptions
            Not checked again.
        """
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in known})

    def relations(self) -> list[str]:
        """Constraints between fields (one line each); none by default."""
        return []

    def to_dict(self) -> dict:
        """What enters the stage key and ``meta.options``."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class EquilibriumOptions(StageOptions):
    """equilibrium: the sampling of the manifold and the range of the listing's beta fit."""

    STAGE: ClassVar[str] = "equilibrium"
    samples: int = option(361, integer(3, 200001), "theta2 samples on [-pi, pi]", flag="--samples")
    fit_range: float | None = option(
        None,
        optional(number(0.0, math.pi, open_lo=True, text="(0, pi]")),
        "fit beta on [-R, R]; null: the range closest to the listing's alphas",
        flag="--fit-range",
    )


@dataclass(frozen=True)
class ControllabilityOptions(StageOptions):
    """controllability: no options (it linearizes at every equilibrium sample)."""

    STAGE: ClassVar[str] = "controllability"


EXACT_DPS = 50  # decimal digits of the first evaluation; the second adds 30
MAX_EXPR_CHARS = 20000  # expressions longer than this are summarized, not stored (artifact size)
DEFAULT_POINTS = [
    [0.1, 0.2, 0.3, 0.4],
    [0.3, -0.2, 0.1, 0.5],
    [0.0, 0.0, 0.0, 0.0],
    [1.0, -0.5, 0.7, -1.2],
    [-0.4, 1.1, -2.0, 0.3],
]


@dataclass(frozen=True)
class ExactCheckOptions(StageOptions):
    """exact-check: the states where the brackets are evaluated, and the working precision."""

    STAGE: ClassVar[str] = "exact-check"
    points: list = option(DEFAULT_POINTS, state_points, "states (theta1, theta2, theta1dot, theta2dot) to test")
    dps: int = option(EXACT_DPS, integer(20, 200), "decimal digits of the first evaluation (the second adds 30)")
    max_expr_chars: int = option(MAX_EXPR_CHARS, integer(0, 10**9), "expressions longer than this are summarized")


@dataclass(frozen=True)
class OutputOptions(StageOptions):
    """output: the sampling of x1 for the output-function coefficients."""

    STAGE: ClassVar[str] = "output"
    samples: int = option(361, integer(3, 200001), "x1 samples on [-pi, pi]")


DEFAULT_POLES = [[-3.5, 0.0]] * 4  # Section 5: "We placed all poles ... at -3.5"
MAX_WEIGHT = 1e12  # LQR weights beyond this only make the Riccati equation ill-conditioned


@dataclass(frozen=True)
class SynthesizeOptions(StageOptions):
    """synthesize: the closed-loop poles of the memo's controllers; Q and R of the LQR baseline."""

    STAGE: ClassVar[str] = "synthesize"
    poles: list = option(
        DEFAULT_POLES, poles, "four closed-loop poles (negative real parts, conjugate pairs)", flag="--poles"
    )
    Q: list = option(
        [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)],
        weight_matrix,
        "LQR state weight: 4 numbers (diagonal) or a 4 x 4 matrix, PSD",
    )
    R: float = option(1.0, number(0.0, MAX_WEIGHT, open_lo=True), "LQR input weight (positive)")


SIM_RTOL, SIM_ATOL = 1e-10, 1e-12  # DOP853 for the memo's runs: 100x tighter than the region-of-attraction grid
SCENARIO_FIELDS = ("x0", "amplitude", "omega", "offset", "t_final", "dt")


@dataclass(frozen=True)
class SimulateOptions(StageOptions):
    """simulate: a scenario of the parameter file, any of its fields changed, and the integrator.

    Unset scenario fields (null) come from the scenario (:meth:`resolve`); without a scenario the
    run is ``custom`` and needs at least ``x0``.
    """

    STAGE: ClassVar[str] = "simulate"
    scenario: str | None = option(None, optional(scenario_name), "a scenario of the parameter file", flag="--scenario")
    controllers: list = option(
        ["all"],
        controllers,
        "linear, schedule, nonlinear, nonlinear-listing, lqr, or all (the memo's four)",
        flag="--controller",
    )
    x0: list | None = option(
        None, optional(vector(4, "theta1,theta2,theta1dot,theta2dot", "x0")), "initial state [rad, rad/s]", flag="--x0"
    )
    amplitude: float | None = option(
        None, optional(number(-MAX_REFERENCE, MAX_REFERENCE)), "reference amplitude [rad]", flag="--amplitude"
    )
    omega: float | None = option(
        None, optional(number(-MAX_REFERENCE, MAX_REFERENCE)), "reference frequency [rad/s]", flag="--omega"
    )
    offset: float | None = option(
        None, optional(number(-MAX_REFERENCE, MAX_REFERENCE)), "reference offset [rad]", flag="--offset"
    )
    t_final: float | None = option(None, optional(duration), "length of the run [s]", flag="--t-final")
    dt: float | None = option(None, optional(sample_step), "output sample step [s]", flag="--dt")
    window: list | None = option(None, optional(time_window), "error window [t_start, t_end]; null: second half")
    rtol: float = option(SIM_RTOL, number(0.0, 1.0, open_lo=True, open_hi=True), "integrator relative tolerance")
    atol: float = option(SIM_ATOL, number(0.0, 1.0, open_lo=True, open_hi=True), "integrator absolute tolerance")
    # Filled by resolve(): whether the run differs from the memo's (a changed field or other poles).
    modified: bool = field(default=True, metadata={"resolved": True})
    poles: list | None = field(default=None, metadata={"resolved": True})

    @classmethod
    def keys(cls) -> list[str]:
        return [f.name for f in fields(cls) if not f.metadata.get("resolved")]

    def resolve(self, params: Params, synthesize: SynthesizeOptions, where: str = "simulate") -> "SimulateOptions":
        """Concrete values from the scenario (or the defaults of a custom run); the caps of README, Limits.

        Parameters
        ----------
        params : Params
            The parameter set whose ``scenarios`` are looked up.
        synthesize : SynthesizeOptions
            Its ``poles`` are recorded (and mark the run as modified when not the default).
        where : str
            Context for messages.

        Returns
        -------
        SimulateOptions
            Every scenario field filled in (fields given explicitly override the scenario's), the
            plotted ``window`` defaulting to the second half of the run, and ``modified`` set.

        Raises
        ------
        ConfigError
            When the scenario is unknown, neither a scenario nor ``x0`` is given, or the values break
            the caps (every problem at once).
        """
        name = self.scenario
        if name is not None:
            if name not in params.scenarios:
                known = ", ".join(params.scenarios) or "none"
                raise ConfigError(
                    f"--scenario: unknown scenario {short_repr(name)} for parameter set "
                    f"'{params.name}' (known: {known})"
                )
            base = params.scenarios[name].canonical()
        else:
            if self.x0 is None:
                raise ConfigError(
                    "simulate: give --scenario NAME, or at least --x0 theta1,theta2,theta1dot,theta2dot "
                    "(--amplitude, --omega, --offset, --t-final, --dt default to 0, 1, 0, 10, 0.02)"
                )
            base = dict(SCENARIO_DEFAULTS)
        given = {k: getattr(self, k) for k in SCENARIO_FIELDS if getattr(self, k) is not None}
        values = {k: (list(map(float, base[k])) if k == "x0" else float(base[k])) for k in SCENARIO_FIELDS}
        changed = name is None or any(given[k] != values[k] for k in given)
        values.update(given)
        window = self.window if self.window is not None else [values["t_final"] / 2, values["t_final"]]
        out = replace(
            self,
            scenario=name or "custom",
            **values,
            window=window,
            poles=synthesize.poles,
            modified=bool(changed or synthesize.poles != SynthesizeOptions().poles),
        )
        problems = out._limits()
        if problems:
            raise ConfigError(
                problems[0] if len(problems) == 1 else f"{len(problems)} problems in the simulate options", problems
            )
        return out

    def _limits(self) -> list[str]:
        out = []
        if self.dt > self.t_final:
            out.append(f"--dt: {self.dt:g} s is longer than --t-final {self.t_final:g} s")
        n = len(CONTROLLERS) if self.controllers == ["all"] else len(self.controllers)
        n_samples = self.t_final / self.dt + 1
        if n_samples * n > MAX_SAMPLES:
            out.append(
                f"--dt, --t-final: {n_samples:.3g} samples ({self.t_final:g} s every {self.dt:g} s) x {n} "
                f"controller(s) exceeds the cap of {MAX_SAMPLES} samples in one artifact "
                f"(~{MAX_SAMPLES * 230 / 1e6:.0f} MB); use a larger --dt, a shorter --t-final or fewer "
                "--controller (see README, Limits)"
            )
        for i, v in enumerate(self.x0):
            limit, unit = (MAX_ANGLE0, "rad") if i < 2 else (MAX_RATE0, "rad/s")
            if (abs(v) >= limit) if i < 2 else (abs(v) > limit):
                out.append(
                    f"--x0: x0[{i}] = {v:g} {unit} is outside the allowed range "
                    f"({'below' if i < 2 else 'at most'} {limit:g} {unit} in magnitude)"
                )
        if not 0 <= self.window[0] < self.window[1] <= self.t_final:
            out.append(f"simulate: window {self.window} must satisfy 0 <= start < end <= t_final")
        return out

    def to_dict(self) -> dict:
        d = super().to_dict()
        if d["controllers"] == ["all"]:
            d["controllers"] = list(CONTROLLERS)
        return d

    @property
    def controller_names(self) -> list[str]:
        return list(CONTROLLERS) if self.controllers == ["all"] else list(self.controllers)


@dataclass(frozen=True)
class RoaOptions(StageOptions):
    """roa: which controllers, which method (attraction.m's rays, a grid, both; or a 4-D Monte-Carlo
    volume), the grid, the sampled box, and tolerances."""

    STAGE: ClassVar[str] = "roa"
    controllers: list = option(
        ["all"],
        controllers,
        "linear, schedule, nonlinear, nonlinear-listing, lqr, or all (the memo's four)",
        flag="--controller",
    )
    method: str = option(
        "both",
        one_of("rays", "grid", "both", "montecarlo"),
        "rays (attraction.m), grid, both (the theta-dot = 0 slice), or montecarlo (the 4-D volume)",
        flag="--method",
    )
    grid: int = option(101, integer(2, 1001), "grid points per axis", flag="--grid")
    window: list = option(
        [-3.0, 3.0, -3.0, 3.0], window4, "grid window theta1min,theta1max,theta2min,theta2max [rad]", flag="--window"
    )
    samples: int = option(
        MC_SAMPLES, integer(100, MAX_MC_SAMPLES), "montecarlo: initial states per controller", flag="--samples"
    )
    box: list = option(
        MC_BOX, box4, "montecarlo: half-widths of the sampled box in theta1, theta2 [rad], theta1dot, theta2dot [rad/s]"
    )
    seed: int = option(0, integer(0, 2**32 - 1), "montecarlo: seed of the sampled states", flag="--seed")
    rtol: float = option(1e-8, number(1e-13, 1e-2, open_hi=True), "integrator relative tolerance", flag="--rtol")
    atol: float = option(
        1e-10, number(0.0, 1e-2, open_lo=True, open_hi=True), "integrator absolute tolerance", flag="--atol"
    )

    def to_dict(self) -> dict:
        d = {"controllers": self.controllers, "method": self.method, "rtol": self.rtol, "atol": self.atol}
        if self.method in ("grid", "both"):  # grid settings enter the key only when a grid is computed
            d["grid"], d["window"] = self.grid, self.window
        if self.method == "montecarlo":  # and the sampling only for the Monte-Carlo volume
            d["samples"], d["box"], d["seed"] = self.samples, self.box, self.seed
        return d

    @property
    def controller_names(self) -> list[str]:
        return list(CONTROLLERS) if self.controllers == ["all"] else list(self.controllers)


REPORT_FORMATS = ("html", "pdf")


def report_formats(v) -> list[str]:
    """'html,pdf', one name or a list -> the formats in the canonical order (none: figures and tables only).

    Parameters
    ----------
    v : Any
        Comma-separated text or a list of names of REPORT_FORMATS.

    Returns
    -------
    list of str
        In the order of REPORT_FORMATS, possibly empty.

    Raises
    ------
    Invalid
        When ``v`` is not text or a list, or names an unknown format.
    """
    items = v.split(",") if isinstance(v, str) else v
    if not isinstance(items, (list, tuple)):
        raise Invalid(f"must name formats: {', '.join(REPORT_FORMATS)} (comma-separated)")
    items = [str(s).strip() for s in items if str(s).strip()]
    unknown = [s for s in items if s not in REPORT_FORMATS]
    if unknown:
        choose = f"(choose from {', '.join(REPORT_FORMATS)}, comma-separated)"
        raise Invalid(
            f"is not a format {choose}"
            if len(items) == 1
            else f"names an unknown format {short_repr(unknown[0])} {choose}"
        )
    return [f for f in REPORT_FORMATS if f in items]


@dataclass(frozen=True)
class ReportOptions(StageOptions):
    """report: which documents to render (figures/ and tables/ are always written)."""

    STAGE: ClassVar[str] = "report"
    formats: list = option(list(REPORT_FORMATS), report_formats, "html, pdf (comma-separated)", flag="--format")


OPTIONS: dict[str, type[StageOptions]] = {
    cls.STAGE: cls
    for cls in (
        EquilibriumOptions,
        ControllabilityOptions,
        ExactCheckOptions,
        OutputOptions,
        SynthesizeOptions,
        SimulateOptions,
        RoaOptions,
        ReportOptions,
    )
}


# ----------------------------------------------------------------------------------- resolution


@dataclass(frozen=True)
class Config:
    """A parameter set and the resolved options of every stage."""

    params: Params
    options: dict[str, StageOptions]

    def of(self, stage: str) -> StageOptions:
        """One stage's options as configured (simulate's not yet resolved, see ``resolved``).

        Parameters
        ----------
        stage : str
            A stage with options.

        Returns
        -------
        StageOptions

        Raises
        ------
        KeyError
            When the stage has no options.
        """
        return self.options[stage]

    def with_options(self, stage: str, **changes) -> "Config":
        """This configuration with some options of one stage changed (validated like ``--set``).

        Parameters
        ----------
        stage : str
            A stage with options.
        **changes
            New values by option name.

        Returns
        -------
        Config
            A new configuration; this one is unchanged.

        Raises
        ------
        ConfigError
            Listing every problem with the merged options.
        """
        raw = {k: (v, f"{stage}.{k}") for k, v in changes.items()}
        current = self.options[stage]
        merged = {
            f.name: (getattr(current, f.name), f"{stage}.{f.name}") for f in fields(current) if f.name in current.keys()
        }
        merged.update(raw)
        problems: list[str] = []
        opts = type(current).parse(merged, problems)
        if problems:
            raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in options", problems)
        return Config(self.params, {**self.options, stage: opts})

    def resolved(self, stage: str) -> StageOptions:
        """The options a stage runs with (simulate's scenario fields filled in).

        Parameters
        ----------
        stage : str
            A stage with options.

        Returns
        -------
        StageOptions

        Raises
        ------
        ConfigError
            From ``SimulateOptions.resolve``.
        """
        opts = self.options[stage]
        if isinstance(opts, SimulateOptions):
            return opts.resolve(self.params, self.options["synthesize"])
        return opts


def parse(stage: str, raw: dict[str, Any]) -> StageOptions:
    """One stage's options from plain values.

    Parameters
    ----------
    stage : str
        A stage with options (:data:`OPTIONS`).
    raw : dict
        ``{key: value}``; values may be flag text (``"41"``, ``"-3,3,-3,3"``).

    Returns
    -------
    StageOptions
        The stage's options object (defaults for the keys not given).

    Raises
    ------
    ConfigError
        Every problem, each labelled by the key's flag (exit 2).
    """
    if stage not in OPTIONS:
        raise ConfigError(f"unknown stage '{stage}' (known: {', '.join(OPTIONS)})")
    cls = OPTIONS[stage]
    flag_of = {f.name: f.metadata.get("flag") or f"{stage}.{f.name}" for f in fields(cls)}
    problems: list[str] = []
    opts = cls.parse({k: (v, flag_of.get(k, f"{stage}.{k}")) for k, v in raw.items()}, problems)
    if problems:
        raise ConfigError(
            problems[0] if len(problems) == 1 else f"{len(problems)} problems in the {stage} options", problems
        )
    return opts


def parse_set(items: list[str] | tuple[str, ...], problems: list[str]) -> dict[str, dict[str, tuple[Any, str]]]:
    """``--set STAGE.KEY=VALUE`` items -> ``{stage: {key: (value, where)}}`` (VALUE read as YAML); each
    malformed item is appended to ``problems``.

    Parameters
    ----------
    items : list or tuple of str
        The ``--set`` arguments.
    problems : list of str
        Appended to in place: items not of the form STAGE.KEY=VALUE, unknown stages, VALUE that is
        not valid YAML.

    Returns
    -------
    dict
        ``{stage: {key: (value, where)}}``; an empty VALUE is None. Keys are not checked here
        (``StageOptions.parse`` does that).
    """
    from acrobotctl.config import yaml_load

    out: dict[str, dict[str, tuple[Any, str]]] = {}
    for item in items or ():
        name, sep, text = item.partition("=")
        where = f"--set {name.strip()[:60]}" if sep else f"--set {short_repr(item)}"
        stage, dot, key = name.strip().partition(".")
        if not sep or not dot or not key:
            problems.append(f"{where}: must be STAGE.KEY=VALUE (e.g. --set roa.grid=41)")
            continue
        if stage not in OPTIONS:
            problems.append(f"{where}: unknown stage {short_repr(stage)} (known: {', '.join(OPTIONS)})")
            continue
        try:
            value = yaml_load(text) if text.strip() else None
        except Exception as exc:  # PyYAML's errors, refused aliases: the text is not a value
            problems.append(f"{where}: VALUE is not valid YAML ({str(exc).splitlines()[0][:100]})")
            continue
        out.setdefault(stage, {})[key.strip()] = (value, where)
    return out


def resolve(
    params: Params, *, sets: list[str] | tuple[str, ...] = (), flags: dict[str, dict[str, Any]] | None = None
) -> Config:
    """The configuration: flags > ``--set`` > the parameter file's sections > defaults.

    Parameters
    ----------
    params : Params
        The parameter set (its ``sections`` are the file's stage sections).
    sets : sequence of str, optional
        ``--set STAGE.KEY=VALUE`` items (VALUE read as YAML).
    flags : dict, optional
        ``{stage: {key: value}}`` of the command's own flags (None: not given).

    Returns
    -------
    Config
        The parameter set and every stage's options.

    Raises
    ------
    ConfigError
        Every problem at once, one line each naming where the value came from, the value and the
        constraint (exit 2).
    """
    raw: dict[str, dict[str, tuple[Any, str]]] = {s: {} for s in OPTIONS}
    problems: list[str] = []
    where_file = params.source or params.name
    for stage, section in (params.sections or {}).items():
        for key, value in section.items():
            raw[stage][key] = (value, f"{where_file}: {stage}.{key}")
    for stage, items in parse_set(sets, problems).items():
        raw[stage].update(items)
    for stage, given in (flags or {}).items():
        cls = OPTIONS[stage]
        flag_of = {f.name: f.metadata.get("flag") or f"--{f.name}" for f in fields(cls)}
        for key, value in given.items():
            if value is not None:
                raw[stage][key] = (value, flag_of.get(key, f"--{key}"))
    options = {stage: cls.parse(raw[stage], problems) for stage, cls in OPTIONS.items()}
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in the options", problems)
    return Config(params, options)


def defaults_table() -> list[tuple[str, str, Any, str, str]]:
    """(stage, key, default, flag, doc) for every option: the README's and docs' table.

    Returns
    -------
    list of tuple
        ``(stage, key, default, flag, doc)`` in the order of OPTIONS and of each class's fields;
        ``flag`` is ``""`` when the option has none. Fields filled in by ``resolve`` are left out.
    """
    out = []
    for stage, cls in OPTIONS.items():
        for f in fields(cls):
            if f.metadata.get("resolved"):
                continue
            default = f.default if f.default is not MISSING else f.default_factory()
            out.append((stage, f.name, default, f.metadata.get("flag", ""), f.metadata.get("doc", "")))
    return out
