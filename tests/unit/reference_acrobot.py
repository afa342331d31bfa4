"""An independent numpy acrobot for the tests: the memo's eqs. (1)-(2) in a..e and eq. (3) with the
second row's sign corrected (G2 = -e sin(th1 + th2), from V = d cos th1 + e cos(th1 + th2)).

Nothing here imports acrobotctl's model, so tests that compare against it check the sympy
derivation, the lambdify step and the stages' numerics from the outside.
"""

from __future__ import annotations

import numpy as np


def coefficients(p) -> dict[str, float]:
    return {
        "a": p.m1 * p.l1**2 + p.m2 * p.l1**2,
        "b": p.m2 * p.l2**2,
        "c": p.m2 * p.l1 * p.l2,
        "d": p.g * (p.m1 + p.m2) * p.l1,
        "e": p.g * p.m2 * p.l2,
    }


def xdot(p, x, u) -> np.ndarray:
    """f(x) + g(x) u for x = (th1, th2, th1dot, th2dot)."""
    k = coefficients(p)
    th1, th2, w1, w2 = x
    M = np.array(
        [
            [k["a"] + k["b"] + 2 * k["c"] * np.cos(th2), k["b"] + k["c"] * np.cos(th2)],
            [k["b"] + k["c"] * np.cos(th2), k["b"]],
        ]
    )
    C = np.array([[-k["c"] * np.sin(th2) * w2, -k["c"] * np.sin(th2) * (w1 + w2)], [k["c"] * np.sin(th2) * w1, 0.0]])
    G = np.array([-k["d"] * np.sin(th1) - k["e"] * np.sin(th1 + th2), -k["e"] * np.sin(th1 + th2)])
    acc = np.linalg.solve(M, np.array([0.0, u]) - C @ np.array([w1, w2]) - G)
    return np.array([w1, w2, acc[0], acc[1]])


def jacobian(p, x, u, h=1e-6) -> tuple[np.ndarray, np.ndarray]:
    """A = d(f + g u)/dx by central differences, b = d(f + g u)/du (exact: affine in u)."""
    x = np.asarray(x, dtype=float)
    A = np.column_stack([(xdot(p, x + h * e, u) - xdot(p, x - h * e, u)) / (2 * h) for e in np.eye(4)])
    b = xdot(p, x, u + 1.0) - xdot(p, x, u)
    return A, b


def ctrb_det(A, b) -> float:
    cols = [b]
    for _ in range(3):
        cols.append(A @ cols[-1])
    return float(np.linalg.det(np.column_stack(cols)))


def centre_of_mass(p, th1, th2) -> np.ndarray:
    """(x, y) of the centre of mass, y up, from the mass positions of Fig. 1."""
    p1 = p.l1 * np.array([np.sin(th1), np.cos(th1)])
    p2 = p1 + p.l2 * np.array([np.sin(th1 + th2), np.cos(th1 + th2)])
    return (p.m1 * p1 + p.m2 * p2) / (p.m1 + p.m2)
