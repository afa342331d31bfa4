"""The errata as a reader meets them: one entry per erratum, ranked by consequence, in plain words.

The stages record every printed result of the memo they check as a claim (:class:`acrobotctl.artifacts.Claim`);
the ones that disagree are the errata. This module turns those claims into what the report shows:

* one :class:`Erratum` per claim id: the same erratum found for two parameter sets (the memo's
  equations are wrong for both) is one entry listing both sets and both values;
* a consequence (:data:`CONSEQUENCES`): whether following the memo changes results downstream, changes
  a figure, or is a slip of the text that nothing computed depends on; the entries are ranked by it;
* a one-line summary in plain language (:data:`BRIEF`, the report's own words for the claims the stages
  record; a claim without one gets the first sentence of its derivation);
* values written for people (:func:`reader_value`): no mapping keys of the artifact, no Python or sympy
  syntax, no file names of the test suite.

Nothing here computes: the values are the claims' own, only arranged and worded.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

from acrobotctl.report.formatting import format_float

# Ranked: most consequential first.
CONSEQUENCES = {
    "results": "changes results downstream",
    "figure": "changes a figure",
    "text": "a slip in the text; nothing computed depends on it",
}
RANK = {k: i for i, k in enumerate(CONSEQUENCES)}

# The report's summary of each erratum the stages record: (consequence, one line in plain words).
BRIEF: dict[str, tuple[str, str]] = {
    "equilibrium.model_eq3_G": (
        "results",
        "Eq. (3): the second entry of the gravity term G has the wrong sign; it is −e sin(θ1 + θ2), the sign "
        "that reproduces the memo's own A matrix of Section 3.1.",
    ),
    "equilibrium.equations": (
        "results",
        "The equilibrium equations after eq. (4) have θ2 where θ1 belongs (d sin θ1 = −e sin(θ1 + θ2)) and "
        "the wrong sign of the trim torque (u0 = −e sin(θ1 + θ2)).",
    ),
    "equilibrium.x2_section42": (
        "results",
        "Section 4.2: the coordinate x2 adds sin β instead of β (the arcsin of eq. (20) is missing); the "
        "correct coordinate is x2 = θ1 + β(θ2).",
    ),
    "synthesize.beta_exact_vs_fit": (
        "results",
        "schedule.m and approximate.m evaluate β by a quintic fit made for the UC Berkeley parameters; for "
        "this set it is visibly off, so the controllers here use the exact β of eq. (20).",
    ),
    "synthesize.listing_by": (
        "results",
        "approximate.m computes by with the formula of ay (L_g φ4); the control law needs L_f φ4, as "
        "schedule.m has it. As printed, the closed loop at the upright point is unstable.",
    ),
    "synthesize.nonlinear_text_vs_listing": (
        "results",
        "Section 5 says all nonlinearities are kept in L_f φ4 and L_g φ4; approximate.m approximates them. "
        "The 'nonlinear' controller follows the text, 'nonlinear-listing' the listing.",
    ),
    "controllability.fig6_method": (
        "figure",
        "Fig. 6 is computed (linearize.m) on the balanced manifold θ1 = −θ2/2 for both sets and without the "
        "trim term u0 ∂g/∂x; along each set's own equilibria the curve is different.",
    ),
    "controllability.det_zeros_theta2": (
        "figure",
        "Fig. 6 (right): on this set's own equilibrium manifold the controllability determinant does not "
        "vanish at θ2 = ±π; the zeros come from linearize.m's balanced manifold.",
    ),
    "controllability.listing_parameters": (
        "figure",
        "acrobot.m's real[] has g = 0.98 where Table 1 has 9.8, which makes Fig. 6 (right), if computed with "
        "the listing, 100 times too small.",
    ),
    "simulate.fig9_parameter_set": (
        "figure",
        "Fig. 9's label x2 = θ1 + θ2/2 holds for the balanced set only; compare.m's header says the UC Berkeley "
        "values, Section 5 the balanced ones.",
    ),
    "roa.not_noticeably_different": (
        "text",
        "Section 5.1 calls the regions of attraction of the linear and nonlinear controllers 'not noticeably "
        "different'; the nonlinear one is measurably smaller.",
    ),
    "roa.small_decrease": (
        "text",
        "Section 5.4 calls the nonlinear controller's loss of region of attraction 'a small decrease'; it is "
        "larger than that reading allows.",
    ),
    "roa.two_descriptions": (
        "text",
        "Sections 5.1 ('not noticeably different') and 5.4 ('a small decrease') describe Fig. 10 in two ways "
        "that fit together only for a decrease of at most 10 %.",
    ),
    "controllability.transfer_function": (
        "text",
        "The printed transfer function θ1/τ has the wrong sign: it is −3 (s² − 20/3) / (4 (s⁴ − 60 s² + "
        "400)); poles and zeros agree.",
    ),
    "controllability.gravity_needed": (
        "text",
        "Section 3.1: with g = 0 it is A²b (and A³b), not Ab, that vanishes; the conclusion, gravity is "
        "needed for controllability, stands.",
    ),
    "controllability.E_two_components": (
        "text",
        "Section 4.2: 'always two components' of the controllable equilibria holds for d ≠ e only; for the "
        "balanced set (d = e) there are four.",
    ),
    "equilibrium.symmetry": (
        "text",
        "Fig. 3: the maps (π ± θ1, π ± θ2) do not take equilibria to equilibria; the symmetries are "
        "(−θ1, −θ2), (θ1 + π, θ2) and (π − θ1, −θ2).",
    ),
    "exact-check.second_bracket_determinant": (
        "text",
        "Section 3.2: the determinant that is nonzero is the one with [ad_f g, ad_f² g], not [g, ad_f² g]; the "
        "conclusion (not input/state linearizable) stands.",
    ),
    "output.eq14_b0_typo": (
        "text",
        "Eq. (14): b0 should be b(x1), as output.m computes it; read literally the output would not have "
        "relative degree 4.",
    ),
}

# Claim ids of the simulate stage carry the scenario (simulate.<scenario>.<claim>); BRIEF is keyed without it.
_SCENARIO_CLAIM = re.compile(r"^simulate\.[^.]+\.(improvement_unclear)$")
BRIEF["simulate.improvement_unclear"] = (
    "text",
    "Section 5.3 (Fig. 12) finds it unclear that the nonlinear controller improves tracking at ω = 0.5; here "
    "it clearly does, by a large factor over the linear one.",
)


# The derivation of an erratum in formulas, typeset in its card (the HTML and PDF; the table's files keep the words).
# Only errata whose formulas hold for every parameter set are here (symbols, not one set's numbers).
DERIVATION_TEX: dict[str, tuple[str, ...]] = {
    "equilibrium.model_eq3_G": (
        r"G(\theta) = \dfrac{\partial V}{\partial \theta},\quad V = d\,\cos\theta_1 + e\,\cos(\theta_1 + \theta_2)",
        r"G_2 = \dfrac{\partial V}{\partial \theta_2} = -e\,\sin(\theta_1 + \theta_2)"
        r"\quad (\mathrm{printed:}\ +e\,\sin(\theta_1 + \theta_2))",
    ),
    "equilibrium.equations": (
        r"G(\theta) = (0,\ u_0):\quad d\,\sin\theta_1 = -e\,\sin(\theta_1 + \theta_2),\quad"
        r" u_0 = -e\,\sin(\theta_1 + \theta_2)",
        r"\mathrm{printed:}\ d\,\sin\theta_2 = -e\,\sin(\theta_1 + \theta_2),\quad u_0 = e\,\sin(\theta_1 + \theta_2)",
    ),
    "equilibrium.x2_section42": (
        r"x_2 = \theta_1 + \beta(\theta_2),\quad \beta(\theta_2) = "
        r"\arcsin \dfrac{e\,\sin\theta_2}{\sqrt{d^2 + e^2 + 2de\,\cos\theta_2}}",
        r"\mathrm{printed:}\ x_2 = \theta_1 + \dfrac{e\,\sin\theta_2}{\sqrt{d^2 + e^2 + 2de\,\cos\theta_2}}"
        r" = \theta_1 + \sin\beta(\theta_2)",
    ),
    "synthesize.listing_by": (
        r"u = \dfrac{v - b_y}{a_y},\quad a_y = L_g \varphi_4,\quad b_y = L_f \varphi_4",
        r"\mathrm{printed:}\ b_y = L_g \varphi_4 = a_y,\ \mathrm{so}\ u = \dfrac{v}{a_y} - 1",
    ),
    "controllability.gravity_needed": (r"g = 0:\quad A^2 b = A^3 b = 0,\quad A b \neq 0",),
    "equilibrium.symmetry": (
        r"G_1 = -d\,\sin\theta_1 - e\,\sin(\theta_1 + \theta_2) = 0\ \mathrm{is\ kept\ by}",
        r"(\theta_1, \theta_2) \mapsto (-\theta_1, -\theta_2),\ (\theta_1 + \pi, \theta_2),\ (\pi - \theta_1, -\theta_2)",
    ),
    "controllability.fig6_method": (
        r"A = \dfrac{\partial (f + g\,u)}{\partial x}(x_0,\,u_0) = \dfrac{\partial f}{\partial x} + u_0\,"
        r"\dfrac{\partial g}{\partial x}\quad \mathrm{on}\quad \theta_1 = -\beta(\theta_2)",
        r"\mathrm{the\ listing:}\ \dfrac{\partial f}{\partial x}\ \mathrm{only,\ on}\ \theta_1 = -\theta_2/2"
        r"\ \mathrm{for\ every\ set}",
    ),
    "controllability.det_zeros_theta2": (
        r"\det\,[b,\ Ab,\ A^2 b,\ A^3 b] \neq 0\ \mathrm{on}\ \theta_1 = -\beta(\theta_2),\ "
        r"\theta_2 \in [-\pi,\ \pi]\quad (d \neq e)",
        r"\mathrm{the\ zeros\ at}\ \theta_2 = \pm\pi\ \mathrm{belong\ to}\ \theta_1 = -\theta_2/2,"
        r"\ \mathrm{not\ an\ equilibrium\ for}\ d \neq e",
    ),
    "controllability.transfer_function": (
        r"\lim_{s \to \infty}\, s^2\,\dfrac{\theta_1(s)}{\tau(s)} = b_3 = (M(0)^{-1})_{12} = "
        r"-\dfrac{b + c}{\det M(0)} < 0",
    ),
    "controllability.E_two_components": (
        r"d = e:\quad G(\theta_1,\ \pi) = -d\,\sin\theta_1 - e\,\sin(\theta_1 + \pi) = 0\ \mathrm{for\ every}\ "
        r"\theta_1",
    ),
    "exact-check.second_bracket_determinant": (
        r"\det\,[g,\ \mathrm{ad}_f\,g,\ \mathrm{ad}_f^2\,g,\ [g,\ \mathrm{ad}_f^2\,g]] = 0,\quad"
        r" \det\,[g,\ \mathrm{ad}_f\,g,\ \mathrm{ad}_f^2\,g,\ [\mathrm{ad}_f\,g,\ \mathrm{ad}_f^2\,g]] \neq 0",
    ),
    "output.eq14_b0_typo": (
        r"c(x_1)\,[b(x_1),\ A(x_1)\,b(x_1),\ \ldots,\ A(x_1)^{n-2}\,b(x_1)] = 0"
        r"\quad (\mathrm{printed:}\ A(x_1)\,b_0)",
    ),
}


def brief_of(claim_id: str, note: str, affects: str) -> tuple[str, str]:
    """(consequence, one-line summary) of an erratum: the report's own words, else a guess from the claim.

    Parameters
    ----------
    claim_id : str
        The claim's id (a simulate claim's scenario part is ignored).
    note : str
        The claim's note; its first sentence is the guessed summary.
    affects : str
        What of the memo the claim affects; a figure gives ``figure``, anything else ``results``, nothing
        ``text``.

    Returns
    -------
    consequence : str
        One of :data:`CONSEQUENCES`.
    summary : str
        One sentence, ending in a full stop.
    """
    key = _SCENARIO_CLAIM.sub(r"simulate.\1", claim_id)
    if key in BRIEF:
        return BRIEF[key]
    a = (affects or "").lower()
    consequence = "text" if not a else ("figure" if re.search(r"\bfig", a) else "results")
    first = reader_text(first_sentence(note or "")) or "The memo and the computation disagree"
    return consequence, first + "."


_ABBREVIATIONS = ("eq", "eqs", "Eq", "Eqs", "Fig", "Figs", "Sec", "e.g", "i.e", "cf", "vs", "approx")


def first_sentence(text: str) -> str:
    """The text up to its first full stop that ends a sentence (not the one of 'eq. (20)' or 'e.g.').

    Parameters
    ----------
    text : str
        The text.

    Returns
    -------
    str
        The first sentence without its full stop; the whole text (stripped, without a final full stop) when no
        sentence ends before its end.
    """
    text = text.strip()
    for m in re.finditer(r"\.(\s|$)", text):
        before = text[: m.start()]
        word = re.split(r"[\s(]", before)[-1] if before else ""
        if word not in _ABBREVIATIONS:
            return before
    return text.rstrip(".")


# ------------------------------------------------------------------------------------ values for people

_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")
_WORDS = (
    (re.compile(r"/dtheta\b"), "/dθ"),
    (re.compile(r"\bdtheta/dt\b"), "dθ/dt"),
    (re.compile(r"\btheta(\d)dot\b"), r"θ\1'"),
    (re.compile(r"\bthetadot\b"), "θ'"),
    (re.compile(r"\btheta(\d)\b"), r"θ\1"),
    (re.compile(r"\bth(\d)\b"), r"θ\1"),
    (re.compile(r"\btheta\b"), "θ"),
    (re.compile(r"\bbeta\b"), "β"),
    (re.compile(r"\balpha(\d)\b"), r"α\1"),
    (re.compile(r"\bphi(\d?)\b"), r"φ\1"),
    (re.compile(r"\bomega\b"), "ω"),
    (re.compile(r"\btau\b"), "τ"),
    (re.compile(r"\bxi(\d)\b"), r"ξ\1"),
    (re.compile(r"(?<![\w.])pi\b"), "π"),
    (re.compile(r"\+-"), "±"),
    (re.compile(r"-\+"), "∓"),
    (re.compile(r"!="), "≠"),
    (re.compile(r"<="), "≤"),
    (re.compile(r">="), "≥"),
    (re.compile(r"\bsqrt\("), "√("),
    (re.compile(r": \[\]"), ": none"),
)
# sympy's and the memo's ASCII powers: x**2, x^2, x**(-1), x^(n-2) (a parenthesised exponent of digits only)
_POWER = re.compile(r"(?:\*\*|\^)(?:(\d+)|\((-?\d+)\))")
_TIMES = re.compile(r"(?<=[\w)\]])\*(?=[\w(\[])")  # a*b, 2*x, (..)*(..): not the emphasis of *all*
_TEST_PATHS = re.compile(r"\s*\((?:see |in )?tests/[\w/.-]*\)|\btests/[\w/.-]+")


def reader_text(text: str) -> str:
    """ASCII mathematics of the stages' sentences and sympy's strings, written for people: Greek letters,
    ±, ≤, superscript powers, products as spaces; references to the tool's test files dropped.

    Parameters
    ----------
    text : str
        The text (anything else is converted with ``str``).

    Returns
    -------
    str
        The rewritten text.
    """
    out = _TEST_PATHS.sub("", str(text))
    out = _POWER.sub(lambda m: (m.group(1) or m.group(2)).translate(_SUPERSCRIPT), out)
    out = _TIMES.sub(" ", out)
    for pattern, repl in _WORDS:
        out = pattern.sub(repl, out)
    return out


# Names of values in the stages' claims, as a reader would say them.
_KEY_WORDS = {
    "det_zeros_theta2": "zeros of det C in θ2",
    "listing_det_zeros_theta2": "zeros of linearize.m's det C in θ2",
    "det_at_theta2_pm_pi": "det C at θ2 = ±π",
    "det_at_theta2_pi_over_2": "det C at θ2 = π/2",
    "derived_minus_printed": "derived minus printed",
    "residual_max": "largest residual",
    "relative_to_linear": "relative to linear",
    "g_listing": "g in the listing",
    "A2b_is_zero": "A²b = 0",
    "A3b_is_zero": "A³b = 0",
    "Ab_is_zero": "Ab = 0",
    "det": "det C",
}


def _key(k: Any) -> str:
    k = str(k)
    return _KEY_WORDS.get(k) or reader_text(k.replace("_", " "))


def reader_number(x: float) -> str:
    """A value that is exactly a short decimal (150.0625, 0.4397) in full; others to 6 significant digits.

    Parameters
    ----------
    x : float
        The value.

    Returns
    -------
    str
        The number (an integral value without ``.0``), or ``not finite`` for NaN and infinities.
    """
    if not math.isfinite(x):
        return "not finite"
    short = repr(x)
    digits = re.sub(r"[^0-9]", "", short.split("e")[0]).strip("0")
    if "e" not in short and len(digits) <= 10:
        return short[:-2] if short.endswith(".0") else short
    return format_float(x)


def reader_value(obj: Any, *, percent: bool = False) -> str:
    """A claim's value as people write it: numbers (exact ones exactly), 'none' for an empty list, yes/no,
    'name value' pairs for a mapping (its keys put into words), sympy expressions in ordinary notation.

    Parameters
    ----------
    obj : Any
        A JSON value of a claim; None and an empty list read ``none``.
    percent : bool, default False
        If True, floats are fractions printed as signed percentages (also applied to a mapping's
        ``relative_to_linear`` entry).

    Returns
    -------
    str
        The value in words and symbols.
    """
    if obj is None:
        return "none"
    if isinstance(obj, bool):
        return "yes" if obj else "no"
    if isinstance(obj, int):
        return str(obj)
    if isinstance(obj, float):
        if percent:
            return f"{100 * obj:+.1f} %".replace("-", "−")
        return reader_number(obj)
    if isinstance(obj, str):
        return reader_text(obj)
    if isinstance(obj, dict) and set(obj) == {"re", "im"}:
        im = obj["im"] or 0.0
        return reader_value(obj["re"]) + (f" {'−' if im < 0 else '+'} {reader_value(abs(im))}j" if im else "")
    if isinstance(obj, (list, tuple)):
        if not obj:
            return "none"
        return "[" + ", ".join(reader_value(v, percent=percent) for v in obj) + "]"
    if isinstance(obj, dict):
        parts = []
        for k, v in obj.items():
            pct = percent or k == "relative_to_linear"
            if isinstance(v, dict) and v and not (set(v) == {"re", "im"}):
                parts.append(f"{_key(k)}: ({reader_value(v, percent=pct)})")
            else:
                parts.append(f"{_key(k)} {reader_value(v, percent=pct)}")
        return "; ".join(parts)
    return reader_text(str(obj))


# Names of the values in the reproduced and checks cards (the stages' mapping keys), as a reader says them. The
# errata keep :data:`_KEY_WORDS` only (their committed table does not move when a card's wording changes).
CARD_WORDS = {
    **_KEY_WORDS,
    "A_with_printed_eq3": "A with the printed eq. (3)",
    "max_abs_diff_numeric": "largest difference (numeric)",
    "zero_dynamics_eigenvalues": "eigenvalues of the zero dynamics",
    "relative_degree": "relative degree",
    "transfer_function_zeros": "zeros of the transfer function",
    "theta2_pi_line_residual": "residual on the line θ2 = π",
    "lower_bound": "lower bound",
    "det_range": "range of det C",
    "det_M": "det M",
    "d_equals_e": "d = e",
    "ctrb_det_symbolic": "det C (symbolic)",
    "ctrb_det_exact": "det C (exact)",
    "ctrb_det": "det C",
    "cm_distance_min": "closest distance of the centre of mass to the bar",
    "closed_loop_poles": "closed-loop poles",
    "closed_form": "closed form",
    "theta1_range_closed_form": "θ1 range (closed form)",
    "theta1_range": "θ1 range (sampled)",
    "rel_errors": "relative errors",
    "rank_condition_holds": "rank condition holds",
    "fit_max_abs_error": "largest error of the fit",
    "exact_slope": "exact slope",
}
# A Python list of strings written into a stage's sentence: [['inverted', 'theta2 = pi line']]
_QUOTED_IN_LIST = re.compile(r"(?<=[\[,] )'([^'\[\]]*)'|(?<=\[)'([^'\[\]]*)'")


# Powers that reader_text leaves as written: a letter, -1 or a short difference as the exponent (A^T, (-A)^j,
# M(0)^{-1}, ad^(j-1) g), as superscripts.
_LETTER_SUPERSCRIPT = str.maketrans("0123456789-+()ijknT", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻⁺⁽⁾ⁱʲᵏⁿᵀ")
_POWER_MORE = re.compile(r"\^(?:\{(-?[0-9ijknT])\}|(-1|[ijknT])\b|(\([ijkn][-+][0-9]\)))")
_UNDERSCORE = re.compile(r"(?<=[A-Za-z0-9]{2})_(?=[A-Za-z0-9]{2})")  # max_abs_diff, not u_c


def card_text(text: Any) -> str:
    """A sentence of a reproduced or checks card: :func:`reader_text`, powers with a letter or -1 as the exponent
    as superscripts, and Python's quotes of strings inside a list (``[['inverted', 'theta2 = pi line']]``)
    dropped.

    Parameters
    ----------
    text : Any
        The text (anything else is converted with ``str``).

    Returns
    -------
    str
        The rewritten text.
    """
    out = str(text)
    while True:
        new = _QUOTED_IN_LIST.sub(lambda m: m.group(1) if m.group(1) is not None else m.group(2), out)
        if new == out:
            break
        out = new
    out = _POWER_MORE.sub(lambda m: next(g for g in m.groups() if g).translate(_LETTER_SUPERSCRIPT), out)
    return reader_text(out)


def card_value(obj: Any, *, tiny: bool = True) -> str:
    """A claim's value in a reproduced or checks card: numbers by the formatting rules (round-off below 1e-7 as
    ``<1e-7``), a mapping as ``name: value; ...`` with its keys in words (:data:`CARD_WORDS`), yes/no, ``none``
    for an empty list, sympy and Python syntax in ordinary notation.

    Parameters
    ----------
    obj : Any
        A JSON value of a claim (its ``memo``, ``computed`` or ``tolerance``).
    tiny : bool, default True
        If True, residual-sized numbers (0 < abs(x) < 1e-7, also inside a sentence) read ``<1e-7``
        (:func:`acrobotctl.report.formatting.untiny`); a tolerance keeps its digits (False).

    Returns
    -------
    str
        The value in words and symbols.
    """
    from acrobotctl.report.formatting import format_value, untiny

    if tiny:
        obj = untiny(obj)
    if obj is None:
        return "none"
    if isinstance(obj, bool):
        return "yes" if obj else "no"
    if isinstance(obj, (int, float)) or (isinstance(obj, dict) and set(obj) == {"re", "im"}):
        return format_value(obj)
    if isinstance(obj, str):
        return card_text(obj)
    if isinstance(obj, (list, tuple)):
        return "none" if not obj else "[" + ", ".join(card_value(v, tiny=tiny) for v in obj) + "]"
    if isinstance(obj, dict):
        parts = []
        for k, v in obj.items():
            name = CARD_WORDS.get(str(k)) or card_text(_UNDERSCORE.sub(" ", str(k)))
            value = card_value(v, tiny=tiny)
            parts.append(
                f"{name}: ({value})" if isinstance(v, dict) and v and set(v) != {"re", "im"} else f"{name}: {value}"
            )
        return "; ".join(parts)
    return card_text(str(obj))


# ------------------------------------------------------------------------------------ merging the sets


@dataclass
class Erratum:
    """One erratum of the memo, with every parameter set it was found for."""

    id: str
    where: str
    memo: str
    note: str
    affects: str
    consequence: str
    brief: str
    found: list[tuple[str, str]] = field(default_factory=list)  # (set name, what we find there)
    numbers_of: str = ""  # the set whose derivation is shown, when the sets' derivations differ in their numbers

    @property
    def sets(self) -> list[str]:
        return [s for s, _ in self.found]

    @property
    def we_find(self) -> str:
        """One value when the sets agree on it, else 'set: value' for each set."""
        values = list(dict.fromkeys(v for _, v in self.found))
        if len(values) == 1:
            return values[0] + (" (every set)" if len(self.found) > 1 else "")
        return " | ".join(f"{s}: {v}" for s, v in self.found)


def errata(claims: list[tuple[str, Any]]) -> list[Erratum]:
    """The memo claims that disagree (``claims``: ('<set>/<artifact>', Claim) in report order), one entry
    per claim id with the sets in the given order, ranked by consequence (stable: report order within).

    Parameters
    ----------
    claims : list of (str, Claim)
        ``('<set>/<artifact>', Claim)`` in report order; only memo claims that disagree are kept.

    Returns
    -------
    list of Erratum
        One per claim id, ordered by consequence, then by the order of :data:`BRIEF`, then report order.
    """
    from acrobotctl.report.formatting import untiny as _untiny

    by_id: dict[str, Erratum] = {}
    for art_key, c in claims:
        if c.agrees is not False or c.kind != "memo":
            continue
        set_name = art_key.split("/", 1)[0]
        found = reader_value(_untiny(c.computed))
        e = by_id.get(c.id)
        if e is None:
            consequence, brief = brief_of(c.id, c.note, c.affects)
            e = by_id[c.id] = Erratum(
                id=c.id,
                where=reader_text(c.where),
                memo=reader_value(_untiny(c.memo)),
                note=reader_text(c.note),
                affects=reader_text(c.affects),
                consequence=consequence,
                brief=brief,
            )
        if set_name not in e.sets:
            e.found.append((set_name, found))
            if reader_text(c.note) != e.note:
                e.numbers_of = e.numbers_of or e.sets[0]
    for e in by_id.values():
        if e.numbers_of:
            e.note += f" (The numbers in this derivation are for {e.numbers_of}.)"
    # Within a consequence, the order of BRIEF (the most fundamental first), then report order.
    order = {k: i for i, k in enumerate(BRIEF)}

    def key(e: Erratum) -> tuple[int, int]:
        return RANK.get(e.consequence, len(RANK)), order.get(_SCENARIO_CLAIM.sub(r"simulate.\1", e.id), len(order))

    return sorted(by_id.values(), key=key)
