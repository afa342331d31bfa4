r"""Stage ``roa``: the region of attraction of the closed loops (Section 5.1, 5.4, Fig. 10; attraction.m).

Two estimates of the slice theta1dot = theta2dot = 0 of the region of attraction of the upright
equilibrium x = 0 under each controller (reference y_d = 0):

* ``rays`` -- attraction.m exactly. Directions phi_i = (i - 1) 2 pi / 16, i = 1..16; initial
  state s (cos phi, sin phi, 0, 0) in (theta1, theta2); bisection of s on [min, max] = [0, 1]::

      good = min; bad = max
      for (scale = min; bad - good > eps; scale = good + (bad - good)/2)
          simulate 10 s from scale * vector;  stable ? good = scale : bad = scale
      return good                                            (eps = 0.01)

  The first trial is scale = min = 0 (the equilibrium itself); then 0.5, 0.75 or 0.25, ...: 8
  trials per ray, and the answer is the largest multiple of 1/128 below the boundary (or 1 -
  1/128 when the whole ray is stable: s = 1 itself is never tried). All 16 rays of all the
  controllers advance one bisection level per batch call of the integrator.

  The listing's Mathematica loop stops at 17 directions (i = 1..17, the 17th repeats the first to
  close the plotted polygon); we compute the 16 distinct ones.

* ``grid`` -- an N x N map over a theta1 x theta2 window, each point classified converged /
  diverged / undecided, and the area of the converged set.

The criterion (recorded in the artifact)
----------------------------------------
A run lasts 10 s (attraction.m's ``{0, 10}``). It is **diverged** when it reaches |theta1| >= 3 or
|theta2| >= 3 (the simulation's ``if(fabs(x1) > 3 || fabs(x2) > 3) exit(3)``) or the integrator
fails (non-finite derivative, i.e. a singular control law, or step-size underflow); **converged**
when it does neither and max_i |x_i(10 s)| < 1e-3; **undecided** otherwise (still inside the guard
but not yet within 1e-3 of the origin after 10 s: slow, or caught near another equilibrium or
orbit), and also when the run is stopped at the step cap (``MAX_STEPS`` accepted steps before 10 s:
the step size has collapsed near a singular control law, and the run has shown neither outcome). A ray trial is stable exactly when it is converged. attraction.m itself counts any run that
was not stopped by the guard as stable (``SameQ[result, {}]`` only tests whether the run exited);
the added 1e-3 test (this tool's criterion) keeps runs that wander inside |theta| < 3 for 10 s from
counting as attracted.

Symmetry
--------
With y_d = 0 every closed loop here is odd, f(-x) = -f(x) (the acrobot's M is even and C, G odd in
the angles; the controllers are odd), so the region is symmetric under x -> -x. The directions of
rays i and i + 8 are built as exact negatives, and the grid points as exact mirror images for a
symmetric window, so that the symmetry holds bit for bit in the artifact (tested).

Speed
-----
The trajectories are integrated by :mod:`acrobotctl.integrate` (compiled Dormand-Prince 5(4) with
scipy RK45's error control, all cores). The number of worker threads is not an option of this
stage: it does not change any result, so it must not change the key.
"""

from __future__ import annotations

import contextvars
import math
from typing import Callable, Iterator, Sequence

import numpy as np

from acrobotctl.artifacts import Claim, StageResult, to_jsonable
from acrobotctl.config import Params
from acrobotctl.errors import ConfigError
from acrobotctl.model.controllers import CONTROLLERS as KNOWN_CONTROLLERS
from acrobotctl.model.criterion import CONVERGED_TOL, GUARD, HORIZON  # attraction.m's test
from acrobotctl.options import RoaOptions

_DEFAULTS = RoaOptions()  # the defaults are written once, in acrobotctl/options.py

STAGE_VERSION = 6  # 5: rays.capped; 6: montecarlo (the 4-D volume), lqr

# attraction.m: fixed by the memo's procedure, not options.
N_RAYS = 16
S_MIN = 0.0
S_MAX = 1.0
BISECTION_EPS = 0.01
# Per-trajectory step cap (accepted steps in one 10 s run). The shipped sets' 101 x 101 grids need at
# most 736 (balanced) and 981 (ucb) steps, accepted and rejected, for any run and any controller; the
# integrator's own cap (10^6) let a heavy-tip set (l1 0.4, l2 1.2, m1 2, m2 6) spend 810 s on 154 runs
# creeping along with a step size of ~1e-5 s. A run stopped at the cap is undecided.
MAX_STEPS = 5_000
PILOT_RUNS = 256  # grid points (spread over the grid) run first for each controller, to time the rest
ESTIMATE_NOTICE_SECONDS = 20.0  # say how long a controller's grid will take when it is longer than this

METHODS = ("rays", "grid", "both")
# The slice is long and thin along the equilibrium manifold theta1 = -beta(theta2) (for the
# balanced parameters theta1 = -theta2/2), which runs corner to corner; the guard bounds it by
# |theta| < 3. This window holds the whole slice for the shipped parameter sets (see the claims).
GRID_CHUNK = 4096  # trajectories per integrator call: progress and Ctrl-C in between

STATUS_CONVERGED = 1
STATUS_UNDECIDED = 0
STATUS_DIVERGED = -1
STATUS_CODES = {"converged": STATUS_CONVERGED, "undecided": STATUS_UNDECIDED, "diverged": STATUS_DIVERGED}

# §5.1 / §5.4 read as numbers (our reading, stated in the claims): "not noticeably different" =
# the nonlinear controller's area within 10 % of the linear controller's; "small decrease" = below
# the linear one's, by less than 20 %. attraction.m and Fig. 10 compare linear and nonlinear only.
MEMO_COMPARED = ("linear", "nonlinear")
NOT_DIFFERENT_REL = 0.10
SMALL_DECREASE_REL = 0.20
# §5.1 "roughly uniform size about the equilibrium manifold": the width across the manifold varies
# by at most this factor over the operating region x1 = theta2 in UNIFORM_X1.
UNIFORM_X1 = (-1.0, 1.0)
UNIFORM_MAX_RATIO = 2.0

# Progress reporting is a side channel for the CLI (a pure stage cannot print): the CLI sets a
# callback(fraction_done, label) here around Runner.run. It never affects the result.
PROGRESS: contextvars.ContextVar[Callable[[float, str], None] | None] = contextvars.ContextVar(
    "roa_progress", default=None
)
# The number of trajectories the run will integrate, said once before the first (for "done / total").
RUNS: contextvars.ContextVar[Callable[[int], None] | None] = contextvars.ContextVar("roa_runs", default=None)
# Notices (a line of text: the time estimate before long work); the CLI sets this to stderr.
NOTICE: contextvars.ContextVar[Callable[[str], None] | None] = contextvars.ContextVar("roa_notice", default=None)


def _notice(message: str) -> None:
    cb = NOTICE.get()
    if cb is not None:
        cb(message)


def _report(done: float, label: str) -> None:
    cb = PROGRESS.get()
    if cb is not None:
        cb(min(max(done, 0.0), 1.0), label)


# ------------------------------------------------------------------------------- options


def label(options) -> str:
    """The variant's name in ``status`` and the index: roa, the method unless both, the controllers unless all.

    Parameters
    ----------
    options : RoaOptions
        The stage's options (``method`` and ``controllers`` are read).

    Returns
    -------
    str
        For example ``"roa"``, ``"roa-grid"`` or ``"roa-rays-linear+nonlinear"``.
    """
    name = "roa" if options.method == "both" else f"roa-{options.method}"
    return name if options.controllers == ["all"] else name + "-" + "+".join(options.controllers)


# ------------------------------------------------------------------------------- procedures


def ray_directions(n_rays: int = N_RAYS) -> tuple[np.ndarray, np.ndarray]:
    """(angles (n,), unit directions (n, 2) in (theta1, theta2)); ray i + n/2 is exactly -ray i.

    Parameters
    ----------
    n_rays : int
        Number of rays, evenly spaced from angle 0.

    Returns
    -------
    angles : ndarray, shape (n_rays,)
        [rad], from the theta1 axis toward the theta2 axis.
    directions : ndarray, shape (n_rays, 2)
        Unit vectors (cos, sin); for even ``n_rays`` the second half is the exact negation of the first.
    """
    angles = np.array([(i - 1) * 2.0 * math.pi / n_rays for i in range(1, n_rays + 1)])
    dirs = np.column_stack([np.cos(angles), np.sin(angles)])
    if n_rays % 2 == 0:
        half = n_rays // 2
        dirs[half:] = -dirs[:half]
    return angles, dirs


def bisect_rays(
    stable: Callable[[np.ndarray], np.ndarray],
    n_rays: int,
    *,
    s_min: float = S_MIN,
    s_max: float = S_MAX,
    eps: float = BISECTION_EPS,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[np.ndarray, int]:
    """attraction.m's VectorCheck for all rays at once.

    ``stable(scales (k,), ray_index (k,)) -> bool (k,)`` runs the trials of one bisection level for
    the rays still active. Returns (good per ray, number of levels). Floating-point arithmetic is
    the listing's: scale = good + (bad - good)/2.

    Parameters
    ----------
    stable : callable
        ``stable(scales, ray_index) -> bool array``, both arguments of shape (k,).
    n_rays : int
        Number of rays.
    s_min, s_max : float
        Initial bracket of the radius [rad]; the first trial is at ``s_min``.
    eps : float
        Bisection stops for a ray once bad - good <= eps [rad].
    progress : callable, optional
        ``progress(levels_done, levels_total)`` after each level.

    Returns
    -------
    good : ndarray, shape (n_rays,)
        Largest radius found stable on each ray [rad] (``s_min`` if none was).
    levels : int
        Number of bisection levels run.
    """
    good = np.full(n_rays, float(s_min))
    bad = np.full(n_rays, float(s_max))
    scale = np.full(n_rays, float(s_min))
    # bad - good halves at every level whatever the outcome, so the number of levels is known up front
    total = trials_per_ray(s_min, s_max, eps)
    levels = 0
    active = np.nonzero(bad - good > eps)[0]
    while active.size:
        ok = np.asarray(stable(scale[active], active), dtype=bool)
        good[active] = np.where(ok, scale[active], good[active])
        bad[active] = np.where(ok, bad[active], scale[active])
        scale = good + (bad - good) / 2
        levels += 1
        if progress is not None:
            progress(levels, total)
        active = np.nonzero(bad - good > eps)[0]
    return good, levels


def trials_per_ray(s_min: float = S_MIN, s_max: float = S_MAX, eps: float = BISECTION_EPS) -> int:
    """Trials of one ray when every trial is stable: the first at s_min, then one per halving.

    Parameters
    ----------
    s_min, s_max : float
        Bracket of the radius [rad].
    eps : float
        Bisection tolerance [rad].

    Returns
    -------
    int
        0 when the bracket is already no wider than ``eps``.
    """
    if not s_max - s_min > eps:
        return 0
    width, n = s_max - s_min, 1
    while width > eps:
        width /= 2
        n += 1
    return n


def grid_axes(window: Sequence[float], n: int) -> tuple[np.ndarray, np.ndarray]:
    """theta1 (n,), theta2 (n,): n points each, end points included; point k and n-1-k are exact
    mirror images when the window is symmetric (lo (n-1-k) + hi k) / (n-1) rounds symmetrically).

    Parameters
    ----------
    window : sequence of float
        ``(theta1_lo, theta1_hi, theta2_lo, theta2_hi)`` [rad].
    n : int
        Points per axis (at least 2).

    Returns
    -------
    theta1, theta2 : ndarray, shape (n,)
        [rad].
    """
    k = np.arange(n, dtype=float)

    def axis(lo, hi):
        return (lo * (n - 1 - k) + hi * k) / (n - 1)

    return axis(window[0], window[1]), axis(window[2], window[3])


def classify(status: np.ndarray, x_final: np.ndarray, *, tol: float = CONVERGED_TOL) -> np.ndarray:
    """converged (1) / undecided (0) / diverged (-1) from integrator exit codes and final states.

    Parameters
    ----------
    status : ndarray of int, shape (k,)
        Integrator exit codes (``acrobotctl.integrate.STATUS_NAMES``).
    x_final : ndarray, shape (k, 4)
        States at the end of each run.
    tol : float
        A finished run converged when max_i |x_i| < tol.

    Returns
    -------
    ndarray of int64, shape (k,)
        A finished run is converged or undecided by ``tol``; a run stopped at the step cap is
        undecided; any other exit (guard, integrator failure) is diverged.
    """
    from acrobotctl.integrate import STATUS_FINISHED, STATUS_MAX_STEPS

    finished = status == STATUS_FINISHED
    small = np.max(np.abs(x_final), axis=1) < tol
    out = np.where(finished, np.where(small, STATUS_CONVERGED, STATUS_UNDECIDED), STATUS_DIVERGED)
    return np.where(status == STATUS_MAX_STEPS, STATUS_UNDECIDED, out).astype(np.int64)


def polygon_area(radius: Sequence[float], angles: Sequence[float]) -> float:
    """Area of the star polygon with vertices r_i (cos phi_i, sin phi_i) (the plotted Fig. 10 outline).

    Parameters
    ----------
    radius : sequence of float
        Vertex radii [rad], one per ray.
    angles : sequence of float
        Ray angles [rad], increasing, covering one turn.

    Returns
    -------
    float
        [rad^2].
    """
    r = np.asarray(radius, dtype=float)
    a = np.asarray(angles, dtype=float)
    r2 = np.roll(r, -1)
    da = np.roll(a, -1) - a
    da[-1] += 2 * math.pi
    return float(0.5 * np.sum(r * r2 * np.sin(da)))


class ClosedLoopRunner:
    """Runs batches of 10 s trials for one closed loop and classifies them (the stage's one use of
    the integrator; tests build one from a toy source)."""

    def __init__(self, source: str, ref: Sequence[float], *, rtol: float, atol: float):
        from acrobotctl.integrate import batch_integrator

        self.integrator = batch_integrator(source)
        self.ref = np.asarray(ref, dtype=float)
        self.rtol = rtol
        self.atol = atol
        self.n_trajectories = 0
        self.seconds = 0.0
        self.steps = 0
        self.exit_counts: dict[str, int] = {}

    def _kwargs(self) -> dict:
        return {
            "ref": self.ref,
            "t_final": HORIZON,
            "rtol": self.rtol,
            "atol": self.atol,
            "guard": GUARD,
            "max_steps": MAX_STEPS,
        }

    def _account(self, res):
        from acrobotctl.integrate import STATUS_NAMES

        self.n_trajectories += len(res.status)
        self.seconds += float(res.seconds)
        self.steps += int(np.sum(res.n_accepted) + np.sum(res.n_rejected))
        for code, count in zip(*np.unique(res.status, return_counts=True), strict=False):
            name = STATUS_NAMES[int(code)]
            self.exit_counts[name] = self.exit_counts.get(name, 0) + int(count)
        return classify(res.status, res.x_final), res

    def run(self, x0s: np.ndarray):
        """Integrate a batch for ``HORIZON`` s and classify it (the runner's counters are updated).

        Parameters
        ----------
        x0s : ndarray, shape (k, 4)
            Initial states.

        Returns
        -------
        classes : ndarray of int64, shape (k,)
            See ``classify``.
        result : BatchResult
            The integrator's output.
        """
        return self._account(self.integrator.integrate(x0s, **self._kwargs()))

    def stable(self, x0s: np.ndarray) -> np.ndarray:
        """Which initial states converge.

        Parameters
        ----------
        x0s : ndarray, shape (k, 4)
            Initial states.

        Returns
        -------
        ndarray of bool, shape (k,)
        """
        return self.run(x0s)[0] == STATUS_CONVERGED


def run_many(batches: Sequence[tuple[ClosedLoopRunner, np.ndarray]]) -> list[np.ndarray]:
    """Classes of several closed loops' batches, integrated in one call (they share the threads).

    Parameters
    ----------
    batches : sequence of (ClosedLoopRunner, ndarray)
        Each runner with its initial states, shape (k_i, 4).

    Returns
    -------
    list of ndarray
        The classes of each batch (see ``classify``), in order.
    """
    from acrobotctl.integrate import integrate_many

    results = integrate_many([(r.integrator, x0s, r._kwargs()) for r, x0s in batches])
    return [r._account(res)[0] for (r, _), res in zip(batches, results, strict=False)]


def ray_radii(
    runners: dict[str, ClosedLoopRunner], *, n_rays: int = N_RAYS, progress: Callable[[float], None] | None = None
) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """The bisection of every ray for every controller, level by level: one batch call (all
    controllers' active rays) per level. Returns (angles, directions, {controller: radius (n_rays,)}).

    Parameters
    ----------
    runners : dict of str to ClosedLoopRunner
        One per controller.
    n_rays : int
        Number of rays.
    progress : callable, optional
        ``progress(fraction_done)``.

    Returns
    -------
    angles : ndarray, shape (n_rays,)
        [rad] (``ray_directions``).
    directions : ndarray, shape (n_rays, 2)
    radius : dict of str to ndarray
        Each of shape (n_rays,) [rad].
    """
    angles, dirs = ray_directions(n_rays)
    names = list(runners)
    m = len(names)
    # One joint bisection over (controller, ray) pairs: rows c * n_rays + i.
    all_dirs = np.tile(dirs, (m, 1))

    def stable(scales, rows):
        # One batch call per bisection level: every active ray of every controller.
        out = np.zeros(rows.size, dtype=bool)
        batches, selections = [], []
        for ci, name in enumerate(names):
            sel = (rows // n_rays) == ci
            if not np.any(sel):
                continue
            x0s = np.zeros((int(sel.sum()), 4))
            x0s[:, :2] = scales[sel, None] * all_dirs[rows[sel]]
            batches.append((runners[name], x0s))
            selections.append(sel)
        for sel, classes in zip(selections, run_many(batches), strict=False):
            out[sel] = classes == STATUS_CONVERGED
        return out

    good, _ = bisect_rays(stable, m * n_rays, progress=(lambda lv, tot: progress(lv / tot)) if progress else None)
    return angles, dirs, {name: good[ci * n_rays : (ci + 1) * n_rays] for ci, name in enumerate(names)}


def grid_map(
    runner: ClosedLoopRunner,
    theta1: np.ndarray,
    theta2: np.ndarray,
    *,
    progress: Callable[[float], None] | None = None,
    after_pilot: Callable[[int, float, int], None] | None = None,
) -> np.ndarray:
    """status[i, j] for the initial state (theta1[i], theta2[j], 0, 0).

    A pilot of ``PILOT_RUNS`` points spread over the grid runs first; ``after_pilot(runs, seconds,
    capped)`` gets its timing (the stage's estimate of the rest). Every trajectory is computed alone,
    so the order never changes a result.

    Parameters
    ----------
    runner : ClosedLoopRunner
        The closed loop.
    theta1, theta2 : ndarray, shape (n1,), (n2,)
        Grid axes [rad].
    progress : callable, optional
        ``progress(fraction_done)`` after each chunk.
    after_pilot : callable, optional
        ``after_pilot(runs, seconds, capped)`` after the pilot (only when the grid has more than
        4 ``PILOT_RUNS`` points).

    Returns
    -------
    ndarray of int64, shape (n1, n2)
        ``STATUS_CONVERGED``, ``STATUS_UNDECIDED`` or ``STATUS_DIVERGED``.
    """
    T1, T2 = np.meshgrid(theta1, theta2, indexing="ij")
    x0s = np.zeros((T1.size, 4))
    x0s[:, 0] = T1.ravel()
    x0s[:, 1] = T2.ravel()
    status = np.empty(T1.size, dtype=np.int64)
    order = np.arange(T1.size)
    if T1.size > 4 * PILOT_RUNS:
        pilot = order[:: T1.size // PILOT_RUNS][:PILOT_RUNS]
        capped_before, seconds_before = runner.exit_counts.get("max-steps", 0), runner.seconds
        status[pilot] = runner.run(x0s[pilot])[0]
        if after_pilot is not None:
            after_pilot(
                pilot.size, runner.seconds - seconds_before, runner.exit_counts.get("max-steps", 0) - capped_before
            )
        order = np.setdiff1d(order, pilot)
    done = T1.size - order.size
    for start in range(0, order.size, GRID_CHUNK):
        rows = order[start : start + GRID_CHUNK]
        status[rows] = runner.run(x0s[rows])[0]
        done += rows.size
        if progress is not None:
            progress(done / T1.size)
    return status.reshape(T1.shape)


# ------------------------------------------------------------------------------- the 4-D volume

MC_CHUNK = 16384  # states per integrator call (the samples are drawn in chunks of this size: part of the result)
Z95 = 1.959963984540054  # the 97.5 % point of the standard normal


def wilson_interval(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion k / n (95 % by default).

    Parameters
    ----------
    k : int
        Successes.
    n : int
        Trials.
    z : float
        Standard-normal quantile of the interval.

    Returns
    -------
    lo, hi : float
        Within [0, 1]; exactly 0 when k = 0 and 1 when k = n; NaN when n <= 0.
    """
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # The end points are exact where the share is 0 or 1 (the formula leaves a rounding residue there).
    return (0.0 if k == 0 else max(0.0, centre - half), 1.0 if k == n else min(1.0, centre + half))


def paired_ratio_interval(k_a: int, k_b: int, k_ab: int, n: int, z: float = Z95) -> tuple[float, float, float]:
    """(p_a / p_b, 95 % interval) for two proportions measured on the same n samples.

    Delta method on log(p_a / p_b) with the covariance of paired indicators:
    var = (1 - p_a)/(n p_a) + (1 - p_b)/(n p_b) - 2 (p_ab - p_a p_b)/(n p_a p_b), p_ab the share of samples
    in both sets. Common random numbers make the ratio much tighter than two independent estimates.

    Parameters
    ----------
    k_a, k_b : int
        Samples in set a and in set b.
    k_ab : int
        Samples in both.
    n : int
        Samples drawn.
    z : float
        Standard-normal quantile of the interval.

    Returns
    -------
    ratio, lo, hi : float
        p_a / p_b and its interval. When k_a or k_b is 0 (or n <= 0) the interval is NaN and the
        ratio is 0 (k_a = 0 < k_b) or NaN (k_b = 0).
    """
    if k_a == 0 or k_b == 0 or n <= 0:
        return (math.nan if k_b == 0 else 0.0, math.nan, math.nan)
    pa, pb, pab = k_a / n, k_b / n, k_ab / n
    var = (1 - pa) / (n * pa) + (1 - pb) / (n * pb) - 2 * (pab - pa * pb) / (n * pa * pb)
    ratio = pa / pb
    sd = math.sqrt(max(var, 0.0))
    return (ratio, ratio * math.exp(-z * sd), ratio * math.exp(z * sd))


def sample_box(box: Sequence[float], samples: int, seed: int) -> Iterator[np.ndarray]:
    """Uniform initial states in prod [-box_i, box_i], chunk by chunk (numpy default_rng(seed)).

    Parameters
    ----------
    box : sequence of float
        Half-widths of (theta1, theta2, theta1dot, theta2dot) [rad, rad, rad/s, rad/s].
    samples : int
        Total number of states.
    seed : int
        Seed of the generator.

    Yields
    ------
    ndarray, shape (m, 4)
        ``MC_CHUNK`` states per chunk (fewer in the last).
    """
    rng = np.random.default_rng(seed)
    half = np.asarray(box, dtype=float)
    for start in range(0, samples, MC_CHUNK):
        n = min(MC_CHUNK, samples - start)
        yield (2.0 * rng.random((n, 4)) - 1.0) * half


def montecarlo_volume(
    runners: dict[str, ClosedLoopRunner],
    *,
    box: Sequence[float],
    samples: int,
    seed: int,
    progress: Callable[[float], None] | None = None,
) -> dict:
    """The 4-D region of attraction's volume inside the box, by uniform sampling, for every controller.

    Every controller is run from the same states (common random numbers), so the ratio between two
    controllers is estimated from paired outcomes.

    Parameters
    ----------
    runners : dict of str to ClosedLoopRunner
        One per controller.
    box : sequence of float
        Half-widths of the box (see ``sample_box``).
    samples : int
        Number of initial states.
    seed : int
        Seed of the sampler.
    progress : callable, optional
        ``progress(fraction_done)`` after each chunk.

    Returns
    -------
    dict
        The sample (``box``, ``samples``, ``seed``, ``sampling``, ``box_volume``), per controller
        ``counts``, ``fraction`` with ``fraction_ci95``, ``volume`` with ``volume_ci95``
        [rad^2 (rad/s)^2], and ``ratio`` (to the ``reference`` controller: ``value``, ``ci95``,
        ``both_converged``), with ``interval_rule``.
    """
    names = list(runners)
    reference = next((c for c in MEMO_COMPARED if c in names), names[0])
    converged = {c: np.zeros(samples, dtype=bool) for c in names}
    counts = {c: dict.fromkeys(STATUS_CODES, 0) for c in names}
    done = 0
    for x0s in sample_box(box, samples, seed):
        classes = run_many([(runners[c], x0s) for c in names])
        for c, cls in zip(names, classes, strict=False):
            converged[c][done : done + len(x0s)] = cls == STATUS_CONVERGED
            for k, v in STATUS_CODES.items():
                counts[c][k] += int(np.sum(cls == v))
        done += len(x0s)
        if progress is not None:
            progress(done / samples)
    box_volume = float(np.prod(2.0 * np.asarray(box, dtype=float)))
    k = {c: counts[c]["converged"] for c in names}
    both = {c: int(np.sum(converged[c] & converged[reference])) for c in names}
    fraction_ci = {c: list(wilson_interval(k[c], samples)) for c in names}
    ratios = {c: paired_ratio_interval(k[c], k[reference], both[c], samples) for c in names}
    return {
        "box": list(box),
        "samples": samples,
        "seed": seed,
        "sampling": "uniform in prod [-box_i, box_i] over (theta1, theta2, theta1dot, theta2dot), numpy "
        f"default_rng(seed), {MC_CHUNK} states per draw; the same states for every controller",
        "box_volume": box_volume,
        "counts": counts,
        "fraction": {c: k[c] / samples for c in names},
        "fraction_ci95": fraction_ci,
        "volume": {c: box_volume * k[c] / samples for c in names},
        "volume_ci95": {c: [box_volume * v for v in fraction_ci[c]] for c in names},
        "ratio": {
            "reference": reference,
            "value": {c: ratios[c][0] for c in names},
            "ci95": {c: [ratios[c][1], ratios[c][2]] for c in names},
            "both_converged": both,
        },
        "interval_rule": "fraction: Wilson score interval; ratio to the reference: delta method on the log ratio "
        "with the paired covariance (same states)",
    }


# ------------------------------------------------------------------------------- the stage


def _controller_names(synth) -> list[str]:
    """The controllers a synthesize artifact holds (its ``controller_names``, else its ``controllers``)."""
    listed = synth.controller_names
    if isinstance(listed, list) and all(isinstance(c, str) for c in listed):
        extra = [c for c in synth.controllers if c not in listed] if isinstance(synth.controllers, dict) else []
        return list(listed) + extra  # the memo's, then the baselines (lqr)
    ctrls = synth.controllers
    if isinstance(ctrls, dict):
        return [c for c in KNOWN_CONTROLLERS if c in ctrls] + [c for c in ctrls if c not in KNOWN_CONTROLLERS]
    return []


def _gains(synth, controller: str) -> list[float]:
    """K1..K4 of the tracking law: the poles' for the memo's controllers, its own for ``lqr``."""
    return list(synth.gains_for(controller))


def regulation_ref(gains: Sequence[float]) -> list[float]:
    """ref = (amplitude, omega, offset, K1, K2, K3, K4) for regulation to y_d = 0 (Parm[..., amplitude->0]).

    Parameters
    ----------
    gains : sequence of float
        K1..K4 of the law (17).

    Returns
    -------
    list of float
        ``[0, 1, 0, K1, K2, K3, K4]``.
    """
    return [0.0, 1.0, 0.0, *[float(g) for g in gains]]


def _rays_data(runners: dict[str, ClosedLoopRunner], progress: Callable[[float], None]) -> dict:
    """``rays``: attraction.m's 16-ray bisection for every controller, and the polygon outline."""
    names = list(runners)
    angles, dirs, radii = ray_radii(runners, progress=progress)
    return {
        "angles": angles,
        "directions": dirs,
        "radius": {c: radii[c] for c in names},
        "boundary": {c: radii[c][:, None] * dirs for c in names},
        "polygon_area": {c: polygon_area(radii[c], angles) for c in names},
        # Trials sit on multiples of 1/128: radius >= s_max - eps only when no trial of the ray failed.
        "capped": {c: radii[c] >= S_MAX - BISECTION_EPS for c in names},
        "s_min": S_MIN,
        "s_max": S_MAX,
        "eps": BISECTION_EPS,
        "trials_per_ray": trials_per_ray(),
    }


def _grid_data(
    runners: dict[str, ClosedLoopRunner], grid: int, window: Sequence[float], progress: Callable[[float, str], None]
) -> dict:
    """``grid``: the N x N map of every controller over the window, its areas and counts.

    ``progress(runs_done, label)`` receives the runs done so far in this grid (all controllers)."""
    names = list(runners)
    theta1, theta2 = grid_axes(window, grid)
    statuses, areas, counts = {}, {}, {}
    cell = (window[1] - window[0]) * (window[3] - window[2]) / (grid * grid)
    done = 0

    def estimate(name: str, runs: int, seconds: float, capped: int) -> None:
        # After each controller's pilot: its rate times the runs left, said when it is long.
        left = grid * grid - runs
        if runs == 0 or seconds <= 0 or left <= 0:
            return
        eta = seconds / runs * left
        if eta >= ESTIMATE_NOTICE_SECONDS:
            share = f"; {100 * capped / runs:.0f} % of them stopped at the {MAX_STEPS}-step cap" if capped else ""
            _notice(
                f"roa: grid for {name}: {left} more runs, about {_duration(eta)} at the rate of a pilot of "
                f"{runs} runs ({runs / seconds:.1f} runs/s{share}); Ctrl-C stops cleanly"
            )

    for name in names:
        st = grid_map(
            runners[name],
            theta1,
            theta2,
            progress=lambda f, d=done, name=name: progress(d + f * grid * grid, f"grid {name}"),
            after_pilot=lambda runs, secs, capped, name=name: estimate(name, runs, secs, capped),
        )
        done += grid * grid
        statuses[name] = st
        n_conv = int(np.sum(st == STATUS_CONVERGED))
        areas[name] = n_conv * cell
        counts[name] = {k: int(np.sum(st == v)) for k, v in STATUS_CODES.items()}
    return {
        "theta1": theta1,
        "theta2": theta2,
        "window": list(window),
        "n": grid,
        "status": statuses,
        "status_codes": dict(STATUS_CODES),
        "area": areas,
        "counts": counts,
        "area_rule": "area = (number of converged points / N^2) x window area",
        "layout": "status[controller][i][j] is the initial state (theta1[i], theta2[j], 0, 0)",
        "symmetric": {c: bool(np.array_equal(statuses[c], statuses[c][::-1, ::-1])) for c in names}
        if np.allclose(window, [-window[1], window[1], -window[3], window[3]])
        else None,
        "touches_window_edge": {
            c: bool(
                np.any(statuses[c][[0, -1], :] == STATUS_CONVERGED)
                or np.any(statuses[c][:, [0, -1]] == STATUS_CONVERGED)
            )
            for c in names
        },
        "width_along_manifold": width_along_manifold(theta1, theta2, statuses),
    }


def estimate_region_of_attraction(
    sources: dict[str, str],
    refs: dict[str, Sequence[float]],
    *,
    method: str,
    grid: int = _DEFAULTS.grid,
    window: Sequence[float] = tuple(_DEFAULTS.window),
    rtol: float = _DEFAULTS.rtol,
    atol: float = _DEFAULTS.atol,
    samples: int = _DEFAULTS.samples,
    box: Sequence[float] = tuple(_DEFAULTS.box),
    seed: int = _DEFAULTS.seed,
) -> dict:
    """Rays and/or grid (the slice), or the 4-D Monte-Carlo volume, for every closed loop in ``sources``.

    Parameters
    ----------
    sources : dict of str to str
        Controller name -> closed-loop module text (``acrobotctl.model.controllers.closed_loop_source``).
    refs : dict of str to sequence of float
        Controller name -> ``ref`` of the generated code (the regulation reference and K1..K4).
    method : {"rays", "grid", "both", "montecarlo"}
        What to estimate.
    grid, window : int, sequence of 4 float
        The slice's grid (``grid``, ``both``).
    rtol, atol : float
        Integrator tolerances.
    samples, box, seed : int, sequence of 4 float, int
        The Monte-Carlo sampling (``montecarlo``).

    Returns
    -------
    dict
        ``controllers``, ``rays`` / ``grid`` / ``montecarlo`` as computed, ``runs`` and ``backend``.
    """
    runners = {name: ClosedLoopRunner(src, refs[name], rtol=rtol, atol=atol) for name, src in sources.items()}
    do_rays = method in ("rays", "both")
    do_grid = method in ("grid", "both")
    # Progress weights: a ray level is 16 runs per controller, the grid N^2.
    n_ray_runs = trials_per_ray() * N_RAYS * len(runners) if do_rays else 0
    n_grid_runs = grid * grid * len(runners) if do_grid else 0
    n_mc_runs = samples * len(runners) if method == "montecarlo" else 0
    total = max(1, n_ray_runs + n_grid_runs + n_mc_runs)
    names = list(runners)
    data: dict = {"controllers": names}
    if RUNS.get() is not None:
        RUNS.get()(n_ray_runs + n_grid_runs)
    _report(0.0, "compiling")
    for name in names:
        runners[name].integrator.compile()
    if do_rays:
        data["rays"] = _rays_data(runners, progress=lambda f: _report(f * n_ray_runs / total, "rays"))
    if do_grid:
        data["grid"] = _grid_data(
            runners, grid, window, progress=lambda runs, label: _report((n_ray_runs + runs) / total, label)
        )
    if n_mc_runs:
        _montecarlo_notice(runners, samples, box)
        data["montecarlo"] = montecarlo_volume(
            runners, box=box, samples=samples, seed=seed, progress=lambda f: _report(f, "4-D volume")
        )
    data["runs"] = {
        c: {"trajectories": runners[c].n_trajectories, "exits": dict(sorted(runners[c].exit_counts.items()))}
        for c in names
    }
    data["backend"] = sorted({runners[c].integrator.backend for c in names})
    _report(1.0, "done")
    return data


def _montecarlo_notice(runners: dict[str, ClosedLoopRunner], samples: int, box: Sequence[float]) -> None:
    """Time a pilot (other states than the sample's; not part of the result) and say how long it will take."""
    import time

    pilot = next(sample_box(box, min(PILOT_RUNS, samples), seed=2**32 - 1))
    start = time.perf_counter()
    for r in runners.values():
        r.integrator.integrate(pilot, **r._kwargs())
    eta = (time.perf_counter() - start) / len(pilot) * samples
    if eta >= ESTIMATE_NOTICE_SECONDS:
        _notice(
            f"roa: 4-D volume: {samples} states x {len(runners)} controllers, about {_duration(eta)} at the rate "
            f"of a pilot of {len(pilot)} runs each; Ctrl-C stops cleanly"
        )


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def width_along_manifold(theta1, theta2, status: dict, x1_range=UNIFORM_X1) -> dict:
    """Width of the converged set across the manifold, column by column of the grid.

    The zero-velocity slice of the equilibrium manifold is theta1 = -beta(theta2), parameterized
    by x1 = theta2; for each grid column theta2 = x1 in ``x1_range`` the width is the number of
    converged points in the column times the theta1 spacing (rad).

    Parameters
    ----------
    theta1, theta2 : array_like, shape (n1,), (n2,)
        Grid axes [rad].
    status : dict of str to array_like
        Per controller, the grid's classes, shape (n1, n2).
    x1_range : tuple of float
        The columns theta2 = x1 considered [rad].

    Returns
    -------
    dict
        ``x1`` (the columns' theta2), ``x1_range``, ``width`` (per controller, one width [rad] per
        column) and ``max_over_min`` (per controller; inf when some column has no converged point).
    """
    theta1, theta2 = np.asarray(theta1), np.asarray(theta2)
    cols = np.nonzero((theta2 >= x1_range[0] - 1e-12) & (theta2 <= x1_range[1] + 1e-12))[0]
    d1 = float(theta1[1] - theta1[0]) if theta1.size > 1 else 0.0
    out = {"x1": theta2[cols].tolist(), "x1_range": list(x1_range)}
    widths, ratio = {}, {}
    for c, st in status.items():
        w = np.sum(np.asarray(st)[:, cols] == STATUS_CONVERGED, axis=0) * d1
        widths[c] = w.tolist()
        ratio[c] = float(np.max(w) / np.min(w)) if w.size and np.min(w) > 0 else math.inf
    out["width"] = widths
    out["max_over_min"] = ratio
    return out


def _areas(data: dict) -> tuple[str, dict, dict]:
    """(primary measure name, {measure: {controller: area}}, {measure: basis path prefix})."""
    measures, prefix = {}, {}
    if "rays" in data:
        measures["ray polygon area"], prefix["ray polygon area"] = data["rays"]["polygon_area"], "rays.polygon_area"
    if "grid" in data:
        measures["grid area"], prefix["grid area"] = data["grid"]["area"], "grid.area"
    return ("ray polygon area" if "rays" in data else "grid area"), measures, prefix


def judge(params: Params, options: dict, data: dict) -> list[Claim]:
    """The stage's claims, judged from its artifact data alone: the memo's statements on the slice, and the
    precision of a 4-D volume.

    Parameters
    ----------
    params : Params
        The parameter set (not read).
    options : RoaOptions
        The stage's options (not read).
    data : dict
        The artifact data in its JSON form.

    Returns
    -------
    list of Claim
        The slice claims, then the volume's precision when ``data`` has ``montecarlo``.
    """
    claims = _slice_claims(data)
    if "montecarlo" in data:
        claims.append(_montecarlo_claim(data["montecarlo"]))
    return claims


MC_REL_HALF_WIDTH = 0.10  # the 4-D volume is "measured" when its 95 % interval is within +-10 % of it


def _montecarlo_claim(mc: dict) -> Claim:
    """Enough samples: every controller's 95 % interval of the volume within +-10 % of the estimate."""
    rel = {}
    for c, (lo, hi) in mc["fraction_ci95"].items():
        f = mc["fraction"][c]
        rel[c] = (hi - lo) / (2 * f) if f > 0 else math.inf
    worst = max(rel.values()) if rel else math.inf
    return Claim(
        id="roa.montecarlo.precision",
        kind="check",
        memo="not in the memo (its Fig. 10 is the theta-dot = 0 slice): the 4-D volume of the region of "
        "attraction in the sampled box, estimated to +-10 % at 95 %",
        computed="; ".join(
            f"{c}: {mc['volume'][c]:.4g} ({100 * mc['fraction'][c]:.2f} % of the box), half-width "
            f"{100 * rel[c]:.1f} %"
            if math.isfinite(rel[c])
            else f"{c}: no sample converged"
            for c in rel
        ),
        agrees=bool(worst <= MC_REL_HALF_WIDTH),
        tolerance=f"95 % half-width / estimate <= {MC_REL_HALF_WIDTH:g} for every controller",
        where="Section 5.4 (the slice only); the 4-D question is the memo's open one",
        note=f"{mc['samples']} uniform states in the box {mc['box']} (seed {mc['seed']}); Wilson intervals. "
        "When it fails, raise --samples or shrink the box.",
        basis=tuple(f"montecarlo.fraction_ci95.{c}" for c in rel) + tuple(f"montecarlo.fraction.{c}" for c in rel),
    )


def _slice_claims(data: dict) -> list[Claim]:
    """The memo's region-of-attraction statements, judged on the controllers it compared (linear, nonlinear)."""
    names = data["controllers"]
    if not all(c in names for c in MEMO_COMPARED):
        return []
    primary, measures, prefix = _areas(data)
    if not measures:
        return []
    rel = {
        m: {c: (v[c] / v["linear"] - 1.0) if v["linear"] > 0 else None for c in names if c != "linear"}
        for m, v in measures.items()
    }
    r = rel[primary]["nonlinear"]
    computed = {m: {"area": {c: measures[m][c] for c in names}, "relative_to_linear": rel[m]} for m in measures}

    def pct(v):
        return "n/a" if v is None else f"{100 * v:+.1f} %"

    measured = (
        "Measured, area relative to linear: "
        + "; ".join(f"{c}: " + ", ".join(f"{pct(rel[m][c])} ({m})" for m in rel) for c in names if c != "linear")
        + f". Judged on nonlinear against linear, on the {primary}."
    )
    basis = (f"{prefix[primary]}.linear", f"{prefix[primary]}.nonlinear")
    compared = (
        "attraction.m computes LNdata (linear) and NLdata (nonlinear, approximate.m's controller) and Fig. 10 "
        "draws those two; the gain-scheduled controller is not in the figure. "
    )
    claims = [
        Claim(
            id="roa.not_noticeably_different",
            memo="The region of attraction is not noticeably different [for the linear and nonlinear controllers]",
            computed=computed,
            agrees=bool(r is not None and abs(r) <= NOT_DIFFERENT_REL),
            tolerance=f"|area(nonlinear)/area(linear) - 1| <= {NOT_DIFFERENT_REL:g}",
            where="Section 5.1, Fig. 10",
            note=compared
            + "Read as: within 10 % (the memo gives no number; Fig. 10 is the 16-ray outline of attraction.m, "
            "so the ray polygon area is the primary measure when rays were computed). " + measured,
            affects="Fig. 10, Section 5.1",
            basis=basis,
        ),
        Claim(
            id="roa.small_decrease",
            memo="the nonlinear controllers constructed here result in a small decrease in the region of attraction",
            computed=computed,
            agrees=bool(r is not None and -SMALL_DECREASE_REL < r < 0),
            tolerance=f"-{SMALL_DECREASE_REL:g} < area(nonlinear)/area(linear) - 1 < 0",
            where="Section 5.4, Fig. 10",
            note=compared + "Read as: smaller than the linear controller's, by less than 20 %. " + measured,
            affects="Section 5.4",
            basis=basis,
        ),
        Claim(
            id="roa.two_descriptions",
            memo='Section 5.1 ("not noticeably different") and Section 5.4 ("a small decrease") describe the same '
            "figure, Fig. 10, in two different ways",
            computed=f"area(nonlinear)/area(linear) - 1 = {pct(r)} ({primary})",
            agrees=bool(r is not None and -NOT_DIFFERENT_REL <= r < 0),
            tolerance=f"both readings hold at once: -{NOT_DIFFERENT_REL:g} <= area(nonlinear)/area(linear) - 1 < 0",
            where="Sections 5.1 and 5.4, Fig. 10",
            note="The two sentences are compatible only for a decrease of at most 10 %: a larger change is noticeable, "
            "an increase is no decrease.",
            affects="Sections 5.1, 5.4",
            basis=basis,
        ),
    ]
    wid = data.get("grid", {}).get("width_along_manifold")
    if wid:
        ratio = {c: wid["max_over_min"][c] for c in MEMO_COMPARED}
        claims.append(
            Claim(
                id="roa.uniform_about_manifold",
                memo="The region of stability is roughly uniform size about the equilibrium manifold (Fig. 10)",
                computed="max/min width across the manifold for x1 = theta2 in "
                f"[{wid['x1_range'][0]:g}, {wid['x1_range'][1]:g}]: "
                + ", ".join(
                    f"{c} "
                    + ("unbounded (a column without converged points)" if ratio[c] is None else f"{ratio[c]:.3g}")
                    for c in MEMO_COMPARED
                ),
                agrees=bool(all(ratio[c] is not None and ratio[c] <= UNIFORM_MAX_RATIO for c in MEMO_COMPARED)),
                tolerance=f"max/min width <= {UNIFORM_MAX_RATIO:g} for linear and nonlinear",
                where="Section 5.1, Fig. 10",
                note="Width = theta1 extent of the converged grid points in the column theta2 = x1 (the slice's manifold "
                "is theta1 = -beta(theta2)).",
                basis=tuple(f"grid.width_along_manifold.max_over_min.{c}" for c in MEMO_COMPARED),
            )
        )
    return claims


def compute(params: Params, *, options: dict, inputs: dict) -> StageResult:
    """Rays (attraction.m) and/or an N x N grid for the chosen controllers.

    Parameters
    ----------
    params : Params
        The parameter set; the closed loops are regenerated from it.
    options : RoaOptions
        ``controllers``, ``method``, ``grid``, ``window``, ``rtol``, ``atol``, and for the 4-D
        volume ``samples``, ``box``, ``seed``.
    inputs : dict
        ``{"synthesize": artifact}``: which controllers exist and their gains.

    Returns
    -------
    StageResult
        The estimate, the classification criterion, the integrator and tolerances, and the claims.

    Raises
    ------
    ConfigError
        When a requested controller is not in the synthesize artifact.
    """
    from acrobotctl.integrate import KERNEL_VERSION
    from acrobotctl.model.controllers import closed_loop_source

    synth = inputs["synthesize"]
    available = _controller_names(synth)
    wanted = options.controller_names  # "all": the memo's four
    missing = [c for c in wanted if c not in available]
    if missing:
        raise ConfigError(
            f"--controller: '{missing[0]}' is not in the synthesize artifact "
            f"(available: {', '.join(available)}, or all)"
        )
    sources = {c: closed_loop_source(params, c) for c in wanted}  # from the derivation, not the artifact
    refs = {c: regulation_ref(_gains(synth, c)) for c in wanted}
    data = estimate_region_of_attraction(
        sources,
        refs,
        method=options.method,
        grid=options.grid,
        window=options.window,
        rtol=options.rtol,
        atol=options.atol,
        samples=options.samples,
        box=options.box,
        seed=options.seed,
    )
    data["criterion"] = {
        "horizon": HORIZON,
        "guard": GUARD,
        "guard_states": ["theta1", "theta2"],
        "converged_tol": CONVERGED_TOL,
        "converged": "never |theta1| >= 3 or |theta2| >= 3 at an accepted step, the integrator does not fail, "
        "and max_i |x_i(10 s)| < 1e-3",
        "diverged": "reaches |theta1| >= 3 or |theta2| >= 3, or the integrator fails (non-finite derivative: "
        "singular control law; step-size underflow)",
        "undecided": "neither: inside the guard for 10 s but max_i |x_i(10 s)| >= 1e-3, or stopped at the step "
        f"cap ({MAX_STEPS} steps) before 10 s",
        "max_steps": MAX_STEPS,
        "ray_stable": "converged",
        "memo": "attraction.m counts a run as stable when the simulation was not stopped by the guard "
        "(SameQ[result, {}]); the 1e-3 test on the final state is added here",
        "initial_velocity": [0.0, 0.0],
        "reference": "y_d = 0 (amplitude 0, offset 0)",
    }
    data["integrator"] = {
        "method": "Dormand-Prince 5(4), scipy RK45 error control (initial step, RMS error norm, safety 0.9, "
        "factor in [0.2, 10]), one step size per trajectory",
        "implementation": (
            "numba-compiled batch (acrobotctl.integrate)"
            if data.pop("backend") == ["numba"]
            else "Python loop over scipy RK45 (acrobotctl.integrate fallback: numba not importable)"
        ),
        "kernel_version": KERNEL_VERSION,
        "rtol": options.rtol,
        "atol": options.atol,
        "max_step": None,
    }
    data["tolerances"] = {
        "rtol": options.rtol,
        "atol": options.atol,
        "converged_tol": CONVERGED_TOL,
        "bisection_eps": BISECTION_EPS,
    }
    return StageResult(data=data, claims=judge(params, options, to_jsonable(data)))


def summarize(artifact) -> str:
    """A few lines for the terminal: rays, grid areas and counts, the 4-D volume, the claims' tally.

    Parameters
    ----------
    artifact : Artifact
        The roa stage's stored artifact.

    Returns
    -------
    str
        Lines joined by newlines, no trailing newline.
    """
    what = "4-D, sampled" if artifact.montecarlo else "theta-dot = 0 slice"
    lines = [
        f"region of attraction ({artifact.meta['params_name']}), {what}, "
        f"{artifact.criterion['horizon']:g} s runs, guard |theta| >= {artifact.criterion['guard']:g}"
    ]
    names = artifact.controllers
    if artifact.rays:
        rays = artifact.rays
        lines.append("rays (attraction.m, 16 directions, bisection eps 0.01):")
        lines.append("  phi[deg] " + "".join(f"{c:>19}" for c in names))
        for i, a in enumerate(rays["angles"]):
            lines.append(f"  {math.degrees(a):7.1f}  " + "".join(f"{rays['radius'][c][i]:19.4f}" for c in names))
        lines.append("  polygon  " + "".join(f"{rays['polygon_area'][c]:19.4f}" for c in names))
    if artifact.grid:
        g = artifact.grid
        w = g["window"]
        lines.append(f"grid {g['n']} x {g['n']} on theta1 [{w[0]:g}, {w[1]:g}] x theta2 [{w[2]:g}, {w[3]:g}]:")
        for c in names:
            k = g["counts"][c]
            edge = "  (converged points on the window edge: widen --window)" if g["touches_window_edge"][c] else ""
            lines.append(
                f"  {c:<18} area {g['area'][c]:.4f} rad^2   converged {k['converged']}, "
                f"undecided {k['undecided']}, diverged {k['diverged']}{edge}"
            )
    if artifact.montecarlo:
        mc = artifact.montecarlo
        b = mc["box"]
        lines.append(
            f"4-D volume: {mc['samples']} uniform states in |theta1| <= {b[0]:g}, |theta2| <= {b[1]:g} rad, "
            f"|theta1dot| <= {b[2]:g}, |theta2dot| <= {b[3]:g} rad/s (box volume {mc['box_volume']:.4g}), "
            f"seed {mc['seed']}:"
        )
        ref = mc["ratio"]["reference"]
        for c in names:
            lo, hi = mc["volume_ci95"][c]
            rlo, rhi = mc["ratio"]["ci95"][c]
            ratio = "" if c == ref else f"   / {ref} {mc['ratio']['value'][c]:.4f} [{rlo:.4f}, {rhi:.4f}]"
            lines.append(f"  {c:<18} volume {mc['volume'][c]:.4g} [{lo:.4g}, {hi:.4g}] (95 %){ratio}")
    from acrobotctl.summary import claims_summary

    lines.append(claims_summary(artifact.claims))
    return "\n".join(lines)
