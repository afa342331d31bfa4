"""What a reader meets in the built report (ucb, HTML and PDF): no sympy or Python syntax, no file names of
the test suite, each erratum once, typeset formulas in place of polynomial coefficient tables."""

from __future__ import annotations

import csv
import re
from html.parser import HTMLParser

import pytest
from report_support import ucb_report

# sympy's and Python's spelling of mathematics: x**2, 2*x, Derivative(beta(x1), x1), {'K1': ...}
SYNTAX = re.compile(r"\*\*|Derivative\(|[A-Za-z0-9)\]]\*[A-Za-z0-9(\[]|\{'|: \[\]")
PATHS = re.compile(r"tests/|\.json\b|simulate-[\w-]+\.json")


class VisibleText(HTMLParser):
    """The text a browser shows: without the stylesheet and the inline SVG of the typeset formulas."""

    def __init__(self):
        super().__init__()
        self.skip = 0
        self.parts: list[str] = []
        self.svgs = 0

    def handle_starttag(self, tag, attrs):
        if tag in ("style", "svg"):
            self.skip += 1
            self.svgs += tag == "svg"

    def handle_endtag(self, tag):
        if tag in ("style", "svg"):
            self.skip -= 1

    def handle_data(self, data):
        if not self.skip:
            self.parts.append(data)


@pytest.fixture(scope="module")
def built(pytestconfig, tmp_path_factory):
    return ucb_report(pytestconfig, tmp_path_factory)


@pytest.fixture(scope="module")
def html_text(built):
    _, out = built
    v = VisibleText()
    v.feed((out / "report.html").read_text(encoding="utf-8"))
    return " ".join(v.parts), v.svgs


def test_no_sympy_or_python_syntax_in_the_html(html_text):
    text, _ = html_text
    hits = sorted({text[max(0, m.start() - 30) : m.end() + 30] for m in SYNTAX.finditer(text)})
    assert not hits, hits[:10]


def test_no_sympy_syntax_in_the_pdf(built):
    from pypdf import PdfReader

    _, out = built
    text = " ".join(page.extract_text() for page in PdfReader(str(out / "report.pdf")).pages)
    hits = sorted({text[max(0, m.start() - 30) : m.end() + 30] for m in re.finditer(r"\*\*|Derivative\(", text)})
    assert not hits, hits[:10]


def test_no_file_names_of_the_test_suite_in_the_document(html_text):
    text, _ = html_text
    assert not PATHS.search(text), PATHS.search(text)


def test_each_erratum_once_and_in_the_opening_summary(built):
    _, out = built
    with open(out / "tables" / "errata.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    ids = [r["claim"] for r in rows]
    assert ids and len(ids) == len(set(ids))
    # The memo's eq. (3) sign error holds for both sets of Table 1: one entry naming both.
    eq3 = next(r for r in rows if r["claim"] == "equilibrium.model_eq3_G")
    assert set(eq3["sets"].split(", ")) == {"ucb", "balanced"}
    html = (out / "report.html").read_text(encoding="utf-8")
    summary = html[html.index('id="errata-summary"') : html.index('<nav class="toc">')]
    for claim in ids:
        assert summary.count(f">{claim}</a>") == 1, claim
    # ranked: every 'changes results downstream' entry before every 'changes a figure' one, and so on
    from acrobotctl.report.errata import CONSEQUENCES

    ranks = [list(CONSEQUENCES.values()).index(r["consequence"]) for r in rows]
    assert ranks == sorted(ranks) and ranks[0] == 0


def test_we_find_is_values_not_keys(built):
    _, out = built
    with open(out / "tables" / "errata.csv", encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            found = r["we find"]
            assert not re.search(r"\b[a-z0-9]+_[a-z0-9_]+:", found), (r["claim"], found)  # det_zeros_theta2: []
            assert ": []" not in found and "null" not in found, (r["claim"], found)


def test_polynomials_are_typeset_not_tabulated(built, html_text):
    _, out = built
    text, svgs = html_text
    html = (out / "report.html").read_text(encoding="utf-8")
    tf = html[html.index('id="transfer_function"') :]
    tf = tf[: tf.index("</div>")]
    assert "<svg" in tf and "<th>imaginary part" not in tf  # the formula, not the index/real/imag rows
    ctrl = html[html.index('id="controllers"') :]
    ctrl = ctrl[: ctrl.index("</div>")]
    assert "<svg" in ctrl and "<th>imaginary part" not in ctrl
    assert svgs >= 8  # dynamics, eqs. (1)-(3), θ1/τ with zeros and poles, the tracking law and gains, h(x), β fit
    # the files keep every value (the golden tables)
    assert "imaginary part" in (out / "tables" / "transfer_function.csv").read_text(encoding="utf-8")


# A mapping key of an artifact printed as is ('max_abs_diff_numeric: 0'), sympy's or Python's syntax, a JSON null
# or an empty Python list: none of these may reach a reproduced or checks card.
KEY_DUMP = re.compile(r"\b[a-z0-9]+_[a-z0-9_]+:")
CARD_SYNTAX = re.compile(r"\*\*|Derivative\(|\{'|\['|: \[\]|(?:^|[:=,\[] )null\b|\bnull(?=\s*[;,\]]|$)")
CARD_COLUMNS = {
    "reproduced": ("where in the memo", "memo says", "we find", "tolerance", "note"),
    "checks": ("where", "expected", "we find", "tolerance", "note"),
}


@pytest.mark.parametrize("table", sorted(CARD_COLUMNS))
def test_card_tables_show_values_not_keys_or_syntax(built, table):
    _, out = built
    with open(out / "tables" / f"{table}.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert rows
    bad = [
        (r[next(iter(r))], col, r[col][:120])
        for r in rows
        for col in CARD_COLUMNS[table]
        if KEY_DUMP.search(r[col]) or CARD_SYNTAX.search(r[col]) or re.search(r"[A-Za-z0-9)\]]\*[A-Za-z0-9(\[]", r[col])
    ]
    assert not bad, bad[:5]


@pytest.mark.parametrize("anchor", ["reproduced", "checks"])
def test_card_sections_of_the_html_show_values_not_keys(built, anchor):
    _, out = built
    html = (out / "report.html").read_text(encoding="utf-8")
    part = html[html.index(f'id="{anchor}"') :]
    part = part[: part.index("</section>")]
    v = VisibleText()
    v.feed(part)
    text = " ".join(v.parts)
    assert "card" in part and text.strip()
    hits = [
        text[max(0, m.start() - 30) : m.end() + 30] for p in (KEY_DUMP, CARD_SYNTAX, SYNTAX) for m in p.finditer(text)
    ]
    assert not hits, hits[:5]


def test_card_value_puts_keys_into_words_and_formats_numbers():
    from acrobotctl.report.errata import card_value

    value = {
        "max_abs_diff_numeric": 0.0,
        "symbolic": "g*m2/(l1*m1)",
        "det_zeros_theta2": [],
        "d_equals_e": False,
        "residual": 3e-12,
        "K1": 150.0625,
        "ratio": 2 / 3,
    }
    assert card_value(value) == (
        "largest difference (numeric): 0; symbolic: g m2/(l1 m1); zeros of det C in θ2: none; d = e: no; "
        "residual: <1e-7; K1: 150.0625; ratio: 0.666667"
    )
    # a tolerance keeps its digits; a nested mapping is bracketed; an unknown key loses its underscores only
    assert card_value({"numeric": 1e-9}, tiny=False) == "numeric: 1e-09"
    assert card_value({"per_set": {"a": 1}, "u_c": None}) == "per set: (a: 1); u_c: none"


def test_card_text_drops_python_quotes_and_writes_powers():
    from acrobotctl.report.errata import card_text

    assert card_text("[['inverted', 'theta2 = pi line'], ['hanging']]") == "[[inverted, θ2 = π line], [hanging]]"
    assert card_text("-M(0)^{-1} dG/dtheta and A^T, (-A)^j b, ad^(j-1) g, x**2") == (
        "-M(0)⁻¹ dG/dθ and Aᵀ, (-A)ʲ b, ad⁽ʲ⁻¹⁾ g, x²"
    )
    assert card_text("it's a 'quoted' word") == "it's a 'quoted' word"  # quotes outside a list are prose


def test_errata_derivations_are_typeset_in_their_cards(built):
    from acrobotctl.report.errata import DERIVATION_TEX

    _, out = built
    with open(out / "tables" / "errata.csv", encoding="utf-8") as fh:
        ids = [r["claim"] for r in csv.DictReader(fh)]
    html = (out / "report.html").read_text(encoding="utf-8")
    shown = [c for c in ids if c in DERIVATION_TEX]
    assert "equilibrium.model_eq3_G" in shown  # an erratum of both Table 1 sets
    for i, claim in enumerate(ids, start=1):
        card = html[html.index(f'id="errata-{i}"') :]
        card = card[: card.index("</table>")]
        assert f"<code>{claim}</code>" in card
        formulas = card[card.index("in formulas") :] if "in formulas" in card else ""
        if claim in shown:
            assert formulas.count("<svg") == len(DERIVATION_TEX[claim]), claim
        else:
            assert not formulas, claim
    assert "in formulas" not in (out / "tables" / "errata.md").read_text(encoding="utf-8")


def test_every_errata_formula_is_mathtext():
    from acrobotctl.report import math as M
    from acrobotctl.report.errata import BRIEF, DERIVATION_TEX

    assert set(DERIVATION_TEX) <= set(BRIEF)  # formulas only for errata the report words itself
    for claim, formulas in DERIVATION_TEX.items():
        for tex in formulas:
            assert "**" not in tex and "*" not in tex, claim
            assert M.svg(tex).startswith("<svg"), claim  # mathtext raises ValueError on what it cannot parse


def _block(html: str, anchor: str) -> str:
    part = html[html.index(f'id="{anchor}"') :]
    return part[: part.index('<div class="table-wrap"', 1) if '<div class="table-wrap"' in part[1:] else len(part)]


def test_matrices_closed_loop_and_phi_are_typeset(built):
    _, out = built
    html = (out / "report.html").read_text(encoding="utf-8")
    lin = _block(html, "linearization")
    assert lin.count("<svg") >= 2 and "A[:, theta1]" not in lin and "<thead>" not in lin  # matrices, not rows
    assert "stroke-linejoin: miter" in lin  # the drawn brackets of A and b
    closed = _block(html, "closed_loop")
    assert closed.count("<svg") >= 4 and "<thead>" not in closed and "requested: [" not in closed
    phi = _block(html, "controller_approximations")
    # linear: phi1..phi4 on one line each; every controller of the synthesize stage is named beside its phi
    assert phi.count("<svg") >= 4 + 2
    for name in ("linear", "schedule", "nonlinear"):
        assert f"<th>{name}</th>" in phi, name
    # the CSV keep every value (golden tables)
    with open(out / "tables" / "linearization.csv", encoding="utf-8") as fh:
        assert len(list(csv.reader(fh))) == 5  # header + 4 rows of A | b
    with open(out / "tables" / "closed_loop.csv", encoding="utf-8") as fh:
        assert len(list(csv.reader(fh))) > 4
