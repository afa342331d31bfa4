r"""The memo's controllers of Section 5 for a Lagrangian system file, derived numerically along the manifold.

Coordinates (those of ``system_findings``, which for the acrobot are the memo's balancing coordinates):

    z1 = p,   z2 = o - o_e(p),   z3 = p',   z4 = o' - o_e'(p) p'

with p the manifold parameter, o the other coordinate and o_e(p) its equilibrium value. In them

    z' = F(z) + G(z) u,   F = T(p) f(x) + (0, 0, 0, -o_e''(p) p'^2),   G = T(p) g(x),

where T = dz/dx (``system_findings._balancing_transform``). The output is eq. (14)'s h = z1 + c2 z2 + c3 z3
+ c4 z4 with c(z1) the left null vector of [b, A b, A^2 b] along the manifold (``output_coefficients``).

Every function of z is handled as a *first-order jet* in the small variables z' = (z2, z3, z4):
J = a(z1) + b(z1) . z', with a and b known by their values at Chebyshev nodes of the design interval of z1,
differentiated in z1 through their Chebyshev interpolants. The Lie derivative of a jet along the jet of F,
truncated to first order in z', is

    L_F J = a' F_1 + b . F_(2:4) = [a' F0_1 + b . F0_(2:4)] + sum_j [a' F1_1j + b_j' F0_1 + b . F1_(2:4)j] z_j

(F0 = F at z' = 0, F1 = dF/dz' there). The three controllers, each u = (v - L_f phi4) / L_g phi4 with
v = y_d'''' + K1 (y_d - phi1) + ... + K4 (y_d''' - phi4) (eq. (17)):

* ``schedule``  phi1 = h, phi_(i+1) = L_F phi_i, L_f phi4 = L_F phi4, L_g phi4 = L_G phi4, each truncated to
  first order in z' and exact in z1: the memo's schedule.m, whose symbolic derivation for the acrobot
  (``controllers.derive_schedule``) the tests compare this one with.
* ``nonlinear`` the same phi1..phi4, with L_f phi4 = d phi4 . F(z) and L_g phi4 = d phi4 . G(z) exact
  (Section 5: the nonlinearities of the last step kept). The acrobot's listing also keeps x2 inside sin and
  cos while truncating (approximate.m's horule); that rule depends on how the acrobot's equations are
  written, so for a system file every term of degree >= 2 in z' is dropped from phi2..phi4.
* ``linear``    the Jacobian linearization at upright in the original coordinates x: xi_i = c0 A0^(i-1) (x - x0)
  with c0 = dh/dx there, u = u_e0 + (v - c0 A0^4 (x - x0)) / (c0 A0^3 b0) (the memo's linear.m, which has
  u_e0 = 0).

The design interval is the largest interval of the manifold range around upright on which the manifold is
found and eq. (14) is solvable, less a margin; outside it the controllers are undefined (nan) and a run stops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial import Chebyshev
from numpy.polynomial.chebyshev import chebval

from acrobotctl.errors import StageError
from acrobotctl.model.controllers import format_complex, gains_from_poles
from acrobotctl.model.criterion import CONVERGED_TOL, GUARD, HORIZON  # attraction.m's test

NODES = 96  # Chebyshev nodes of the design interval: spectral accuracy for analytic c(z1), o_e(z1) (the acrobot's atan2 needs ~90 over 2 pi for 1e-10)
MARGIN = 0.05  # fraction of the solvable interval left out at each end (c grows without bound at its ends)
SCAN = 241  # samples of the manifold range scanned for the solvable interval
LG_MIN = 1e-9  # |L_g phi4| below this: the law is undefined (nan), as for the acrobot's generated code
CONTROLLERS = ("linear", "schedule", "nonlinear")
POLE_TOL = (
    1e-6  # characteristic polynomial of the closed loop at upright vs the poles', relative to its largest coefficient
)


@dataclass
class Jet:
    """a(z1) + b(z1) . (z2, z3, z4), by values at the design's Chebyshev nodes."""

    a: np.ndarray  # (N,)
    b: np.ndarray  # (3, N)


@dataclass
class Controller:
    """One controller's law u(t, x; ref) in the original coordinates x = (q1, q2, q1', q2')."""

    name: str
    law: object  # callable (t, x, ref) -> u
    drops: str


@dataclass
class GenericDesign:
    """The three controllers of one system, their design interval and the checks of the design."""

    system: object
    poles: tuple
    gains: dict
    domain: tuple[float, float]
    controllers: dict[str, Controller]
    checks: list[dict] = field(default_factory=list)
    o_e: Chebyshev | None = None
    o_e1: Chebyshev | None = None


def _nodes(lo: float, hi: float, n: int | None = None) -> np.ndarray:
    n = NODES if n is None else n
    k = np.arange(n)
    return np.sort(0.5 * (lo + hi) + 0.5 * (hi - lo) * np.cos(np.pi * (k + 0.5) / n))


def _fit(nodes: np.ndarray, values: np.ndarray, lo: float, hi: float) -> Chebyshev:
    return Chebyshev.fit(nodes, values, deg=nodes.size - 1, domain=[lo, hi])


def solvable_interval(system) -> tuple[float, float]:
    """The interval of the manifold parameter around upright where eq. (14) is solvable, less the margin.

    Raises
    ------
    StageError
        When eq. (14) has no solution at upright.
    """
    from acrobotctl.model.system_findings import output_coefficients

    k = system.q.index(system.manifold.parameter)
    p0 = float(system.spec.upright[k])
    lo_r, hi_r = (float(v) for v in system.spec.manifold_range)
    values = np.unique(np.append(np.linspace(lo_r, hi_r, SCAN), p0))
    ok = np.array([e["c"] is not None for e in output_coefficients(system, values)])
    i0 = int(np.flatnonzero(values == p0)[0])
    if not ok[i0]:
        raise StageError(
            f"synthesize: eq. (14) has no solution at upright ({system.manifold.parameter} = {p0:g}) for "
            f"{system.name}: the artificial output of Section 4.3 does not exist there"
        )
    i_lo, i_hi = i0, i0
    while i_lo > 0 and ok[i_lo - 1]:
        i_lo -= 1
    while i_hi < values.size - 1 and ok[i_hi + 1]:
        i_hi += 1
    lo, hi = values[i_lo], values[i_hi]
    # an end where eq. (14) fails is approached only up to the margin (c2 grows without bound there)
    cut = MARGIN * (hi - lo)
    if i_lo > 0:
        lo = lo + cut
    if i_hi < values.size - 1:
        hi = hi - cut
    if not lo < p0 < hi:
        raise StageError(f"synthesize: the solvable interval of eq. (14) around upright is too short for {system.name}")
    return float(lo), float(hi)


def _fields_on_nodes(system, nodes: np.ndarray):
    """o_e, c and the jets (F0, F1), (G0, G1) of the fields in z at the nodes."""
    from acrobotctl.model.system_findings import _balancing_transform, _coordinate_slope, output_coefficients

    x_e, _ = system.manifold_points(nodes)
    if not np.all(np.isfinite(x_e)):
        raise StageError(f"synthesize: the equilibrium manifold of {system.name} was not found on the design interval")
    k = system.q.index(system.manifold.parameter)
    o, p_dot, o_dot = 1 - k, 2 + k, 3 - k
    slope_fn = _coordinate_slope(system)
    n = nodes.size
    c = np.zeros((4, n))
    F0, G0 = np.zeros((4, n)), np.zeros((4, n))
    F1, G1 = np.zeros((4, 3, n)), np.zeros((4, 3, n))
    for i, entry in enumerate(output_coefficients(system, nodes)):
        if entry["c"] is None:
            raise StageError(f"synthesize: eq. (14) has no solution at {nodes[i]:.6g} inside the design interval")
        c[:, i] = entry["c"]
        x = x_e[:, i]
        slope = float(slope_fn(x[0], x[1]))
        T = _balancing_transform(system, slope)
        f0 = system.numeric.rhs(x, 0.0)
        g0 = system.numeric.rhs(x, 1.0) - f0
        A0, _ = system.numeric.linearization(x, 0.0)
        A1, _ = system.numeric.linearization(x, 1.0)
        dx_dz = np.zeros((4, 3))  # columns: dx/dz2, dx/dz3, dx/dz4 at z' = 0
        dx_dz[o, 0] = 1.0
        dx_dz[p_dot, 1], dx_dz[o_dot, 1] = 1.0, slope
        dx_dz[o_dot, 2] = 1.0
        F0[:, i], G0[:, i] = T @ f0, T @ g0
        F1[:, :, i] = T @ A0 @ dx_dz
        G1[:, :, i] = T @ (A1 - A0) @ dx_dz
    return x_e[o], c, (F0, F1), (G0, G1)


class _Calculus:
    """Derivatives in z1 of values at the nodes (through the Chebyshev interpolant)."""

    def __init__(self, nodes, lo, hi):
        self.nodes, self.lo, self.hi = nodes, lo, hi

    def fit(self, values) -> Chebyshev:
        return _fit(self.nodes, values, self.lo, self.hi)

    def d(self, values) -> np.ndarray:
        return self.fit(values).deriv()(self.nodes)

    def lie(self, jet: Jet, fields) -> Jet:
        """L_F jet to first order in z' (the module docstring's formula)."""
        F0, F1 = fields
        da = self.d(jet.a)
        db = np.array([self.d(jet.b[j]) for j in range(3)])
        a = da * F0[0] + np.einsum("kn,kn->n", jet.b, F0[1:])
        b = np.array([da * F1[0, j] + db[j] * F0[0] + np.einsum("kn,kn->n", jet.b, F1[1:, j]) for j in range(3)])
        return Jet(a, b)


def _vector_fields(system):
    """x (4,) or (4, N) -> (f(x), g(x)) of the same shape (lambdified once, common subexpressions shared)."""
    import sympy as sp

    xs = list(system.states)
    fg = sp.lambdify(xs, [*system.f, *system.g], modules="numpy", cse=True)

    def fields(x):
        out = np.empty((8, *np.shape(x[0])))
        for i, c in enumerate(fg(*x)):
            out[i] = c  # a constant entry (lambdify returns it as a number) is broadcast by the assignment
        return out[:4], out[4:]

    return fields


def _reference(t: float, ref) -> tuple:
    amplitude, omega, offset = ref[0], ref[1], ref[2]
    s, co = math.sin(omega * t), math.cos(omega * t)
    return (
        amplitude * s + offset,
        amplitude * omega * co,
        -amplitude * omega**2 * s,
        -amplitude * omega**3 * co,
        amplitude * omega**4 * s,
    )


def _v(yd, xi, gains) -> float:
    K = (gains["K1"], gains["K2"], gains["K3"], gains["K4"])
    return yd[4] + sum(K[i] * (yd[i] - xi[i]) for i in range(4))


def design(system, poles=(-3.5, -3.5, -3.5, -3.5)) -> GenericDesign:
    """The linear, gain-scheduled and nonlinear controllers of Section 5 for a Lagrangian system.

    Parameters
    ----------
    system : LagrangianSystem
        A derived system file (``lagrangian.load_system``).
    poles : sequence of complex
        The closed-loop poles (the memo's four at -3.5 by default).

    Returns
    -------
    GenericDesign
        ``controllers`` by name, the design interval ``domain`` of the manifold parameter, and ``checks``
        (each controller's closed-loop poles at upright against ``poles``).

    Raises
    ------
    StageError
        Where the method does not apply (eq. (14) without a solution at upright, no manifold).
    """
    from acrobotctl.model.system_findings import _balancing_transform, _coordinate_slope, output_coefficients

    poles = tuple(complex(*q) if isinstance(q, (list, tuple)) else complex(q) for q in poles)
    gains = gains_from_poles(list(poles))
    lo, hi = solvable_interval(system)
    nodes = _nodes(lo, hi)
    calc = _Calculus(nodes, lo, hi)
    o_e_values, c, Fj, Gj = _fields_on_nodes(system, nodes)
    o_e = calc.fit(o_e_values)
    o_e1, o_e2 = o_e.deriv(), o_e.deriv(2)
    phi = [Jet(nodes.copy(), c[1:].copy())]
    for _ in range(3):
        phi.append(calc.lie(phi[-1], Fj))
    Lf, Lg = calc.lie(phi[3], Fj), calc.lie(phi[3], Gj)

    # Every series the laws need, as the columns of one coefficient table: one chebval per evaluation.
    # Columns: o_e, o_e', o_e'', then (a, b1, b2, b3) of phi1..phi4, L_f phi4, L_g phi4 and d phi4/dz1.
    series = [o_e, o_e1, o_e2]
    for jet in (*phi, Lf, Lg):
        series += [calc.fit(jet.a), *(calc.fit(jet.b[j]) for j in range(3))]
    series += [s.deriv() for s in series[3 + 12 : 3 + 16]]  # d/dz1 of phi4's a, b1, b2, b3
    width = max(len(s.coef) for s in series)
    table = np.zeros((width, len(series)))
    for i, s in enumerate(series):
        table[: len(s.coef), i] = s.coef
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    degrees = np.arange(width, dtype=float)
    k = system.q.index(system.manifold.parameter)
    o, p_dot, o_dot = 1 - k, 2 + k, 3 - k
    numeric = system.numeric

    vector_fields = _vector_fields(system)

    # The laws take x of shape (4,) or (4, N) (a batch of states, for the region of attraction) and give
    # u of shape () or (N,): nan outside the design interval or where |L_g phi4| < LG_MIN.
    def at(x):
        """z and the values of every series at z1 (nan outside the design interval)."""
        p = x[k]
        inside = (p >= lo) & (p <= hi)
        tt = np.clip((np.clip(p, lo, hi) - mid) / half, -1.0, 1.0)
        if np.ndim(p) == 0:
            v = chebval(tt, table)
        else:  # a batch: T_k(t) = cos(k arccos t), then one matrix product (Clenshaw loops in python)
            v = table.T @ np.cos(np.outer(degrees, np.arccos(tt)))
        v = np.where(inside, v, np.nan)
        return np.array([p, x[o] - v[0], x[p_dot], x[o_dot] - v[1] * x[p_dot]]), v

    def jet_value(v, i, z):  # the i-th jet (0..3 phi, 4 L_f phi4, 5 L_g phi4, 6 d phi4/dz1) at z
        j = 3 + 4 * i
        return v[j] + v[j + 1] * z[1] + v[j + 2] * z[2] + v[j + 3] * z[3]

    def finish(t, ref, z, v, lf, lg):
        lg = np.where(np.abs(lg) >= LG_MIN, lg, np.nan)
        return (_v(_reference(t, ref), [jet_value(v, i, z) for i in range(4)], gains) - lf) / lg

    def law_schedule(t, x, ref):
        z, v = at(np.asarray(x, dtype=float))
        return finish(t, ref, z, v, jet_value(v, 4, z), jet_value(v, 5, z))

    def law_nonlinear(t, x, ref):
        x = np.asarray(x, dtype=float)
        z, v = at(x)
        f, g = vector_fields(x)
        # F = T f + kappa, G = T g with T = dz/dx (system_findings._balancing_transform)
        F = [f[k], f[o] - v[1] * f[k], f[p_dot], f[o_dot] - v[1] * f[p_dot] - v[2] * x[p_dot] ** 2]
        G = [g[k], g[o] - v[1] * g[k], g[p_dot], g[o_dot] - v[1] * g[p_dot]]
        grad = [jet_value(v, 6, z), v[3 + 12 + 1], v[3 + 12 + 2], v[3 + 12 + 3]]
        lf = sum(grad[i] * F[i] for i in range(4))
        lg = sum(grad[i] * G[i] for i in range(4))
        return finish(t, ref, z, v, lf, lg)

    # linear: the Jacobian linearization at upright, in the original coordinates
    x0 = np.array([float(v) for v in system.spec.upright] + [0.0, 0.0])
    u0 = float(system.upright_trim)
    A0, b0 = numeric.linearization(x0, u0)
    at_upright = output_coefficients(system, [x0[k]])[0]
    slope0 = float(_coordinate_slope(system)(x0[0], x0[1]))  # exact (implicit differentiation)
    T0 = _balancing_transform(system, slope0)
    c0 = np.array(at_upright["c"]) @ T0  # dh/dx at upright (dc/dz1 multiplies z' = 0 there)
    rows = [c0]
    for _ in range(4):
        rows.append(rows[-1] @ A0)
    denominator = float(rows[3] @ b0)

    def law_linear(t, x, ref):
        dx = np.asarray(x, dtype=float) - (x0 if np.ndim(x) == 1 else x0[:, None])
        xi = [rows[i] @ dx for i in range(4)]
        return u0 + (_v(_reference(t, ref), xi, gains) - rows[4] @ dx) / denominator

    controllers = {
        "linear": Controller("linear", law_linear, "the Jacobian linearization at upright (linear.m)"),
        "schedule": Controller(
            "schedule",
            law_schedule,
            "phi1..phi4, L_f phi4 and L_g phi4 to first order in (x2, x3, x4), exact in x1 (schedule.m)",
        ),
        "nonlinear": Controller(
            "nonlinear",
            law_nonlinear,
            "phi1..phi4 to first order in (x2, x3, x4); L_f phi4 and L_g phi4 exact (Section 5)",
        ),
    }
    d = GenericDesign(system, tuple(poles), gains, (lo, hi), controllers, o_e=o_e, o_e1=o_e1)
    d.checks = [_pole_check(system, d, name, x0) for name in CONTROLLERS]
    return d


def closed_loop_jacobian(system, controller: Controller, x0, ref, step: float = 1e-6) -> np.ndarray:
    """d/dx of f(x) + g(x) u(0, x) at x0 by central differences (ref held: a regulation reference)."""
    n = 4
    J = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = step
        plus = system.numeric.rhs(x0 + e, controller.law(0.0, x0 + e, ref))
        minus = system.numeric.rhs(x0 - e, controller.law(0.0, x0 - e, ref))
        J[:, j] = (plus - minus) / (2 * step)
    return J


def _pole_check(system, d: GenericDesign, name: str, x0) -> dict:
    """The closed loop's eigenvalues at upright against the poles asked for (a verdict that can fail)."""
    k = system.q.index(system.manifold.parameter)
    ref = (0.0, 0.0, float(x0[k]))
    eig = np.linalg.eigvals(closed_loop_jacobian(system, d.controllers[name], x0, ref))
    eig = eig[np.lexsort((eig.imag, eig.real))]
    found = np.sort(np.poly(eig).real)
    wanted = np.sort(np.poly(np.array(d.poles, dtype=complex)).real)
    error = float(np.max(np.abs(np.poly(eig).real - np.poly(np.array(d.poles, dtype=complex)).real)))
    scale = float(np.max(np.abs(wanted)))
    ok = bool(np.all(np.isfinite(found)) and error <= POLE_TOL * scale)
    return {
        "id": f"synthesize.{name}.poles_at_upright",
        "ok": ok,
        "eigenvalues": [complex(v) for v in eig],
        "charpoly_error": error,
        "text": f"{name}: closed-loop eigenvalues at upright "
        + ", ".join(f"{v.real:.4g}{v.imag:+.3g}j" if abs(v.imag) > 1e-9 else f"{v.real:.4g}" for v in eig)
        + f" (characteristic polynomial off by {error:.2g}; wanted {', '.join(format_complex(p) for p in d.poles)})",
    }


def simulate(system, d: GenericDesign, name: str, x0=None, t_final: float = 10.0, dt: float = 0.02, ref=None) -> dict:
    """A closed-loop run of one controller from x0 (default: 0.2 off upright in the manifold parameter).

    Parameters
    ----------
    system : LagrangianSystem
    d : GenericDesign
    name : str
        ``"linear"``, ``"schedule"`` or ``"nonlinear"``.
    x0 : array_like, shape (4,), optional
        Initial state (q1, q2, q1', q2').
    t_final, dt : float
        Length of the run and the output step [s].
    ref : tuple, optional
        (amplitude, omega, offset) of y_d = amplitude sin(omega t) + offset; regulation to upright by default.

    Returns
    -------
    dict
        ``t``, ``x`` (4 x n), ``u``, ``status`` ("ok", "diverged", "left the domain": the manifold parameter
        left the design interval, or the law became undefined) and ``t_end``.
    """
    from scipy.integrate import solve_ivp

    k = system.q.index(system.manifold.parameter)
    up = np.array([float(v) for v in system.spec.upright] + [0.0, 0.0])
    if x0 is None:
        x0 = up.copy()
        x0[k] += 0.2
    x0 = np.asarray(x0, dtype=float)
    if ref is None:
        ref = (0.0, 0.0, float(up[k]))
    law = d.controllers[name].law
    bound = 1e3 * (1.0 + float(np.max(np.abs(x0))))

    def rhs(t, x):
        u = law(t, x, ref)
        if not math.isfinite(u):
            return np.full(4, np.nan)
        return system.numeric.rhs(x, u)

    def undefined(t, x):
        return 1.0 if math.isfinite(law(t, x, ref)) else -1.0

    def escaped(t, x):
        return bound - float(np.max(np.abs(x)))

    undefined.terminal = escaped.terminal = True
    if not math.isfinite(law(0.0, x0, ref)):  # the law is undefined at the start (events see only changes)
        return {
            "t": np.array([0.0]),
            "x": x0[:, None],
            "u": np.array([math.nan]),
            "status": "left the domain",
            "t_end": 0.0,
        }
    t_eval = np.arange(0.0, t_final + dt / 2, dt)
    sol = solve_ivp(rhs, (0.0, t_final), x0, t_eval=t_eval, rtol=1e-9, atol=1e-11, events=(undefined, escaped))
    status = "ok"
    if sol.t_events[0].size:
        status = "left the domain"
    elif sol.t_events[1].size or not sol.success:
        status = "diverged"
    u = np.array([law(t, sol.y[:, i], ref) for i, t in enumerate(sol.t)])
    return {"t": sol.t, "x": sol.y, "u": u, "status": status, "t_end": float(sol.t[-1]) if sol.t.size else 0.0}


# ------------------------------------------------------------------------------ region of attraction

STEP = 0.01  # s, the fixed step of the batch integrator (classical Runge-Kutta), checked against STEP / 2
CONVERGED, UNDECIDED, DIVERGED = 1, 0, -1


def default_window(system) -> tuple[float, float, float, float]:
    """upright +- 1 in each coordinate: (q1 min, q1 max, q2 min, q2 max)."""
    q1, q2 = (float(v) for v in system.spec.upright)
    return (q1 - 1.0, q1 + 1.0, q2 - 1.0, q2 + 1.0)


def roa_grid(system, d: GenericDesign, name: str, *, window=None, points: int = 21, step: float = STEP):
    """The region of attraction on a grid (see ``_roa_runs``), checked against a run at half the step.

    A point whose class differs between ``step`` and ``step / 2`` is counted undecided: the area counts
    only points that converge at both steps, so a too-coarse step cannot enlarge it. ``step_changed`` says
    how many points that was.
    """
    window = default_window(system) if window is None else tuple(window)
    coarse = _roa_runs(system, d, name, window=window, points=points, step=step)
    fine = _roa_runs(system, d, name, window=window, points=points, step=step / 2)
    changed = coarse["status"] != fine["status"]
    status = np.where(changed, UNDECIDED, fine["status"])
    cell = (coarse["q1"][1] - coarse["q1"][0]) * (coarse["q2"][1] - coarse["q2"][0])
    counts = {s: int(np.sum(status == v)) for s, v in (("converged", 1), ("undecided", 0), ("diverged", -1))}
    return {
        "q1": coarse["q1"],
        "q2": coarse["q2"],
        "status": status,
        "area": counts["converged"] * cell,
        "counts": counts,
        "window": list(window),
        "step": step,
        "step_changed": int(np.sum(changed)),
    }


def _roa_runs(system, d: GenericDesign, name: str, *, window, points: int, step: float):
    """The slice q' = 0 of the region of attraction of upright under one controller, on a grid.

    Every state of an N x N grid of (q1, q2) over ``window`` = (q1 min, q1 max, q2 min, q2 max), at rest, is run for HORIZON seconds with y_d = the upright value of the
    manifold parameter, all at once with classical Runge-Kutta at a fixed ``step``. A run is diverged when a
    coordinate leaves upright by GUARD or more, or the law becomes undefined (outside the design interval,
    L_g phi4 = 0, non-finite), converged when it is within CONVERGED_TOL of upright at the end, undecided
    otherwise (the acrobot stage's criterion).

    Returns
    -------
    dict
        ``q1``, ``q2`` (the grid's axes), ``status`` (N x N, rows along q2: 1 converged, 0 undecided,
        -1 diverged), ``area`` (converged cells times the cell area, in the coordinates' units squared)
        and ``counts``.
    """
    k = system.q.index(system.manifold.parameter)
    up = np.array([float(v) for v in system.spec.upright] + [0.0, 0.0])
    a1 = np.linspace(window[0], window[1], points)
    a2 = np.linspace(window[2], window[3], points)
    Q1, Q2 = np.meshgrid(a1, a2)
    x = np.zeros((4, Q1.size))
    x[0], x[1] = Q1.ravel(), Q2.ravel()
    ref = (0.0, 0.0, float(up[k]))
    law = d.controllers[name].law
    fields = _vector_fields(system)
    alive = np.ones(Q1.size, dtype=bool)

    def rhs(t, x):
        f, g = fields(x)
        return f + g * law(t, x, ref)

    steps = int(round(HORIZON / step))
    for i in range(steps):
        t = i * step
        live = np.flatnonzero(alive)
        if live.size == 0:
            break
        y = x[:, live]
        with np.errstate(all="ignore"):
            k1 = rhs(t, y)
            k2 = rhs(t + step / 2, y + step / 2 * k1)
            k3 = rhs(t + step / 2, y + step / 2 * k2)
            k4 = rhs(t + step, y + step * k3)
            y = y + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            off = np.abs(y[:2] - up[:2, None]).max(axis=0)
        x[:, live] = y
        alive[live] = np.all(np.isfinite(y), axis=0) & (off < GUARD)
    with np.errstate(all="ignore"):
        final = np.where(alive, np.abs(x - up[:, None]).max(axis=0), np.inf)
    status = np.where(alive, np.where(final < CONVERGED_TOL, CONVERGED, UNDECIDED), DIVERGED)
    status = status.reshape(Q1.shape)
    cell = (a1[1] - a1[0]) * (a2[1] - a2[0])
    counts = {s: int(np.sum(status == v)) for s, v in (("converged", 1), ("undecided", 0), ("diverged", -1))}
    return {"q1": a1, "q2": a2, "status": status, "area": counts["converged"] * cell, "counts": counts}
