r"""The report of a Lagrangian system file (``acrobotctl report --params pendubot``): the memo's method applied to
any 2-DOF, single-input system, as generic findings.

What it holds, in the memo's order, each from one summary of the command line (nothing is cached):

* the system: its file's name, description, source, parameters, T and V (typeset with :mod:`math`);
* the equilibrium manifold (Section 2; :func:`acrobotctl.model.lagrangian.equilibrium_summary`): the other
  coordinate and the holding input u_e against the manifold parameter;
* controllability along the manifold (Section 3.1; ``controllability_summary``): det [b, Ab, A^2 b, A^3 b] on a
  symlog axis (it spans many decades and changes sign), where it vanishes, the transfer functions at upright;
* exact linearization (Section 3.2; ``system_findings.exact_check_summary``): the verdict and the bracket
  determinants at the sample states;
* the artificial output of eq. (14) (Section 4.3; ``system_findings.output_summary``): c2..c4 against x1, where
  eq. (14) has no solution, the relative degree at upright;
* the controllers of Section 5 and one stabilization run each, when :mod:`acrobotctl.model.generic_control` is
  installed (imported inside a try: without it, or when its design raises, the section says why in one
  sentence and the rest is written).

A "Findings" box at the top answers four questions from those summaries' data. None of the memo's claims of
its own parameter sets (Table 1, the figures' values) is judged here.

"Vanishes" for det C: a sign change between two samples (the summary's ``uncontrollable_near``), or a sample
whose |det C| is below :data:`DET_ZERO` times the largest sampled |det C| (the pendubot's det C touches 0 at
q1 = +-pi/2 without changing sign; in float64 it is 1e-31 there against 4e3 at upright).

Output: the same folder rules as the acrobot report (:func:`acrobotctl.report.build.check_out`: an existing
folder is replaced only when it is empty or holds the ``.acrobotctl-report`` mark), written into a temporary
sibling and renamed into place, so a failed run leaves the previous report and never deletes a user's file.
Figures are SVG with fixed hash salt and no date (:func:`acrobotctl.report.figures.save_svg`); the HTML has
no dates or timings.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from acrobotctl.errors import AcrobotctlError, ConfigError

MANIFOLD_SAMPLES = 361  # values of the manifold parameter for the manifold figure (as `equilibrium`)
SAMPLES = 241  # values for det C and c(x1): every 1.5 degrees of [-pi, pi]
C_ZERO = 1e-12  # a coefficient of c below this fraction of the largest is round-off (printed as 0)
OUTPUT_LINTHRESH = 1e-2  # the symlog axis of c(x1) is linear within this of 0
DET_ZERO = 1e-9  # |det C| below this fraction of the largest sampled |det C| counts as vanishing
POLES = (-3.5, -3.5, -3.5, -3.5)  # the memo's closed-loop poles (Section 5)
RUN_SECONDS = 10.0  # length of each stabilization run [s]
RUN_STEP = 0.02  # output step of a run [s]
ROA_POINTS = 15  # grid points per axis of the report's region-of-attraction map (roa --grid N for a finer one)
FORMATS = ("html", "pdf")
CONTROL_MODULE = "acrobotctl.model.generic_control"  # optional: the controllers section needs it
SUMMARIES = ("equilibrium", "controllability", "exact-check", "output")


@dataclass(frozen=True)
class Finding:
    """One answer of the findings box: the question, the answer in words, and whether it is a yes (None:
    not determined)."""

    question: str
    answer: str
    yes: bool | None


@dataclass(frozen=True)
class Summaries:
    """The four summaries of the command line for one system (:func:`summarize`).

    Attributes
    ----------
    data : dict
        Summary name (``equilibrium``, ``controllability``, ``exact-check``, ``output``) -> its plain data, as
        ``--json`` prints it.
    failed : dict
        Summary name -> why it could not be computed (the error's message).
    """

    data: dict
    failed: dict


@dataclass(frozen=True)
class ControllerRuns:
    """The controllers section's content (:func:`controllers`).

    Attributes
    ----------
    available : bool
        Whether the design was made.
    reason : str
        When not available: one sentence saying why; else "".
    domain : tuple of float or None
        (lo, hi) of the manifold parameter where the controllers are defined.
    checks : list of dict
        ``{"id", "ok", "text"}`` per check of the design.
    runs : dict
        Controller name -> its run (``t``, ``x`` (4 x n), ``u``, ``status``, ``t_end``), or ``{"error": message}``
        when the run raised.
    """

    available: bool
    reason: str = ""
    domain: tuple[float, float] | None = None
    checks: list = field(default_factory=list)
    runs: dict = field(default_factory=dict)
    roa: dict = field(default_factory=dict)  # controller -> generic_control.roa_grid's result, or {"error": ...}


@dataclass
class SystemReportResult:
    """What :func:`build_system_report` wrote.

    Attributes
    ----------
    out : Path
        The report folder.
    system : str
        The system's name.
    formats : tuple of str
        The documents written (``html``, ``pdf``).
    documents : list of Path
        Their paths (inside ``out``).
    figures : list of str
        The figure files, relative to ``out``.
    findings : list of Finding
        The findings box.
    failed : dict of str to str
        Summary name -> why it could not be computed (its section says so; the rest is written).
    controllers : str
        "" when the controllers section was drawn, else the one sentence saying why not.
    roa : dict
        Controller -> its region-of-attraction map (``generic_control.roa_grid``), or ``{"error": ...}``.
    """

    out: Path
    system: str
    formats: tuple[str, ...]
    documents: list[Path] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    findings: list[Finding] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    controllers: str = ""
    roa: dict = field(default_factory=dict)


# ---------------------------------------------------------------- computing


def summarize(system, *, samples: int = SAMPLES) -> Summaries:
    """The four summaries of the command line, each on its own: one that raises is recorded, not propagated.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    samples : int
        Values of the manifold parameter for det C and c(x1).

    Returns
    -------
    Summaries
        Each summary's data, or why it failed.
    """
    from acrobotctl.model.lagrangian import controllability_summary, equilibrium_summary
    from acrobotctl.model.system_findings import exact_check_summary, output_summary

    calls = {
        "equilibrium": lambda: equilibrium_summary(system, MANIFOLD_SAMPLES),
        "controllability": lambda: controllability_summary(system, samples),
        "exact-check": lambda: exact_check_summary(system),
        "output": lambda: output_summary(system, samples),
    }
    data, failed = {}, {}
    for name, call in calls.items():
        try:
            data[name] = call()
        except AcrobotctlError as exc:
            failed[name] = str(exc)
        except (ArithmeticError, ValueError, TypeError, np.linalg.LinAlgError) as exc:
            failed[name] = f"{name}: internal error ({type(exc).__name__}: {str(exc)[:160]})"
    return Summaries(data, failed)


def vanishing(points: list[dict], crossings: list[float]) -> list[float]:
    """Where det C vanishes along the manifold: each run of samples with |det| <= DET_ZERO max |det| (its sample
    of smallest |det|), and the summary's sign changes that are not next to such a run, sorted. Empty when det C
    is 0 at every sample (see :func:`identically_zero`).

    Parameters
    ----------
    points : list of dict
        ``{"parameter", "det"}`` per sample (det None where not found).
    crossings : list of float
        The summary's ``uncontrollable_near``.

    Returns
    -------
    list of float
        Values of the manifold parameter.
    """
    values = [(p["parameter"], abs(p["det"])) for p in points if p["det"] is not None]
    if not values:
        return sorted(crossings)
    top = max(d for _, d in values)
    if top == 0:
        return []
    spans: list[tuple[float, float]] = []
    found: list[float] = []
    run: list[tuple[float, float]] = []
    for p, d in values + [(math.nan, math.inf)]:
        if d <= DET_ZERO * top:
            run.append((p, d))
        elif run:
            found.append(min(run, key=lambda item: item[1])[0])
            spans.append((run[0][0], run[-1][0]))
            run = []
    step = min((abs(b[0] - a[0]) for a, b in zip(values, values[1:], strict=False)), default=0.0)
    found += [c for c in crossings if not any(lo - step <= c <= hi + step for lo, hi in spans)]
    return sorted(found)


def identically_zero(points: list[dict]) -> bool:
    """Whether det C is exactly 0 at every sample where it was computed (and at one at least)."""
    values = [p["det"] for p in points if p["det"] is not None]
    return bool(values) and all(d == 0 for d in values)


def _g(x: float) -> str:
    return "not finite" if x is None or not math.isfinite(x) else f"{x + 0.0:.4g}"


def _values(values: list[float], limit: int = 8) -> str:
    shown = ", ".join(_g(v) for v in values[:limit])
    return shown + (f" and {len(values) - limit} more" if len(values) > limit else "")


def findings(system, data: dict, failed: dict) -> list[Finding]:
    """The findings box: four questions answered from the summaries' data, in words.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system (names and the manifold range).
    data, failed : dict
        ``Summaries.data`` and ``Summaries.failed`` of :func:`summarize`.

    Returns
    -------
    list of Finding
        Controllable along the manifold; exactly linearizable; where eq. (14) is solvable; the relative
        degree at upright.
    """
    lo, hi = system.spec.manifold_range
    p = str(system.manifold.parameter)
    span = f"{p} in [{_g(lo)}, {_g(hi)}]"
    out = []
    q = "Controllable along the equilibrium manifold?"
    if "controllability" in data:
        c = data["controllability"]
        zeros = vanishing(c["det_along_manifold"], c["uncontrollable_near"])
        n = len(c["det_along_manifold"])
        up = c["det_upright"]
        if up == 0:
            out.append(Finding(q, "No: the linearization at upright is not controllable (det C = 0 there).", False))
        elif identically_zero(c["det_along_manifold"]):
            out.append(
                Finding(
                    q,
                    f"At upright yes (det C = {_g(up)}); elsewhere no: det C = 0 at all {n} samples of {span}.",
                    False,
                )
            )
        elif zeros:
            out.append(
                Finding(
                    q,
                    f"At upright yes (det C = {_g(up)}); along the manifold the linearization loses controllability "
                    f"(det C vanishes) at {p} = {_values(zeros)} ({n} samples of {span}).",
                    False,
                )
            )
        else:
            out.append(
                Finding(q, f"Yes: det C is nonzero at upright ({_g(up)}) and at all {n} samples of {span}.", True)
            )
    else:
        out.append(Finding(q, f"Not determined: {failed['controllability']}", None))
    q = "Exactly feedback-linearizable (involutive) about upright?"
    if "exact-check" in data:
        e = data["exact-check"]
        s = e["sampling"]
        if e["involutive"] is None:
            out.append(
                Finding(
                    q,
                    f"No: the rank condition fails at upright (g, ad_f g, ad_f² g, ad_f³ g have rank "
                    f"{e['rank_upright']}), so the involutivity condition is not evaluated.",
                    False,
                )
            )
        elif e["linearizable"]:
            out.append(
                Finding(
                    q,
                    f"Yes: the rank condition holds at upright and the distribution span{{g, ad_f g, ad_f² g}} is "
                    f"involutive (every bracket determinant is zero at upright and {s['count']} states near it).",
                    True,
                )
            )
        else:
            big = e["largest"]
            out.append(
                Finding(
                    q,
                    f"No: span{{g, ad_f g, ad_f² g}} is not involutive ({big['determinant']} = "
                    f"{big['relative']:+.3g}, relative, near upright), so only an approximate linearization "
                    "applies.",
                    False,
                )
            )
    else:
        out.append(Finding(q, f"Not determined: {failed['exact-check']}", None))
    q = "Where does eq. (14) (the artificial output) have a solution?"
    if "output" in data:
        o = data["output"]
        n = len(o["points"])
        missing = [m["parameter"] for m in o["not_solvable"]]
        if not missing:
            out.append(Finding(q, f"Everywhere sampled: at all {n} samples of {span}.", True))
        else:
            out.append(
                Finding(
                    q,
                    f"At {o['solvable']} of {n} samples of {span}; not at x1 = {p} = {_values(missing)} "
                    f"({o['not_solvable'][0]['reason']}).",
                    False,
                )
            )
    else:
        out.append(Finding(q, f"Nowhere, or not determined: {failed['output']}", None))
    q = "Relative degree of the artificial output at upright?"
    if "output" in data:
        up = data["output"]["upright"]
        degree = up["relative_degree"]
        if up["c"] is None:
            out.append(Finding(q, f"Undefined: eq. (14) has no solution at upright ({up['reason']}).", False))
        elif degree is None:
            out.append(Finding(q, "Undefined: c A^k b = 0 for k = 0..3.", False))
        else:
            out.append(
                Finding(
                    q,
                    f"{degree}" + (" (full: the method of Section 4 applies at upright)." if degree == 4 else "."),
                    degree == 4,
                )
            )
    else:
        out.append(Finding(q, f"Not determined: {failed['output']}", None))
    return out


def controllers(system, log: Callable[[str], None]) -> ControllerRuns:
    """The controllers of Section 5 and one stabilization run each, when ``acrobotctl.model.generic_control``
    exists; otherwise (or when it raises) the reason.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    log : callable
        ``log(message)`` for progress.

    Returns
    -------
    ControllerRuns
        The design's interval, checks and runs, or (not available) the reason.
    """
    import importlib

    try:
        generic_control = importlib.import_module(CONTROL_MODULE)
    except ImportError as exc:
        if exc.name == CONTROL_MODULE:
            return _no_controllers(f"the generic controller design ({CONTROL_MODULE}) is not installed")
        return _no_controllers(f"the generic controller design cannot be imported ({_first_line(exc)})")
    except Exception as exc:  # a module being written elsewhere: a broken import is a sentence, not a crash
        return _no_controllers(
            f"the generic controller design cannot be imported ({type(exc).__name__}: {_first_line(exc)})"
        )
    try:
        design = generic_control.design(system, poles=POLES)
        names = [n for n in ("linear", "schedule", "nonlinear") if n in design.controllers]
        names += sorted(n for n in design.controllers if n not in names)
        lo, hi = (float(v) for v in design.domain)
        checks = [
            {"id": str(c.get("id", "")), "ok": bool(c.get("ok")), "text": str(c.get("text", ""))}
            for c in (design.checks or [])
        ]
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # the design is another module's: any failure is a sentence, not a crash
        return _no_controllers(f"the design failed ({_described(exc)})")
    runs = {}
    for name in names:
        log(f"  {system.name}: simulating the {name} controller ...")
        try:
            run = generic_control.simulate(system, design, name, x0=None, t_final=RUN_SECONDS, dt=RUN_STEP)
            runs[name] = {
                "t": np.asarray(run["t"], dtype=float),
                "x": np.asarray(run["x"], dtype=float).reshape(4, -1),
                "u": np.asarray(run["u"], dtype=float),
                "status": str(run["status"]),
                "t_end": float(run["t_end"]),
            }
        except KeyboardInterrupt:
            raise
        except Exception as exc:
            runs[name] = {"error": _described(exc)}
    roa = {}
    for name in names:
        log(f"  {system.name}: region of attraction of the {name} controller ({ROA_POINTS} x {ROA_POINTS}) ...")
        try:
            roa[name] = generic_control.roa_grid(system, design, name, points=ROA_POINTS)
        except KeyboardInterrupt:
            raise
        except Exception as exc:
            roa[name] = {"error": _described(exc)}
    return ControllerRuns(True, "", (lo, hi), checks, runs, roa)


def _described(exc: BaseException) -> str:
    """The error in a few words: our own errors by their message, others with their type (a bug elsewhere)."""
    return _first_line(exc) if isinstance(exc, AcrobotctlError) else f"{type(exc).__name__}: {_first_line(exc)}"


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0][:200] if text else "no message"


def _no_controllers(why: str) -> ControllerRuns:
    return ControllerRuns(False, f"The controllers of Section 5 are not available for this system: {why}.")


# ---------------------------------------------------------------- typesetting


def _symbols(spec) -> dict:
    import sympy as sp

    names = list(spec.coordinates) + [f"{c}_dot" for c in spec.coordinates] + list(spec.parameters)
    return {n: sp.Symbol(n, real=True) for n in names}


# sympy's LaTeX of one letter or a Greek name, with an optional index: (base, index)
_INDEXED_LETTER = r"(\\[A-Za-z]+|[A-Za-z])(_\{[^{}]*\})"


def _name_tex(name: str) -> str:
    """LaTeX of a declared name that juxtaposed factors cannot misread: sympy's where it is one letter or a
    Greek name, with or without an index (m1 -> m_{1}, alpha -> \\alpha); else the first letter with the rest
    as its index when that is short (mp -> m_{p}, lc1 -> l_{c1}), as physics writes them, and upright type
    for a longer word (mass -> \\mathrm{mass}). sympy's own 'lp mp' would read as four symbols."""
    import re

    import sympy as sp

    tex = sp.latex(sp.Symbol(name))
    if re.fullmatch(_INDEXED_LETTER + "?", tex):
        return tex
    if re.fullmatch(r"[A-Za-z][A-Za-z0-9]{1,2}", name):
        return f"{name[0]}_{{{name[1:]}}}"
    return r"\mathrm{" + name.replace("_", r"\_") + "}"


def _latex_names(spec) -> dict:
    """LaTeX of every declared name (see :func:`_name_tex`), the velocities as dotted coordinates
    (q1_dot -> \\dot{q}_{1})."""
    import re

    import sympy as sp

    names = {sp.Symbol(n, real=True): _name_tex(n) for n in list(spec.coordinates) + list(spec.parameters)}
    for c in spec.coordinates:
        base = _name_tex(c)
        m = re.fullmatch(_INDEXED_LETTER, base)
        dotted = r"\dot{" + m.group(1) + "}" + m.group(2) if m else r"\dot{" + base + "}"
        names[sp.Symbol(f"{c}_dot", real=True)] = dotted
    return names


def energy_formulas(spec) -> list[tuple[str, Any]]:
    """T and V as the file writes them (parameters as symbols), typeset; plain text when typesetting fails.

    Parameters
    ----------
    spec : SystemSpec
        The validated file.

    Returns
    -------
    list of (str, str or Markup)
        ``("T", formula)``, ``("V", formula)``: inline SVG markup, or ordinary-notation text.
    """
    import markupsafe
    import sympy as sp

    from acrobotctl.model.expressions import parse_expression
    from acrobotctl.report import math as M
    from acrobotctl.report.errata import reader_text

    out = []
    for label, text in (("T", spec.kinetic), ("V", spec.potential)):
        try:
            expr = parse_expression(text, _symbols(spec), where=label)
            tex = sp.latex(expr, symbol_names=_latex_names(spec)).replace(r"\frac{", r"\dfrac{")
            out.append((label, markupsafe.Markup(M.svg(f"{label} = {tex}", 10.0))))
        except Exception:  # mathtext cannot lay out every expression a file may hold: the text instead
            out.append((label, f"{label} = {reader_text(' '.join(text.split()))}"))
    return out


def transfer_formulas(system, ctrb: dict) -> list[tuple[str, Any]]:
    """Each coordinate's transfer function from u at upright, typeset (plain text when that fails)."""
    import markupsafe

    from acrobotctl.report import math as M

    out = []
    for name, tf in ctrb["transfer_functions"].items():
        num, den = M.polynomial(tf["num"], zero=1e-9), M.polynomial(tf["den"], zero=1e-9)
        lhs = M.ratio(_name_tex(name) + "(s)", "u(s)")
        try:
            out.append((f"{name}/u", markupsafe.Markup(M.svg(f"{lhs} = {M.ratio(num, den)}", 10.0))))
        except Exception:
            out.append((f"{name}/u", f"({_poly_text(tf['num'])}) / ({_poly_text(tf['den'])})"))
    return out


def _poly_text(coefficients) -> str:
    n = len(coefficients) - 1
    terms = [
        f"{_g(c)} s^{n - i}" if n - i > 1 else (f"{_g(c)} s" if n - i == 1 else _g(c))
        for i, c in enumerate(coefficients)
    ]
    return " + ".join(terms)


# ---------------------------------------------------------------- figures


def _unit(system, coordinate: str) -> str:
    """The coordinate's unit as the energies tell it: rad when it is an argument of sin, cos or tan in T or V,
    m when it appears otherwise; a coordinate that appears only through its velocity (a wheel's angle) takes the
    unit of a coordinate whose velocity it is added to (q1_dot + q2_dot); else 'SI units'."""
    names = list(system.spec.coordinates)
    own = _direct_unit(system, names.index(coordinate))
    if own is not None:
        return own
    import sympy as sp

    i = names.index(coordinate)
    for add in system.T.atoms(sp.Add):
        if system.qdot[i] in add.args:
            for j in range(len(names)):
                if j != i and system.qdot[j] in add.args and _direct_unit(system, j) is not None:
                    return _direct_unit(system, j)
    return "SI units"


def _direct_unit(system, i: int) -> str | None:
    import sympy as sp

    q = system.q[i]
    for expr in (system.T, system.V):
        for fn in expr.atoms(sp.sin, sp.cos, sp.tan):
            if fn.args[0].has(q):
                return "rad"
    return "m" if system.T.has(q) or system.V.has(q) else None


def _input_unit(system) -> str:
    acting = [c for c, b in zip(system.spec.coordinates, system.spec.input, strict=True) if b != 0]
    units = {_unit(system, c) for c in acting}
    return {"rad": "N m", "m": "N"}.get(units.pop(), "SI units") if len(units) == 1 else "SI units"


def _nan(values) -> np.ndarray:
    return np.array([math.nan if v is None else float(v) for v in values], dtype=float)


def _break(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from acrobotctl.report.figures import break_jumps

    return break_jumps(x, y, limit=math.pi)


def fig_manifold(system, eq: dict):
    """The equilibrium manifold: the other coordinate and u_e against the manifold parameter, gaps where the
    manifold was not found."""
    from acrobotctl.report.figures import new_figure

    p, o = eq["manifold_parameter"], eq["other"]
    k = eq["coordinates"].index(o)
    x = np.array([pt["parameter"] for pt in eq["points"]])
    other = _nan(pt["q"][k] for pt in eq["points"])
    u_e = _nan(pt["u_e"] for pt in eq["points"])
    fig, axes = new_figure(2.6, ncols=2)
    left, right = axes[0]
    left.plot(*_break(x, other), color="#1f77b4")
    left.set_xlabel(f"{p} [{_unit(system, p)}]")
    left.set_ylabel(f"{o} on the manifold [{_unit(system, o)}]")
    right.plot(x, u_e, color="#d62728")
    right.set_xlabel(f"{p} [{_unit(system, p)}]")
    right.set_ylabel(f"holding input u_e [{_input_unit(system)}]")
    up = eq["upright"][eq["coordinates"].index(p)]
    for ax, y in ((left, eq["upright"][k]), (right, eq["upright_trim"])):
        ax.plot([up], [y], "o", color="k", markersize=4, label="upright")
        ax.legend(loc="best", frameon=False)
    return fig


def fig_det(system, ctrb: dict, zeros: list[float]):
    """det [b, Ab, A^2 b, A^3 b] along the manifold on a symlog axis, with the points where it vanishes."""
    from acrobotctl.report.figures import new_figure

    p = str(system.manifold.parameter)
    x = np.array([d["parameter"] for d in ctrb["det_along_manifold"]])
    det = _nan(d["det"] for d in ctrb["det_along_manifold"])
    finite = np.abs(det[np.isfinite(det)])
    top = float(finite.max()) if finite.size else 1.0
    fig, axes = new_figure(2.6)
    ax = axes[0, 0]
    ax.plot(x, det, color="#1f77b4", label="det C")
    if top > 0:  # else det C = 0 at every sample: a linear axis around 0
        ax.set_yscale("symlog", linthresh=top * 1e-4)
    ax.axhline(0.0, color="0.4", linewidth=0.8)
    for i, z in enumerate(zeros):
        ax.axvline(z, color="#d62728", linestyle=":", linewidth=1.2, label="det C vanishes" if i == 0 else None)
    ax.set_xlabel(f"{p} [{_unit(system, p)}]")
    ax.set_ylabel("det C [SI units]")
    ax.legend(loc="best", frameon=False)
    return fig


def fig_output(system, out: dict):
    """c2, c3, c4 of eq. (14) against x1 (symlog: c can grow without bound near where there is no solution),
    gaps and marks where eq. (14) has no solution."""
    from acrobotctl.report.figures import new_figure

    p = str(system.manifold.parameter)
    x = np.array([q["parameter"] for q in out["points"]])
    fig, axes = new_figure(2.8)
    ax = axes[0, 0]
    styles = (("#1f77b4", "-"), ("#ff7f0e", "--"), ("#2ca02c", "-."))
    coefficients = np.array([[math.nan] * 4 if q["c"] is None else q["c"] for q in out["points"]], dtype=float)
    with np.errstate(invalid="ignore"):
        scale = np.abs(coefficients).max(axis=1, keepdims=True)  # nan for a sample without a solution
        coefficients[np.abs(coefficients) < C_ZERO * scale] = 0.0  # the SVD's round-off drawn as 0
    for j, (colour, style) in zip((1, 2, 3), styles, strict=True):
        ax.plot(x, coefficients[:, j], color=colour, linestyle=style, label=f"c{j + 1}")
    ax.set_yscale("symlog", linthresh=OUTPUT_LINTHRESH)
    lo, hi = ax.get_ylim()  # at least the linear band around 0, so constant coefficients are not magnified
    ax.set_ylim(min(lo, -OUTPUT_LINTHRESH), max(hi, OUTPUT_LINTHRESH))
    for i, m in enumerate(out["not_solvable"]):
        ax.axvline(
            m["parameter"], color="#d62728", linestyle=":", linewidth=1.2, label="no solution" if i == 0 else None
        )
    ax.set_xlabel(f"x1 = {p} [{_unit(system, p)}]")
    ax.set_ylabel("c2, c3, c4 [SI units]")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    return fig


def fig_roa(system, roa: dict):
    """One map per controller of the region of attraction's slice q' = 0: converged, undecided, diverged."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from acrobotctl.report.figures import new_figure

    shown = {n: r for n, r in roa.items() if "error" not in r}
    fig, axes = new_figure(2.8, ncols=len(shown))
    colours = ["#f4c7c3", "#c8c8c8", "#2e7d32"]  # diverged, undecided, converged
    cmap = ListedColormap(colours)
    q1, q2 = system.spec.coordinates
    for ax, (name, r) in zip(axes[0], shown.items(), strict=False):
        a1, a2 = np.asarray(r["q1"]), np.asarray(r["q2"])
        h1, h2 = (a1[1] - a1[0]) / 2, (a2[1] - a2[0]) / 2
        ax.imshow(
            np.asarray(r["status"]) + 1,
            origin="lower",
            extent=(a1[0] - h1, a1[-1] + h1, a2[0] - h2, a2[-1] + h2),
            cmap=cmap,
            vmin=0,
            vmax=2,
            aspect="auto",
            interpolation="nearest",
        )
        ax.set_title(f"{name}: area {r['area']:.3g}", fontsize=9)
        ax.set_xlabel(f"{q1} [{_unit(system, q1)}]")
    axes[0][0].set_ylabel(f"{q2} [{_unit(system, q2)}]")
    handles = [
        Patch(color=c, label=t) for c, t in zip(colours[::-1], ("converged", "undecided", "diverged"), strict=True)
    ]
    fig.legend(handles=handles, loc="outside lower center", ncol=3, frameon=False)  # below the maps
    return fig


def fig_runs(system, runs: dict):
    """The manifold parameter and the input of each stabilization run against time."""
    from acrobotctl.report.figures import controller_style, new_figure

    p = str(system.manifold.parameter)
    k = system.q.index(system.manifold.parameter)
    fig, axes = new_figure(2.6, ncols=2)
    left, right = axes[0]
    for name, run in runs.items():
        if "error" in run or run["t"].size == 0:
            continue
        style = controller_style(name, runs)
        label = style.pop("label") + ("" if run["status"] == "ok" else f" ({run['status']})")
        left.plot(run["t"], run["x"][k], label=label, **style)
        right.plot(run["t"], run["u"], **style)
    left.set_xlabel("t [s]")
    left.set_ylabel(f"{p} [{_unit(system, p)}]")
    limit = system.spec.input_limit
    if limit is not None:
        for sign in (1, -1):
            right.axhline(
                sign * limit, color="0.4", linestyle=":", linewidth=1.0, label="|u| limit" if sign > 0 else None
            )
        right.legend(loc="best", frameon=False)
    right.set_xlabel("t [s]")
    right.set_ylabel(f"u [{_input_unit(system)}]")
    if left.get_legend_handles_labels()[0]:
        left.legend(loc="best", frameon=False)
    return fig


# ---------------------------------------------------------------- the document


def _section_data(system, data: dict, failed: dict, ctl: ControllerRuns, figures: dict) -> list[dict]:
    """The sections of the document as plain data for the template."""
    p = str(system.manifold.parameter)
    sections = []
    eq = data.get("equilibrium")
    facts = []
    if eq is not None:
        from acrobotctl.report.errata import reader_text

        closed = eq["other_closed_form"]
        facts = [
            ("manifold parameter", f"{eq['manifold_parameter']} (the memo's x1)"),
            ("equilibrium equation", f"{reader_text(eq['equation'])} = 0 (B⊥ · dV/dq, with q_dot = 0)"),
            (
                eq["other"],
                f"{eq['other']} = {reader_text(closed)}"
                if closed is not None
                else "found numerically, continued from upright",
            ),
            ("holding input", f"u_e = {reader_text(eq['trim'])}"),
            ("at upright", f"{tuple(eq['upright'])}, u_e = {_g(eq['upright_trim'])}"),
        ]
        missing = [pt["parameter"] for pt in eq["points"] if pt["u_e"] is None or None in pt["q"]]
        if missing:
            facts.append(("gaps", f"no equilibrium found at {len(missing)} of {len(eq['points'])} samples"))
    sections.append(
        {
            "id": "manifold",
            "title": "Equilibrium manifold",
            "ref": "memo Section 2",
            "intro": f"The equilibria (q, 0) with a constant input u_e, where dV/dq = B u_e, parameterized by {p}.",
            "failed": failed.get("equilibrium", ""),
            "facts": facts,
            "figures": [figures["manifold"]] if "manifold" in figures else [],
            "formulas": [],
            "table": None,
        }
    )
    c = data.get("controllability")
    facts, formulas = [], []
    if c is not None:
        zeros = vanishing(c["det_along_manifold"], c["uncontrollable_near"])
        facts = [
            ("det C at upright", _g(c["det_upright"])),
            (
                "det C vanishes at",
                "every sample (det C = 0 along the whole sampled manifold)"
                if identically_zero(c["det_along_manifold"])
                else f"{p} = {_values(zeros, 12)}"
                if zeros
                else f"nowhere among the {len(c['det_along_manifold'])} samples",
            ),
        ]
        formulas = transfer_formulas(system, c)
    sections.append(
        {
            "id": "controllability",
            "title": "Controllability along the manifold",
            "ref": "memo Section 3.1",
            "intro": "det C = det [b, Ab, A²b, A³b] of the Jacobian linearization at each equilibrium, with its "
            "holding input frozen; where it vanishes the linearization is not controllable. The transfer "
            "functions are those of the linearization at upright (coefficients to 6 significant digits).",
            "failed": failed.get("controllability", ""),
            "facts": facts,
            "figures": [figures["det"]] if "det" in figures else [],
            "formulas": formulas,
            "table": None,
        }
    )
    e = data.get("exact-check")
    facts, table = [], None
    if e is not None:
        facts = [
            (
                "rank condition (i)",
                f"det [g, ad_f g, ad_f² g, ad_f³ g] at upright = {_g(e['rank_det_upright'])}: "
                f"rank {e['rank_upright']}",
            ),
        ]
        if e["involutive"] is not None:
            for lab, text in e["determinants"].items():
                facts.append((lab, text))
            facts.append(("involution (ii)", "holds" if e["involutive"] else "fails"))
            labels = list(e["determinants"])
            table = {
                "caption": "The determinants at upright and the seeded states near it, each relative to the "
                "product of its columns' norms (zero where both evaluations, at "
                f"{e['sampling']['dps']} and {e['sampling']['dps'] + 30} digits, agree it vanishes).",
                "headers": ["state x", *[f"{lab} (relative)" for lab in labels]],
                "rows": [
                    [
                        "(" + ", ".join(f"{v:.3g}" for v in pt["x"]) + ")",
                        *[f"{pt[lab + '_rel']:+.3e} ({pt['verdict'][lab]})" for lab in labels],
                    ]
                    for pt in e["points"]
                ],
            }
        facts.append(("exactly linearizable", "yes" if e["linearizable"] else "no"))
    sections.append(
        {
            "id": "exact",
            "title": "Exact linearization (involutivity)",
            "ref": "memo Section 3.2",
            "intro": "Theorem 1 for n = 4: exactly feedback-linearizable about upright if and only if g, ad_f g, "
            "ad_f² g, ad_f³ g span R⁴ there (i) and span{g, ad_f g, ad_f² g} is involutive (ii): each determinant "
            "d_k below must vanish near upright.",
            "failed": failed.get("exact-check", ""),
            "facts": facts,
            "figures": [],
            "formulas": [],
            "table": table,
        }
    )
    o = data.get("output")
    facts = []
    if o is not None:
        co = o["coordinates"]
        facts = [
            ("coordinates", f"x1 = {co['x1']}, x2 = {co['x2']}, x3 = {co['x3']}, x4 = {co['x4']}"),
            (
                "no solution at",
                f"x1 = {_values([m['parameter'] for m in o['not_solvable']], 12)}: {o['not_solvable'][0]['reason']}"
                if o["not_solvable"]
                else f"nowhere among the {len(o['points'])} samples",
            ),
        ]
        up = o["upright"]
        if up["c"] is not None:
            scale = max(abs(v) for v in up["c"])
            shown = [0.0 if abs(v) < C_ZERO * scale else v for v in up["c"]]  # round-off of the SVD printed as 0
            facts.append(("c at upright", "(" + ", ".join(_g(v) for v in shown) + ")"))
            facts.append(
                (
                    "relative degree at upright",
                    str(up["relative_degree"]) if up["relative_degree"] is not None else "undefined",
                )
            )
        else:
            facts.append(("at upright", f"no solution ({up['reason']})"))
    sections.append(
        {
            "id": "output",
            "title": "Artificial output",
            "ref": "memo Section 4.3, eq. (14)",
            "intro": "h = x1 + c2 x2 + c3 x3 + c4 x4 with c(x1) the left null vector of [b, Ab, A²b] of the "
            "linearization at each equilibrium, normalized to c1 = 1; where eq. (14) has no such solution the "
            "curves have a gap.",
            "failed": failed.get("output", ""),
            "facts": facts,
            "figures": [figures["output"]] if "output" in figures else [],
            "formulas": [],
            "table": None,
        }
    )
    facts, table = [], None
    if ctl.available:
        lo, hi = ctl.domain
        facts.append(("design interval", f"{p} in [{_g(lo)}, {_g(hi)}]"))
        facts.append(("closed-loop poles", ", ".join(f"{v:g}" for v in POLES)))
        for name, run in ctl.runs.items():
            if "error" in run:
                facts.append((f"run: {name}", f"failed ({run['error']})"))
            else:
                start = ", ".join(_g(v) for v in run["x"][:, 0]) if run["x"].shape[1] else "none"
                facts.append((f"run: {name}", f"{run['status']} (to t = {_g(run['t_end'])} s) from x0 = ({start})"))
        for name, r in ctl.roa.items():
            if "error" in r:
                facts.append((f"region of attraction: {name}", f"not computed ({r['error']})"))
            else:
                c = r["counts"]
                facts.append(
                    (
                        f"region of attraction: {name}",
                        f"area {_g(r['area'])} ({c['converged']} of {sum(c.values())} grid points converged, "
                        f"{c['undecided']} undecided)",
                    )
                )
        if ctl.checks:
            table = {
                "caption": "Checks of the design.",
                "headers": ["check", "result", "what"],
                "rows": [[c["id"], "pass" if c["ok"] else "FAIL", c["text"]] for c in ctl.checks],
            }
    sections.append(
        {
            "id": "controllers",
            "title": "Controllers, stabilization runs and region of attraction",
            "ref": "memo Section 5",
            "intro": (
                "The linear, gain-scheduled and nonlinear controllers of Section 5, designed along the manifold, "
                f"each run for {RUN_SECONDS:g} s from the design's initial state near upright (x0 below, in the "
                f"order {', '.join(system.state_names)})."
                if ctl.available
                else ctl.reason
            ),
            "failed": "",
            "facts": facts,
            "figures": [figures[k] for k in ("runs", "roa") if k in figures],
            "formulas": [],
            "table": table,
        }
    )
    return sections


FIGURE_TEXT = {
    "manifold": (
        "Equilibrium manifold",
        "Left: the other coordinate at each equilibrium; right: the input that holds it there. A gap is where no "
        "equilibrium was found.",
    ),
    "det": (
        "Controllability determinant along the manifold",
        "det C of the linearization at each equilibrium, on a symmetric-log axis (linear within 1e-4 of the "
        "largest |det C|). The dotted lines mark where it vanishes (a sign change, or |det C| below 1e-9 of its "
        "largest sampled value).",
    ),
    "output": (
        "Coefficients of the artificial output",
        "c2, c3, c4 of eq. (14) against x1 (c1 = 1), on a symmetric-log axis (linear within 0.01 of 0, so "
        "round-off shows as 0); the dotted lines mark where eq. (14) has no solution.",
    ),
    "roa": (
        "Region of attraction",
        f"The slice of zero velocities of the region of attraction of upright for each controller, on a "
        f"{ROA_POINTS} x {ROA_POINTS} grid over upright ± 1 (the acrobot's criterion: 10 s runs, diverged when a "
        "coordinate leaves upright by 3 or the law is undefined, converged within 1e-3 of upright at the end; a "
        "point whose class changes when the integration step is halved is undecided). The area counts the "
        "converged points times the cell area, in the coordinates' units squared.",
    ),
    "runs": (
        "Stabilization runs",
        "The manifold parameter and the input of each controller's run (the dotted lines: the system file's input "
        "limit, when it gives one); a run that left the design interval or diverged stops early.",
    ),
}


def _draw_figures(system, data: dict, ctl: ControllerRuns, folder: Path) -> dict:
    from acrobotctl.report.figures import save_svg

    drawn = {}
    if "equilibrium" in data:
        drawn["manifold"] = fig_manifold(system, data["equilibrium"])
    if "controllability" in data:
        c = data["controllability"]
        drawn["det"] = fig_det(system, c, vanishing(c["det_along_manifold"], c["uncontrollable_near"]))
    if "output" in data:
        drawn["output"] = fig_output(system, data["output"])
    if ctl.available and any("error" not in r for r in ctl.runs.values()):
        drawn["runs"] = fig_runs(system, ctl.runs)
    if ctl.available and any("error" not in r for r in ctl.roa.values()):
        drawn["roa"] = fig_roa(system, ctl.roa)
    figures = {}
    for i, (key, fig) in enumerate(drawn.items(), start=1):
        rel = f"figures/{key}.svg"
        save_svg(fig, folder / rel)
        title, caption = FIGURE_TEXT[key]
        figures[key] = {"id": f"fig-{key}", "number": i, "file": rel, "title": title, "caption": caption}
    return figures


def render_html(
    system, data: dict, failed: dict, ctl: ControllerRuns, figures: dict, found: list[Finding], template_dir=None
) -> str:
    """The report's HTML (the stylesheet inlined; the figures referenced by relative path).

    Parameters
    ----------
    system : LagrangianSystem
        The derived system.
    data, failed : dict
        ``Summaries.data`` and ``Summaries.failed`` of :func:`summarize`.
    ctl : ControllerRuns
        From :func:`controllers`.
    figures : dict
        Figure key -> ``{"id", "number", "file", "title", "caption"}``.
    found : list of Finding
        The findings box.
    template_dir : Path, optional
        The template folder; None means the installed templates.

    Returns
    -------
    str
        The document.
    """
    from acrobotctl import __version__
    from acrobotctl.report import render

    env = render.environment(template_dir)
    css = env.loader.get_source(env, "report.css")[0]
    spec = system.spec
    html = env.get_template("system_report.html.j2").render(
        css=css,
        version=__version__,
        source_date=render.source_date(),
        name=spec.name,
        description=spec.description,
        source=spec.source,
        file_name=Path(spec.path).name,
        parameters=[(k, f"{v:g}") for k, v in spec.parameters.items()],
        coordinates=list(spec.coordinates),
        upright=", ".join(f"{c} = {v:g}" for c, v in zip(spec.coordinates, spec.upright, strict=True)),
        input=", ".join(f"{v:g}" for v in spec.input),
        damping=", ".join(f"{v:g}" for v in spec.damping),
        input_limit=None if spec.input_limit is None else f"{spec.input_limit:g}",
        manifold_range=f"[{_g(spec.manifold_range[0])}, {_g(spec.manifold_range[1])}]",
        manifold_parameter=str(system.manifold.parameter),
        energies=energy_formulas(spec),
        findings=found,
        failed=failed,
        sections=_section_data(system, data, failed, ctl, figures),
    )
    return render.unique_formula_ids(html)


# ---------------------------------------------------------------- writing


def check_formats(formats) -> tuple[str, ...]:
    """The documents asked for, in the order html, pdf; ConfigError (exit 2) for an unknown one."""
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        raise ConfigError(f"--format: unknown format '{bad[0]}' (choose from {', '.join(FORMATS)})")
    return tuple(f for f in FORMATS if f in formats)


def build_system_report(
    system,
    *,
    out: Path,
    formats=FORMATS,
    log: Callable[[str], None] = lambda m: None,
    results: Path = Path("results"),
    template_dir: Path | None = None,
) -> SystemReportResult:
    """Compute the four summaries (and the controllers when available), write figures/, report.html and
    report.pdf into ``out`` atomically.

    Parameters
    ----------
    system : LagrangianSystem
        The derived system (:func:`acrobotctl.model.lagrangian.load_system`).
    out : Path
        The report folder; replaced only when it is new, empty or an earlier report (see
        :func:`acrobotctl.report.build.check_out`).
    formats : iterable of str, default ("html", "pdf")
        The documents; empty writes only the figures.
    log : callable, optional
        ``log(message)`` for progress.
    results : Path, default Path("results")
        The results directory: nothing is written there, but ``out`` may not contain it or lie inside it.
    template_dir : Path, optional
        The template folder; None means the installed templates.

    Returns
    -------
    SystemReportResult
        What was written, the findings, and which summaries failed.

    Raises
    ------
    ConfigError
        If ``out`` is refused, a format is unknown, or the folder cannot be written.
    StageError
        If the PDF is asked for and WeasyPrint cannot load its libraries.
    """
    from acrobotctl import leftovers
    from acrobotctl.report import build
    from acrobotctl.report import render as R

    out = Path(out)
    formats = check_formats(formats)
    build.check_out(out, results)  # before anything is computed: a refused folder leaves everything untouched
    log(f"report {system.name}: equilibrium, controllability, exact-check, output ...")
    summaries = summarize(system)
    data, failed = summaries.data, summaries.failed
    for name, why in failed.items():
        log(f"  {system.name}/{name}: FAILED: {why}")
    ctl = controllers(system, log)
    if not ctl.available:
        log(f"  {system.name}: {ctl.reason}")
    found = findings(system, data, failed)

    build.check_out(out, results)  # again: the folder may have changed meanwhile
    created: list[Path] = []
    try:
        build._make_parents(out.parent, created)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{leftovers.tag()}-", dir=out.parent))
    except OSError as exc:
        build._remove_created(created)
        raise ConfigError(f"--out {out}: cannot create the report folder ({exc.strerror or exc})") from None
    leftovers.remove_dead(out.parent, leftovers.report_tmp_pattern(out.name), dirs=True, log=log)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    result = SystemReportResult(
        out,
        system.name,
        formats,
        findings=found,
        failed=failed,
        controllers="" if ctl.available else ctl.reason,
        roa=dict(ctl.roa),
    )
    try:
        (tmp / build.MARK_FILE).write_text(build.MARK_TEXT, encoding="utf-8", newline="\n")
        (tmp / "figures").mkdir()
        figures = _draw_figures(system, data, ctl, tmp)
        result.figures = [f["file"] for f in figures.values()]
        html = render_html(system, data, failed, ctl, figures, found, template_dir)
        if formats:
            (tmp / "report.html").write_text(html, encoding="utf-8", newline="\n")
        if "pdf" in formats:
            log("  report: rendering PDF ...")
            R.write_pdf(tmp / "report.html", tmp / "report.pdf")
        if "html" not in formats and (tmp / "report.html").exists():
            (tmp / "report.html").unlink()
        build._swap_into_place(tmp, out)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        build._remove_created(created)
        if isinstance(exc, OSError):
            raise ConfigError(f"--out {out}: cannot write the report ({exc.strerror or exc})") from None
        raise
    result.documents = [out / f"report.{f}" for f in formats]
    return result
