"""The report's typeset mathematics (acrobotctl/report/math.py): matrices drawn from mathtext cells, sympy's
expressions converted to what mathtext accepts, long expressions wrapped to the page, and the same bytes on
every run."""

from __future__ import annotations

import re

import pytest

M = pytest.importorskip("acrobotctl.report.math")

A_UPRIGHT = [[0, 0, 1, 0], [0, 0, 0, 1], [19.6, -22.4, 0, 0], [-19.6, 50.4, 0, 0]]


# A drawn bracket: an open stroked path of three segments, top serif, the vertical, bottom serif.
BRACKET = re.compile(
    r'<path d="M ([0-9.]+) ([0-9.]+) \s*L ([0-9.]+) \2 \s*L \3 ([0-9.]+) \s*L \1 \4 \s*" style="fill: none; stroke'
)


def _brackets(svg: str) -> list[tuple[float, float, float, float]]:
    return [tuple(float(v) for v in m.groups()) for m in BRACKET.finditer(svg)]


def test_a_matrix_is_cells_between_two_drawn_brackets():
    plain = M.display(("A = ",))
    matrix = M.Matrix.of(A_UPRIGHT)
    assert matrix.rows[2] == ("19.6", "-22.4", "0", "0") and len(matrix.rows) == 4
    assert M.Matrix.of([0.0, 1.5]).rows == (("0",), ("1.5",))  # a flat list is a column vector
    drawn = M.display(("A = ", matrix))
    # 16 cells of glyphs (the same digit glyph is defined once, used many times) and the two brackets
    assert drawn.count("<use ") >= 16 + plain.count("<use ")
    assert _brackets(plain) == []
    (lx, top, lv, bottom), (rx, _, rv, _) = _brackets(drawn)
    assert lx > lv and rx < rv  # '[' opens to the right, ']' to the left
    assert rv - lv > 4 * (lx - lv)  # the cells are between them
    assert bottom - top > 3 * M.FONT_SIZE  # four rows high
    width = float(re.search(r'width="([0-9.]+)pt"', drawn).group(1))
    assert width > 4 * float(re.search(r'width="([0-9.]+)pt"', plain).group(1))


def test_a_display_is_byte_stable_and_its_ids_are_its_own():
    parts = ("A = ", M.Matrix.of(A_UPRIGHT), r",\quad b = ", M.Matrix.of([0, 0, -0.952381, 1.80952]))
    first = M.display(parts)
    M._CACHE.clear()
    assert M.display(parts) == first  # drawn again from scratch: the same bytes
    assert "Date" not in first and "<metadata" not in first
    other = M.display(("B = ", M.Matrix.of([[1, 2], [3, 4]])))
    ids = set(re.findall(r'id="([^"]+)"', first))
    assert ids and not ids & set(re.findall(r'id="([^"]+)"', other))


def test_sympy_strings_become_latex_that_mathtext_reads():
    tex = M.sympy_latex("x1 - x2*(8*cos(x1) + 11)/(8*cos(x1)*Derivative(beta(x1), x1) - 6)")
    assert "Derivative" not in tex and "**" not in tex and "*" not in tex
    assert r"\beta'" in tex and r"\dfrac" in tex and "x_{1}" in tex
    assert r"\beta{" not in tex  # beta(x1) is written β, not as a function call
    M.svg(tex)  # mathtext parses it (raises ValueError otherwise)
    assert M.sympy_latex("171*theta1dot/14 + x3**2") == r"\dfrac{171 \dot{\theta}_1}{14} + x_{3}^{2}"


def test_a_long_expression_wraps_into_lines_of_the_page():
    long = " + ".join(f"{k}*sin(x{1 + k % 4} - {k}*x1)" for k in range(1, 31))
    lines = M.wrapped(r"\varphi_3", long, 300.0, 10.0)
    assert len(lines) > 2 and lines[0].startswith(r"\varphi_3 = ")
    assert all(M.width(line, 10.0) <= 300.0 for line in lines)
    assert all(line.startswith(r"\qquad ") for line in lines[1:])
    # nothing lost: every term is on some line
    assert sum(line.count(r"\sin") for line in lines) == 30
    assert M.wrapped(r"\varphi_3", long, 300.0, 10.0, max_lines=2) == []  # too long for 2 lines: described instead
    assert M.wrapped(r"\varphi_1", "x1 + x2", 300.0) == [r"\varphi_1 = x_{1} + x_{2}"]


def test_a_continuation_line_keeps_its_indent():
    def width_pt(svg: str) -> float:
        return float(re.search(r'width="([0-9.]+)pt"', svg).group(1))

    flush = M.display(("x + y",), 10.0)
    indented = M.display(("x + y",), 10.0, indent=2.0)
    assert width_pt(indented) - width_pt(flush) == pytest.approx(20.0, abs=0.05)  # 2 em of 10 pt, not cut away


def test_the_same_formula_twice_in_a_page_gets_ids_of_its_own():
    from acrobotctl.report.render import unique_formula_ids

    formula = M.svg(r"s^4 + 14\,s^3")
    page = f"<p>{formula}</p><p>{formula}</p><p>{M.svg('x')}</p>"
    fixed = unique_formula_ids(page)
    ids = re.findall(r'\bid="([^"]+)"', fixed)
    assert len(ids) == len(set(ids)) and len(ids) == 2 * len(re.findall(r'\bid="', formula)) + len(
        re.findall(r'\bid="', M.svg("x"))
    )
    for ref in re.findall(r'href="#([^"]+)"', fixed) + re.findall(r"url\(#([^)]+)\)", fixed):
        assert ref in ids, ref  # every reference of the copy points into the copy
    assert fixed.startswith(f"<p>{formula}</p>")  # the first copy is left as it was


def test_a_polynomial_known_to_seven_digits_prints_its_short_decimals_in_full():
    # The closed-loop coefficients come from a central-difference Jacobian (about 1e-8 relative): rounded
    # to 7 digits, (s + 3.5)^4 = s^4 + 14 s^3 + 73.5 s^2 + 171.5 s + 150.0625 (expanded by hand) reads
    # exactly, where 6 digits would print 150.062; a coefficient with more digits keeps 7 of them.
    noisy = [1.0, 14.00000000000001, 73.50000000075444, 171.50000000085782, 150.06249999569198]
    assert M.polynomial(noisy, sig=7) == r"s^{4} + 14\,s^{3} + 73.5\,s^{2} + 171.5\,s + 150.0625"
    assert M.polynomial([1.0, 10.942134567, 2.0], sig=7) == r"s^{2} + 10.94213\,s + 2"
    assert M.number(150.06249999569198) == "150.062"  # without sig: the stored value to 6 digits
    assert M.number(-2.5e-9, 7) == r"-2.5\times 10^{-9}"
