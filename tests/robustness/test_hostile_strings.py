"""Hostile strings in names and descriptions are neutralized in every output format of the report.

* Markdown passes raw HTML through: '<' opening a tag becomes '&lt;' ('x < 3' stays).
* CSV: a text cell starting with =, +, -, @ (a spreadsheet formula) gets a leading apostrophe; numbers
  (-0.5, complex -2+1j, lists) are never touched. (The golden tables are checked byte for byte by .ci/run.)
* Bidi and control characters (U+202E reverses the text after it) are shown as [U+XXXX] in CSV, Markdown,
  HTML, PDF (rendered from the HTML) and the figures' titles.
* A 50 KB unbroken string stays on the PDF page (and is cut in the HTML at MAX_TEXT characters).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import sys
from pathlib import Path

import pytest

from acrobotctl.config import load_params
from acrobotctl.report import build as B
from acrobotctl.report import render
from acrobotctl.report import tables as T

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "unit"))
from report_support import parse_html  # noqa: E402

IMG = "<img src=x onerror=alert(1)>"
RLO = "\u202e"


def hostile_table() -> T.Table:
    return T.Table(
        "hostile",
        f"Title {IMG}",
        [T.Column(f"name {IMG}"), T.Column("=SUM(A1)"), T.Column("value", "rad")],
        [
            [IMG, '=HYPERLINK("http://x","y")', -0.5],
            [f"abc{RLO}def", "+1+1", {"re": -2.0, "im": 1.0}],
            ["@cmd", "-x", [-3.5, -3.5]],
            ["x < 3 and y > 2", "-0.5", -1e-05],
            ["tab\tstart", "\tcmd", float("-inf")],
        ],
        caption=f"caption {IMG}",
        notes=[f"note {IMG} {RLO}"],
    )


def test_markdown_escapes_raw_html_and_bidi():
    md = T.to_markdown(hostile_table())
    assert "<img" not in md and md.count("&lt;img") == 5  # title, header, cell, caption, note: all escaped
    assert "x < 3 and y > 2" in md  # a comparison is not a tag
    assert RLO not in md and "abc[U+202E]def" in md


def test_csv_prefixes_formulas_in_text_cells_only():
    rows = list(csv.reader(io.StringIO(T.to_csv(hostile_table()))))
    assert rows[0] == [f"name {IMG}", "'=SUM(A1)", "value [rad]"]
    assert rows[1] == [IMG, '\'=HYPERLINK("http://x","y")', "-0.5"]
    assert rows[2] == ["abc[U+202E]def", "'+1+1", "-2+1j"]
    assert rows[3] == ["'@cmd", "'-x", "[-3.5, -3.5]"]
    assert rows[4] == ["x < 3 and y > 2", "-0.5", "-1e-05"]  # a number written as text stays a number
    assert rows[5] == ["tab\tstart", "'\tcmd", "-inf"]


def test_neutralize_shows_every_layout_character():
    from acrobotctl.report.formatting import neutralize

    for ch in (
        "\u202e",
        "\u202a",
        "\u2066",
        "\u2069",
        "\u200e",
        "\u200f",
        "\u061c",
        "\u200b",
        "\ufeff",
        "\x00",
        "\x1b",
        "\r",
        "\x85",
        "\u2028",
    ):
        assert neutralize(f"a{ch}b") == f"a[U+{ord(ch):04X}]b"
    assert neutralize("θ1 ≤ π/2, ² – x\ty\n") == "θ1 ≤ π/2, ² – x\ty\n"  # ordinary text untouched


def minimal_report(description: str, cell: str = "ok"):
    p = dataclasses.replace(load_params("balanced"), description=description)
    t = T.Table("hostile", "Hostile", [T.Column("name")], [[cell]])
    sec = B.Section(
        "s",
        f"Section {RLO}",
        "ref",
        items=[B.TableItem(t, t.id, t.title)],
        facts=[(f"fact {IMG}", f"{RLO}<script>alert(1)</script>")],
    )
    return B.ReportResult(Path("/tmp/unused"), p, [], [sec], ("html",), [], ["hostile"])


def test_html_escapes_and_shows_bidi_and_cuts_long_strings():
    MAX_TEXT = 10_000  # acrobotctl.report.formatting.MAX_TEXT
    html = render.render_html(minimal_report(f"{IMG} {RLO}reversed " + "A" * 50_000, cell=f"{IMG}{RLO}"))
    parsed = parse_html(html)
    assert parsed.handlers == [] and parsed.scripts == 0  # no <img onerror>, no <script>
    assert not [x for x in parsed.links if x == "x"] and "<img src=x" not in html
    assert RLO not in html and "[U+202E]reversed" in html
    assert "more characters not shown" in html and html.count("A") < MAX_TEXT + 200
    assert "A" * 61 not in html  # long runs get a place to wrap


def _widest_box(html: str) -> tuple[float, float]:
    weasyprint = pytest.importorskip("weasyprint")
    try:
        doc = weasyprint.HTML(string=html).render()
    except OSError as exc:  # Pango missing (see docs/report.md)
        pytest.skip(f"WeasyPrint cannot load its libraries: {exc}")
    widest, page_width = 0.0, doc.pages[0].width
    for page in doc.pages:
        for box in page._page_box.descendants():
            if getattr(box, "width", None) is not None and hasattr(box, "position_x"):
                widest = max(widest, box.position_x + box.margin_width())
    return widest, page_width


def test_a_50kb_unbroken_string_stays_on_the_pdf_page():
    widest, page_width = _widest_box(render.render_html(minimal_report("A" * 50_000, cell="B" * 3000)))
    assert widest <= page_width + 1e-6, f"a box reaches x = {widest:.0f} pt on a {page_width:.0f} pt page"


def test_figure_titles_show_bidi_characters():
    from acrobotctl.report import figures as F

    assert F.plain(f"a{RLO}b$x$") == "a[U+202E]b\\$x\\$"
    assert len(F.plain("A" * 50_000)) < 300
