"""Artifact -> table rows, and the CSV and Markdown writers for the report's tables.

A :class:`Table` holds raw values (floats at full precision, strings); cells are
turned into text only by :func:`acrobotctl.report.formatting.format_value`, so the
CSV under ``reports/<set>/tables/`` (diffed by CI), the Markdown beside it and the
HTML all show the same digits. Writers: a header row with units (``name [unit]``),
a fixed column order, rows in a fixed order (documented per table), ``\\n`` line
endings and a final newline. No table contains a timing.

Each ``*_table`` builder takes typed artifacts (acrobotctl.artifact_types, as the pipeline returns
them) and only reads and arranges their values; it raises :class:`MissingData` when an artifact lacks
a nested key the report needs (the stage's interface changed: a real failure, shown in the report and
in the exit code).
"""

from __future__ import annotations

import csv
import io
import math
import re
from dataclasses import dataclass, field
from typing import Any, Iterable

from acrobotctl.errors import AcrobotctlError
from acrobotctl.report.formatting import DEFAULT_SIG, DEFAULT_ZERO_FLOOR, format_value, neutralize, untiny


class MissingData(AcrobotctlError):
    """An artifact does not have what a figure or table needs."""


@dataclass(frozen=True)
class Column:
    title: str
    unit: str = ""
    zero_floor: float = DEFAULT_ZERO_FLOOR

    @property
    def header(self) -> str:
        return f"{self.title} [{self.unit}]" if self.unit else self.title


@dataclass
class Table:
    """One table of the report: ``id`` is the file stem under tables/ (``<id>.csv``, ``<id>.md``)."""

    id: str
    title: str
    columns: list[Column]
    rows: list[list[Any]]
    caption: str = ""
    sig: int = DEFAULT_SIG
    notes: list[str] = field(default_factory=list)
    layout: str = "rows"  # "cards": the HTML shows each row as a block (long text: errata), files stay tabular

    def cells(self) -> list[list[str]]:
        out = []
        for row in self.rows:
            if len(row) != len(self.columns):
                raise MissingData(f"table {self.id}: a row has {len(row)} cells for {len(self.columns)} columns")
            out.append([format_value(v, self.sig, c.zero_floor) for v, c in zip(row, self.columns, strict=False)])
        return out

    @property
    def headers(self) -> list[str]:
        return [neutralize(c.header) for c in self.columns]


_NUMBER = re.compile(r"^[-+]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?$|^[-+]?(?:inf|nan)$")
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")


def csv_text_cell(text: str) -> str:
    """A text cell that a spreadsheet would read as a formula (=, +, -, @, tab, CR first) gets a leading
    apostrophe, which spreadsheets show as text; a number (-0.5, -1e-05, -inf) stays a number.

    Parameters
    ----------
    text : str
        A formatted cell.

    Returns
    -------
    str
        ``text``, or ``text`` with a leading apostrophe.
    """
    if text.startswith(_FORMULA_START) and not _NUMBER.match(text):
        return "'" + text
    return text


def to_csv(table: Table) -> str:
    """A table as CSV: the headers, then the formatted cells (text cells guarded by `csv_text_cell`).

    Parameters
    ----------
    table : Table
        The table.

    Returns
    -------
    str
        The CSV text, ``\\n`` line endings.

    Raises
    ------
    MissingData
        If a row's number of cells differs from the number of columns.
    """
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow([csv_text_cell(h) for h in table.headers])
    for raw, row in zip(table.rows, table.cells(), strict=False):  # numbers (also lists, complex) are never prefixed
        writer.writerow([csv_text_cell(c) if isinstance(v, str) else c for v, c in zip(raw, row, strict=False)])
    return buf.getvalue()


# Raw HTML in Markdown is passed through by renderers: '<' opening a tag, comment, declaration or processing
# instruction becomes '&lt;' ('x < 3' is left as is; Markdown shows '&lt;' as '<').
_HTML_OPEN = re.compile(r"<(?=[A-Za-z/!?])")


def _md_text(text: str) -> str:
    return _HTML_OPEN.sub("&lt;", neutralize(text))


def _md_cell(text: str) -> str:
    return _md_text(text.replace("\\", "\\\\").replace("|", "\\|").replace("\n", " "))


def to_markdown(table: Table) -> str:
    """A table as Markdown: a ``##`` title, the table, then its caption and notes.

    Parameters
    ----------
    table : Table
        The table.

    Returns
    -------
    str
        The Markdown text; raw HTML tags in cells are escaped, ``|`` and ``\\`` too.

    Raises
    ------
    MissingData
        If a row's number of cells differs from the number of columns.
    """
    lines = [f"## {_md_text(table.title).replace(chr(10), ' ')}", ""]
    lines.append("| " + " | ".join(_md_cell(h) for h in table.headers) + " |")
    lines.append("|" + "|".join("---" for _ in table.columns) + "|")
    for row in table.cells():
        lines.append("| " + " | ".join(_md_cell(c) for c in row) + " |")
    if table.caption:
        lines += ["", _md_text(table.caption)]
    for note in table.notes:
        lines += ["", _md_text(note)]
    return "\n".join(lines) + "\n"


def need(artifact, *keys: str) -> Any:
    """artifact.k1[k2]...; MissingData naming the artifact and the key path when absent (a field the
    stage did not write is ABSENT, which counts as absent).

    Parameters
    ----------
    artifact : Artifact
        A typed artifact.
    *keys : str
        The attribute, then keys into nested dicts.

    Returns
    -------
    Any
        The value at that path (the artifact itself without keys).

    Raises
    ------
    MissingData
        If a key of the path is absent.
    """
    from acrobotctl.artifacts import ABSENT

    meta = getattr(artifact, "meta", None)
    name = (meta.get("artifact") or meta.get("stage") or "artifact") if isinstance(meta, dict) else "artifact"
    obj = getattr(artifact, keys[0], ABSENT) if keys else artifact
    if obj is ABSENT:
        raise MissingData(f"{name}.json has no key '{keys[0]}'")
    for i, k in enumerate(keys[1:], start=1):
        if not isinstance(obj, dict) or k not in obj:
            raise MissingData(f"{name}.json has no key '{'.'.join(keys[:i + 1])}'")
        obj = obj[k]
    return obj


MEMO_CONTROLLERS = ("linear", "schedule", "nonlinear")  # the memo's order; others follow, sorted by name


def controller_order(names) -> list[str]:
    """The memo's controllers in its order (linear, gain-scheduled, nonlinear), then any others by name.

    Parameters
    ----------
    names : iterable of str
        Controller names.

    Returns
    -------
    list of str
        The names, reordered.
    """
    names = list(names)
    return [n for n in MEMO_CONTROLLERS if n in names] + sorted(n for n in names if n not in MEMO_CONTROLLERS)


# --- Table 1 -------------------------------------------------------------------------------------

PARAM_ROWS = (
    ("l1", "m", "length of link 1 (pivot to hip)"),
    ("l2", "m", "length of link 2 (hip to tip)"),
    ("m1", "kg", "point mass at the hip"),
    ("m2", "kg", "point mass at the tip"),
    ("g", "m/s^2", "gravitational acceleration"),
)


DERIVED_ROWS = (
    ("a", "kg m^2", "(m1 + m2) l1^2"),
    ("b", "kg m^2", "m2 l2^2"),
    ("c", "kg m^2", "m2 l1 l2"),
    ("d", "N m", "g (m1 + m2) l1"),
    ("e", "N m", "g m2 l2 (d = e: connected equilibrium set)"),
)


def parameters_table(sets: list) -> Table:
    """Table 1: one column per parameter set (this set first), plus the memo's a..e (Section 2) from each
    set's equilibrium artifact. ``sets`` is a list of (Params, EquilibriumManifold).

    Parameters
    ----------
    sets : list of (Params, EquilibriumManifold)
        The sets, in column order.

    Returns
    -------
    Table
        ``table01_parameters``.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    cols = [Column("parameter"), Column("unit")] + [Column(p.name) for p, _ in sets] + [Column("meaning")]
    rows = []
    for key, unit, meaning in PARAM_ROWS:
        rows.append([key, unit] + [float(getattr(p, key)) for p, _ in sets] + [meaning])
    for key, unit, meaning in DERIVED_ROWS:
        rows.append([key, unit] + [float(need(eq, "coefficients", key)) for _, eq in sets] + [meaning])
    return Table(
        "table01_parameters",
        "Table 1: acrobot parameters",
        cols,
        rows,
        caption="Point masses at the link ends, no link inertia, no friction. a..e are the memo's "
        "coefficients of eqs. (1)-(3), computed from the five parameters.",
    )


# --- Section 3.1 ---------------------------------------------------------------------------------

STATE_LABELS = ("theta1", "theta2", "theta1dot", "theta2dot")


def linearization_table(ctrb) -> Table:
    """A and b of the Jacobian linearization at the upright point, one row per state (fixed state order).

    Parameters
    ----------
    ctrb : Linearization
        A controllability artifact.

    Returns
    -------
    Table
        The rows of A (4 x 4) and b (4).

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    A = need(ctrb, "A")
    b = need(ctrb, "b")
    b = [v[0] if isinstance(v, list) else v for v in b]
    cols = [Column("row")] + [Column(f"A[:, {s}]") for s in STATE_LABELS] + [Column("b")]
    rows = [[f"d {STATE_LABELS[i]}/dt"] + list(A[i]) + [b[i]] for i in range(4)]
    det = ctrb.ctrb_det
    notes = [f"det [b, Ab, A^2 b, A^3 b] at the upright point = {format_value(det)}"] if det is not None else []
    return Table(
        "linearization",
        "Linearization at the upright point (Section 3.1): A, b",
        cols,
        rows,
        caption="z' = A z + b v about theta = 0, thetadot = 0, u0 = 0; units SI (1/s^2 and "
        "1/(kg m^2) in the acceleration rows).",
        notes=notes,
    )


def _complex_parts(v: Any) -> tuple[float | None, float]:
    if isinstance(v, dict) and "re" in v:
        return v["re"], v.get("im", 0.0)
    if isinstance(v, (list, tuple)) and len(v) == 2:
        return v[0], v[1]
    return v, 0.0


def _sorted_roots(roots: Iterable[Any]) -> list[tuple[float | None, float]]:
    parts = [_complex_parts(r) for r in roots]
    # Fixed order: by real part, then imaginary part (None sorts last).
    return sorted(parts, key=lambda p: (math.inf if p[0] is None else p[0], p[1] or 0.0))


def transfer_function_table(ctrb) -> Table:
    """theta1/tau: numerator and denominator coefficients (highest power first), zeros, poles, gain.

    Parameters
    ----------
    ctrb : Linearization
        A controllability artifact.

    Returns
    -------
    Table
        The transfer function, zeros and poles sorted.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    num = need(ctrb, "transfer_function", "num")
    den = need(ctrb, "transfer_function", "den")
    cols = [
        Column("quantity"),
        Column("index"),
        Column("real part", zero_floor=1e-9),
        Column("imaginary part", zero_floor=1e-9),
    ]
    rows = []
    for i, c in enumerate(num):
        rows.append([f"num coefficient of s^{len(num) - 1 - i}", i, c, 0.0])
    for i, c in enumerate(den):
        rows.append([f"den coefficient of s^{len(den) - 1 - i}", i, c, 0.0])
    for i, (real, imag) in enumerate(_sorted_roots(need(ctrb, "transfer_function", "zeros"))):
        rows.append(["zero", i, real, imag])
    for i, (real, imag) in enumerate(_sorted_roots(need(ctrb, "transfer_function", "poles"))):
        rows.append(["pole", i, real, imag])
    rows.append(["gain (leading num / leading den)", 0, need(ctrb, "transfer_function", "gain"), 0.0])
    return Table(
        "transfer_function",
        "Transfer function from hip torque tau to theta1 (Section 3.1)",
        cols,
        rows,
        caption="Coefficients from the highest power of s down; den monic. Zeros and poles sorted by "
        "real part, then imaginary part.",
    )


def involutivity_table(exact) -> Table:
    """d1, d2, d3 of eq. (8) at each state of the exact-check stage (stored order).

    Parameters
    ----------
    exact : InvolutivityCheck
        An exact-check artifact.

    Returns
    -------
    Table
        One row per checked state.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    points = need(exact, "points")
    cols = [Column(s, "rad" if i < 2 else "rad/s") for i, s in enumerate(STATE_LABELS)] + [
        Column("d1 = det[g, ad_f g, ad_f^2 g, [g, ad_f g]]", zero_floor=1e-9),
        Column("d2 = det[.., [ad_f g, ad_f^2 g]]", zero_floor=1e-9),
        Column("d3 = det[.., [g, ad_f^2 g]]", zero_floor=1e-9),
    ]
    rows = []
    for p in points:
        x = p["x"]
        rows.append(list(x) + [p.get("d1"), p.get("d2"), p.get("d3")])
    lin = exact.linearizable
    notes = []
    if lin is not None:
        notes.append(f"input/state linearizable: {format_value(lin)}")
    conv = exact.bracket_convention
    if conv:
        notes.append(f"bracket convention: {format_value(conv)}")
    return Table(
        "involutivity",
        "Involutivity determinants of eq. (8) (Section 3.2, exact.m)",
        cols,
        rows,
        caption="Determinant of [g, ad_f g, ad_f^2 g, B] for each bracket B of eq. (8), at states "
        "x = (theta1, theta2, theta1dot, theta2dot); a nonzero value means the distribution "
        "is not involutive there. Round-off below 1e-9 prints as 0.",
        notes=notes,
    )


def output_function_table(output, rows_wanted: int = 13) -> Table:
    """c = (1, c2, c3, c4) along the manifold, at ``rows_wanted`` evenly spaced samples (including both ends).

    Parameters
    ----------
    output : OutputFunction
        An output artifact.
    rows_wanted : int, default 13
        Rows of the table (fewer when the artifact has fewer samples).

    Returns
    -------
    Table
        One row per sample of x1 [rad].

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    x1 = need(output, "x1")
    c = need(output, "c")
    n = len(x1)
    if n == 0:
        raise MissingData("output.json: 'x1' is empty")
    if n <= rows_wanted:
        idx = list(range(n))
    else:
        idx = sorted({round(i * (n - 1) / (rows_wanted - 1)) for i in range(rows_wanted)})
    cols = [
        Column("x1 = theta2", "rad"),
        Column("c1"),
        Column("c2", zero_floor=1e-9),
        Column("c3", zero_floor=1e-9),
        Column("c4", zero_floor=1e-9),
    ]
    rows = [[x1[i]] + (list(c[i]) if c[i] is not None else [None] * 4) for i in idx]
    h = output.h or ""
    return Table(
        "output_function",
        "Output function (Section 4.3, output.m)",
        cols,
        rows,
        caption=f"h(x) = {h}. Row vector c, normalized so c1 = 1, with c [b, Ab, A^2 b] = 0 for "
        f"the linearization in balancing coordinates at x1 (every {max(1, (n - 1) // (rows_wanted - 1))}"
        f"th of {n} stored samples).",
    )


# --- Section 5 -----------------------------------------------------------------------------------


def controller_names(synth) -> list[str]:
    """Controllers in the stage's order (``controller_names``).

    Parameters
    ----------
    synth : ControllerSet
        A synthesize artifact.

    Returns
    -------
    list of str
        The names.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    return [str(n) for n in need(synth, "controller_names")]


def controller_table(synth) -> Table:
    """Gains K1..K4, then the requested closed-loop poles sorted by real, imaginary part.

    Parameters
    ----------
    synth : ControllerSet
        A synthesize artifact.

    Returns
    -------
    Table
        The gains and poles.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    poles = need(synth, "poles")
    gains = need(synth, "gains")
    if isinstance(gains, dict):
        gains = [gains[k] for k in sorted(gains)]
    cols = [
        Column("item"),
        Column("index"),
        Column("real part", zero_floor=1e-9),
        Column("imaginary part", zero_floor=1e-9),
    ]
    rows = []
    for i, k in enumerate(gains):
        rows.append([f"K{i + 1}", i + 1, k, 0.0])
    for i, (real, imag) in enumerate(_sorted_roots(poles)):
        rows.append(["closed-loop pole", i + 1, real, imag])
    names = controller_names(synth)
    return Table(
        "controllers",
        "Controller gains and closed-loop poles (Section 5)",
        cols,
        rows,
        caption="v = y_d^(4) - K (z - z_d), K from the requested poles of the (approximating) closed loop; "
        "the same gains for every controller: " + (", ".join(names) or "see synthesize.json") + ".",
    )


def closed_loop_table(synth) -> Table | None:
    """Characteristic polynomial of each controller's closed-loop Jacobian at the check points x1 on the manifold.

    The coefficients, not the eigenvalues: a fourfold pole at -3.5 moves by ~eps^(1/4) ~ 1e-4 under round-off,
    which would make the 6-digit golden table machine dependent; the coefficients are well conditioned.

    Parameters
    ----------
    synth : ControllerSet
        A synthesize artifact.

    Returns
    -------
    Table or None
        One row per controller and check point (coefficients of s^4 .. s^0); None when no controller has a
        well-formed check.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    ctrls = need(synth, "controllers")
    cols = [
        Column("controller"),
        Column("x1", "rad"),
        Column("s^4"),
        Column("s^3"),
        Column("s^2"),
        Column("s^1"),
        Column("s^0"),
    ]
    rows = []
    checks_x1 = synth.check_x1 or []
    for name in controller_names(synth):
        checks = (ctrls.get(name) or {}).get("closed_loop_checks") or []
        for i, chk in enumerate(checks):
            cp = chk.get("charpoly") if isinstance(chk, dict) else None
            if not isinstance(cp, list) or len(cp) != 5:
                continue
            x1 = chk.get("x1", checks_x1[i] if i < len(checks_x1) else None)
            rows.append([name, x1] + cp)
    if not rows:
        return None
    want = synth.characteristic_polynomial
    notes = [f"requested: {format_value(want)}"] if want else []
    return Table(
        "closed_loop",
        "Closed-loop characteristic polynomial at equilibria on the manifold (Section 5)",
        cols,
        rows,
        notes=notes,
        caption="det(sI - J) of the closed-loop Jacobian J of the true acrobot with each controller at "
        "(x1, 0, 0, 0): equal to the requested polynomial means the poles are where the design "
        "put them.",
    )


def controller_terms_table(synth) -> Table | None:
    """Which terms each controller drops (the synthesize artifact's plain statement).

    Parameters
    ----------
    synth : ControllerSet
        A synthesize artifact.

    Returns
    -------
    Table or None
        One row per controller; None when no controller is described.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    ctrls = need(synth, "controllers")
    rows = []
    for name in controller_names(synth):
        c = ctrls.get(name)
        if not isinstance(c, dict):
            continue
        drops = c.get("drops") or c.get("dropped") or c.get("description") or ""
        rows.append([name, c.get("reading", ""), format_value(drops)])
    if not rows:
        return None
    return Table(
        "controller_approximations",
        "What each controller's approximation drops (Section 5)",
        [Column("controller"), Column("reading"), Column("approximation")],
        rows,
    )


def metrics_table(sims: list[tuple[str, str, Any]]) -> Table:
    """RMS and maximum error of y - y_d per (scenario, controller), scenarios in parameter-file order.
    ``sims``: (scenario name, memo figure number from the parameter file, Simulation).

    Parameters
    ----------
    sims : list of (str, str, Simulation)
        The scenarios' runs.

    Returns
    -------
    Table
        One row per scenario and controller; errors in rad, ``t_end`` in s.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    cols = [
        Column("scenario"),
        Column("figure"),
        Column("controller"),
        Column("status"),
        Column("t_end", "s"),
        Column("rms_error", "rad"),
        Column("max_error", "rad"),
        Column("window", "s"),
    ]
    rows = []
    for scen, figure, art in sims:
        ctrls = need(art, "controllers")
        for name in controller_order(ctrls):
            run = ctrls[name]
            m = run.get("metrics") or {}
            window = m.get("window")
            rows.append(
                [
                    scen,
                    figure,
                    name,
                    run.get("status", ""),
                    run.get("t_end"),
                    m.get("rms_error"),
                    m.get("max_error"),
                    format_value(window) if window is not None else "",
                ]
            )
    return Table(
        "metrics",
        "Stability and tracking metrics per controller and scenario (Section 5)",
        cols,
        rows,
        caption="Error e = y - y_d of the Section 4.3 output y = h(x) over the stated window; a run that "
        "leaves |x1| < 3, |x2| < 3 or whose integrator fails is 'diverged' (its metrics are over "
        "the part that was run).",
    )


def roa_controllers(roa) -> list[str]:
    """The controllers of a roa artifact's rays, in `controller_order`.

    Parameters
    ----------
    roa : RegionOfAttraction
        A roa artifact.

    Returns
    -------
    list of str
        The names.

    Raises
    ------
    MissingData
        If the artifact has no ``rays.radius`` or it names no controller.
    """
    radius = need(roa, "rays", "radius")
    if not isinstance(radius, dict) or not radius:
        raise MissingData("roa.json: 'rays.radius' has no controllers")
    return controller_order(radius)


def roa_rays_table(roa) -> Table:
    """One row per ray (attraction.m's order, angle (i-1) 2 pi/16), one radius column per controller.

    Parameters
    ----------
    roa : RegionOfAttraction
        A roa artifact.

    Returns
    -------
    Table
        The rays' angles [rad] and radii.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    angles = need(roa, "rays", "angles")
    radius = need(roa, "rays", "radius")
    names = roa_controllers(roa)
    cols = [Column("ray"), Column("angle", "rad")] + [Column(f"radius {n}", "rad") for n in names]
    rows = [[i + 1, angles[i]] + [radius[n][i] for n in names] for i in range(len(angles))]
    return Table(
        "roa_rays",
        "Region of attraction: bisection radius per ray (Fig. 10, attraction.m)",
        cols,
        rows,
        caption="Initial state s (cos phi, sin phi, 0, 0) in (theta1, theta2); the largest s in [0, 1] "
        "found stable by bisection to 0.01 (attraction.m); 1 means the whole ray is stable.",
    )


def roa_area_table(roa) -> Table:
    """Per controller: the 16-ray polygon area, the grid area and the grid's point counts (the roa artifact's).

    Parameters
    ----------
    roa : RegionOfAttraction
        A roa artifact.

    Returns
    -------
    Table
        One row per controller.

    Raises
    ------
    MissingData
        If the artifact lacks a field the table reads.
    """
    poly_area = need(roa, "rays", "polygon_area")
    grid = roa.grid or {}
    grid_area = grid.get("area") or {}
    counts = grid.get("counts") or {}
    names = controller_order(dict.fromkeys(roa_controllers(roa) + list(grid_area)))
    cols = [
        Column("controller"),
        Column("16-ray polygon area", "rad^2"),
        Column("grid area", "rad^2"),
        Column("converged points"),
        Column("undecided points"),
        Column("diverged points"),
    ]
    rows = []
    for n in names:
        poly = poly_area.get(n)
        c = counts.get(n) or {}
        rows.append([n, poly, grid_area.get(n), c.get("converged", ""), c.get("undecided", ""), c.get("diverged", "")])
    n = grid.get("n")
    window = grid.get("window")
    return Table(
        "roa_areas",
        "Region of attraction: areas of the dtheta/dt = 0 slice (Fig. 10)",
        cols,
        rows,
        caption="Polygon: through the 16 ray end points (shoelace formula). Grid: converged points / N^2 "
        f"times the window area (N = {format_value(n)}, window theta1, theta2 = "
        f"{format_value(window)} rad).",
    )


# --- Errata --------------------------------------------------------------------------------------

# Claim values below TINY print as "<1e-7" (see formatting.untiny).
_untiny = untiny


def claim_cell(obj: Any) -> str:
    """A claim's memo/computed value as text, with residual-sized numbers (|x| < 1e-7, also inside the
    stage's sentences, e.g. '2.487e-14') written as '<1e-7': they are round-off whose digits differ
    between machines, and the committed errata/reproduced tables must not.

    Parameters
    ----------
    obj : Any
        A JSON value.

    Returns
    -------
    str
        The cell text (see `format_value`).
    """
    return format_value(_untiny(obj))


def collect_claims(artifacts: dict[str, Any]) -> list[tuple[str, Any]]:
    """(artifact name, Claim) for every claim of every artifact, in the given artifact order, then by id.

    Parameters
    ----------
    artifacts : dict
        ``'<set>/<artifact>'`` -> artifact.

    Returns
    -------
    list of (str, Claim)
        The claims.
    """
    out = []
    for name, art in artifacts.items():
        for claim in sorted(art.claims, key=lambda c: str(c.id)):
            out.append((name, claim))
    return out


def is_memo_claim(claim) -> bool:
    """A result the memo prints or states (counted as reproduced or erratum), not an internal check.

    Parameters
    ----------
    claim : Claim
        A claim of an artifact.

    Returns
    -------
    bool
        True when its kind is ``memo``.
    """
    return claim.kind == "memo"


def errata_table(artifacts: dict[str, Any]) -> Table:
    """Memo claims with agrees = false, one row per erratum (both sets' values when found for both), ranked by
    consequence, then in report order. ``artifacts`` maps '<set>/<artifact>' to the artifact, in report order.

    Parameters
    ----------
    artifacts : dict
        ``'<set>/<artifact>'`` -> artifact, in report order.

    Returns
    -------
    Table
        ``errata``.
    """
    from acrobotctl.report.errata import CONSEQUENCES, errata

    cols = [
        Column("claim"),
        Column("sets"),
        Column("where in the memo"),
        Column("consequence"),
        Column("in short"),
        Column("memo says"),
        Column("we find"),
        Column("why (derivation)"),
        Column("affects"),
    ]
    rows = [
        [e.id, ", ".join(e.sets), e.where, CONSEQUENCES[e.consequence], e.brief, e.memo, e.we_find, e.note, e.affects]
        for e in errata(collect_claims(artifacts))
    ]
    return Table(
        "errata",
        "Errata: where the memo and the computation disagree",
        cols,
        rows,
        layout="cards",
        caption="Every memo claim the stages check that the computation contradicts, once per claim with every "
        "parameter set it was found for, most consequential first: those that change results downstream, then "
        "those that change a figure, then slips of the text that nothing computed depends on. Internal checks "
        "are in their own table.",
    )


def reproduced_table(artifacts: dict[str, Any]) -> Table:
    """Memo claims with agrees = true, same order as the errata.

    Parameters
    ----------
    artifacts : dict
        ``'<set>/<artifact>'`` -> artifact, in report order.

    Returns
    -------
    Table
        ``reproduced``.
    """
    from acrobotctl.report.errata import card_text, card_value

    cols = [
        Column("claim"),
        Column("set"),
        Column("where in the memo"),
        Column("memo says"),
        Column("we find"),
        Column("tolerance"),
        Column("note"),
    ]
    rows = []
    for name, c in collect_claims(artifacts):
        if c.agrees is True and is_memo_claim(c):
            rows.append(
                [
                    c.id,
                    name.split("/")[0],
                    card_text(c.where),
                    card_value(c.memo),
                    card_value(c.computed),
                    card_value(c.tolerance, tiny=False) if c.tolerance is not None else "",
                    card_text(c.note),
                ]
            )
    return Table(
        "reproduced",
        "Reproduced: claims of the memo that the computation confirms",
        cols,
        rows,
        layout="cards",
        caption="Every memo claim of every stage with agrees = true, by stage, then claim id.",
    )


def checks_table(artifacts: dict[str, Any]) -> Table:
    """Claims of kind "check" (internal consistency and design checks), passing or not, same order.

    Parameters
    ----------
    artifacts : dict
        ``'<set>/<artifact>'`` -> artifact, in report order.

    Returns
    -------
    Table
        ``checks``.
    """
    from acrobotctl.report.errata import card_text, card_value

    cols = [
        Column("check"),
        Column("set"),
        Column("where"),
        Column("expected"),
        Column("we find"),
        Column("passes"),
        Column("tolerance"),
        Column("note"),
    ]
    rows = []
    for name, c in collect_claims(artifacts):
        if not is_memo_claim(c):
            rows.append(
                [
                    c.id,
                    name.split("/")[0],
                    card_text(c.where),
                    card_value(c.memo),
                    card_value(c.computed),
                    "yes" if c.agrees else "NO",
                    card_value(c.tolerance, tiny=False) if c.tolerance is not None else "",
                    card_text(c.note),
                ]
            )
    return Table(
        "checks",
        "Internal checks: consistency and design checks of the computation",
        cols,
        rows,
        layout="cards",
        caption="Claims of kind 'check' (symbolic against numeric routes, derivations "
        "re-checked numerically, fit ranges): not results of the memo, so not "
        "counted as reproduced or errata. By stage, then id.",
    )
