r"""A 2-DOF, single-input mechanical system described by its Lagrangian, read from a system file.

A system file (YAML, read with the project's alias-refusing loader) gives the kinetic energy
T(q, q_dot), the potential V(q), the generalized force B u of the scalar input u, optional viscous
damping D = diag(d_i), and the point the analysis is centred on (``upright``)::

    model: lagrangian
    name: pendubot
    source: "Spong & Block (1995) ..."
    coordinates: [q1, q2]
    parameters: {m1: 1.0, ...}
    kinetic: "..."
    potential: "..."
    input: [1, 0]
    upright: [0, 0]
    manifold_parameter: q1
    damping: [0, 0]          # optional
    input_limit: 10          # optional
    manifold_range: [-3.14159, 3.14159]   # optional: where the CLI samples the manifold parameter

Derivation (Euler-Lagrange)
---------------------------
With L = T - V and T = 1/2 q_dot^T M(q) q_dot (checked: M = d^2 T / d q_dot^2 must not depend on
q_dot and T must equal that quadratic form),

    M(q) q'' + C(q, q') q' + G(q) + D q' = B u,     G = dV/dq,
    C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) q'_i     (Christoffel symbols),

as acrobotctl.model.acrobot does for the acrobot. With x = (q1, q2, q1_dot, q2_dot),

    f(x) = ( q', -M^{-1} (C q' + G + D q') ),     g(x) = ( 0, M^{-1} B ).

Equilibria (the memo, Section 2): x = (q, 0) is an equilibrium with the constant input u_e exactly
when G(q) = B u_e, i.e. when G(q) lies in the span of B. With B_perp = (-B2, B1) that is the one
equation B_perp . G(q) = 0, and then u_e = B . G / (B . B). The manifold is parameterized by the
coordinate ``manifold_parameter`` (the memo's x1); the other coordinate is written as its function
where the equation can be solved in closed form (linear in it, or A sin y + B cos y = 0), else found
numerically by continuation from ``upright``.
"""

from __future__ import annotations

import keyword
import math
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from acrobotctl.config import MAX_TEXT, _is_finite_number, read_yaml_file, short_repr
from acrobotctl.errors import ConfigError, ModelError
from acrobotctl.model.expressions import RESERVED, parse_expression
from acrobotctl.model.system import ControlAffineSystem, controllability_matrix

REQUIRED_KEYS = (
    "model",
    "name",
    "source",
    "coordinates",
    "parameters",
    "kinetic",
    "potential",
    "input",
    "upright",
    "manifold_parameter",
)
# scenarios: the acrobot pipeline's runs, read only when the file is the Table 1 acrobot (table1_parameters)
OPTIONAL_KEYS = ("description", "damping", "input_limit", "manifold_range", "scenarios")
SYSTEM_KEYS = set(REQUIRED_KEYS) | set(OPTIONAL_KEYS)
IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}", re.ASCII)
SYSTEM_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,63}", re.ASCII)
MAX_PARAMETERS = 64
INPUT_SYMBOL = "u"  # the scalar input; a coordinate or parameter may not take this name
EQUILIBRIUM_TOL = 1e-9  # relative: |G - B u_e| <= tol (1 + |G|) at upright counts as an equilibrium
DEFINITE_TOL = 1e-12  # relative: det M > tol M11 M22 at upright counts as positive definite
N_DOF = 2


@dataclass(frozen=True)
class SystemSpec:
    """A validated system file (the numbers and the expressions' text, not yet derived).

    Attributes
    ----------
    name, source, description : str
        The system's name, the citation of its model and parameters, a free description.
    coordinates : tuple of str
        (q1, q2) names; the velocities are ``<name>_dot``.
    parameters : dict of str to float
        Parameter values (SI units).
    kinetic, potential : str
        T(q, q_dot) and V(q) as written in the file.
    input, upright, damping : tuple of float
        B (the generalized force of u = 1), the equilibrium of the analysis, viscous coefficients.
    manifold_parameter : str
        The coordinate that parameterizes the equilibrium manifold.
    input_limit : float or None
        |u| bound, when given.
    manifold_range : tuple of float
        (lo, hi) of the manifold parameter sampled by the command line; (-pi, pi) by default.
    path : str
        The file it was read from.
    """

    name: str
    source: str
    coordinates: tuple[str, str]
    parameters: dict[str, float]
    kinetic: str
    potential: str
    input: tuple[float, float]
    upright: tuple[float, float]
    manifold_parameter: str
    damping: tuple[float, float] = (0.0, 0.0)
    input_limit: float | None = None
    manifold_range: tuple[float, float] = (-math.pi, math.pi)
    description: str = ""
    path: str = "<system>"


def exact(value: float) -> sp.Rational:
    """A number read exactly through its shortest repr (0.083 -> 83/1000), as acrobot.exact does."""
    return sp.Integer(value) if isinstance(value, int) else sp.Rational(repr(float(value)))


# ---------------------------------------------------------------- files


def shipped_system_dirs() -> list[Path]:
    """Where named system files live: the installed package data, then a checkout's systems/.

    Returns
    -------
    list of Path
        The folders that exist, in search order, without duplicates.
    """
    here = Path(__file__).resolve().parent.parent
    dirs = [here / "systems", here.parent / "systems"]
    try:
        from importlib.resources import files

        dirs.insert(0, Path(str(files("acrobotctl.systems"))))
    except (ModuleNotFoundError, TypeError, ValueError):
        pass
    unique = []
    for d in dirs:
        if d.is_dir() and d not in unique:
            unique.append(d)
    return unique


def available_systems() -> list[str]:
    """Names of the shipped system files (stems of ``*.yaml`` in ``shipped_system_dirs()``), sorted."""
    return sorted({p.stem for d in shipped_system_dirs() for p in d.glob("*.yaml")})


def resolve_system_path(spec: str) -> Path:
    """A shipped system's name, or a path (anything with a slash or ending in .yaml/.yml), to its file.

    Raises
    ------
    ConfigError
        When the file does not exist or the name is not shipped (the message lists the shipped ones).
    """
    if "/" in spec or "\\" in spec or spec.endswith((".yaml", ".yml")):
        path = Path(spec)
        if not path.is_file():
            raise ConfigError(f"no such system file '{spec}'")
        return path
    for d in shipped_system_dirs():
        if (d / f"{spec}.yaml").is_file():
            return d / f"{spec}.yaml"
    raise ConfigError(
        f"unknown system '{spec}' (shipped: {', '.join(available_systems()) or 'none found'}; or give a path)"
    )


def is_system_file(raw: Any) -> bool:
    """True when a parsed YAML document declares ``model: lagrangian``."""
    return isinstance(raw, dict) and raw.get("model") == "lagrangian"


def load_system_spec(spec: str | Path) -> SystemSpec:
    """Read and validate a system file; raise one ConfigError listing every problem.

    Parameters
    ----------
    spec : str or Path
        A shipped system's name (``"pendubot"``) or a file path.

    Returns
    -------
    SystemSpec

    Raises
    ------
    ConfigError
        See :func:`validate_system`.
    """
    path = spec if isinstance(spec, Path) else resolve_system_path(spec)
    return validate_system(read_yaml_file(path), where=str(path))


# ---------------------------------------------------------------- validation


def _vector(raw: dict, key: str, where: str, problems: list[str], *, nonnegative: bool = False):
    value = raw[key]
    ok = isinstance(value, list) and len(value) == N_DOF and all(_is_finite_number(v) for v in value)
    if ok and nonnegative and any(v < 0 for v in value):
        ok = False
    if not ok:
        what = "non-negative finite numbers" if nonnegative else "finite numbers"
        length = f" (got {len(value)})" if isinstance(value, list) and len(value) != N_DOF else ""
        problems.append(
            f"{where}: key '{key}' = {short_repr(value)} must be a list of {N_DOF} {what}, "
            + ("[lo, hi]" if key == "manifold_range" else "one per coordinate")
            + length
        )
        return None
    return tuple(float(v) for v in value)


def _numeric_clash(name: str) -> str | None:
    """Coordinates (and their velocities) become argument names of lambdified numpy/math code: a name such
    as ``arctan2`` or ``e`` would shadow what that code calls."""
    import builtins

    for candidate in (name, f"{name}_dot"):
        if hasattr(np, candidate) or hasattr(math, candidate) or hasattr(builtins, candidate):
            return f"clashes with '{candidate}' of numpy, math or Python's builtins (used by the numeric code)"
    return None


def _symbols(coordinates, parameters) -> dict[str, sp.Symbol]:
    names = list(coordinates) + [f"{c}_dot" for c in coordinates] + list(parameters)
    return {n: sp.Symbol(n, real=True) for n in names}


def validate_system(raw: Any, *, where: str = "<system>") -> SystemSpec:
    """Check a parsed system file: schema, names, expressions and the mechanics at ``upright``.

    Parameters
    ----------
    raw : Any
        The parsed YAML document.
    where : str
        Prefix of every message (the file's path).

    Returns
    -------
    SystemSpec

    Raises
    ------
    ConfigError
        Every problem at once, one line each naming the file and the key: unknown or missing keys;
        names that are not identifiers, clash with each other, with a function name, ``pi`` or ``u``;
        parameters that are not finite numbers; an unknown symbol, a function with the wrong number of
        arguments or another refused construct in ``kinetic``/``potential``; ``input``, ``upright`` or
        ``damping`` of the wrong length; a potential depending on velocities; a kinetic energy that is
        not a quadratic form in the velocities or not positive definite at ``upright``; no equilibrium
        at ``upright`` (dV/dq not in the span of ``input``), or one needing more than ``input_limit``.
    """
    if not isinstance(raw, dict):
        got = "an empty file" if raw is None else type(raw).__name__
        raise ConfigError(f"{where}: expected a mapping with keys {', '.join(REQUIRED_KEYS)}; got {got}")
    problems: list[str] = []
    for key in sorted(set(map(str, raw)) - SYSTEM_KEYS):
        problems.append(f"{where}: unknown key {short_repr(key)} (allowed: {', '.join(sorted(SYSTEM_KEYS))})")
    for key in REQUIRED_KEYS:
        if key not in raw:
            problems.append(f"{where}: missing key '{key}'")
    if "model" in raw and raw["model"] != "lagrangian":
        problems.append(f"{where}: key 'model' = {short_repr(raw['model'])} must be 'lagrangian'")
    text = {}
    for key in ("name", "source", "description"):
        if key not in raw:
            continue
        value = raw[key]
        if not isinstance(value, str):
            problems.append(f"{where}: key '{key}' = {short_repr(value)} must be a string")
        elif len(value) > MAX_TEXT:
            problems.append(f"{where}: key '{key}' is longer than {MAX_TEXT} characters")
        elif key == "name" and not SYSTEM_NAME.fullmatch(value):
            problems.append(
                f"{where}: key 'name' = {short_repr(value)} must be 1 to 64 ASCII letters, digits, '_', '-', '.', '+'"
            )
        elif key == "source" and not value.strip():
            problems.append(f"{where}: key 'source' must cite where the model and its parameters come from")
        else:
            text[key] = value

    def bad_name(name: Any) -> str | None:
        if not (isinstance(name, str) and IDENTIFIER.fullmatch(name)) or keyword.iskeyword(name):
            return "must be an identifier: an ASCII letter, then up to 31 letters, digits or '_'"
        if name in RESERVED or name == INPUT_SYMBOL:
            return f"clashes with a reserved name ({', '.join(sorted(RESERVED))}, {INPUT_SYMBOL})"
        return None

    coordinates = None
    if "coordinates" in raw:
        value = raw["coordinates"]
        if not (isinstance(value, list) and len(value) == N_DOF):
            problems.append(f"{where}: key 'coordinates' = {short_repr(value)} must be a list of {N_DOF} names")
        else:
            found = [(c, bad_name(c) or _numeric_clash(c)) for c in value]
            for c, why in found:
                if why:
                    problems.append(f"{where}: key 'coordinates': name {short_repr(c)} {why}")
            if not any(why for _, why in found):
                if value[0] == value[1]:
                    problems.append(f"{where}: key 'coordinates' names '{value[0]}' twice")
                elif value[1] == f"{value[0]}_dot" or value[0] == f"{value[1]}_dot":
                    problems.append(
                        f"{where}: key 'coordinates' = {short_repr(value)}: a coordinate is named like the other's velocity"
                    )
                else:
                    coordinates = tuple(value)
    parameters = None
    if "parameters" in raw:
        value = raw["parameters"] if raw["parameters"] is not None else {}
        if not isinstance(value, dict):
            problems.append(f"{where}: key 'parameters' = {short_repr(value)} must be a mapping of name to number")
        elif len(value) > MAX_PARAMETERS:
            problems.append(f"{where}: key 'parameters' has {len(value)} entries (at most {MAX_PARAMETERS})")
        else:
            parameters = {}
            taken = set(coordinates or ()) | {f"{c}_dot" for c in coordinates or ()}
            for name, number in value.items():
                why = bad_name(name)
                if why is None and name in taken:
                    why = "clashes with a coordinate or velocity name"
                if why:
                    problems.append(f"{where}: key 'parameters': name {short_repr(name)} {why}")
                    continue
                if not _is_finite_number(number):
                    problems.append(f"{where}: key 'parameters.{name}' = {short_repr(number)} must be a finite number")
                    continue
                parameters[name] = float(number)
            if len(parameters) != len(value):
                parameters = None
    vectors = {}
    for key in ("input", "upright", "damping"):
        if key in raw:
            vectors[key] = _vector(raw, key, where, problems, nonnegative=(key == "damping"))
    if vectors.get("input") == (0.0, 0.0):
        problems.append(f"{where}: key 'input' = [0, 0]: the input must act on the system")
        vectors["input"] = None
    input_limit = None
    if "input_limit" in raw and raw["input_limit"] is not None:
        value = raw["input_limit"]
        if not (_is_finite_number(value) and value > 0):
            problems.append(f"{where}: key 'input_limit' = {short_repr(value)} must be a positive finite number")
        else:
            input_limit = float(value)
    manifold_range = (-math.pi, math.pi)
    if "manifold_range" in raw:
        found = _vector(raw, "manifold_range", where, problems)
        if found is not None and not found[0] < found[1]:
            problems.append(
                f"{where}: key 'manifold_range' = {short_repr(raw['manifold_range'])} must be [lo, hi] with lo < hi"
            )
        elif found is not None:
            manifold_range = found
    manifold_parameter = raw.get("manifold_parameter")
    if "manifold_parameter" in raw and coordinates is not None and manifold_parameter not in coordinates:
        problems.append(
            f"{where}: key 'manifold_parameter' = {short_repr(manifold_parameter)} must be one of the coordinates "
            f"({', '.join(coordinates)})"
        )
    expressions = {}
    if coordinates is not None and parameters is not None:
        symbols = _symbols(coordinates, parameters)
        for key in ("kinetic", "potential"):
            if key in raw:
                try:
                    expressions[key] = parse_expression(raw[key], symbols, where=f"{where}: key '{key}'")
                except ConfigError as exc:
                    problems.append(str(exc))
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in {where}", problems)
    spec = SystemSpec(
        name=text["name"],
        source=text["source"],
        description=text.get("description", ""),
        coordinates=coordinates,
        parameters=parameters,
        kinetic=raw["kinetic"],
        potential=raw["potential"],
        input=vectors["input"],
        upright=vectors["upright"],
        damping=vectors.get("damping") or (0.0, 0.0),
        manifold_parameter=manifold_parameter,
        input_limit=input_limit,
        manifold_range=manifold_range,
        path=where,
    )
    try:
        problems = _mechanics_problems(spec, expressions["kinetic"], expressions["potential"])
    except (ArithmeticError, RecursionError, MemoryError) as exc:  # sympy's numeric evaluation overflowing
        problems = [
            f"{where}: keys 'kinetic', 'potential': the expressions cannot be evaluated with these parameters "
            f"({type(exc).__name__}: {str(exc)[:80]}); are the numbers physical?"
        ]
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in {where}", problems)
    return spec


def _float(expr, at: dict | None = None) -> float:
    """``expr`` at the point ``at`` ({symbol: number}) in floating point; nan when not a finite real number.

    Evaluated with the math module (a lambdified sympy tree, built from the whitelisted parse), never with
    sympy's arbitrary precision: exp(exp(exp(100))) must overflow at once, not compute for hours.
    """
    at = at or {}
    names = sorted(expr.free_symbols, key=str)
    if any(n not in at for n in names):
        return math.nan
    try:
        value = sp.lambdify(names, expr, modules="math")(*(float(at[n]) for n in names))
        value = complex(value)
    except (ArithmeticError, ValueError, TypeError, RecursionError):
        return math.nan
    return value.real if value.imag == 0 and math.isfinite(value.real) else math.nan


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in values) + "]"


def _mechanics_problems(spec: SystemSpec, T: sp.Expr, V: sp.Expr) -> list[str]:
    """The checks that need the expressions: V free of velocities, T a positive definite quadratic form at
    upright, an equilibrium at upright (every problem found, one line each)."""
    where = spec.path
    symbols = _symbols(spec.coordinates, spec.parameters)
    q = [symbols[c] for c in spec.coordinates]
    qd = [symbols[f"{c}_dot"] for c in spec.coordinates]
    values = {symbols[n]: exact(v) for n, v in spec.parameters.items()}
    T, V = T.subs(values), V.subs(values)
    problems = []
    if V.free_symbols & set(qd):
        problems.append(f"{where}: key 'potential' depends on the velocities; V may depend on the coordinates only")
    M = sp.hessian(T, qd)
    if any(sp.simplify(entry).free_symbols & set(qd) for entry in M):
        problems.append(
            f"{where}: key 'kinetic' is not quadratic in the velocities: its Hessian in "
            f"({', '.join(str(s) for s in qd)}) depends on them"
        )
        return problems
    quadratic = (sp.Matrix([qd]) * M * sp.Matrix(qd))[0, 0] / 2
    if sp.simplify(sp.expand(T - quadratic)) != 0:
        problems.append(
            f"{where}: key 'kinetic' must be a quadratic form 1/2 q_dot^T M(q) q_dot in the velocities "
            "(it has terms of degree 0 or 1 in them)"
        )
    up = dict(zip(q, (exact(v) for v in spec.upright), strict=True))
    M0 = [[_float(M[i, j], up) for j in range(N_DOF)] for i in range(N_DOF)]
    flat = [v for row in M0 for v in row]
    if not all(math.isfinite(v) for v in flat):
        problems.append(f"{where}: key 'kinetic': the mass matrix is not finite at upright = {_fmt(spec.upright)}")
    else:
        det = M0[0][0] * M0[1][1] - M0[0][1] * M0[1][0]
        if not (M0[0][0] > 0 and det > DEFINITE_TOL * abs(M0[0][0] * M0[1][1])):
            problems.append(
                f"{where}: key 'kinetic': the mass matrix M = d^2T/dq_dot^2 = {M0} at upright = "
                f"{_fmt(spec.upright)} is not positive definite"
            )
    G0 = [_float(sp.diff(V, qi), up) for qi in q]
    if not all(math.isfinite(v) for v in G0):
        problems.append(f"{where}: key 'potential': dV/dq is not finite at upright = {_fmt(spec.upright)}")
        return problems
    B = spec.input
    # The manifold B_perp . dV/dq = 0 is a curve over manifold_parameter only if the equation involves the
    # other coordinate (or vanishes identically: then every configuration is an equilibrium).
    k = spec.coordinates.index(spec.manifold_parameter)
    h = sp.simplify(-exact(B[1]) * sp.diff(V, q[0]) + exact(B[0]) * sp.diff(V, q[1]))
    if h != 0 and not h.has(q[1 - k]):
        problems.append(
            f"{where}: key 'manifold_parameter' = '{spec.manifold_parameter}': the equilibria (where dV/dq is in "
            f"the span of input) do not depend on {spec.coordinates[1 - k]}, so they cannot be parameterized by "
            f"{spec.manifold_parameter}; use manifold_parameter: {spec.coordinates[1 - k]}"
        )
    u_e = (B[0] * G0[0] + B[1] * G0[1]) / (B[0] ** 2 + B[1] ** 2)
    residual = math.hypot(G0[0] - B[0] * u_e, G0[1] - B[1] * u_e)
    if residual > EQUILIBRIUM_TOL * (1 + math.hypot(*G0)):
        problems.append(
            f"{where}: key 'upright' = {_fmt(spec.upright)} is not an equilibrium: dV/dq = {_fmt(G0)} there is not "
            f"in the span of input = {_fmt(B)}, so no constant u holds it"
        )
    elif spec.input_limit is not None and abs(u_e) > spec.input_limit:
        problems.append(
            f"{where}: key 'upright' = {_fmt(spec.upright)} needs the constant input u = {u_e:.6g} to be held, "
            f"beyond input_limit = {spec.input_limit:g}"
        )
    return problems


# ---------------------------------------------------------------- derivation


@dataclass(frozen=True)
class EquilibriumManifoldLagrangian:
    """The equilibria (q, 0) with constant input u_e of a Lagrangian system (memo, Section 2).

    Attributes
    ----------
    parameter, other : sympy.Symbol
        The coordinate parameterizing the manifold (``manifold_parameter``) and the other one.
    equation : sympy.Expr
        B_perp . dV/dq; the equilibria are its zeros (with q_dot = 0).
    other_closed_form : sympy.Expr or None
        ``other`` as a function of ``parameter`` on the branch through ``upright``, when found in
        closed form.
    trim : sympy.Expr
        u_e = B . dV/dq / (B . B) as a function of the coordinates.
    """

    parameter: sp.Symbol
    other: sp.Symbol
    equation: sp.Expr
    other_closed_form: sp.Expr | None
    trim: sp.Expr


@dataclass(frozen=True)
class LagrangianSystem:
    """A system file's model: T, V, the Euler-Lagrange terms and the control-affine f, g.

    Attributes
    ----------
    spec : SystemSpec
        The validated file.
    q, qdot : tuple of sympy.Symbol
        Coordinates and velocities; the state is x = (q1, q2, q1_dot, q2_dot).
    T, V : sympy.Expr
        Kinetic and potential energy with the parameters substituted exactly.
    M, C, G, D, B : sympy.Matrix
        Mass matrix (2 x 2), Coriolis matrix (2 x 2), dV/dq (2 x 1), damping (2 x 2), input (2 x 1) of
        M q'' + C q' + G + D q' = B u.
    system : ControlAffineSystem
        x' = f(x) + g(x) u.
    """

    spec: SystemSpec
    q: tuple
    qdot: tuple
    T: sp.Expr
    V: sp.Expr
    M: sp.Matrix
    C: sp.Matrix
    G: sp.Matrix
    D: sp.Matrix
    B: sp.Matrix
    system: ControlAffineSystem
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def f(self) -> sp.Matrix:
        """Drift f(x), shape (4, 1)."""
        return self.system.f

    @property
    def g(self) -> sp.Matrix:
        """Input vector field g(x), shape (4, 1)."""
        return self.system.g

    @property
    def u(self) -> sp.Symbol:
        return self.system.u

    @property
    def states(self) -> tuple:
        return self.system.states

    @property
    def state_names(self) -> tuple:
        return self.system.state_names

    @property
    def upright(self) -> dict:
        """``{state symbol: exact value}`` of the upright point (at rest)."""
        values = [exact(v) for v in self.spec.upright] + [sp.Integer(0), sp.Integer(0)]
        return dict(zip(self.states, values, strict=True))

    @property
    def upright_trim(self) -> sp.Expr:
        """u_e holding the upright point: B . G / (B . B) there (0 when gravity does not act on it)."""
        return sp.simplify(self.manifold.trim.subs(self.upright))

    def linearize(self, x0: dict | None = None, u0=None) -> tuple[sp.Matrix, sp.Matrix]:
        """The Jacobian linearization A = d(f + g u)/dx, b = g (the trim term u0 dg/dx kept, Section 3.1).

        Parameters
        ----------
        x0 : dict, optional
            ``{state symbol: value}``; the upright point by default.
        u0 : number or sympy.Expr, optional
            The input there; the upright trim by default.

        Returns
        -------
        A : sympy.Matrix, shape (4, 4)
        b : sympy.Matrix, shape (4, 1)
            Exact (simplified) at the upright point.
        """
        if x0 is None:
            x0 = self.upright
        if u0 is None:
            u0 = self.upright_trim
        A, b = self.system.jacobian_linearization(x0, u0)
        return sp.simplify(A), sp.simplify(b)

    def transfer_functions(self) -> dict[str, tuple[list, list]]:
        """From u to each coordinate, about the upright point: q_i(s)/u(s) = e_i (sI - A)^{-1} b.

        Returns
        -------
        dict of str to (list, list)
            ``{coordinate name: (num, den)}``, exact coefficients, highest power of s first; ``den`` is
            the monic characteristic polynomial det(sI - A), ``num`` has no leading zeros.
        """
        s = sp.Symbol("s")
        A, b = self.linearize()
        n = A.shape[0]
        den = (s * sp.eye(n) - A).det(method="berkowitz")
        adj = (s * sp.eye(n) - A).adjugate() * b
        out = {}
        for i, name in enumerate(self.spec.coordinates):
            num = sp.Poly(sp.expand(adj[i]), s).all_coeffs()
            while len(num) > 1 and num[0] == 0:
                num = num[1:]
            out[name] = (
                [sp.simplify(c) for c in num],
                [sp.simplify(c) for c in sp.Poly(sp.expand(den), s).all_coeffs()],
            )
        return out

    def controllability_determinant_upright(self) -> sp.Expr:
        """det [b, Ab, A^2 b, A^3 b] at the upright point, exact."""
        A, b = self.linearize()
        return sp.simplify(controllability_matrix(A, b).det())

    def controllability_determinant_on_manifold(self) -> sp.Expr | None:
        """det [b, Ab, A^2 b, A^3 b] along the manifold as an expression in ``manifold_parameter``.

        A = d(f + g u)/dx with the trim u_e, and b = g, at x_e = (q(p), 0) with the other coordinate in closed
        form (Berkowitz determinant, not simplified: it can be thousands of operations).

        Returns
        -------
        sympy.Expr or None
            None when the manifold has no closed form (use ``controllability_along_manifold``).
        """
        m = self.manifold
        if m.other_closed_form is None:
            return None
        point = {m.other: m.other_closed_form, self.qdot[0]: 0, self.qdot[1]: 0}
        u_e = m.trim.subs(point)
        A = self.system.rhs().jacobian(self.system.x).subs(self.u, u_e).subs(point)
        b = self.g.subs(point)
        return controllability_matrix(A, b).det(method="berkowitz")

    @cached_property
    def manifold(self) -> EquilibriumManifoldLagrangian:
        """The equilibrium manifold (see :class:`EquilibriumManifoldLagrangian`)."""
        B = [self.B[0], self.B[1]]
        G = [self.G[0], self.G[1]]
        equation = sp.simplify(-B[1] * G[0] + B[0] * G[1])
        trim = sp.simplify((B[0] * G[0] + B[1] * G[1]) / (B[0] ** 2 + B[1] ** 2))
        k = self.spec.coordinates.index(self.spec.manifold_parameter)
        parameter, other = self.q[k], self.q[1 - k]
        upright = {self.q[i]: exact(self.spec.upright[i]) for i in range(N_DOF)}
        closed = _solve_branch(equation, other, parameter, upright)
        return EquilibriumManifoldLagrangian(parameter, other, equation, closed, trim)

    @cached_property
    def numeric(self):
        """f, g and their Jacobians lambdified (acrobotctl.model.linearization.NumericFields)."""
        from acrobotctl.model.linearization import numeric_fields

        return numeric_fields(self.system)

    def rhs(self, x, u) -> np.ndarray:
        """f(x) + g(x) u in floating point.

        Parameters
        ----------
        x : array_like, shape (4,)
        u : float

        Returns
        -------
        ndarray, shape (4,)
        """
        return self.numeric.rhs(x, u)

    def manifold_points(self, values) -> tuple[np.ndarray, np.ndarray]:
        """Equilibria along the manifold at the given values of ``manifold_parameter``.

        The closed form is used where there is one; otherwise Newton's method on the manifold equation,
        continued from ``upright`` outward (a point where it does not converge, or where the manifold
        turns back, is nan).

        Parameters
        ----------
        values : array_like, shape (k,)
            Values of the manifold parameter.

        Returns
        -------
        x_e : ndarray, shape (4, k)
            States (q1, q2, 0, 0).
        u_e : ndarray, shape (k,)
            The inputs holding them.
        """
        m = self.manifold
        values = np.asarray(values, dtype=float).ravel()
        k = self.q.index(m.parameter)
        other = np.full(values.shape, np.nan)
        if m.other_closed_form is not None:
            fn = sp.lambdify([m.parameter], m.other_closed_form, modules="numpy")
            other = np.asarray(fn(values), dtype=float) * np.ones_like(values)
        else:
            h = sp.lambdify([m.parameter, m.other], m.equation, modules="numpy")
            dh = sp.lambdify([m.parameter, m.other], sp.diff(m.equation, m.other), modules="numpy")
            p0, y0 = float(self.spec.upright[k]), float(self.spec.upright[1 - k])
            for direction in (1, -1):
                order = np.argsort(values) if direction == 1 else np.argsort(values)[::-1]
                p_prev, y = p0, y0
                for i in order:
                    if (values[i] - p0) * direction < 0:
                        continue
                    y = _newton(h, dh, values[i], y, p_prev)
                    other[i] = y
                    if not np.isfinite(y):
                        break
                    p_prev = values[i]
        q = np.zeros((N_DOF, values.size))
        q[k], q[1 - k] = values, other
        trim = sp.lambdify(list(self.q), m.trim, modules="numpy")
        u_e = np.asarray(trim(q[0], q[1]), dtype=float) * np.ones_like(values)
        return np.vstack([q, np.zeros_like(q)]), u_e

    def controllability_along_manifold(self, values) -> np.ndarray:
        """det [b, Ab, A^2 b, A^3 b] of the linearization (with its trim) at each manifold point.

        Parameters
        ----------
        values : array_like, shape (k,)
            Values of the manifold parameter.

        Returns
        -------
        ndarray, shape (k,)
            nan where the manifold point was not found.
        """
        from acrobotctl.model.linearization import ctrb_det

        x_e, u_e = self.manifold_points(values)
        out = np.full(u_e.shape, np.nan)
        for i in range(u_e.size):
            if np.all(np.isfinite(x_e[:, i])) and np.isfinite(u_e[i]):
                A, b = self.numeric.linearization(x_e[:, i], u_e[i])
                out[i] = ctrb_det(A, b)
        return out


def _newton(h, dh, p, y, p_prev, *, iterations: int = 50) -> float:
    """A zero of h(p, .) near y (nan when Newton does not converge or the slope vanishes)."""
    for _ in range(iterations):
        value, slope = float(h(p, y)), float(dh(p, y))
        if not (math.isfinite(value) and math.isfinite(slope)) or abs(slope) < 1e-12:
            return math.nan
        step = value / slope
        y -= step
        if abs(step) < 1e-13 * (1 + abs(y)):
            return y if abs(y) < 1e6 else math.nan
    return math.nan


def _solve_branch(equation: sp.Expr, other: sp.Symbol, parameter: sp.Symbol, upright: dict) -> sp.Expr | None:
    """``other`` as a closed-form function of ``parameter`` solving equation = 0 through upright, or None.

    Two forms are solved (no general solver: sympy's may take minutes): equation linear in ``other``, and
    a sin(other) + b cos(other) = 0 with a, b free of ``other`` (the two-link pendulums: gravity torques are
    sines of sums of angles), whose zeros are other = atan2(-b, a) and atan2(b, -a) (+ 2 pi k); the branch
    through upright is chosen. When the equation does not involve ``other``, the upright value is kept.
    """
    target = float(upright[other])
    if not equation.has(other):
        return upright[other] if equation == 0 else None
    candidates = []
    expanded = sp.expand(sp.expand_trig(equation))
    poly = sp.Poly(expanded, other) if expanded.is_polynomial(other) else None
    if poly is not None and poly.degree() == 1:
        a1, a0 = poly.all_coeffs()
        candidates.append(-a0 / a1)
    else:
        s, c = sp.Dummy("s"), sp.Dummy("c")
        replaced = expanded.subs({sp.sin(other): s, sp.cos(other): c})
        if not replaced.has(other) and replaced.is_polynomial(s, c):
            poly2 = sp.Poly(replaced, s, c)
            if poly2.total_degree() == 1 and poly2.coeff_monomial(1) == 0:
                a, b = poly2.coeff_monomial(s), poly2.coeff_monomial(c)
                candidates += [sp.atan2(-b, a), sp.atan2(b, -a)]
    for candidate in candidates:
        at = _float(candidate, upright)
        if not math.isfinite(at):
            continue
        turns = round((target - at) / (2 * math.pi))
        if abs(at + 2 * math.pi * turns - target) < 1e-9:
            return sp.simplify(candidate + 2 * sp.pi * turns) if turns else candidate
    return None


def derive(spec: SystemSpec) -> LagrangianSystem:
    """The Euler-Lagrange equations of a validated system file, in control-affine form.

    Parameters
    ----------
    spec : SystemSpec
        From :func:`load_system_spec` or :func:`validate_system`.

    Returns
    -------
    LagrangianSystem
        With M, C (Christoffel symbols), G, D, B and f, g simplified (parameters exact).

    Raises
    ------
    ModelError
        When M cannot be inverted symbolically (det M identically zero).
    """
    symbols = _symbols(spec.coordinates, spec.parameters)
    q = tuple(symbols[c] for c in spec.coordinates)
    qd = tuple(symbols[f"{c}_dot"] for c in spec.coordinates)
    values = {symbols[n]: exact(v) for n, v in spec.parameters.items()}
    T = parse_expression(spec.kinetic, symbols, where=f"{spec.path}: key 'kinetic'").subs(values)
    V = parse_expression(spec.potential, symbols, where=f"{spec.path}: key 'potential'").subs(values)
    M = sp.simplify(sp.hessian(T, qd))
    G = sp.simplify(sp.Matrix([V]).jacobian(q).T)
    C = sp.zeros(N_DOF, N_DOF)
    for k in range(N_DOF):
        for j in range(N_DOF):
            C[k, j] = sp.simplify(
                sum(
                    sp.Rational(1, 2)
                    * (sp.diff(M[k, j], q[i]) + sp.diff(M[k, i], q[j]) - sp.diff(M[i, j], q[k]))
                    * qd[i]
                    for i in range(N_DOF)
                )
            )
    D = sp.diag(*(exact(d) for d in spec.damping))
    B = sp.Matrix([exact(b) for b in spec.input])
    det = sp.simplify(M.det())
    if det == 0:
        raise ModelError(f"{spec.path}: the mass matrix is singular everywhere (det M = 0)")
    Minv = M.adjugate() / det
    qdv = sp.Matrix(qd)
    accel = sp.simplify(-Minv * (C * qdv + G + D * qdv))
    accel_u = sp.simplify(Minv * B)
    u = sp.Symbol(INPUT_SYMBOL, real=True)
    system = ControlAffineSystem(
        states=q + qd,
        f=sp.Matrix([*qd, accel[0], accel[1]]),
        g=sp.Matrix([0, 0, accel_u[0], accel_u[1]]),
        u=u,
        state_names=tuple(spec.coordinates) + tuple(f"{c}_dot" for c in spec.coordinates),
    )
    return LagrangianSystem(spec=spec, q=q, qdot=qd, T=T, V=V, M=M, C=C, G=G, D=D, B=B, system=system)


TABLE1_KEYS = ("l1", "l2", "m1", "m2", "g")


def table1_parameters(spec: SystemSpec) -> dict[str, float] | None:
    """l1, l2, m1, m2, g when the system file is the memo's acrobot of Table 1, else None.

    It is when its coordinates are (theta1, theta2) in the memo's sense (the torque acts on the second,
    ``input: [0, 1]``, the manifold is parameterized by the second, upright at 0, no damping), its parameters
    include l1, l2, m1, m2, g, and its Euler-Lagrange terms M, C and dV/dq equal the acrobot model's
    (``acrobot.mcg``, eqs. (1)-(3)) with those values, exactly (sympy, the coordinates renamed). Such a file
    then runs the acrobot pipeline (every table and figure of the memo) under its own name.

    Parameters
    ----------
    spec : SystemSpec
        A validated system file.

    Returns
    -------
    dict or None
        ``{"l1": ..., "l2": ..., "m1": ..., "m2": ..., "g": ...}`` or None.
    """
    if not (
        all(k in spec.parameters for k in TABLE1_KEYS)
        and tuple(spec.input) == (0.0, 1.0)
        and tuple(spec.upright) == (0.0, 0.0)
        and tuple(spec.damping) == (0.0, 0.0)
        and spec.manifold_parameter == spec.coordinates[1]
    ):
        return None
    from acrobotctl.config import Params
    from acrobotctl.model import acrobot as ac

    values = {k: float(spec.parameters[k]) for k in TABLE1_KEYS}
    try:
        system = derive(spec)
        M, C, G = ac.mcg(Params(name="table1-check", **values))
    except (ArithmeticError, RecursionError, MemoryError, ModelError, TypeError, ValueError):
        return None
    rename = {
        ac.theta1: system.q[0],
        ac.theta2: system.q[1],
        ac.theta1dot: system.qdot[0],
        ac.theta2dot: system.qdot[1],
    }
    for mine, theirs in ((system.M, M), (system.C, C), (system.G, G)):
        if any(sp.simplify(d) != 0 for d in (mine - theirs.xreplace(rename))):
            return None
    return values


def load_system(spec: str | Path) -> LagrangianSystem:
    """Read, validate and derive a system file (see :func:`load_system_spec` and :func:`derive`).

    Raises
    ------
    ConfigError
        When the file is invalid (every problem listed).
    ModelError
        When the derivation fails (a singular mass matrix, or sympy's arithmetic overflowing).
    """
    checked = load_system_spec(spec)
    try:
        return derive(checked)
    except (ArithmeticError, RecursionError, MemoryError) as exc:
        raise ModelError(
            f"{checked.path}: the equations of motion cannot be derived ({type(exc).__name__}: {str(exc)[:80]})"
        ) from None


# ---------------------------------------------------------------- summaries (what the command line prints)


def _number(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def equilibrium_summary(system: LagrangianSystem, samples: int = 361) -> dict:
    """The equilibrium manifold as plain data: its equation, closed form, trim, and samples.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    samples : int
        Number of values of the manifold parameter, evenly spaced on ``spec.manifold_range``.

    Returns
    -------
    dict
        ``system``, ``source``, ``coordinates``, ``manifold_parameter``, ``equation`` (text, = 0),
        ``other`` and ``other_closed_form`` (text or None), ``trim`` (text), ``upright`` and ``upright_trim``,
        and ``points``: ``{"parameter", "q", "u_e"}`` per sample (None where the manifold was not found).
    """
    m = system.manifold
    values = np.linspace(*system.spec.manifold_range, samples)
    x_e, u_e = system.manifold_points(values)
    points = [
        {
            "parameter": float(values[i]),
            "q": [_number(x_e[0, i]), _number(x_e[1, i])],
            "u_e": _number(u_e[i]),
        }
        for i in range(values.size)
    ]
    return {
        "system": system.name,
        "source": system.spec.source,
        "coordinates": list(system.spec.coordinates),
        "manifold_parameter": str(m.parameter),
        "other": str(m.other),
        "equation": sp.sstr(m.equation),
        "other_closed_form": None if m.other_closed_form is None else sp.sstr(m.other_closed_form),
        "trim": sp.sstr(m.trim),
        "upright": list(system.spec.upright),
        "upright_trim": float(system.upright_trim),
        "points": points,
    }


def controllability_summary(system: LagrangianSystem, samples: int = 61) -> dict:
    """The linearization at upright, its transfer functions and controllability, as plain data.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    samples : int
        Number of manifold points at which det [b, Ab, A^2 b, A^3 b] is evaluated.

    Returns
    -------
    dict
        ``A``, ``b`` (floats) and ``A_exact``, ``b_exact`` (text) at upright with its trim;
        ``transfer_functions``: per coordinate ``{"num", "den", "num_exact", "den_exact"}`` (highest power
        of s first); ``det_upright`` and ``det_upright_exact``; ``det_along_manifold``:
        ``{"parameter", "det"}`` per sample; ``uncontrollable_near``: manifold parameter values where the
        sampled determinant changes sign or vanishes.
    """
    A, b = system.linearize()
    tfs = system.transfer_functions()
    det0 = system.controllability_determinant_upright()
    values = np.linspace(*system.spec.manifold_range, samples)
    dets = system.controllability_along_manifold(values)
    crossings = []
    for i in range(values.size - 1):
        d0, d1 = dets[i], dets[i + 1]
        if np.isfinite(d0) and np.isfinite(d1) and (d0 == 0 or d0 * d1 < 0):
            crossings.append(float(values[i] if d0 == 0 else values[i] - d0 * (values[i + 1] - values[i]) / (d1 - d0)))
    return {
        "system": system.name,
        "states": list(system.state_names),
        "upright": list(system.spec.upright),
        "upright_trim": float(system.upright_trim),
        "A": [[float(v) for v in A.row(i)] for i in range(A.rows)],
        "b": [float(v) for v in b],
        "A_exact": [[sp.sstr(v) for v in A.row(i)] for i in range(A.rows)],
        "b_exact": [sp.sstr(v) for v in b],
        "transfer_functions": {
            name: {
                "num": [float(c) for c in num],
                "den": [float(c) for c in den],
                "num_exact": [sp.sstr(c) for c in num],
                "den_exact": [sp.sstr(c) for c in den],
            }
            for name, (num, den) in tfs.items()
        },
        "det_upright": float(det0),
        "det_upright_exact": sp.sstr(det0),
        "det_along_manifold": [{"parameter": float(values[i]), "det": _number(dets[i])} for i in range(values.size)],
        "uncontrollable_near": crossings,
    }
