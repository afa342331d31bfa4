"""Batch closed-loop integration: Dormand-Prince 5(4) with scipy RK45's error control, compiled with numba.

Why this exists
---------------
The region of attraction takes thousands to millions of 10 s closed-loop runs. A loop over
``scipy.integrate.solve_ivp`` spends almost all its time in Python overhead (~100 us per step);
here the whole step loop, the controller and the acrobot dynamics are compiled, and the
trajectories are spread over the cores (threads running the GIL-free kernel on interleaved sets).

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
    ``if(fabs(x1) > 3 || fabs(x2) > 3) exit(3)``, with >= at the guard);
  2 ``STATUS_NONFINITE`` the derivative at the initial state is not finite (a singular control
    law); later NaNs are rejected by the error control as scipy does, ending in
  3 ``STATUS_STEP_UNDERFLOW`` (scipy's "Required step size is less than spacing between numbers");
  4 ``STATUS_MAX_STEPS`` more than ``max_steps`` accepted steps (scipy has no such limit and could
    loop for ever on a NaN initial derivative; this bound is never reached by a sane run).
* States at requested sample times from the dense output (NaN after an early exit).

How the controller gets inside the loop
---------------------------------------
``closed_loop_source`` (acrobotctl.model.controllers) is plain Python using ``math`` and scalar
arithmetic. A short footer is appended that compiles its ``control``, ``output`` and ``rhs`` with
``numba.njit(cache=True)``, ``rhs`` with the fixed signature ``RHS_SIG``; the text is written to a
content-addressed module file in the JIT cache folder (:func:`jit_cache_dir`) and imported, so
numba's disk cache (keyed on the file's path and timestamp; the file name is the sha256 of its
text, so a stale entry cannot be picked up) keeps the compiled rhs between processes. The step
loop itself lives in :mod:`acrobotctl.integrate_kernel`, compiled once per machine, and receives
``rhs`` as a first-class function (a function pointer). Measured on this 2-core machine: the
specialised alternative (the whole integrator generated and compiled per closed loop, rhs
inlined) ran the 101 x 101 grid no faster (0.39 vs 0.26 s linear, 3.29 vs 3.32 s nonlinear,
same load) but cost ~4 s of compilation per controller instead of ~0.3-0.9 s.

The compiled code uses numba's ``error_model="numpy"``: a division by zero or a math domain error
in a control law gives inf/NaN (then the error control rejects the step) instead of raising; the
scipy reference maps Python's ZeroDivisionError/ValueError/OverflowError to NaN the same way.

Threads and batches
-------------------
:func:`set_workers` sets the thread count (default: the cores this process may use); it never
changes a result. :func:`integrate_many` runs several closed loops' batches in one call.
``BatchIntegrator(src, backend="scipy")`` is the same contract as a Python loop over scipy's RK45,
used automatically when numba cannot be imported.
"""

from __future__ import annotations

import hashlib
import importlib.util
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

# Appended to the closed-loop source: compile its functions with numba, rhs with the kernel's
# fixed signature (eagerly, so it can be passed as a function pointer; cached on disk).
_FOOTER = """

# ---- acrobotctl.integrate footer v{version} (generated; do not edit) ----
from numba import njit as _njit
from acrobotctl.integrate_kernel import RHS_SIG as _RHS_SIG

control = _njit(cache=True, nogil=True, error_model="numpy")(control)
output = _njit(cache=True, nogil=True, error_model="numpy")(output)
rhs = _njit(_RHS_SIG, cache=True, nogil=True, error_model="numpy")(rhs)
"""


def _kernel_text(closed_loop_source: str) -> str:
    return closed_loop_source.rstrip("\n") + "\n" + _FOOTER.format(version=KERNEL_VERSION)


def jit_cache_dir() -> Path:
    """Where generated kernel modules and numba's compiled code live.

    ``$ACROBOTCTL_JIT_CACHE`` if set, else ``$XDG_CACHE_HOME/acrobotctl/jit`` (``~/.cache/...``);
    a per-user temporary folder when that cannot be created.

    Returns
    -------
    Path
        A writable folder (created if needed).

    Raises
    ------
    OSError
        When neither folder can be created or written.
    """
    env = os.environ.get("ACROBOTCTL_JIT_CACHE")
    if env:
        candidates = [Path(env)]
    else:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        candidates = [Path(base) / "acrobotctl" / "jit"]
    candidates.append(
        Path(tempfile.gettempdir()) / f"acrobotctl-jit-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
    )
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
    import numba

    # The numba and Python versions are part of the name: two environments sharing the cache folder
    # (a CI virtualenv beside a developer's) would otherwise overwrite each other's cache index.
    tag = f"numba {numba.__version__} python {sys.version_info[:3]}\n"
    digest = hashlib.sha256((tag + text).encode()).hexdigest()[:24]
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
    """Whether numba can be imported.

    Returns
    -------
    bool
    """
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        return False
    return True


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


_WORKERS: list[int] = []  # empty: default_workers()


def set_workers(workers: int | None) -> int:
    """Set the number of integrator threads (None: all cores); returns the count in force.

    The compiled kernel releases the GIL; this many threads run disjoint, interleaved sets of
    trajectories. The count never changes a result (each trajectory is computed alone).

    Parameters
    ----------
    workers : int or None
        Number of threads (>= 1); None uses every core this process may use.

    Returns
    -------
    int
        The thread count now in force.

    Raises
    ------
    ValueError
        When ``workers`` is less than 1.
    """
    if workers is not None and int(workers) < 1:
        raise ValueError(f"workers must be >= 1; got {workers}")
    _WORKERS[:] = [] if workers is None else [int(workers)]
    return get_workers()


def get_workers() -> int:
    """The integrator thread count in force (``set_workers``, else ``default_workers()``).

    Returns
    -------
    int
    """
    return _WORKERS[0] if _WORKERS else default_workers()


_POOL: dict = {}


def _pool(workers: int):
    from concurrent.futures import ThreadPoolExecutor

    pool = _POOL.get(workers)
    if pool is None:
        pool = _POOL[workers] = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="acrobotctl-dopri")
    return pool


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

    ``backend="scipy"`` (the default when numba cannot be imported) runs the same contract as a
    Python loop over scipy's RK45 (same steps, same exit codes; ~100-300x slower).
    """

    def __init__(self, closed_loop_source: str, backend: str | None = None):
        if backend is None:
            backend = "numba" if numba_available() else "scipy"
        if backend not in ("numba", "scipy"):
            raise ValueError(f"backend must be 'numba' or 'scipy'; got {backend!r}")
        self.backend = backend
        self.source = closed_loop_source
        self.text = _kernel_text(closed_loop_source)
        self.path: Path | None = None
        self.module = None
        self.compile_seconds: float | None = None

    @property
    def rhs(self) -> Callable:
        """The compiled rhs(t, x, ref, out) (callable from Python; plain Python for the scipy backend)."""
        self.compile()
        return self.module.rhs if self.backend == "numba" else self.module["rhs"]

    def _load(self) -> None:
        # Importing the generated module compiles rhs (eager signature) or loads it from the cache.
        self.path = _write_module(self.text)
        name = self.path.stem
        spec = importlib.util.spec_from_file_location(name, self.path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
        self.module = module

    def compile(self) -> float:
        """Compile (or load from the disk cache) the kernel and this rhs; returns the seconds it took.

        Returns
        -------
        float
            Wall time [s] of the first compilation (the same value on later calls).
        """
        if self.compile_seconds is None:
            started = time.perf_counter()
            if self.backend == "scipy":
                self.module = python_closed_loop(self.source)
                self.compile_seconds = time.perf_counter() - started
                return self.compile_seconds
            import acrobotctl.integrate_kernel  # noqa: F401  (compiled once per machine, then cached)

            self._load()
            self._run(
                np.zeros((1, 4)), np.zeros(7), 0.0, 1e-3, DEFAULT_RTOL, DEFAULT_ATOL, DEFAULT_GUARD, np.zeros(0), 10
            )
            self.compile_seconds = time.perf_counter() - started
        return self.compile_seconds

    def _run(self, x0s, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps):
        if self.backend == "scipy":
            return self._run_scipy(x0s, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps)
        outs, tasks = self._tasks(x0s, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps)
        _execute(tasks)
        x_final, status, t_end, n_acc, n_rej, samples = outs
        return x_final, status, t_end, samples, n_acc, n_rej

    def _tasks(self, x0s, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps, n_sets=None):
        """Output arrays and the kernel calls (one per interleaved row set) that fill them."""
        from acrobotctl.integrate_kernel import integrate_rows

        n = x0s.shape[0]
        m = sample_times.shape[0]
        outs = (
            np.empty((n, 4)),
            np.empty(n, dtype=np.int64),
            np.empty(n),
            np.empty(n, dtype=np.int64),
            np.empty(n, dtype=np.int64),
            np.empty((n, m, 4)),
        )
        args = (
            self.module.rhs,
            x0s,
            ref,
            float(t0),
            float(t_final),
            float(rtol),
            float(atol),
            float(guard),
            sample_times,
            int(max_steps),
        )
        # Interleaved row sets (a contiguous block of early exits does not all land on one thread),
        # several per thread, handed out as threads free up.
        if n_sets is None:
            n_sets = 8 * get_workers()
        n_sets = max(1, min(n, n_sets))
        tasks = [(integrate_rows, (*args, np.arange(c, n, n_sets, dtype=np.int64), *outs)) for c in range(n_sets)]
        return outs, tasks

    def _run_scipy(self, x0s, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps):
        n, m = x0s.shape[0], sample_times.shape[0]
        x_final, samples = np.empty((n, 4)), np.empty((n, m, 4))
        status, n_acc, n_rej = (np.empty(n, dtype=np.int64) for _ in range(3))
        t_end = np.empty(n)
        for i in range(n):
            x_final[i], status[i], t_end[i], samples[i], n_acc[i], n_rej[i] = _scipy_trajectory(
                self.module["rhs"],
                x0s[i],
                ref=ref,
                t_final=t_final,
                t0=t0,
                rtol=rtol,
                atol=atol,
                guard=guard,
                method="RK45",
                sample_times=sample_times,
                max_steps=max_steps,
            )
        return x_final, status, t_end, samples, n_acc, n_rej

    def _validate(
        self,
        x0s,
        *,
        ref: Sequence[float],
        t_final: float,
        t0: float = 0.0,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
        guard: float = DEFAULT_GUARD,
        sample_times: Sequence[float] = (),
        max_steps: int = DEFAULT_MAX_STEPS,
    ):
        x0s = np.ascontiguousarray(np.atleast_2d(np.asarray(x0s, dtype=float)))
        if x0s.ndim != 2 or x0s.shape[1] != 4:
            raise ValueError(f"x0s must have shape (n, 4); got {x0s.shape}")
        ref = np.ascontiguousarray(np.asarray(ref, dtype=float).ravel())
        st = np.ascontiguousarray(np.sort(np.asarray(sample_times, dtype=float).ravel()))
        if not (t_final > t0):
            raise ValueError(f"t_final must be > t0; got t0={t0}, t_final={t_final}")
        if not (rtol > 0 and atol > 0):
            raise ValueError(f"rtol and atol must be positive; got rtol={rtol}, atol={atol}")
        return (
            x0s,
            ref,
            st,
            {"t0": t0, "t_final": t_final, "rtol": rtol, "atol": atol, "guard": guard, "max_steps": max_steps},
        )

    def integrate(
        self,
        x0s,
        *,
        ref: Sequence[float],
        t_final: float,
        t0: float = 0.0,
        rtol: float = DEFAULT_RTOL,
        atol: float = DEFAULT_ATOL,
        guard: float = DEFAULT_GUARD,
        sample_times: Sequence[float] = (),
        max_steps: int = DEFAULT_MAX_STEPS,
    ) -> BatchResult:
        """Integrate every row of ``x0s`` (n, 4) from t0 to t_final with reference ``ref`` (7,).

        Parameters
        ----------
        x0s : array_like, shape (n, 4) or (4,)
            Initial states (theta1, theta2, theta1dot, theta2dot) [rad, rad, rad/s, rad/s].
        ref : sequence of float, length 7
            ``(amplitude, omega, offset, K1, K2, K3, K4)`` of the generated closed loop.
        t_final : float
            End time [s], greater than ``t0``.
        t0 : float
            Start time [s].
        rtol, atol : float
            Error tolerances of the Dormand-Prince 5(4) step control, positive.
        guard : float
            A run stops (``STATUS_GUARD``) when |theta1| or |theta2| reaches it at an accepted step [rad].
        sample_times : sequence of float
            Times [s] at which states are recorded from the dense output (sorted here).
        max_steps : int
            Accepted steps after which a run stops (``STATUS_MAX_STEPS``).

        Returns
        -------
        BatchResult
            One row per initial state; ``seconds`` excludes compilation.

        Raises
        ------
        ValueError
            When ``x0s`` is not of shape (n, 4), t_final <= t0, or rtol or atol is not positive.
        """
        x0s, ref, st, o = self._validate(
            x0s,
            ref=ref,
            t_final=t_final,
            t0=t0,
            rtol=rtol,
            atol=atol,
            guard=guard,
            sample_times=sample_times,
            max_steps=max_steps,
        )
        self.compile()
        started = time.perf_counter()
        x_final, status, t_end, samples, n_acc, n_rej = self._run(
            x0s, ref, o["t0"], o["t_final"], o["rtol"], o["atol"], o["guard"], st, o["max_steps"]
        )
        return BatchResult(
            x_final=x_final,
            status=status,
            t_end=t_end,
            samples=samples,
            sample_times=st,
            n_accepted=n_acc,
            n_rejected=n_rej,
            seconds=time.perf_counter() - started,
        )


def _execute(tasks) -> None:
    """Run kernel calls on the thread pool (inline when one thread or one task)."""
    workers = min(get_workers(), len(tasks))
    if workers <= 1:
        for fn, args in tasks:
            fn(*args)
        return
    futures = [_pool(get_workers()).submit(fn, *args) for fn, args in tasks]
    try:
        for f in futures:
            f.result()
    except BaseException:
        for f in futures:  # Ctrl-C: drop the sets not started; running ones end within one set
            f.cancel()
        raise


def integrate_many(jobs: Sequence[tuple["BatchIntegrator", object, dict]]) -> list[BatchResult]:
    """Several closed loops' batches in one call: ``jobs`` = [(integrator, x0s, integrate kwargs), ...].

    All their row sets share the thread pool at once (so 16 rays x 4 controllers keep both cores busy
    with one wait); results are exactly those of separate ``integrate`` calls.

    Parameters
    ----------
    jobs : sequence of (BatchIntegrator, array_like, dict)
        Each integrator, its initial states (n_i, 4) and the keyword arguments of
        ``BatchIntegrator.integrate``.

    Returns
    -------
    list of BatchResult
        In the order of ``jobs``. For the numba backend ``seconds`` is the wall time of the whole
        call; a scipy-backend job is run on its own first.

    Raises
    ------
    ValueError
        As ``BatchIntegrator.integrate``, for any job.
    """
    prepared, tasks = [], []
    for integ, x0s, kwargs in jobs:
        if integ.backend != "numba":
            prepared.append(("done", integ.integrate(x0s, **kwargs)))
            continue
        x0s, ref, st, opts = integ._validate(x0s, **kwargs)
        integ.compile()
        outs, t = integ._tasks(
            x0s,
            ref,
            opts["t0"],
            opts["t_final"],
            opts["rtol"],
            opts["atol"],
            opts["guard"],
            st,
            opts["max_steps"],
            n_sets=max(1, 8 * get_workers() // max(1, len(jobs))),
        )
        prepared.append(("run", (outs, st)))
        tasks.extend(t)
    started = time.perf_counter()
    _execute(tasks)
    seconds = time.perf_counter() - started
    results = []
    for kind, item in prepared:
        if kind == "done":
            results.append(item)
            continue
        (x_final, status, t_end, n_acc, n_rej, samples), st = item
        results.append(
            BatchResult(
                x_final=x_final,
                status=status,
                t_end=t_end,
                samples=samples,
                sample_times=st,
                n_accepted=n_acc,
                n_rejected=n_rej,
                seconds=seconds,
            )
        )
    return results


_INTEGRATORS: dict[tuple, BatchIntegrator] = {}


def batch_integrator(closed_loop_source: str, backend: str | None = None) -> BatchIntegrator:
    """The (process-wide memoised) compiled integrator for a closed-loop source.

    Parameters
    ----------
    closed_loop_source : str
        Generated closed-loop module text (``controllers.closed_loop_source``).
    backend : {"numba", "scipy"}, optional
        None chooses numba when it can be imported.

    Returns
    -------
    BatchIntegrator
        The same object for the same source and backend (compiled lazily).

    Raises
    ------
    ValueError
        When ``backend`` is not one of the two.
    """
    key = (hashlib.sha256(closed_loop_source.encode()).hexdigest(), backend)
    if key not in _INTEGRATORS:
        _INTEGRATORS[key] = BatchIntegrator(closed_loop_source, backend)
    return _INTEGRATORS[key]


# ------------------------------------------------------------------ the solve_ivp reference


def python_closed_loop(closed_loop_source: str) -> dict[str, Callable]:
    """exec the source as plain Python: {'control', 'output', 'rhs'} (for reference runs).

    Parameters
    ----------
    closed_loop_source : str
        Generated closed-loop module text.

    Returns
    -------
    dict of str to callable
        ``control(t, x, ref)``, ``output(x)`` and ``rhs(t, x, ref, out)``.
    """
    namespace: dict = {"__name__": "acrobotctl_closed_loop_reference"}
    exec(compile(closed_loop_source, "<closed-loop>", "exec"), namespace)
    return {k: namespace[k] for k in ("control", "output", "rhs")}


def scipy_fun(rhs: Callable, ref) -> Callable:
    """fun(t, x) -> x' for scipy from a generated rhs(t, x, ref, out).

    Python raises where compiled code (error_model="numpy") gives inf/NaN; returning NaN keeps the
    same semantics (the run is classified diverged, not a crash).

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x, ref, out)``, writing x' into ``out`` (4,).
    ref : sequence of float, length 7
        The closed loop's reference and gains.

    Returns
    -------
    callable
        ``fun(t, x) -> ndarray (4,)``, a fresh array each call; all NaN where ``rhs`` raises
        ZeroDivisionError, ValueError or OverflowError.
    """
    ref_arr = np.asarray(ref, dtype=float)
    out = np.empty(4)

    def fun(t, x):
        try:
            rhs(t, x, ref_arr, out)
        except (ZeroDivisionError, ValueError, OverflowError):
            return np.full(4, np.nan)
        return out.copy()

    return fun


def solve_ivp_trajectory(
    rhs: Callable,
    x0,
    *,
    ref,
    t_final: float,
    t0: float = 0.0,
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    guard: float = DEFAULT_GUARD,
    method: str = "RK45",
    sample_times: Sequence[float] = (),
):
    """One trajectory with scipy's solver and the same exit criterion as the batch integrator.

    Returns (x_final, status, t_end, samples (m, 4)). The guard is checked at accepted steps (as the
    batch integrator does) by stepping the solver object; samples come from its dense output.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x, ref, out)`` of a generated closed loop.
    x0 : array_like, shape (4,)
        Initial state [rad, rad, rad/s, rad/s].
    ref : sequence of float, length 7
        The closed loop's reference and gains.
    t_final : float
        End time [s].
    t0 : float
        Start time [s].
    rtol, atol : float
        Solver tolerances.
    guard : float
        Angle bound on |theta1|, |theta2| [rad], checked at the initial state and accepted steps.
    method : {"RK45", "DOP853"}
        scipy solver class.
    sample_times : sequence of float
        Times [s] to record (sorted here); those at or before ``t0`` get ``x0``.

    Returns
    -------
    x_final : ndarray, shape (4,)
    status : int
        A ``STATUS_*`` code.
    t_end : float
        Time of the last accepted step [s].
    samples : ndarray, shape (m, 4)
        NaN for times after an early exit.
    """
    return _scipy_trajectory(
        rhs,
        x0,
        ref=ref,
        t_final=t_final,
        t0=t0,
        rtol=rtol,
        atol=atol,
        guard=guard,
        method=method,
        sample_times=sample_times,
    )[:4]


def _scipy_trajectory(
    rhs, x0, *, ref, t_final, t0, rtol, atol, guard, method, sample_times, max_steps: int = DEFAULT_MAX_STEPS
):
    """(x_final, status, t_end, samples, n_accepted, n_rejected) of one run with scipy's RK45/DOP853."""
    from scipy.integrate import DOP853, RK45

    solver_cls = {"RK45": RK45, "DOP853": DOP853}[method]
    fun = scipy_fun(rhs, ref)

    x0 = np.asarray(x0, dtype=float)
    st = np.sort(np.asarray(sample_times, dtype=float).ravel())
    samples = np.full((st.size, 4), np.nan)
    k = 0
    while k < st.size and st[k] <= t0:
        samples[k] = x0
        k += 1
    if abs(x0[0]) >= guard or abs(x0[1]) >= guard:
        return x0.copy(), STATUS_GUARD, t0, samples, 0, 0
    f0 = fun(t0, x0)
    if not np.all(np.isfinite(f0)):
        return x0.copy(), STATUS_NONFINITE, t0, samples, 0, 0
    solver = solver_cls(fun, t0, x0, t_final, rtol=rtol, atol=atol)
    stages = 6 if method == "RK45" else 12
    n_acc = 0

    def rejected():  # nfev = 2 (f0, initial step) + stages per attempt (RK45, DOP853)
        return max(0, (solver.nfev - 2) // stages - n_acc)

    while solver.status == "running":
        if n_acc >= max_steps:
            return solver.y.copy(), STATUS_MAX_STEPS, solver.t, samples, n_acc, rejected()
        solver.step()
        if solver.status == "failed":
            return solver.y.copy(), STATUS_STEP_UNDERFLOW, solver.t, samples, n_acc, rejected()
        n_acc += 1
        if k < st.size and st[k] <= solver.t:
            dense = solver.dense_output()
            while k < st.size and st[k] <= solver.t:
                samples[k] = dense(st[k])
                k += 1
        y = solver.y
        if abs(y[0]) >= guard or abs(y[1]) >= guard:
            return y.copy(), STATUS_GUARD, solver.t, samples, n_acc, rejected()
    return solver.y.copy(), STATUS_FINISHED, solver.t, samples, n_acc, rejected()
