"""A whitelist parser for the expressions of a system file (kinetic and potential energy).

User text never reaches ``eval``, ``sympify`` or ``parse_expr``: the text is parsed with
``ast.parse(mode="eval")`` and the tree is walked with a strict whitelist, building the sympy
expression node by node. Allowed:

* numbers (integers and decimals, read exactly: ``0.5`` is 1/2, as ``acrobot.exact`` reads parameters),
* the declared symbols (coordinates, their ``_dot`` velocities, parameters) and the constant ``pi``,
* ``+ - * / **``, unary ``-`` and ``+``, parentheses,
* ``sin cos tan exp sqrt`` of exactly one argument.

Anything else (attribute access, subscripts, other calls, comparisons, ``%``, ``//``, strings, keyword
arguments, lambda ...) is refused with a ConfigError naming the problem and its column. The text is
capped in length (MAX_LENGTH) and nesting depth (MAX_DEPTH); an exponent must be a number of magnitude at
most MAX_EXPONENT and a numeric power at most 1e300, so ``9**9**9`` cannot make sympy compute a number with millions of digits.
"""

from __future__ import annotations

import ast
import re
from typing import Mapping

import sympy as sp

from acrobotctl.errors import ConfigError

MAX_LENGTH = 4000  # characters: a two-link kinetic energy written out is a few hundred
MAX_DEPTH = 40  # nested parentheses, calls, powers and unary signs (a flat sum of many terms is depth 1)
MAX_EXPONENT = 10  # |exponent| of **: mechanics needs squares; larger numeric powers only explode numbers
MAX_DIGITS = 30  # characters of one numeric literal
MAX_MAGNITUDE = 300  # decimal digits of a number computed by ** (about the float range)
MAX_EXP_ARGUMENT = 690.0  # exp(690) ~ 1e300: the float range

FUNCTIONS: dict[str, sp.FunctionClass] = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "exp": sp.exp,
    "sqrt": sp.sqrt,
}
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi}
RESERVED = frozenset(FUNCTIONS) | frozenset(CONSTANTS)

_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_OPERATOR_TEXT = {
    ast.Mod: "%",
    ast.FloorDiv: "//",
    ast.MatMult: "@",
    ast.BitAnd: "&",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.Invert: "~",
    ast.Not: "not",
    ast.And: "and",
    ast.Or: "or",
}
_PRINTABLE = re.compile(r"[ -~\t\n\r]*")  # printable ASCII, tabs and line breaks (a YAML block)


def _fail(where: str, message: str, node: ast.AST | None = None, column: int | None = None, lead: int = 0):
    if node is not None and hasattr(node, "col_offset"):
        column = node.col_offset + 1 + lead  # the text is ASCII, so byte offsets are character offsets
    at = f" at column {column}" if column is not None else ""
    raise ConfigError(f"{where}: {message}{at}")


def parse_expression(text: str, symbols: Mapping[str, sp.Symbol], *, where: str = "<expression>") -> sp.Expr:
    """The sympy expression written in ``text``, built from a whitelisted syntax tree.

    Parameters
    ----------
    text : str
        The expression, e.g. ``"m1/2 * (l1*q1_dot)**2 - m1*g*l1*cos(q1)"``.
    symbols : mapping of str to sympy.Symbol
        The names the text may use (besides the functions and ``pi``).
    where : str
        Prefix of the error message (file and key).

    Returns
    -------
    sympy.Expr
        Real and finite by construction: ``1/0`` and ``sqrt(-1)`` are refused.

    Raises
    ------
    ConfigError
        One message naming the first problem and its column: not a string, empty, too long, not
        printable ASCII, a syntax error, too deeply nested, an unknown symbol, a function with the wrong
        number of arguments, an unsupported operator or construct, an exponent that is not a small
        number, a division by zero or a complex value.
    """
    if not isinstance(text, str):
        _fail(where, f"must be a string holding an expression; got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        _fail(where, f"the expression is too long ({len(text)} characters; at most {MAX_LENGTH})")
    if not text.strip():
        _fail(where, "the expression is empty")
    bad = _PRINTABLE.fullmatch(text)
    if bad is None:
        column = next(i for i, ch in enumerate(text) if not _PRINTABLE.fullmatch(ch)) + 1
        _fail(where, f"character {text[column - 1]!r} is not allowed (printable ASCII only)", column=column)
    _check_paren_depth(text, where)
    # Line breaks of a YAML block scalar are spaces; the leading blanks are cut (Python would see an
    # indent) and added back to every column reported.
    flat = re.sub(r"[\t\n\r]", " ", text)
    lead = len(flat) - len(flat.lstrip())
    try:
        tree = ast.parse(flat.strip(), mode="eval")
    except SyntaxError as exc:
        msg = (exc.msg or "invalid syntax").split("\n")[0][:120]
        _fail(where, f"syntax error: {msg}", column=max(1, exc.offset or 1) + lead)
    except (RecursionError, MemoryError, ValueError):
        _fail(where, f"the expression nests too deeply (at most {MAX_DEPTH} levels)")
    expr = _Builder(symbols, where, lead).build(tree.body, 0)
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        _fail(where, "the expression divides by zero (it is not finite)")
    if expr.has(sp.I):
        _fail(where, "the expression is not real (a square root of a negative number?)")
    return expr


def _check_paren_depth(text: str, where: str) -> None:
    """Refuse deep parenthesis nesting before Python's parser sees it (its own limit is a C-stack one)."""
    depth = 0
    for i, ch in enumerate(text):
        if ch in "([{":
            depth += 1
            if depth > MAX_DEPTH:
                _fail(where, f"the expression nests too deeply (at most {MAX_DEPTH} levels)", column=i + 1)
        elif ch in ")]}":
            depth -= 1


class _Builder:
    """Walks a syntax tree with a whitelist of node types, building sympy objects."""

    def __init__(self, symbols: Mapping[str, sp.Symbol], where: str, lead: int = 0):
        self.symbols = dict(symbols)
        self.where = where
        self.lead = lead

    def fail(self, message: str, node: ast.AST) -> None:
        _fail(self.where, message, node, lead=self.lead)

    def build(self, node: ast.AST, depth: int) -> sp.Expr:
        if depth > MAX_DEPTH:
            self.fail(f"the expression nests too deeply (at most {MAX_DEPTH} levels)", node)
        if isinstance(node, ast.Constant):
            return self._number(node)
        if isinstance(node, ast.Name):
            return self._name(node)
        if isinstance(node, ast.BinOp):
            return self._binary(node, depth)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return -self.build(node.operand, depth + 1)
            if isinstance(node.op, ast.UAdd):
                return self.build(node.operand, depth + 1)
            self.fail(f"unsupported operator '{_OPERATOR_TEXT.get(type(node.op), '?')}'", node)
        if isinstance(node, ast.Call):
            return self._call(node, depth)
        if isinstance(node, ast.BoolOp):
            self.fail(f"unsupported operator '{_OPERATOR_TEXT.get(type(node.op), '?')}'", node)
        self.fail(f"unsupported syntax ({_describe(node)}); allowed: numbers, names, + - * / **, "
              f"{', '.join(FUNCTIONS)}, parentheses", node)  # fmt: skip

    def _number(self, node: ast.Constant) -> sp.Expr:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(f"unsupported constant {type(value).__name__} (only real numbers)", node)
        text = repr(value)
        if len(text) > MAX_DIGITS:
            self.fail(f"the number is too long (at most {MAX_DIGITS} characters)", node)
        if isinstance(value, float) and (value != value or value in (float("inf"), float("-inf"))):
            self.fail("the number is not finite", node)
        # Exact, as acrobot.exact reads parameters: 0.5 -> 1/2, 9.8 -> 49/5 (through the shortest repr).
        return sp.Integer(value) if isinstance(value, int) else sp.Rational(text)

    def _name(self, node: ast.Name) -> sp.Expr:
        if node.id in self.symbols:
            return self.symbols[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            self.fail(f"function '{node.id}' used without an argument (write {node.id}(...))", node)
        self.fail(f"unknown symbol '{node.id}' (declared: {', '.join(sorted(self.symbols)) or 'none'})", node)

    def _binary(self, node: ast.BinOp, depth: int) -> sp.Expr:
        op = type(node.op)
        if op not in _BINARY:
            self.fail(f"unsupported operator '{_OPERATOR_TEXT.get(op, '?')}'", node)
        if op in (ast.Add, ast.Sub):
            # A long sum is a left-leaning chain: walk its spine in a loop, so its length is not depth.
            terms = []
            while isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub)):
                right = self.build(node.right, depth + 1)
                terms.append(right if isinstance(node.op, ast.Add) else -right)
                node = node.left
            terms.append(self.build(node, depth + 1))
            return sp.Add(*terms)
        if op in (ast.Mult, ast.Div):
            factors = []
            while isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Mult, ast.Div)):
                right = self.build(node.right, depth + 1)
                if isinstance(node.op, ast.Div):
                    if right == 0:
                        self.fail("division by zero", node)
                    right = 1 / right
                factors.append(right)
                node = node.left
            factors.append(self.build(node, depth + 1))
            return sp.Mul(*factors)
        base = self.build(node.left, depth + 1)
        exponent = self.build(node.right, depth + 1)
        if not exponent.is_Rational:
            self.fail("an exponent must be a number such as 2 or 0.5 (write exp(...) for other powers)", node.right)
        if abs(exponent) > MAX_EXPONENT:
            self.fail(f"an exponent must be of magnitude at most {MAX_EXPONENT}", node.right)
        if base == 0 and exponent < 0:
            self.fail("division by zero (0 to a negative power)", node)
        if base.is_Rational and base != 0:
            # log10 |base**exponent| from the bit lengths, before sympy computes a number of millions of digits
            p, q = abs(base.p), base.q
            if abs(float(exponent)) * abs(p.bit_length() - q.bit_length()) * 0.30103 > MAX_MAGNITUDE:
                self.fail(f"the power is too large a number (beyond 1e{MAX_MAGNITUDE})", node)
        return base**exponent

    def _call(self, node: ast.Call, depth: int) -> sp.Expr:
        if not isinstance(node.func, ast.Name):
            self.fail(f"unsupported call ({_describe(node.func)}); allowed: {', '.join(FUNCTIONS)}", node)
        name = node.func.id
        if name not in FUNCTIONS:
            self.fail(f"unknown function '{name}' (allowed: {', '.join(FUNCTIONS)})", node)
        if node.keywords:
            self.fail(f"function '{name}' takes no keyword arguments", node)
        if len(node.args) != 1 or any(isinstance(a, ast.Starred) for a in node.args):
            self.fail(f"function '{name}' takes exactly 1 argument ({len(node.args)} given)", node)
        argument = self.build(node.args[0], depth + 1)
        if name == "exp" and argument.is_number:
            # exp of a large constant (exp(exp(100))) makes sympy's own numeric evaluation overflow later
            try:
                large = not abs(float(sp.N(argument, 15))) <= MAX_EXP_ARGUMENT
            except (OverflowError, TypeError, ValueError, ArithmeticError):
                large = True
            if large:
                self.fail(f"exp of a constant beyond {MAX_EXP_ARGUMENT:g} (it overflows)", node)
        return FUNCTIONS[name](argument)


def _describe(node: ast.AST) -> str:
    names = {
        ast.Attribute: "attribute access '.'",
        ast.Subscript: "subscript '[...]'",
        ast.Compare: "comparison",
        ast.Lambda: "lambda",
        ast.IfExp: "conditional expression",
        ast.Tuple: "tuple ','",
        ast.List: "list",
        ast.Dict: "dict",
        ast.Set: "set",
        ast.JoinedStr: "f-string",
        ast.NamedExpr: "assignment ':='",
        ast.Starred: "'*' unpacking",
        ast.Await: "await",
        ast.Yield: "yield",
        ast.GeneratorExp: "generator",
        ast.ListComp: "comprehension",
        ast.SetComp: "comprehension",
        ast.DictComp: "comprehension",
        ast.Slice: "slice",
    }
    return names.get(type(node), type(node).__name__)
