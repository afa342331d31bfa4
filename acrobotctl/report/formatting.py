"""The one number formatter for text that gets diffed (report tables, golden CSV).

Rules (documented in docs/report.md; the committed tables under ``reports/`` depend on them):

* Floats are rounded to ``sig`` significant digits (default 6: well above solver
  and platform noise, see STYLE.md section 9) and printed like C's ``%g``:
  positional notation when the decimal exponent is in [-4, sig), otherwise
  exponent notation ``d.ddddde+XX`` (explicit exponent sign, at least two exponent
  digits). Trailing zeros are dropped (``1.5``, not ``1.50000``), so a number that
  is an integer prints as one (``150.062`` and ``14`` in the same column).
  Python formats floats itself (not through the platform's C library), so the same
  float gives the same text on every machine.
* Before that, values are rounded to ``sig + 2`` significant digits, so that a value
  that is a decimal tie in theory (150.0625 to 6 digits) prints the same whether the
  computation gave 150.06250000090327 or 150.0624999957 (round-off of finite-difference
  Jacobians, up to ~5e-9 relative, is absorbed; ties then round to even, as Python does).
* A float whose shortest decimal form (the one that reads back as the same float, as Python's ``repr``)
  has at most ``EXACT_SIG`` (10) significant digits is printed as that decimal, all its digits kept:
  ``150.0625`` (the listings' K1), ``0.9921875`` (1 - 1/128), ``0.75`` (a parameter as given),
  ``123456789``. Such values come from the input or from exact arithmetic (products of short binary
  fractions), which gives the same float on every IEEE machine; a computed value with round-off in its
  last bits has a long shortest form and follows the rules above.
* ``-0`` and anything that rounds to zero is printed as ``0``. Values whose
  magnitude is below ``zero_floor`` (default 1e-12) are treated as round-off
  noise and printed as ``0`` too: a numerically computed entry that is exactly
  zero in theory (an imaginary part of a real pole, say) comes out as 1e-16 on
  one machine and -3e-17 on another, and must not make a golden table differ.
* ``nan``, ``inf`` and ``-inf`` are spelled out. JSON ``null`` (what the
  artifacts store for NaN and infinities, see acrobotctl/artifacts.py) prints as
  ``nan``: the artifact does not say which non-finite value it was.
* Integers print as integers, booleans as ``true``/``false``, strings as they are.
* Complex numbers (artifacts store them as ``{"re": .., "im": ..}``) print as
  ``a+bj`` / ``a-bj`` with both parts formatted by the rules above.
"""

from __future__ import annotations

import math
import re
from typing import Any

DEFAULT_SIG = 6
DEFAULT_ZERO_FLOOR = 1e-12
EXACT_SIG = 10  # an exactly representable value of at most this many significant digits prints in full


def format_float(x: float | None, sig: int = DEFAULT_SIG, zero_floor: float = DEFAULT_ZERO_FLOOR) -> str:
    """Format one real number for a diffed table (see the module docstring for the rules).

    Parameters
    ----------
    x : float or None
        The number; None (JSON ``null``) prints as ``nan``.
    sig : int, default 6
        Significant digits.
    zero_floor : float, default 1e-12
        Magnitudes below this print as ``0``.

    Returns
    -------
    str
        ``%g``-like text: ``0``, ``nan``, ``inf``, ``-inf`` or the rounded number.

    Examples
    --------
    >>> format_float(-0.0), format_float(2.0), format_float(1/3), format_float(1e-20)
    ('0', '2', '0.333333', '0')
    >>> format_float(1234567891234.0), format_float(float('nan')), format_float(-float('inf'))
    ('1.23457e+12', 'nan', '-inf')
    >>> format_float(150.0625), format_float(150.06250000090327), format_float(123456789.0)
    ('150.0625', '150.062', '123456789')
    """
    if x is None:
        return "nan"
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if abs(x) < zero_floor or x == 0.0:  # -0.0 too
        return "0"
    exact = f"{x:.{EXACT_SIG}g}"
    if float(exact) == x:  # the shortest form is short: print every digit of it
        return exact
    # Round twice: first to sig + 2 digits, which removes round-off noise below the printed digits, then to
    # sig. A value that is in theory a tie (150.0625 to 6 digits) but computed as 150.06250000090327 on one machine
    # and 150.06249999569198 on another would otherwise print as 150.063 / 150.062; both become 150.062 (Python
    # rounds exact ties to even). The price: a value within 5e-(sig+2) relative of a tie rounds as the tie.
    x = float(f"{x:.{sig + 2}g}")
    text = f"{x:.{sig}g}"
    # '%g' can still give '-0' (e.g. -1e-7 with zero_floor=0 rounds to '-1e-07', fine) but
    # never for a nonzero value; only x == -0.0 or a value that rounds to 0 lands here.
    if float(text) == 0.0:
        return "0"
    return text


def format_complex(
    re: float | None, im: float | None, sig: int = DEFAULT_SIG, zero_floor: float = DEFAULT_ZERO_FLOOR
) -> str:
    """``a+bj`` with both parts through :func:`format_float`; a zero imaginary part is omitted.

    Parameters
    ----------
    re, im : float or None
        The real and imaginary parts; None prints as ``nan``.
    sig : int, default 6
        Significant digits.
    zero_floor : float, default 1e-12
        Magnitudes below this print as ``0``.

    Returns
    -------
    str
        ``a+bj`` or ``a-bj``, or just ``a`` when the imaginary part formats as ``0``.
    """
    re_s = format_float(re, sig, zero_floor)
    im_s = format_float(im, sig, zero_floor)
    if im_s == "0":
        return re_s
    sign = "" if im_s.startswith("-") else "+"
    return f"{re_s}{sign}{im_s}j"


# Characters that change how text is laid out or read rather than what it says: C0 and C1 controls (except
# tab and newline), bidirectional marks, embeddings, overrides and isolates (U+202E turns the rest of a line
# around in a browser or PDF viewer), zero-width characters, word joiners, the BOM, and the line and paragraph
# separators. User text (names, descriptions) is shown with each of them as a visible [U+XXXX].
_INVISIBLE = re.compile(
    "[\x00-\x08\x0b-\x1f\x7f-\x9f\u00ad\u061c\u180e\u200b-\u200f\u202a-\u202e"
    "\u2028\u2029\u2060-\u2069\ufeff\ufff9-\ufffb]"
)
MAX_TEXT = 10_000  # characters of one string in the report (a longer one is cut, saying so)


def neutralize(text: str) -> str:
    """``text`` with every layout-changing invisible character (see _INVISIBLE) shown as ``[U+XXXX]``.

    Parameters
    ----------
    text : str
        User text (a name, a description).

    Returns
    -------
    str
        The text with each such character replaced; tab and newline are kept.
    """
    return _INVISIBLE.sub(lambda m: f"[U+{ord(m.group()):04X}]", text)


def clip(text: str, limit: int = MAX_TEXT) -> str:
    """At most ``limit`` characters, plus a note of how many were cut.

    Parameters
    ----------
    text : str
        The text.
    limit : int, default 10000
        The most characters kept.

    Returns
    -------
    str
        ``text`` unchanged when short enough, else its first ``limit`` characters and the note.
    """
    if len(text) <= limit:
        return text
    return text[:limit] + f" … [{len(text) - limit} more characters not shown]"


def is_complex_dict(obj: Any) -> bool:
    """Whether a JSON value is a stored complex number.

    Parameters
    ----------
    obj : Any
        A JSON value.

    Returns
    -------
    bool
        True for a dict whose keys are exactly ``re`` and ``im``.
    """
    return isinstance(obj, dict) and set(obj) == {"re", "im"}


def format_value(obj: Any, sig: int = DEFAULT_SIG, zero_floor: float = DEFAULT_ZERO_FLOOR) -> str:
    """Any JSON value as one table cell: numbers as above, lists as ``[a, b]`` (matrices ``[[..], [..]]``),
    mappings as ``key: value; ...`` (keys in their stored order), strings as they are but with invisible
    layout characters made visible (:func:`neutralize`).

    Parameters
    ----------
    obj : Any
        A JSON value (also complex, tuples and objects with ``__float__``); None prints as ``nan``.
    sig : int, default 6
        Significant digits.
    zero_floor : float, default 1e-12
        Magnitudes below this print as ``0``.

    Returns
    -------
    str
        The cell text.
    """
    if obj is None:
        return "nan"
    if isinstance(obj, bool):
        return "true" if obj else "false"
    if isinstance(obj, int):
        return str(obj)
    if isinstance(obj, float):
        return format_float(obj, sig, zero_floor)
    if isinstance(obj, str):
        return neutralize(obj)
    if isinstance(obj, complex):
        return format_complex(obj.real, obj.imag, sig, zero_floor)
    if is_complex_dict(obj):
        return format_complex(obj["re"], obj["im"], sig, zero_floor)
    if isinstance(obj, (list, tuple)):
        return "[" + ", ".join(format_value(v, sig, zero_floor) for v in obj) + "]"
    if isinstance(obj, dict):
        return "; ".join(f"{neutralize(str(k))}: {format_value(v, sig, zero_floor)}" for k, v in obj.items())
    if hasattr(obj, "__float__"):
        return format_float(float(obj), sig, zero_floor)
    return neutralize(str(obj))


# Claim values below TINY (residuals, round-off, finite-difference noise) print as "<1e-7": their digits differ
# between machines (a relative error of a numerical Jacobian, 1.30e-08 here, 2e-08 there).
TINY = 1e-7
_SCI = re.compile(r"(?<![\w.])[-+]?\d+(?:\.\d+)?[eE]-0*(\d+)(?![\w.])")


def untiny(obj: Any) -> Any:
    """Residual-sized numbers (0 < |x| < TINY, also written inside a sentence) as '<1e-7'.

    Parameters
    ----------
    obj : Any
        A JSON value; lists and dicts are walked, strings have their exponent-notation numbers below 1e-7
        replaced.

    Returns
    -------
    Any
        A copy of ``obj`` with those numbers as the string ``'<1e-7'``; other values unchanged.
    """
    if isinstance(obj, float) and obj != 0.0 and math.isfinite(obj) and abs(obj) < TINY:
        return "<1e-7"
    if isinstance(obj, list):
        return [untiny(v) for v in obj]
    if isinstance(obj, dict):
        return {k: untiny(v) for k, v in obj.items()}
    if isinstance(obj, str):
        # d.dd e-N < 1e-7 exactly when N >= 8
        return _SCI.sub(lambda m: "<1e-7" if int(m.group(1)) >= 8 else m.group(0), obj)
    return obj
