"""A generic single-input control-affine system  x' = f(x) + g(x) u  (sympy).

The stages are written against this class, not against the acrobot: the
equilibrium, controllability, involutivity and output-function computations
only need ``f``, ``g``, the state symbols and the input symbol.

Bracket convention (used everywhere, recorded in the exact-check artifact):

    [a, b] = (db/dx) a - (da/dx) b,        ad_f g = [f, g],   ad_f^k g = [f, ad_f^(k-1) g]

so that for a linear system f = A x, g = b one gets ad_f g = -A b (Isidori's convention).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class ControlAffineSystem:
    """x' = f(x) + g(x) u with symbolic f, g (column matrices of length n).

    Attributes
    ----------
    states : tuple of sympy.Symbol       The state x, in the fixed order of the model.
    f, g : sympy.Matrix, shape (n, 1)    Drift and input vector fields.
    u : sympy.Symbol                     The (scalar) input.
    state_names : tuple of str           Human-readable names, same order as ``states``.
    """

    states: tuple
    f: sp.Matrix
    g: sp.Matrix
    u: sp.Symbol
    state_names: tuple

    @property
    def n(self) -> int:
        return len(self.states)

    @property
    def x(self) -> sp.Matrix:
        return sp.Matrix(self.states)

    def rhs(self) -> sp.Matrix:
        """f(x) + g(x) u."""
        return self.f + self.g * self.u

    def jacobian_linearization(self, x0: dict, u0) -> tuple[sp.Matrix, sp.Matrix]:
        """A = d(f + g u)/dx and b = g at (x0, u0), as in Section 3.1 of the memo.

        Parameters
        ----------
        x0 : dict
            ``{state symbol: value}`` of the operating point (numbers or expressions).
        u0 : number or sympy.Expr
            Input at the operating point (the trim); it enters A through u0 dg/dx.

        Returns
        -------
        A : sympy.Matrix, shape (n, n)
        b : sympy.Matrix, shape (n, 1)
        """
        A = self.rhs().jacobian(self.x).subs({self.u: u0}).subs(x0)
        b = self.g.subs(x0)
        return A, b


def lie_derivative(h, field: sp.Matrix, x: sp.Matrix):
    """L_field h = (dh/dx) field, for a scalar expression h.

    Parameters
    ----------
    h : sympy.Expr
        Scalar function of the state.
    field : sympy.Matrix, shape (n, 1)
        Vector field.
    x : sympy.Matrix, shape (n, 1)
        State symbols.

    Returns
    -------
    sympy.Expr
    """
    return (sp.Matrix([h]).jacobian(x) * field)[0, 0]


def lie_bracket(a: sp.Matrix, b: sp.Matrix, x: sp.Matrix) -> sp.Matrix:
    """[a, b] = (db/dx) a - (da/dx) b (see the module docstring).

    Parameters
    ----------
    a, b : sympy.Matrix, shape (n, 1)
        Vector fields.
    x : sympy.Matrix, shape (n, 1)
        State symbols.

    Returns
    -------
    sympy.Matrix, shape (n, 1)
        Unsimplified.
    """
    return b.jacobian(x) * a - a.jacobian(x) * b


def ad(f: sp.Matrix, g: sp.Matrix, x: sp.Matrix, k: int) -> sp.Matrix:
    """ad_f^k g.

    Parameters
    ----------
    f, g : sympy.Matrix, shape (n, 1)
        Vector fields.
    x : sympy.Matrix, shape (n, 1)
        State symbols.
    k : int
        Number of brackets with f; k = 0 returns g.

    Returns
    -------
    sympy.Matrix, shape (n, 1)
        Unsimplified.
    """
    out = g
    for _ in range(k):
        out = lie_bracket(f, out, x)
    return out


def controllability_matrix(A, b):
    """[b, Ab, ..., A^(n-1) b] for a numpy or sympy A, b.

    Parameters
    ----------
    A : ndarray or sympy.Matrix, shape (n, n)
    b : ndarray or sympy.Matrix, shape (n,) or (n, 1)

    Returns
    -------
    ndarray or sympy.Matrix, shape (n, n)
        Of the same kind as ``A``.
    """
    cols = [b]
    for _ in range(A.shape[0] - 1):
        cols.append(A @ cols[-1] if not isinstance(A, sp.MatrixBase) else A * cols[-1])
    if isinstance(A, sp.MatrixBase):
        return sp.Matrix.hstack(*cols)
    import numpy as np

    return np.column_stack([np.ravel(c) for c in cols])
