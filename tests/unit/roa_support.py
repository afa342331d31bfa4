"""Shared helpers for the roa / integrate tests: toy closed loops with closed-form answers, and the
balanced synthesize artifact computed once per test process."""

from __future__ import annotations

import math

# A decoupled toy closed loop whose region of attraction is known in closed form:
#   theta_k' = -theta_k + theta_k^3 / r^2  (k = 1, 2),   velocities' = -velocities.
# With z = 1/theta^2: z' = 2 z - 2/r^2, so z(t) = 1/r^2 + (z0 - 1/r^2) e^{2t}: for |theta0| < r the
# state decays, for |theta0| > r it blows up in finite time (and meets the |theta| >= 3 guard).
TOY_R = 0.5

TOY_SOURCE = f"""
import math

R2 = {TOY_R!r} * {TOY_R!r}


def output(x):
    return x[0]


def control(t, x, ref):
    return 0.0


def rhs(t, x, ref, out):
    u = control(t, x, ref)
    out[0] = -x[0] + x[0] * x[0] * x[0] / R2 + u
    out[1] = -x[1] + x[1] * x[1] * x[1] / R2
    out[2] = -x[2]
    out[3] = -x[3]
"""


def toy_theta(theta0: float, t: float, r: float = TOY_R) -> float:
    """Closed-form solution of theta' = -theta + theta^3/r^2 (while it exists)."""
    if theta0 == 0.0:
        return 0.0
    z = 1.0 / r**2 + (1.0 / theta0**2 - 1.0 / r**2) * math.exp(2.0 * t)
    return math.copysign(1.0 / math.sqrt(z), theta0)


def toy_converged_bound(horizon: float = 10.0, tol: float = 1e-3, r: float = TOY_R) -> float:
    """|theta0| below which |theta(horizon)| < tol: z(T) > 1/tol^2  <=>  1/theta0^2 > 1/r^2 + (1/tol^2 - 1/r^2) e^{-2T}."""
    return 1.0 / math.sqrt(1.0 / r**2 + (1.0 / tol**2 - 1.0 / r**2) * math.exp(-2.0 * horizon))


# A linear closed loop with a closed-form solution: two damped oscillators
#   theta_k'' = -w^2 theta_k - 2 zeta w theta_k',  w = 2, zeta = 0.3 (x = (theta1, theta2, theta1', theta2')).
OSC_SOURCE = """
import math


def output(x):
    return x[0]


def control(t, x, ref):
    return -ref[3] * x[0] - ref[4] * x[2]


def rhs(t, x, ref, out):
    out[0] = x[2]
    out[1] = x[3]
    out[2] = control(t, x, ref)
    out[3] = -ref[3] * x[1] - ref[4] * x[3]
"""
OSC_W = 2.0
OSC_ZETA = 0.3
OSC_REF = [0.0, 1.0, 0.0, OSC_W**2, 2 * OSC_ZETA * OSC_W, 0.0, 0.0]


def osc_position(p0: float, t: float, w: float = OSC_W, zeta: float = OSC_ZETA) -> float:
    """Underdamped oscillator from (p0, 0): p(t) = p0 e^{-zeta w t} (cos wd t + zeta w / wd sin wd t)."""
    wd = w * math.sqrt(1 - zeta**2)
    return p0 * math.exp(-zeta * w * t) * (math.cos(wd * t) + zeta * w / wd * math.sin(wd * t))


_SYNTH: dict = {}


def balanced_synth(results_dir=None) -> dict:
    """The synthesize artifact for the balanced parameters, computed once per test process.

    ``results_dir`` (e.g. pytest's cache folder) lets runs reuse it across sessions; the pipeline's
    key check recomputes it whenever the code or parameters changed.
    """
    if "balanced" not in _SYNTH:
        import tempfile
        from pathlib import Path

        from acrobotctl.config import load_params
        from acrobotctl.pipeline import Runner, Store

        folder = Path(results_dir) if results_dir else Path(tempfile.mkdtemp(prefix="acrobotctl-roa-tests-"))
        runner = Runner(params=load_params("balanced"), store=Store(folder, "balanced"))
        _SYNTH["balanced"] = runner.run("synthesize", {})
        _SYNTH["folder"] = folder
    return _SYNTH["balanced"]


def synth_results_folder():
    """Where balanced_synth() stored its artifacts (results/<params> layout)."""
    return _SYNTH["folder"]


def results_dir_for(request):
    """pytest's cache folder for the shared synthesize artifact (None without the cache plugin)."""
    cache = getattr(request.config, "cache", None)
    return cache.mkdir("acrobotctl-roa-results") if cache is not None else None
