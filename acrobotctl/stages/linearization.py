"""Numeric helpers shared by the analysis stages (not a stage itself).

Everything here is generic over a :class:`~acrobotctl.model.system.ControlAffineSystem`:
lambdified f, g and their Jacobians, the Jacobian linearization at an operating point
(x0, u0) with the trim term u0 dg/dx kept (Section 3.1 of the memo), and the
controllability matrix and its determinant.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import sympy as sp

from acrobotctl.model.system import ControlAffineSystem, controllability_matrix


@dataclass(frozen=True)
class NumericFields:
    """f, g, df/dx, dg/dx of a control-affine system as numpy callables of x (shape (n,))."""

    n: int
    f: Callable[[np.ndarray], np.ndarray]
    g: Callable[[np.ndarray], np.ndarray]
    df: Callable[[np.ndarray], np.ndarray]
    dg: Callable[[np.ndarray], np.ndarray]

    def rhs(self, x, u) -> np.ndarray:
        """f(x) + g(x) u."""
        return self.f(x) + self.g(x) * float(u)

    def linearization(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """A = df/dx + u dg/dx and b = g at (x, u): the Jacobian linearization of Section 3.1."""
        return self.df(x) + float(u) * self.dg(x), self.g(x)


_SYSTEMS: dict = {}


def system_for(params) -> ControlAffineSystem:
    """``acrobot_system(params)``, built once per physical parameter set (it takes ~1.5 s of sympy)."""
    from acrobotctl.model.acrobot import acrobot_system

    key = tuple(sorted(params.physical().items()))
    if key not in _SYSTEMS:
        _SYSTEMS[key] = acrobot_system(params)
    return _SYSTEMS[key]


def numeric_fields(system: ControlAffineSystem) -> NumericFields:
    """Lambdify f, g and their Jacobians once (numpy backend, common subexpressions shared)."""
    xs = list(system.states)
    n = system.n
    fx = sp.lambdify(xs, system.f, modules="numpy", cse=True)
    gx = sp.lambdify(xs, system.g, modules="numpy", cse=True)
    dfx = sp.lambdify(xs, system.f.jacobian(system.x), modules="numpy", cse=True)
    dgx = sp.lambdify(xs, system.g.jacobian(system.x), modules="numpy", cse=True)

    def wrap(fn, shape):
        # lambdify returns nested lists for constant entries; force float arrays of a fixed shape.
        return lambda x: np.asarray(fn(*np.asarray(x, dtype=float)), dtype=float).reshape(shape)

    return NumericFields(n=n, f=wrap(fx, (n,)), g=wrap(gx, (n,)), df=wrap(dfx, (n, n)), dg=wrap(dgx, (n, n)))


def ctrb_det(A: np.ndarray, b: np.ndarray) -> float:
    """det [b, Ab, ..., A^(n-1) b] (eq. (5) of the memo)."""
    return float(np.linalg.det(controllability_matrix(np.asarray(A, float), np.asarray(b, float).reshape(-1))))


def wrap_angle(a):
    """Angles to [-pi, pi) (numpy)."""
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi
