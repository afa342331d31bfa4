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
import re
from typing import Sequence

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
        buf = io.StringIO()
        fig.savefig(buf, format="svg", bbox_inches="tight", pad_inches=0.02, transparent=True, metadata={"Date": None})
    text = buf.getvalue()
    text = text[text.index("<svg") :]
    text = re.sub(r"<metadata>.*?</metadata>\s*", "", text, flags=re.S)
    prefix = "m" + hashlib.sha256(f"{tex}|{fontsize}".encode()).hexdigest()[:10] + "-"
    text = _ID.sub(lambda m: f'id="{prefix}{m.group(1)}"', text)
    text = _HREF.sub(lambda m: f'{m.group(1)}="#{prefix}{m.group(2)}"', text)
    text = _URL.sub(lambda m: f"url(#{prefix}{m.group(1)})", text)
    return text.replace("<svg ", '<svg class="math" role="img" aria-label="formula" ', 1).strip()


# ------------------------------------------------------------------------------------ writing LaTeX


def number(x: float) -> str:
    """A coefficient as the report prints values (exact short decimals in full), with a proper minus.

    Parameters
    ----------
    x : float
        The value.

    Returns
    -------
    str
        LaTeX: the decimal, exponent notation as ``d\\times 10^{n}``, or ``not finite``.
    """
    from acrobotctl.report.errata import reader_number

    text = reader_number(float(x))
    m = re.match(r"^(-?)([0-9.]+)e([+-])0*(\d+)$", text)
    if m:
        text = f"{m.group(1)}{m.group(2)}\\times 10^{{{'-' if m.group(3) == '-' else ''}{m.group(4)}}}"
    return text


def polynomial(coefficients: Sequence[float], var: str = "s", zero: float = 1e-12) -> str:
    """Coefficients from the highest power down -> 'c_n s^n + ... + c_0' (zero terms left out).

    Parameters
    ----------
    coefficients : sequence of float
        From the highest power down to the constant.
    var : str, default "s"
        The variable's LaTeX.
    zero : float, default 1e-12
        Coefficients of smaller magnitude are left out.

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
        coef = "" if (mag == 1.0 and power > 0) else number(mag)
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
