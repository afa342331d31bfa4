"""Batch closed-loop integration: Dormand-Prince 5(4) with scipy RK45's error control, compiled with numba.

Why this exists
---------------
The region of attraction takes thousands to millions of 10 s closed-loop runs. A loop over
``scipy.integrate.solve_ivp`` spends almost all its time in Python overhead (~100 us per step);
here the whole step loop, the controller and the acrobot dynamics are one compiled function,
and a ``prange`` spreads the trajectories over the cores.

What is the same as scipy's RK45 (scipy/integrate/_ivp/rk.py, common.py)
-------------------------------------------------------------------------
* the Dormand-Prince 5(4) tableau (C, A, B, E) and the quartic dense output P (Shampine);
* the initial step ``select_initial_step`` (Hairer-Norsett-Wanner II.4, order 4);
* the error norm: RMS of ``h K^T E / (atol + rtol max(|y|, |y_new|))``;
* the step-size update: safety 0.9, exponent -1/5, factor clipped to [0.2, 10], no growth
  right after a rejection, minimum step ``10 |nextafter(t, inf) - t|``, last step cut to land on
  ``t_final``; ``max_step`` is unbounded, as scipy's default.
Every trajectory has its own step size. Given the same right-hand side this reproduces scipy's
step sequence up to floating-point summation order (tested).

What is added
-------------
* An early exit per trajectory (``status``):
  0 ``STATUS_FINISHED`` reached t_final;
  1 ``STATUS_GUARD`` |theta1| >= guard or |theta2| >= guard at an accepted step (attraction.m's
    ``if(fabs(x1) > 3 || fabs(x2) > 3) exit(3)``, with >= as the issue states it);
  2 ``STATUS_NONFINITE`` the derivative at the initial state is not finite (a singular control
    law); later NaNs are rejected by the error control as scipy does, ending in
  3 ``STATUS_STEP_UNDERFLOW`` (scipy's "Required step size is less than spacing between numbers");
  4 ``STATUS_MAX_STEPS`` more than ``max_steps`` accepted steps (scipy has no such limit and could
    loop for ever on a NaN initial derivative; this bound is never reached by a sane run).
* States at requested sample times from the dense output (NaN after an early exit).

How the controller gets inside the loop
---------------------------------------
``closed_loop_source`` (acrobotctl.stages.controller) is plain Python using ``math`` and scalar
arithmetic. The integrator template below is appended to it and the whole text is written to a
content-addressed module file in the JIT cache folder, imported, and its functions compiled with
``@njit(cache=True)``. So each closed loop gets its own specialised, fully inlined integrator,
and the compiled machine code is cached on disk next to that file (numba keys the cache on the
file's path and timestamp; the file name is the sha256 of its text, so a stale cache cannot be
picked up). A first-class-function design (one generic kernel, ``rhs`` passed as an argument) was
measured as well: see benchmarks/README.md for why the specialised module won.
"""

from __future__ import annotations

import hashlib
import importlib.util
import math
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

STATUS_FINISHED = 0
STATUS_GUARD = 1
STATUS_NONFINITE = 2
STATUS_STEP_UNDERFLOW = 3
STATUS_MAX_STEPS = 4
STATUS_NAMES = {
    STATUS_FINISHED: "finished",
    STATUS_GUARD: "guard",
    STATUS_NONFINITE: "nonfinite",
    STATUS_STEP_UNDERFLOW: "step-underflow",
    STATUS_MAX_STEPS: "max-steps",
}

# Increase when the template changes in a way that must not reuse old module files (their names
# already change with the text; this is for readers of the cache folder).
KERNEL_VERSION = 1

DEFAULT_RTOL = 1e-8
DEFAULT_ATOL = 1e-10
DEFAULT_GUARD = 3.0
DEFAULT_MAX_STEPS = 1_000_000

# Dormand-Prince 5(4): the coefficients of scipy's RK45, spelled out for the template below.
_RK45_TABLEAU = '''
_C2 = 1.0 / 5.0
_C3 = 3.0 / 10.0
_C4 = 4.0 / 5.0
_C5 = 8.0 / 9.0
_A21 = 1.0 / 5.0
_A31 = 3.0 / 40.0
_A32 = 9.0 / 40.0
_A41 = 44.0 / 45.0
_A42 = -56.0 / 15.0
_A43 = 32.0 / 9.0
_A51 = 19372.0 / 6561.0
_A52 = -25360.0 / 2187.0
_A53 = 64448.0 / 6561.0
_A54 = -212.0 / 729.0
_A61 = 9017.0 / 3168.0
_A62 = -355.0 / 33.0
_A63 = 46732.0 / 5247.0
_A64 = 49.0 / 176.0
_A65 = -5103.0 / 18656.0
_B1 = 35.0 / 384.0
_B3 = 500.0 / 1113.0
_B4 = 125.0 / 192.0
_B5 = -2187.0 / 6784.0
_B6 = 11.0 / 84.0
_E1 = -71.0 / 57600.0
_E3 = 71.0 / 16695.0
_E4 = -71.0 / 1920.0
_E5 = 17253.0 / 339200.0
_E6 = -22.0 / 525.0
_E7 = 1.0 / 40.0
_P = np.array([
    [1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0, -12715105075.0 / 11282082432.0],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0, 87487479700.0 / 32700410799.0],
    [0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0, -10690763975.0 / 1880347072.0],
    [0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0, 701980252875.0 / 199316789632.0],
    [0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0, -1453857185.0 / 822651844.0],
    [0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0],
])
'''

# The integrator, appended to the closed-loop source. It uses only rhs(t, x, ref, out).
# Local 4-vectors are explicit arrays; the loops over the 4 states are unrolled by LLVM.
_KERNEL_TEMPLATE = '''
# ---- acrobotctl.integrate kernel v{version} (generated; do not edit) ----
import math
import numpy as np
from numba import njit as _njit, prange as _prange

control = _njit(cache=True, nogil=True)(control)
output = _njit(cache=True, nogil=True)(output)
rhs = _njit(cache=True, nogil=True)(rhs)
{tableau}

@_njit(cache=True, nogil=True)
def _rms_scaled(v, scale):
    s = 0.0
    for j in range(4):
        r = v[j] / scale[j]
        s += r * r
    return math.sqrt(s / 4.0)


@_njit(cache=True, nogil=True)
def _trajectory(x0, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps, y, samples_out):
    """One trajectory; returns (status, t_end, n_accepted, n_rejected); y (4,) ends as the state at
    t_end, samples_out (n_samples, 4) holds the dense-output samples (NaN after an early exit)."""
    y_new = np.empty(4)
    tmp = np.empty(4)
    scale = np.empty(4)
    err = np.empty(4)
    K = np.empty((7, 4))
    f = np.empty(4)
    f1 = np.empty(4)
    for j in range(4):
        y[j] = x0[j]
    n_samples = sample_times.shape[0]
    for s in range(n_samples):
        for j in range(4):
            samples_out[s, j] = np.nan
    k_sample = 0
    t = t0
    # Samples at (or before) t0 are the initial state.
    while k_sample < n_samples and sample_times[k_sample] <= t0:
        for j in range(4):
            samples_out[k_sample, j] = y[j]
        k_sample += 1
    if abs(y[0]) >= guard or abs(y[1]) >= guard:
        return 1, t, 0, 0
    rhs(t, y, ref, f)
    for j in range(4):
        if not math.isfinite(f[j]) or not math.isfinite(y[j]):
            return 2, t, 0, 0
    # select_initial_step (scipy common.py), error estimator order 4.
    interval = abs(t_final - t0)
    if interval == 0.0:
        return 0, t, 0, 0
    for j in range(4):
        scale[j] = atol + abs(y[j]) * rtol
    d0 = _rms_scaled(y, scale)
    d1 = _rms_scaled(f, scale)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, interval)
    for j in range(4):
        tmp[j] = y[j] + h0 * f[j]
    rhs(t0 + h0, tmp, ref, f1)
    for j in range(4):
        err[j] = f1[j] - f[j]
    d2 = _rms_scaled(err, scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    h_abs = min(100.0 * h0, h1, interval)
    if not (h_abs == h_abs):
        return 2, t, 0, 0
    n_acc = 0
    n_rej = 0
    while t < t_final:
        if n_acc >= max_steps:
            return 4, t, n_acc, n_rej
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return 3, t, n_acc, n_rej
            t_new = t + h_abs
            if t_new - t_final > 0.0:
                t_new = t_final
            h = t_new - t
            h_abs = abs(h)
            for j in range(4):
                K[0, j] = f[j]
                tmp[j] = y[j] + h * (_A21 * K[0, j])
            rhs(t + _C2 * h, tmp, ref, K[1])
            for j in range(4):
                tmp[j] = y[j] + h * (_A31 * K[0, j] + _A32 * K[1, j])
            rhs(t + _C3 * h, tmp, ref, K[2])
            for j in range(4):
                tmp[j] = y[j] + h * (_A41 * K[0, j] + _A42 * K[1, j] + _A43 * K[2, j])
            rhs(t + _C4 * h, tmp, ref, K[3])
            for j in range(4):
                tmp[j] = y[j] + h * (_A51 * K[0, j] + _A52 * K[1, j] + _A53 * K[2, j] + _A54 * K[3, j])
            rhs(t + _C5 * h, tmp, ref, K[4])
            for j in range(4):
                tmp[j] = y[j] + h * (_A61 * K[0, j] + _A62 * K[1, j] + _A63 * K[2, j] + _A64 * K[3, j]
                                     + _A65 * K[4, j])
            rhs(t + h, tmp, ref, K[5])
            for j in range(4):
                y_new[j] = y[j] + h * (_B1 * K[0, j] + _B3 * K[2, j] + _B4 * K[3, j] + _B5 * K[4, j]
                                       + _B6 * K[5, j])
            rhs(t + h, y_new, ref, K[6])
            for j in range(4):
                scale[j] = atol + max(abs(y[j]), abs(y_new[j])) * rtol
                err[j] = h * (_E1 * K[0, j] + _E3 * K[2, j] + _E4 * K[3, j] + _E5 * K[4, j]
                              + _E6 * K[5, j] + _E7 * K[6, j])
            error_norm = _rms_scaled(err, scale)
            if error_norm < 1.0:
                if error_norm == 0.0:
                    factor = 10.0
                else:
                    factor = min(10.0, 0.9 * error_norm ** (-0.2))
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            # A NaN error norm (a singular control law inside the step) also lands here; Python's
            # max(0.2, nan) is 0.2, so shrink by 0.2 as scipy does.
            shrink = 0.9 * error_norm ** (-0.2)
            if not (shrink > 0.2):
                shrink = 0.2
            h_abs *= shrink
            rejected = True
            n_rej += 1
        # Dense output for the sample times in (t, t_new]: y_old + h Q p(x), Q = K^T P.
        while k_sample < n_samples and sample_times[k_sample] <= t_new:
            xs = (sample_times[k_sample] - t) / h
            for j in range(4):
                acc = 0.0
                p = 1.0
                for m in range(4):
                    p *= xs
                    q = 0.0
                    for r in range(7):
                        q += K[r, j] * _P[r, m]
                    acc += q * p
                samples_out[k_sample, j] = y[j] + h * acc
            k_sample += 1
        t = t_new
        for j in range(4):
            y[j] = y_new[j]
            f[j] = K[6, j]
        n_acc += 1
        if abs(y[0]) >= guard or abs(y[1]) >= guard:
            return 1, t, n_acc, n_rej
    return 0, t, n_acc, n_rej


@_njit(cache=True, parallel=True)
def integrate_batch(x0s, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps, n_chunks,
                    x_final, status, t_end, n_accepted, n_rejected, samples):
    """All trajectories; chunk c takes rows c, c + n_chunks, ... (interleaved, so the early exits
    of a contiguous block of diverging initial conditions do not all land on one core)."""
    n = x0s.shape[0]
    for c in _prange(n_chunks):
        for i in range(c, n, n_chunks):
            st, te, na, nr = _trajectory(x0s[i], ref, t0, t_final, rtol, atol, guard, sample_times,
                                         max_steps, x_final[i], samples[i])
            status[i] = st
            t_end[i] = te
            n_accepted[i] = na
            n_rejected[i] = nr
'''


def _kernel_text(closed_loop_source: str) -> str:
    return (closed_loop_source.rstrip("\n") + "\n\n"
            + _KERNEL_TEMPLATE.format(version=KERNEL_VERSION, tableau=_RK45_TABLEAU))


def jit_cache_dir() -> Path:
    """Where generated kernel modules and numba's compiled code live.

    ``$ACROBOTCTL_JIT_CACHE`` if set, else ``$XDG_CACHE_HOME/acrobotctl/jit`` (``~/.cache/...``);
    a per-user temporary folder when that cannot be created.
    """
    env = os.environ.get("ACROBOTCTL_JIT_CACHE")
    if env:
        candidates = [Path(env)]
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        candidates = [Path(base) / "acrobotctl" / "jit"]
    candidates.append(Path(tempfile.gettempdir()) / f"acrobotctl-jit-{os.getuid() if hasattr(os, 'getuid') else 'user'}")
    for folder in candidates:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if os.access(folder, os.W_OK):
                return folder
        except OSError:
            continue
    raise OSError("no writable folder for the JIT cache (set ACROBOTCTL_JIT_CACHE)")


def _write_module(text: str) -> Path:
    """The content-addressed module file for this text; written once (atomically), never rewritten,
    because numba's on-disk cache is keyed on the file's timestamp."""
    digest = hashlib.sha256(text.encode()).hexdigest()[:24]
    folder = jit_cache_dir()
    path = folder / f"acl_{digest}.py"
    if path.exists():
        try:
            if path.read_text(encoding="utf-8") == text:
                return path
        except OSError:
            pass
    fd, tmp = tempfile.mkstemp(prefix=".acl_", suffix=".tmp", dir=folder)
    with os.fdopen(fd, "w", encoding="utf-8") as fh:
        fh.write(text)
    os.replace(tmp, path)
    return path


def numba_available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        return False
    return True


def set_workers(workers: int | None) -> int:
    """Set numba's thread count (None: all cores numba was started with); returns the count used.

    numba cannot go above NUMBA_NUM_THREADS, fixed when numba is first imported; the CLI sets
    that variable before importing numba when ``--workers`` asks for more than the cores.
    """
    import numba

    limit = numba.config.NUMBA_NUM_THREADS
    n = limit if workers is None else int(workers)
    if n < 1:
        raise ValueError(f"workers must be >= 1; got {workers}")
    n = min(n, limit)
    numba.set_num_threads(n)
    return n


@dataclass(frozen=True)
class BatchResult:
    """Final states and exit codes of a batch of closed-loop trajectories.

    x_final : ndarray (n, 4)     state at t_end
    status : ndarray (n,) int    STATUS_* codes (0 finished, 1 guard, 2 nonfinite, 3 step underflow, 4 max steps)
    t_end : ndarray (n,)         time of the last accepted step
    samples : ndarray (n, m, 4)  states at sample_times (dense output), NaN after an early exit
    sample_times : ndarray (m,)
    n_accepted, n_rejected : ndarray (n,) int   step counts (n_fev = 6 (accepted + rejected) + 2)
    seconds : float              wall time of the call (not compilation)
    """

    x_final: np.ndarray
    status: np.ndarray
    t_end: np.ndarray
    samples: np.ndarray
    sample_times: np.ndarray
    n_accepted: np.ndarray
    n_rejected: np.ndarray
    seconds: float


class BatchIntegrator:
    """The compiled integrator for one closed-loop source.

    ``integrate(x0s, ref=..., t_final=...)`` runs all rows of ``x0s`` (n, 4). Compilation happens on
    the first call (or ``compile()``), from numba's disk cache when the same source was compiled
    before; ``compile_seconds`` says how long it took.
    """

    def __init__(self, closed_loop_source: str):
        self.source = closed_loop_source
        self.text = _kernel_text(closed_loop_source)
        self.path = _write_module(self.text)
        name = self.path.stem
        spec = importlib.util.spec_from_file_location(name, self.path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        self.module = module
        self.compile_seconds: float | None = None

    @property
    def rhs(self) -> Callable:
        """The compiled rhs(t, x, ref, out) (callable from Python)."""
        return self.module.rhs

    def compile(self) -> float:
        """Compile (or load from the disk cache) with a tiny batch; returns the seconds it took."""
        if self.compile_seconds is None:
            started = time.perf_counter()
            self._run(np.zeros((1, 4)), np.zeros(7), 0.0, 1e-3, DEFAULT_RTOL, DEFAULT_ATOL, DEFAULT_GUARD,
                      np.zeros(0), 10)
            self.compile_seconds = time.perf_counter() - started
        return self.compile_seconds

    def _run(self, x0s, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps):
        import numba

        n = x0s.shape[0]
        m = sample_times.shape[0]
        x_final = np.empty((n, 4))
        status = np.empty(n, dtype=np.int64)
        t_end = np.empty(n)
        n_acc = np.empty(n, dtype=np.int64)
        n_rej = np.empty(n, dtype=np.int64)
        samples = np.empty((n, m, 4))
        # A few chunks per thread: interleaved rows balance early exits; more chunks than rows is useless.
        n_chunks = max(1, min(n, 4 * numba.get_num_threads()))
        self.module.integrate_batch(x0s, ref, float(t0), float(t_final), float(rtol), float(atol), float(guard),
                                    sample_times, int(max_steps), n_chunks,
                                    x_final, status, t_end, n_acc, n_rej, samples)
        return x_final, status, t_end, samples, n_acc, n_rej

    def integrate(self, x0s, *, ref: Sequence[float], t_final: float, t0: float = 0.0,
                  rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL, guard: float = DEFAULT_GUARD,
                  sample_times: Sequence[float] = (), max_steps: int = DEFAULT_MAX_STEPS) -> BatchResult:
        """Integrate every row of ``x0s`` (n, 4) from t0 to t_final with reference ``ref`` (7,)."""
        x0s = np.ascontiguousarray(np.atleast_2d(np.asarray(x0s, dtype=float)))
        if x0s.ndim != 2 or x0s.shape[1] != 4:
            raise ValueError(f"x0s must have shape (n, 4); got {x0s.shape}")
        ref = np.ascontiguousarray(np.asarray(ref, dtype=float).ravel())
        st = np.ascontiguousarray(np.sort(np.asarray(sample_times, dtype=float).ravel()))
        if not (t_final > t0):
            raise ValueError(f"t_final must be > t0; got t0={t0}, t_final={t_final}")
        if not (rtol > 0 and atol > 0):
            raise ValueError(f"rtol and atol must be positive; got rtol={rtol}, atol={atol}")
        self.compile()
        started = time.perf_counter()
        x_final, status, t_end, samples, n_acc, n_rej = self._run(x0s, ref, t0, t_final, rtol, atol, guard, st,
                                                                  max_steps)
        return BatchResult(x_final=x_final, status=status, t_end=t_end, samples=samples, sample_times=st,
                           n_accepted=n_acc, n_rejected=n_rej, seconds=time.perf_counter() - started)


_INTEGRATORS: dict[str, BatchIntegrator] = {}


def batch_integrator(closed_loop_source: str) -> BatchIntegrator:
    """The (process-wide memoised) compiled integrator for a closed-loop source."""
    key = hashlib.sha256(closed_loop_source.encode()).hexdigest()
    if key not in _INTEGRATORS:
        _INTEGRATORS[key] = BatchIntegrator(closed_loop_source)
    return _INTEGRATORS[key]


# ------------------------------------------------------------------ the solve_ivp reference

def python_closed_loop(closed_loop_source: str) -> dict[str, Callable]:
    """exec the source as plain Python: {'control', 'output', 'rhs'} (for reference runs)."""
    namespace: dict = {"__name__": "acrobotctl_closed_loop_reference"}
    exec(compile(closed_loop_source, "<closed-loop>", "exec"), namespace)
    return {k: namespace[k] for k in ("control", "output", "rhs")}


def solve_ivp_trajectory(rhs: Callable, x0, *, ref, t_final: float, t0: float = 0.0, rtol: float = DEFAULT_RTOL,
                         atol: float = DEFAULT_ATOL, guard: float = DEFAULT_GUARD, method: str = "RK45",
                         sample_times: Sequence[float] = ()):
    """One trajectory with scipy's solve_ivp and the same exit criterion as the batch integrator.

    Returns (x_final, status, t_end, samples (m, 4)). The guard is checked at accepted steps (as the
    batch integrator does) by stepping the solver object; samples come from its dense output.
    """
    from scipy.integrate import DOP853, RK45

    solver_cls = {"RK45": RK45, "DOP853": DOP853}[method]
    ref_arr = np.asarray(ref, dtype=float)
    out = np.empty(4)

    def fun(t, x):
        rhs(t, x, ref_arr, out)
        return out.copy()

    x0 = np.asarray(x0, dtype=float)
    st = np.sort(np.asarray(sample_times, dtype=float).ravel())
    samples = np.full((st.size, 4), np.nan)
    k = 0
    while k < st.size and st[k] <= t0:
        samples[k] = x0
        k += 1
    if abs(x0[0]) >= guard or abs(x0[1]) >= guard:
        return x0.copy(), STATUS_GUARD, t0, samples
    f0 = fun(t0, x0)
    if not np.all(np.isfinite(f0)):
        return x0.copy(), STATUS_NONFINITE, t0, samples
    solver = solver_cls(fun, t0, x0, t_final, rtol=rtol, atol=atol)
    while solver.status == "running":
        message = solver.step()
        if solver.status == "failed":
            return solver.y.copy(), STATUS_STEP_UNDERFLOW, solver.t, samples
        if k < st.size and st[k] <= solver.t:
            dense = solver.dense_output()
            while k < st.size and st[k] <= solver.t:
                samples[k] = dense(st[k])
                k += 1
        y = solver.y
        if abs(y[0]) >= guard or abs(y[1]) >= guard:
            return y.copy(), STATUS_GUARD, solver.t, samples
        del message
    return solver.y.copy(), STATUS_FINISHED, solver.t, samples
