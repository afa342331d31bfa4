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
