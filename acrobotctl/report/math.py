"""Typeset mathematics for the report: LaTeX (as the stages and sympy write it) -> SVG, inlined in the HTML.

matplotlib's mathtext lays the formula out (pure Python, no TeX installation, no network at view time);
the SVG has its glyphs as paths (no fonts needed by the viewer), a fixed hash salt and no date, so the same
formula gives the same bytes. WeasyPrint draws the inline SVG into the PDF.

Several formulas share one HTML page, so the ids inside each SVG (glyph definitions, clip paths) get a
prefix of their own: ids stay unique in the page.

mathtext covers the subset of LaTeX the report needs (fractions, powers, Greek, \\left( \\right), \\cos,
\\sqrt); :func:`polynomial` and :func:`ratio` write the report's own polynomials in it.
"""

from __future__ import annotations

import hashlib
import io
import math
import re
from dataclasses import dataclass
from typing import Sequence, Union

import matplotlib

matplotlib.use("Agg")

from matplotlib.figure import Figure  # noqa: E402

FONT_SIZE = 11.0
RC = {"svg.hashsalt": "acrobotctl-math", "svg.fonttype": "path", "mathtext.fontset": "dejavuserif"}

_ID = re.compile(r'\bid="([^"]+)"')
_HREF = re.compile(r'(xlink:href|href)="#([^"]+)"')
_URL = re.compile(r"url\(#([^)]+)\)")

_CACHE: dict[tuple[str, float], str] = {}


def svg(tex: str, fontsize: float = FONT_SIZE) -> str:
    """One formula (LaTeX without the dollars) as an ``<svg>`` element for inlining: sized in pt, ids made
    unique by a prefix derived from the formula, no XML prolog.

    Parameters
    ----------
    tex : str
        The formula, in matplotlib's mathtext subset of LaTeX.
    fontsize : float, default 11.0
        The font size [pt].

    Returns
    -------
    str
        The ``<svg class="math" ...>`` element (cached: the same formula gives the same text).
    """
    key = (tex, fontsize)
    if key not in _CACHE:
        _CACHE[key] = _render(tex, fontsize)
    return _CACHE[key]


def _render(tex: str, fontsize: float) -> str:
    import matplotlib.pyplot as plt

    with plt.rc_context(RC):
        fig = Figure(figsize=(0.01, 0.01))
        fig.text(0, 0, f"${tex}$", fontsize=fontsize)
        return _finish(fig, f"{tex}|{fontsize}")


def _finish(fig, key: str) -> str:
    """The figure as an inline ``<svg>``: no prolog, no metadata, ids prefixed by a hash of ``key``."""
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight", pad_inches=0.02, transparent=True, metadata={"Date": None})
    text = buf.getvalue()
    text = text[text.index("<svg") :]
    text = re.sub(r"<metadata>.*?</metadata>\s*", "", text, flags=re.S)
    prefix = "m" + hashlib.sha256(key.encode()).hexdigest()[:10] + "-"
    text = _ID.sub(lambda m: f'id="{prefix}{m.group(1)}"', text)
    text = _HREF.sub(lambda m: f'{m.group(1)}="#{prefix}{m.group(2)}"', text)
    text = _URL.sub(lambda m: f"url(#{prefix}{m.group(1)})", text)
    return text.replace("<svg ", '<svg class="math" role="img" aria-label="formula" ', 1).strip()


# ------------------------------------------------------------------------------------ writing LaTeX


def number(x: float, sig: int | None = None) -> str:
    """A coefficient as the report prints values (exact short decimals in full), with a proper minus.

    Parameters
    ----------
    x : float
        The value.
    sig : int, optional
        Round to this many significant digits first (for a value known only to that accuracy); the rounded
        value then prints as any other (a short decimal in full).

    Returns
    -------
    str
        LaTeX: the decimal, exponent notation as ``d\\times 10^{n}``, or ``not finite``.
    """
    from acrobotctl.report.errata import reader_number

    x = float(x)
    if sig is not None and math.isfinite(x):
        x = float(f"{x:.{sig}g}")
    text = reader_number(x)
    m = re.match(r"^(-?)([0-9.]+)e([+-])0*(\d+)$", text)
    if m:
        text = f"{m.group(1)}{m.group(2)}\\times 10^{{{'-' if m.group(3) == '-' else ''}{m.group(4)}}}"
    return text


def polynomial(coefficients: Sequence[float], var: str = "s", zero: float = 1e-12, sig: int | None = None) -> str:
    """Coefficients from the highest power down -> 'c_n s^n + ... + c_0' (zero terms left out).

    Parameters
    ----------
    coefficients : sequence of float
        From the highest power down to the constant.
    var : str, default "s"
        The variable's LaTeX.
    zero : float, default 1e-12
        Coefficients of smaller magnitude are left out.
    sig : int, optional
        Significant digits the coefficients are known to (see :func:`number`).

    Returns
    -------
    str
        The polynomial in LaTeX (a coefficient of magnitude 1 is not written before a power); ``"0"`` when
        every term is left out.
    """
    n = len(coefficients) - 1
    terms: list[str] = []
    for i, c in enumerate(coefficients):
        c = float(c)
        if abs(c) < zero:
            continue
        power = n - i
        mag = abs(c)
        coef = "" if (mag == 1.0 and power > 0) else number(mag, sig)
        mono = "" if power == 0 else (var if power == 1 else f"{var}^{{{power}}}")
        body = f"{coef}\\,{mono}" if coef and mono else (coef or mono)
        sign = "-" if c < 0 else "+"
        terms.append(f"{'-' if sign == '-' else ''}{body}" if not terms else f" {sign} {body}")
    return "".join(terms) or "0"


def ratio(numerator: str, denominator: str) -> str:
    """A fraction in LaTeX.

    Parameters
    ----------
    numerator, denominator : str
        LaTeX.

    Returns
    -------
    str
        ``\\dfrac{numerator}{denominator}``.
    """
    return f"\\dfrac{{{numerator}}}{{{denominator}}}"


# ------------------------------------------------------------------------------------ matrices

# mathtext has no matrix environment: a matrix is a grid of mathtext cells between drawn brackets, laid out here
# with the text metrics of matplotlib's own renderer (the same formula, the same positions, the same bytes).
COLUMN_GAP = 1.0  # between columns [em]
ROW_GAP = 0.35  # between rows [em]
BRACKET_GAP = 0.4  # between a bracket and the cells [em]
BRACKET_SERIF = 0.3  # length of a bracket's top and bottom strokes [em]
BRACKET_WIDTH = 0.06  # stroke width [em]
AXIS = 0.3  # height of the maths axis (the middle of '=') above the baseline [em]


@dataclass(frozen=True)
class Matrix:
    """A matrix (or a column vector) to typeset: the LaTeX of each cell, row by row."""

    rows: tuple[tuple[str, ...], ...]

    @classmethod
    def of(cls, values) -> "Matrix":
        """A matrix of numbers (a list of rows, or a flat list for a column vector), written as :func:`number`.

        Parameters
        ----------
        values : sequence
            Rows of numbers, or numbers (one per row).

        Returns
        -------
        Matrix
            Its cells as LaTeX.
        """
        rows = [list(r) if isinstance(r, (list, tuple)) else [r] for r in values]
        return cls(tuple(tuple(number(float(v)) for v in r) for r in rows))


@dataclass(frozen=True)
class Display:
    """One displayed line: LaTeX pieces and :class:`Matrix` objects side by side, on one baseline."""

    parts: tuple[Union[str, Matrix], ...]
    fontsize: float = FONT_SIZE
    indent: float = 0.0  # [em] of space kept before the first part (a continuation line)

    def svg(self) -> str:
        """The line as an inline ``<svg>`` (see :func:`display`)."""
        return display(self.parts, self.fontsize, self.indent)


def display(parts: Sequence[Union[str, Matrix]], fontsize: float = FONT_SIZE, indent: float = 0.0) -> str:
    """LaTeX pieces and matrices on one line as an ``<svg>`` element for inlining (cached, ids prefixed).

    Parameters
    ----------
    parts : sequence of str or Matrix
        From left to right; a matrix is centred on the maths axis of the text around it.
    fontsize : float, default 11.0
        The font size [pt].
    indent : float, default 0.0
        Space before the first part [em] (kept in the SVG: its box would otherwise be cut to the ink).

    Returns
    -------
    str
        The ``<svg class="math" ...>`` element.
    """
    parts = tuple(parts)
    key = (repr(parts), fontsize, indent)
    if key not in _CACHE:
        _CACHE[key] = _render_display(parts, fontsize, indent)
    return _CACHE[key]


def _render_display(parts: tuple, fontsize: float, indent: float = 0.0) -> str:
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.font_manager import FontProperties
    from matplotlib.lines import Line2D

    em = fontsize  # [pt]; the figure's pixels are points (dpi 72)
    with plt.rc_context(RC):
        width, height = 2000.0, 1000.0
        fig = Figure(figsize=(width / 72, height / 72), dpi=72)
        renderer = FigureCanvasAgg(fig).get_renderer()
        prop = FontProperties(size=fontsize)

        def measure(tex: str) -> tuple[float, float, float]:
            """(width, height above the baseline, depth below it) [pt]."""
            w, h, d = renderer.get_text_width_height_descent(f"${tex}$", prop, ismath=True)
            return w, h - d, d

        def put(x: float, y: float, tex: str) -> None:
            fig.text(x / width, y / height, f"${tex}$", fontsize=fontsize, ha="left", va="baseline")

        def line(xs, ys) -> None:
            fig.add_artist(
                Line2D(
                    [x / width for x in xs],
                    [y / height for y in ys],
                    transform=fig.transFigure,
                    color="black",
                    linewidth=BRACKET_WIDTH * em,
                    solid_capstyle="butt",
                    solid_joinstyle="miter",
                )
            )

        x, base = 10.0, height / 2
        if indent:  # an invisible point where the line starts: the tight box keeps the space after it
            fig.add_artist(
                Line2D([x / width, (x + 0.5) / width], [base / height] * 2, transform=fig.transFigure, color="none")
            )
            x += indent * em
        for part in parts:
            if isinstance(part, str):
                if part:
                    put(x, base, part)
                    x += measure(part)[0]
                continue
            cells = [[measure(t) for t in row] for row in part.rows]
            ncols = max(len(r) for r in part.rows)
            col_w = [max((r[j][0] for r in cells if j < len(r)), default=0.0) for j in range(ncols)]
            asc = [max((c[1] for c in r), default=0.0) for r in cells]
            desc = [max((c[2] for c in r), default=0.0) for r in cells]
            total = sum(asc) + sum(desc) + ROW_GAP * em * (len(cells) - 1)
            top = base + AXIS * em + total / 2
            bottom = top - total
            pad = BRACKET_GAP * em
            serif = BRACKET_SERIF * em
            x += 0.2 * em
            y0, y1 = bottom - 0.15 * em, top + 0.15 * em
            line([x + serif, x, x, x + serif], [y1, y1, y0, y0])
            x += pad
            y = top
            for i, row in enumerate(part.rows):
                y -= asc[i]
                cx = x
                for j, tex in enumerate(row):
                    put(cx + col_w[j] - cells[i][j][0], y, tex)  # right-aligned: the digits line up
                    cx += col_w[j] + COLUMN_GAP * em
                y -= desc[i] + ROW_GAP * em
            x += sum(col_w) + COLUMN_GAP * em * (ncols - 1) + pad
            line([x - serif, x, x, x - serif], [y1, y1, y0, y0])
            x += 0.15 * em
        return _finish(fig, f"{parts!r}|{fontsize}|{indent}")


# ------------------------------------------------------------------------------------ sympy's expressions

# sympy writes the stages' expressions in x1..x4 with beta(x1) and Derivative(beta(x1), x1); typeset as β, β'.
_BETA = "beta"


def sympy_latex(text: str) -> str:
    """A sympy string of a stage (``x1 - x2*(8*cos(x1) + 11)/(... Derivative(beta(x1), x1) ...)``) as LaTeX that
    mathtext accepts: sympy's own LaTeX, β(x1) written β and its derivative β'.

    Parameters
    ----------
    text : str
        The expression as the stage stored it (``str`` of a sympy expression).

    Returns
    -------
    str
        The LaTeX.
    """
    return tex_of(parse(text))


def parse(text: str):
    """The sympy expression of a stage's string, with β(x1) and β'(x1) as the symbols ``beta``, ``beta'``."""
    import sympy as sp

    x1 = sp.Symbol("x1")
    beta = sp.Function(_BETA)
    expr = sp.sympify(text, locals={_BETA: beta})
    return expr.subs(sp.Derivative(beta(x1), x1), sp.Symbol("beta'")).subs(beta(x1), sp.Symbol(_BETA))


def tex_of(expr) -> str:
    """sympy's LaTeX of ``expr`` (mathtext reads it: \\left( \\right), \\cos{...}, powers), fractions full size
    (``\\dfrac``), the joint angles and rates as θ_i and their dots."""
    import sympy as sp

    names = {sp.Symbol("beta'"): r"\beta'", sp.Symbol(_BETA): r"\beta"}
    for i in (1, 2):  # the linear controller's expressions are in the joint angles and rates
        names[sp.Symbol(f"theta{i}")] = rf"\theta_{i}"
        names[sp.Symbol(f"theta{i}dot")] = rf"\dot{{\theta}}_{i}"
    return sp.latex(expr, symbol_names=names).replace(r"\frac{", r"\dfrac{")


_MEASURE: dict = {}


def width(tex: str, fontsize: float = FONT_SIZE) -> float:
    """The typeset width of a formula [pt]."""
    key = (tex, fontsize)
    if key not in _MEASURE:
        import matplotlib.pyplot as plt
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.font_manager import FontProperties

        with plt.rc_context(RC):
            renderer = FigureCanvasAgg(Figure(dpi=72)).get_renderer()
            w, _, _ = renderer.get_text_width_height_descent(f"${tex}$", FontProperties(size=fontsize), ismath=True)
        _MEASURE[key] = w
    return _MEASURE[key]


def _fragments(expr, fits) -> list[str]:
    """LaTeX pieces whose concatenation is ``expr``: the whole if it fits, else its terms (a sum), or a prefix and
    the big factor in parentheses (a product), recursively; a piece that cannot be split is kept whole."""
    import sympy as sp

    tex = tex_of(expr)
    if fits(tex):
        return [tex]
    if expr.is_Add:
        out: list[str] = []
        for i, term in enumerate(expr.as_ordered_terms()):
            negative = term.could_extract_minus_sign()
            sub = _fragments(-term if negative else term, fits)
            sign = "-" if negative else ("+" if i else "")
            sub[0] = f"{sign} {sub[0]}" if sign else sub[0]
            out += sub
        return out
    if expr.is_Mul:
        num, den = sp.fraction(expr)
        if den != 1:
            inner = _fragments(num, fits)
            if len(inner) == 1:
                return [tex]
            # the factor and the parenthesis are a piece of their own: a line may end after them
            return [r"\dfrac{1}{" + tex_of(den) + "}\\,(", *inner[:-1], inner[-1] + ")"]
        big = max(expr.args, key=lambda a: len(tex_of(a)))
        rest = sp.Mul(*[a for a in expr.args if a is not big], evaluate=False) if len(expr.args) > 1 else sp.S.One
        inner = _fragments(big, fits)
        if len(inner) == 1:
            return [tex]
        head = "" if rest == 1 else ("-" if rest == -1 else tex_of(rest) + r"\,")
        if big.is_Add:
            return [head + "(", *inner[:-1], inner[-1] + ")"]
        return [head + inner[0], *inner[1:]]
    return [tex]


MAX_CHARS_PER_LINE = 400  # LaTeX characters: more never fit a line of the page (a line shows about 150)
LINE_CHARS = (
    200  # LaTeX characters of a full line, generously: an expression longer than this many lines is not laid out
)


def wrapped(lhs: str, text: str, max_width: float, fontsize: float = FONT_SIZE, max_lines: int = 0) -> list[str]:
    """``lhs = expression`` of a stage's sympy string as typeset lines no wider than ``max_width`` (pt): split at
    the terms of a sum (and inside a product's big factor), continuation lines indented.

    Parameters
    ----------
    lhs : str
        LaTeX of the left-hand side, e.g. ``\\varphi_3``.
    text : str
        The sympy string.
    max_width : float
        The widest line [pt].
    fontsize : float, default 11.0
        The font size [pt].
    max_lines : int, default 0
        If positive and the expression needs more lines, an empty list (the caller says so in words).

    Returns
    -------
    list of str
        The lines' LaTeX (the first with ``lhs =``).
    """
    if max_lines and len(text) > LINE_CHARS * max_lines:  # its LaTeX is longer still: not even parsed
        return []
    expr = parse(text)
    if max_lines and len(tex_of(expr)) > LINE_CHARS * max_lines:  # surely too long: not laid out at all
        return []
    indent = r"\qquad "
    budget = max_width - width(indent, fontsize)
    # mathtext needs seconds for a formula of thousands of characters: one that long never fits, unmeasured
    pieces = _fragments(expr, lambda t: len(t) <= MAX_CHARS_PER_LINE and width(t, fontsize) <= budget)
    lines: list[str] = []
    current = f"{lhs} = "
    start = True
    for piece in pieces:
        candidate = current + ("" if start else " ") + piece
        if start or width(candidate, fontsize) <= max_width:
            current = candidate
            start = False
        else:
            lines.append(current)
            current = indent + piece
        if max_lines and len(lines) > max_lines:
            return []
    lines.append(current)
    if max_lines and len(lines) > max_lines:
        return []
    return lines
