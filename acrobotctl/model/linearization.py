"""Numeric linearization of a control-affine system, shared by the analysis stages.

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
        """f(x) + g(x) u.

        Parameters
        ----------
        x : array_like, shape (n,)
            State.
        u : float
            Input.

        Returns
        -------
        ndarray, shape (n,)
        """
        return self.f(x) + self.g(x) * float(u)

    def linearization(self, x, u) -> tuple[np.ndarray, np.ndarray]:
        """A = df/dx + u dg/dx and b = g at (x, u): the Jacobian linearization of Section 3.1.

        Parameters
        ----------
        x : array_like, shape (n,)
            Operating point.
        u : float
            Input there (the trim, for an equilibrium).

        Returns
        -------
        A : ndarray, shape (n, n)
        b : ndarray, shape (n,)
        """
        return self.df(x) + float(u) * self.dg(x), self.g(x)


_SYSTEMS: dict = {}


def system_for(params) -> ControlAffineSystem:
    """``acrobot_system(params)``, built once per physical parameter set (it takes ~1.5 s of sympy).

    Parameters
    ----------
    params : Params
        The parameter set; sets with the same physical values share one system.

    Returns
    -------
    ControlAffineSystem
        In the original coordinates (theta1, theta2, theta1dot, theta2dot).
    """
    from acrobotctl.model.acrobot import acrobot_system, physical_key

    key = physical_key(params)
    if key not in _SYSTEMS:
        _SYSTEMS[key] = acrobot_system(params)
    return _SYSTEMS[key]


def numeric_fields(system: ControlAffineSystem) -> NumericFields:
    """Lambdify f, g and their Jacobians once (numpy backend, common subexpressions shared).

    Parameters
    ----------
    system : ControlAffineSystem
        A system with numeric parameters (only the state symbols may remain free).

    Returns
    -------
    NumericFields
        f, g of shape (n,) and df/dx, dg/dx of shape (n, n), as float arrays.
    """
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
    """det [b, Ab, ..., A^(n-1) b] (eq. (5) of the memo).

    Parameters
    ----------
    A : array_like, shape (n, n)
    b : array_like, shape (n,) or (n, 1)

    Returns
    -------
    float
    """
    return float(np.linalg.det(controllability_matrix(np.asarray(A, float), np.asarray(b, float).reshape(-1))))


def wrap_angle(a):
    """Angles to [-pi, pi) (numpy).

    Parameters
    ----------
    a : float or array_like
        Angles [rad].

    Returns
    -------
    ndarray
        Same shape as ``a`` [rad].
    """
    return (np.asarray(a, dtype=float) + np.pi) % (2 * np.pi) - np.pi


def torus_distance(a1, a2, b1, b2):
    """Distance between (a1, a2) and (b1, b2) on the torus of the two joint angles (numpy, broadcasting).

    Parameters
    ----------
    a1, a2 : float or array_like
        (theta1, theta2) of the first point(s) [rad].
    b1, b2 : float or array_like
        (theta1, theta2) of the second point(s) [rad].

    Returns
    -------
    ndarray
        Euclidean distance of the wrapped differences [rad], broadcast shape.
    """
    return np.hypot(wrap_angle(np.asarray(a1) - b1), wrap_angle(np.asarray(a2) - b2))


def count_components(curves: list[dict], *, coincide_tol: float = 1e-9) -> dict:
    """Connected components of a set of sampled curves on the (theta1, theta2) torus.

    ``curves``: ``{"label", "theta1", "theta2", "keep"}`` with ``keep`` a boolean mask (the
    samples that belong to the set). Two kept samples are connected when they are neighbours
    along the same curve (its parametrization: a removed sample cuts the curve there) or when
    they are the same point of the torus (distance < ``coincide_tol``: where curves meet, or a
    curve closes on itself). Union-find over the kept samples; returns the number of
    components, their sizes, and the curve labels each one contains.

    Neighbours along a curve rather than "closer than some radius": components of the
    controllable set can approach each other arbitrarily closely at a removed point (balanced
    set, theta2 = +-pi), where any radius would join them.

    Parameters
    ----------
    curves : list of dict
        Each with ``"label"`` (str), ``"theta1"``, ``"theta2"`` (array_like of equal length, rad)
        and ``"keep"`` (bool mask of that length).
    coincide_tol : float
        Torus distance [rad] below which two kept samples are the same point.

    Returns
    -------
    dict
        ``"count"`` (int), ``"sizes"`` (list of int, samples per component), ``"curves"`` (sorted
        labels per component), ``"samples_kept"``, ``"samples_total"``, ``"coincide_tol"`` and
        ``"method"``. Components are ordered by their first sample.
    """
    th1 = np.concatenate([np.asarray(c["theta1"], float) for c in curves]) if curves else np.zeros(0)
    th2 = np.concatenate([np.asarray(c["theta2"], float) for c in curves]) if curves else np.zeros(0)
    keep = np.concatenate([np.asarray(c["keep"], bool) for c in curves]) if curves else np.zeros(0, bool)
    label = [c["label"] for c in curves for _ in range(len(c["theta1"]))]
    parent = list(range(len(th1)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def union(i, j):
        ri, rj = find(i), find(j)
        if ri != rj:
            parent[max(ri, rj)] = min(ri, rj)

    start = 0
    for c in curves:
        n = len(c["theta1"])
        for i in range(start, start + n - 1):
            if keep[i] and keep[i + 1]:
                union(i, i + 1)
        start += n
    idx = np.flatnonzero(keep)
    for k, i in enumerate(idx):
        near = idx[k + 1 :][torus_distance(th1[idx[k + 1 :]], th2[idx[k + 1 :]], th1[i], th2[i]) < coincide_tol]
        for j in near:
            union(int(i), int(j))
    roots: dict[int, list[int]] = {}
    for i in idx:
        roots.setdefault(find(int(i)), []).append(int(i))
    groups = sorted(roots.values(), key=lambda g: g[0])
    return {
        "count": len(groups),
        "sizes": [len(g) for g in groups],
        "curves": [sorted({label[i] for i in g}) for g in groups],
        "samples_kept": int(keep.sum()),
        "samples_total": int(len(keep)),
        "coincide_tol": coincide_tol,
        "method": "union-find: neighbours along each curve, and coincident points of the torus",
    }


@dataclass(frozen=True)
class OperatingPointLinearization:
    """x' = A dx + B du, dy = C dx + D du about a point x_e(x1) of the inverted equilibrium manifold.

    States (theta1, theta2, theta1dot, theta2dot) in rad and rad/s, input the hip torque tau (N m),
    output y = h(x), the artificial output of Section 4.3 (rad).
    """

    x1: float
    x_e: np.ndarray
    u_e: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray


_FIELDS: dict = {}
_OUTPUT_GRADIENTS: dict = {}


def linearization_on_manifold(params, x1: float = 0.0) -> OperatingPointLinearization:
    """The Jacobian linearization with its trim at the point x_e(x1) of the inverted equilibrium manifold.

    Parameters
    ----------
    params : Params
        A parameter set.
    x1 : float, optional
        The manifold parameter theta2 (rad); x_e = (-beta(x1), x1, 0, 0). Default 0, the upright point.

    Returns
    -------
    OperatingPointLinearization
        A = df/dx + u_e dg/dx (the trim term of Section 3.1 kept), B = g(x_e), C = dh/dx (x_e) with h
        composed with the balancing transform, D = 0; u_e = -e sin(theta1 + theta2) holds x_e.
    """
    from acrobotctl.model import acrobot as ac

    key = ac.physical_key(params)
    if key not in _FIELDS:
        _FIELDS[key] = numeric_fields(system_for(params))
    fields = _FIELDS[key]
    x_e = np.array(ac.inverted_equilibrium(params, float(x1)), dtype=float)
    u_e = float(ac.trim(params, x_e[0], x_e[1]))
    A, B = fields.linearization(x_e, u_e)
    C = _output_gradient(params)(x_e)
    return OperatingPointLinearization(
        x1=float(x1), x_e=x_e, u_e=u_e, A=A, B=B.reshape(4, 1), C=C.reshape(1, 4), D=np.zeros((1, 1))
    )


def _output_gradient(params) -> Callable[[np.ndarray], np.ndarray]:
    """dh/dx in the original coordinates (h of Section 4.3 composed with the balancing transform)."""
    from acrobotctl.model import acrobot as ac
    from acrobotctl.model.output import output_expression

    key = ac.physical_key(params)
    if key not in _OUTPUT_GRADIENTS:
        orig = (ac.theta1, ac.theta2, ac.theta1dot, ac.theta2dot)
        h = ac.in_original_coordinates(output_expression(params), params)  # as synthesize's c0
        grad = sp.lambdify(orig, [sp.diff(h, s) for s in orig], modules="numpy", cse=True)
        _OUTPUT_GRADIENTS[key] = lambda x: np.asarray(grad(*np.asarray(x, dtype=float)), dtype=float)
    return _OUTPUT_GRADIENTS[key]
