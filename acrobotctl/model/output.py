r"""The artificial output h of Section 4.3 (output.m), derived symbolically in balancing coordinates.

Along the inverted equilibria x_e(x1) = (x1, 0, 0, 0), with the trim u_e(x1) frozen, the
linearization is A(x1) = d(f + g u)/dx at (x_e(x1), u_e(x1)) and b(x1) = g(x_e(x1)); c(x1) is the
left null vector of W = [b, A b, A^2 b] (eq. (14)), normalized to c1 = 1 (Lemma 2), and

    h(x) = x1 + c2(x1) x2 + c3(x1) x3 + c4(x1) x4.

For n = 4 the left null vector of the 4 x 3 matrix W is given by its signed 3 x 3 minors,
c_i = (-1)^i det(W without row i); the ratios c_i / c_1 are cancelled and simplified with
beta(x1) kept abstract. The output stage (``acrobotctl.stages.output_function``) checks this
against an SVD null space and records it; the controllers (``acrobotctl.model.controllers``)
build their coordinates from :func:`output_expression`.
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from acrobotctl.config import Params
from acrobotctl.model import acrobot as ac
from acrobotctl.model.system import controllability_matrix


@lru_cache(maxsize=8)
def linearization_along_manifold(key: tuple):
    """(balancing system, A(x1), b(x1)) on x_e(x1) = (x1, 0, 0, 0) with the trim u_e(x1) frozen, beta abstract.

    Parameters
    ----------
    key : tuple
        ``acrobot.physical_key(params)``.

    Returns
    -------
    system : ControlAffineSystem
        The balancing system (``acrobot.balancing_system``).
    A : sympy.Matrix, shape (4, 4)
        Linearization in x1, beta(x1) and its derivatives.
    b : sympy.Matrix, shape (4, 1)
    """
    params = ac.params_from_key(key)
    system = ac.balancing_system(params)
    on_manifold = {s: 0 for s in system.states[1:]}
    x1 = system.states[0]
    u_e = ac.trim(params, -ac.beta(x1), x1)  # theta1 = x2 - beta(x1) = -beta(x1) on the manifold
    A = system.rhs().jacobian(system.x).subs(system.u, u_e).subs(on_manifold)
    b = system.g.subs(on_manifold)
    return system, A, b


@lru_cache(maxsize=8)
def coefficients(key: tuple) -> tuple:
    """(c2/c1, ..., cn/c1) with beta abstract, via the signed minors of W (see the module docstring).

    Parameters
    ----------
    key : tuple
        ``acrobot.physical_key(params)``.

    Returns
    -------
    tuple of sympy.Expr
        c2, c3, c4 (normalized to c1 = 1), functions of x1 through beta(x1) and its derivatives.
    """
    system, A, b = linearization_along_manifold(key)
    n = system.n
    W = controllability_matrix(A, b)[:, : n - 1]
    minors = [
        (-1) ** i * W.extract([r for r in range(n) if r != i], list(range(n - 1))).det(method="berkowitz")
        for i in range(n)
    ]
    return tuple(sp.simplify(sp.cancel(sp.together(m / minors[0]))) for m in minors[1:])


def output_expression(params: Params) -> sp.Expr:
    """h(x) = x1 + c2(x1) x2 + ... in balancing coordinates, beta(x1) kept abstract.

    Parameters
    ----------
    params : Params
        The parameter set.

    Returns
    -------
    sympy.Expr
        In x1..x4, with beta(x1) and Derivative(beta(x1), x1, k) where the coefficients need them.
    """
    coeffs = coefficients(ac.physical_key(params))
    return ac.x1 + sum(c * xi for c, xi in zip(coeffs, (ac.x2, ac.x3, ac.x4), strict=False))


def output_closed_form(params: Params) -> sp.Expr:
    """h with beta's closed form substituted and each coefficient simplified.

    Parameters
    ----------
    params : Params
        The parameter set.

    Returns
    -------
    sympy.Expr
        In x1..x4 only.
    """
    coeffs = [sp.simplify(ac.substitute_beta(c, params)) for c in coefficients(ac.physical_key(params))]
    return ac.x1 + sum(c * xi for c, xi in zip(coeffs, (ac.x2, ac.x3, ac.x4), strict=False))
