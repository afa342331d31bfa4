"""The whitelist expression parser of system files (acrobotctl/model/expressions.py).

* Valid expressions: random expression trees are written out as text and, independently, evaluated with
  the math module; the parsed sympy expression must give the same number.
* Every refusal is a ConfigError naming the problem and its column.
* Hostile strings (hypothesis): nothing but a sympy expression or a clean ConfigError, ever, and fast.
"""

from __future__ import annotations

import math

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acrobotctl.errors import ConfigError
from acrobotctl.model.expressions import MAX_DEPTH, MAX_LENGTH, parse_expression

NAMES = ("q1", "q2", "q1_dot", "m1", "g")
SYMBOLS = {n: sp.Symbol(n, real=True) for n in NAMES}
VALUES = {"q1": 0.3, "q2": -1.1, "q1_dot": 2.5, "m1": 1.7, "g": 9.81}


def evaluate(expr) -> float:
    return float(expr.subs({SYMBOLS[n]: v for n, v in VALUES.items()}).evalf(30))


def test_a_kinetic_energy_is_built_exactly():
    expr = parse_expression("m1/2 * (g*q1_dot)**2 - m1*g*cos(q1) + 0.5", SYMBOLS)
    m1, g, q1, q1d = (SYMBOLS[n] for n in ("m1", "g", "q1", "q1_dot"))
    # 0.5 is read exactly as 1/2, as the model reads parameters
    assert sp.simplify(expr - (m1 * g**2 * q1d**2 / 2 - m1 * g * sp.cos(q1) + sp.Rational(1, 2))) == 0


def test_block_scalars_and_leading_blanks_are_accepted():
    assert parse_expression("  q1 +\n  q2\n", SYMBOLS) == SYMBOLS["q1"] + SYMBOLS["q2"]


def test_a_long_flat_sum_is_not_deep():
    text = " + ".join(f"{k}*q1" for k in range(300))
    assert len(text) < MAX_LENGTH
    assert parse_expression(text, SYMBOLS) == sum(range(300)) * SYMBOLS["q1"]


def _tree(draw_leaf, draw_op):
    return st.recursive(
        draw_leaf,
        lambda children: st.one_of(
            st.tuples(st.sampled_from(["+", "-", "*", "/"]), children, children),
            st.tuples(st.sampled_from(["sin", "cos", "exp", "neg", "sq"]), children),
        ),
        max_leaves=12,
    )


LEAF = st.one_of(st.sampled_from(NAMES), st.integers(1, 9).map(str), st.sampled_from(["0.25", "1.5", "3.0"]))


def render(tree) -> tuple[str, float]:
    """The text of a tree and its value by the math module (the independent evaluation)."""
    if isinstance(tree, str):
        return tree, float(VALUES[tree]) if tree in VALUES else float(tree)
    op = tree[0]
    if len(tree) == 2:
        text, value = render(tree[1])
        if op == "neg":
            return f"-({text})", -value
        if op == "sq":
            return f"({text})**2", value**2
        return f"{op}({text})", getattr(math, op)(value)
    (lt, lv), (rt, rv) = render(tree[1]), render(tree[2])
    value = {"+": lv + rv, "-": lv - rv, "*": lv * rv, "/": lv / rv if rv != 0 else math.inf}[op]
    return f"({lt}) {op} ({rt})", value


@settings(max_examples=150, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(_tree(LEAF, None))
def test_parsed_value_equals_an_independent_evaluation(tree):
    try:
        text, expected = render(tree)
    except (OverflowError, ValueError):  # the reference itself leaves the reals (exp overflow, sin(inf))
        return
    if not math.isfinite(expected) or abs(expected) > 1e12:
        return
    try:
        expr = parse_expression(text, SYMBOLS)
    except ConfigError as exc:  # only an exact division by zero may be refused here
        assert "zero" in str(exc) or "finite" in str(exc)
        return
    assert evaluate(expr) == pytest.approx(expected, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize(
    "text, words",
    [
        ("x + 1", ["unknown symbol 'x'", "column 1"]),
        ("q1 + foo", ["unknown symbol 'foo'", "column 6"]),
        ("sin(q1, q2)", ["'sin' takes exactly 1 argument (2 given)", "column 1"]),
        ("cos()", ["'cos' takes exactly 1 argument (0 given)"]),
        ("q1 % 2", ["unsupported operator '%'"]),
        ("q1 // 2", ["unsupported operator '//'"]),
        ("q1 ^ 2", ["unsupported operator '^'"]),
        ("q1 and q2", ["unsupported operator 'and'"]),
        ("q1.real", ["attribute access"]),
        ("q1[0]", ["subscript"]),
        ("q1 < q2", ["comparison"]),
        ("lambda: 1", ["lambda"]),
        ("__import__('os')", ["unknown function '__import__'"]),
        ("log(q1)", ["unknown function 'log'"]),
        ("sin", ["'sin' used without an argument"]),
        ("'text'", ["unsupported constant str"]),
        ("1j", ["unsupported constant complex"]),
        ("True", ["unsupported constant bool"]),
        ("q1 +", ["syntax error"]),
        ("9**9**9", ["exponent"]),
        ("q1**q2", ["exponent must be a number"]),
        ("(10**9)**10 * 10**10 * (((10**9)**10)**10)**10", ["too large"]),
        ("1/0", ["division by zero"]),
        ("exp(exp(exp(100)))", ["exp of a constant beyond", "column 5"]),
        ("1/(q1-q1)", ["division by zero"]),
        ("sqrt(-1)", ["not real"]),
        ("", ["empty"]),
        ("sin(q1)\u202e", ["printable ASCII", "column 8"]),
        ("\uff53in(q1)", ["printable ASCII"]),  # a full-width 's' that Python would normalize to sin
        ("(" * (MAX_DEPTH + 1) + "q1" + ")" * (MAX_DEPTH + 1), ["nests too deeply"]),
        ("-" * (MAX_DEPTH + 5) + "q1", ["nests too deeply"]),
        ("q1 + " * 1000 + "q1", ["too long"]),
        ("1" * 40, ["number is too long"]),
    ],
)
def test_refusals_name_the_problem(text, words):
    with pytest.raises(ConfigError) as info:
        parse_expression(text, SYMBOLS, where="f.yaml: key 'kinetic'")
    message = str(info.value)
    assert message.startswith("f.yaml: key 'kinetic': ")
    for word in words:
        assert word in message
    assert "\n" not in message


def test_non_strings_are_refused():
    with pytest.raises(ConfigError, match="must be a string"):
        parse_expression(3, SYMBOLS)


ALPHABET = st.sampled_from(
    list("q12_dotmgsincoexpqrt()+-*/., 0123456789e[]{}'\"%@!^&|<>=:;\\#\t\n")
    + ["**", "sin(", "q1", "__", "import", "lambda", "9**9", "\u202e", "\x00", "\uff53", "\U0001f600"]
)


@settings(max_examples=400, deadline=2000, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(st.lists(ALPHABET, max_size=60).map("".join), st.text(max_size=80)))
def test_hostile_strings_give_an_expression_or_a_clean_config_error(text):
    try:
        expr = parse_expression(text, SYMBOLS, where="w")
    except ConfigError as exc:
        assert str(exc).startswith("w: ") and "\n" not in str(exc)
        return
    assert isinstance(expr, sp.Expr)
    assert expr.free_symbols <= set(SYMBOLS.values())
