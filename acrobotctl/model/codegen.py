"""Sympy expressions -> plain Python source that also compiles under numba.

The generated code uses only the ``math`` module and scalar float arithmetic
(no numpy, no sympy, no closures), so the *same* text runs in CPython and under
``numba.njit``. Common subexpressions are shared through :func:`sympy.cse`,
which for the approximate-linearization controllers removes most of the work
(the Lie derivatives repeat the same trigonometric terms many times).

The module knows nothing about the acrobot; ``acrobotctl.model.controllers``
assembles the closed-loop functions from the pieces made here.
"""

from __future__ import annotations

import hashlib
from typing import Iterable, Sequence

import sympy as sp
from sympy.printing.pycode import PythonCodePrinter

# Functions the generated code may call; anything else (an abstract beta(x1), a
# Derivative, a Piecewise) means a substitution was forgotten upstream.
ALLOWED_FUNCTIONS = (sp.sin, sp.cos, sp.tan, sp.atan2, sp.atan, sp.asin, sp.acos, sp.exp, sp.log, sp.Abs)


class _MathPrinter(PythonCodePrinter):
    """pycode with fully qualified ``math.`` names and floats for rationals.

    Rationals print as ``(p/q)`` in the stock printer, which is correct in Python 3
    but evaluates a division at run time; printing the float literal at full
    precision (repr) gives the same IEEE number and keeps numba's constant folding
    trivial.
    """

    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})

    def _print_Rational(self, expr):
        return repr(float(expr.p) / float(expr.q))

    def _print_Integer(self, expr):
        return repr(float(expr.p))

    def _print_Pow(self, expr, rational=False):
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 1 < abs(int(exp)) <= 4:
            # x*x is faster than x**2.0 and exact; keep small integer powers as products.
            b = self.parenthesize(base, sp.printing.precedence.PRECEDENCE["Mul"] + 1)
            prod = "*".join([b] * abs(int(exp)))
            return f"({prod})" if exp > 0 else f"(1.0/({prod}))"
        if exp == -1:
            return f"(1.0/{self.parenthesize(base, sp.printing.precedence.PRECEDENCE['Mul'] + 1)})"
        if exp.is_Integer:
            return f"{self.parenthesize(base, sp.printing.precedence.PRECEDENCE['Pow'])}**{int(exp)}"
        return super()._print_Pow(expr, rational=rational)


_PRINTER = _MathPrinter()


def check_printable(expr: sp.Expr, allowed_symbols: Iterable[sp.Symbol]) -> None:
    """Raise ValueError if ``expr`` has a free symbol or function the generated code cannot evaluate.

    Parameters
    ----------
    expr : sympy.Expr
        The expression to be printed.
    allowed_symbols : iterable of sympy.Symbol
        Symbols bound in the generated function.

    Raises
    ------
    ValueError
        When ``expr`` has a free symbol outside ``allowed_symbols``, or a function or Derivative
        that is not in ``ALLOWED_FUNCTIONS`` (an abstract beta(x1), for example).
    """
    allowed = set(allowed_symbols)
    extra = expr.free_symbols - allowed
    if extra:
        raise ValueError(f"expression has unbound symbols {sorted(map(str, extra))}")
    for fn in expr.atoms(sp.Function, sp.Derivative):
        if not isinstance(fn, ALLOWED_FUNCTIONS):
            raise ValueError(f"expression contains {fn}, which has no math-module equivalent")


def to_source(expr: sp.Expr) -> str:
    """One expression as Python source (math functions, float literals).

    Parameters
    ----------
    expr : sympy.Expr
        An expression that passes ``check_printable``.

    Returns
    -------
    str
        A single Python expression using ``math.`` names and float literals.
    """
    return _PRINTER.doprint(expr)


def assignment_lines(
    targets: Sequence[tuple[str, sp.Expr]], *, inputs: Iterable[sp.Symbol], indent: str = "    ", prefix: str = "_t"
) -> list[str]:
    """Lines ``name = <expr>`` for every target, sharing common subexpressions.

    Parameters
    ----------
    targets : sequence of (python name, sympy expression)
        Evaluated in order; a later expression may use an earlier target's *symbol*
        only if the caller puts that symbol in ``inputs``.
    inputs : iterable of sympy.Symbol
        Symbols that are already bound in the generated function.
    indent : str
        Prepended to every line.
    prefix : str
        Name prefix for the common-subexpression temporaries (must not clash).

    Returns
    -------
    list of str
        The temporaries' assignments, then one assignment per target, in order.

    Raises
    ------
    ValueError
        When a target's expression is not printable (see ``check_printable``); the message starts
        with the target's name.
    """
    inputs = list(inputs)
    exprs = [sp.sympify(e) for _, e in targets]
    for (name, _), e in zip(targets, exprs, strict=False):
        try:
            check_printable(e, inputs)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    replacements, reduced = sp.cse(exprs, symbols=sp.numbered_symbols(prefix), optimizations="basic")
    lines = [f"{indent}{sym} = {to_source(sub)}" for sym, sub in replacements]
    lines += [f"{indent}{name} = {to_source(e)}" for (name, _), e in zip(targets, reduced, strict=False)]
    return lines


def source_sha256(source: str) -> str:
    """The sha256 of generated source text.

    Parameters
    ----------
    source : str
        Module text (encoded as UTF-8).

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    return hashlib.sha256(source.encode("utf-8")).hexdigest()


_COMPILED: dict[tuple[str, bool], dict] = {}


def exec_source(source: str, *, jit: bool = False, functions: Sequence[str] = ()) -> dict:
    """exec the generated module text and return its namespace (cached in-process by source hash).

    With ``jit=True`` every name in ``functions`` is replaced by ``numba.njit(fn)``
    *in the namespace* before anything is called, so jitted functions that call
    each other resolve to the jitted versions (numba looks globals up at compile
    time, and compilation is lazy).

    Parameters
    ----------
    source : str
        Generated module text.
    jit : bool
        Wrap ``functions`` with ``numba.njit`` (numba is imported only then).
    functions : sequence of str
        Names in the namespace to jit; ignored when ``jit`` is False.

    Returns
    -------
    dict
        The module namespace. The same dict is returned for the same (source, jit) pair, so
        callers must not modify it.
    """
    key = (source_sha256(source), bool(jit))
    cached = _COMPILED.get(key)
    if cached is not None:
        return cached
    namespace: dict = {"__name__": f"acrobotctl_generated_{key[0][:12]}"}
    code = compile(source, f"<acrobotctl generated {key[0][:12]}>", "exec")
    exec(code, namespace)  # noqa: S102 - our own generated text, never user input
    if jit:
        import numba

        for name in functions:
            namespace[name] = numba.njit(cache=False, fastmath=False)(namespace[name])
    _COMPILED[key] = namespace
    return namespace
