"""The compiled Dormand-Prince 5(4) kernel behind :mod:`acrobotctl.integrate` (numba; importing compiles).

One generic kernel for every closed loop: the right-hand side comes in as a first-class function
(``numba.types.FunctionType`` with the fixed signature ``RHS_SIG``), so this module is compiled
once per machine and cached on disk (``cache=True``), and each controller only compiles its own
``rhs``. The explicit signatures make numba compile eagerly at import and, above all, type ``rhs``
as a function pointer rather than as a specific dispatcher (which would recompile the kernel for
every controller and defeat the disk cache). The indirect call costs nothing measurable against
the controller's arithmetic (benchmarks/README.md).

The kernel is serial and releases the GIL (``nogil=True``); acrobotctl.integrate runs it on several
threads over interleaved row sets. A ``parallel=True`` / ``prange`` version worked as well and ran
as fast, but its compilation took 5.4 s against 2.3 s for this one (numba 0.68, this machine).

The step logic mirrors scipy's RK45 line by line; see acrobotctl/integrate.py for the contract.
"""

import math

import numpy as np
from numba import njit as _njit
from numba import types as _types

_F8 = _types.float64
_I8 = _types.int64
_A1 = _types.Array(_F8, 1, "C")
_A2 = _types.Array(_F8, 2, "C")
_A3 = _types.Array(_F8, 3, "C")
_I1 = _types.Array(_I8, 1, "C")

#: rhs(t, x, ref, out) -> None: the closed loop's x' into out (all arrays C-contiguous float64).
RHS_SIG = _types.void(_F8, _A1, _A1, _A1)
_RHS_T = _types.FunctionType(RHS_SIG)
_TRAJECTORY_SIG = _types.Tuple((_I8, _F8, _I8, _I8))(_RHS_T, _A1, _A1, _F8, _F8, _F8, _F8, _F8, _A1, _I8, _A1, _A2)
_INITIAL_STEP_SIG = _F8(_RHS_T, _F8, _A1, _A1, _A1, _F8, _F8, _F8, _A1, _A1, _A1, _A1)
_ROWS_SIG = _types.void(_RHS_T, _A2, _A1, _F8, _F8, _F8, _F8, _F8, _A1, _I8, _I1, _A2, _I1, _A1, _I1, _I1, _A3)

# Dormand-Prince 5(4): the coefficients of scipy's RK45 (scipy/integrate/_ivp/rk.py).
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
_P = np.array(
    [
        [1.0, -8048581381.0 / 2820520608.0, 8663915743.0 / 2820520608.0, -12715105075.0 / 11282082432.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 131558114200.0 / 32700410799.0, -68118460800.0 / 10900136933.0, 87487479700.0 / 32700410799.0],
        [0.0, -1754552775.0 / 470086768.0, 14199869525.0 / 1410260304.0, -10690763975.0 / 1880347072.0],
        [0.0, 127303824393.0 / 49829197408.0, -318862633887.0 / 49829197408.0, 701980252875.0 / 199316789632.0],
        [0.0, -282668133.0 / 205662961.0, 2019193451.0 / 616988883.0, -1453857185.0 / 822651844.0],
        [0.0, 40617522.0 / 29380423.0, -110615467.0 / 29380423.0, 69997945.0 / 29380423.0],
    ]
)


@_njit(_F8(_A1, _A1), cache=True, nogil=True, error_model="numpy")
def _rms_scaled(v, scale):
    s = 0.0
    for j in range(4):
        r = v[j] / scale[j]
        s += r * r
    return math.sqrt(s / 4.0)


@_njit(_INITIAL_STEP_SIG, cache=True, nogil=True, error_model="numpy")
def _initial_step(rhs, t0, y, f, ref, rtol, atol, interval, scale, tmp, f1, err):
    """select_initial_step of scipy (common.py) for an error estimator of order 4: the first |h|.

    ``f`` is rhs(t0, y); ``scale``, ``tmp``, ``f1`` and ``err`` are work arrays (4,) (overwritten).
    Called once per trajectory, so keeping it out of the kernel costs nothing.
    """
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
    return min(100.0 * h0, h1, interval)


@_njit(_TRAJECTORY_SIG, cache=True, nogil=True, error_model="numpy")
def _trajectory(rhs, x0, ref, t0, t_final, rtol, atol, guard, sample_times, max_steps, y, samples_out):
    """One trajectory; returns (status, t_end, n_accepted, n_rejected); y (4,) ends as the state at
    t_end, samples_out (n_samples, 4) holds the dense-output samples (NaN after an early exit)."""
    # The step loop (Dormand-Prince stages, error control, dense output) stays in one function on
    # purpose: it is the hot loop of every region-of-attraction grid, and mirroring scipy's RK45 line
    # by line is what makes it checkable; the once-per-trajectory initial step is split out.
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
    interval = abs(t_final - t0)
    if interval == 0.0:
        return 0, t, 0, 0
    h_abs = _initial_step(rhs, t0, y, f, ref, rtol, atol, interval, scale, tmp, f1, err)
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
                tmp[j] = y[j] + h * (_A61 * K[0, j] + _A62 * K[1, j] + _A63 * K[2, j] + _A64 * K[3, j] + _A65 * K[4, j])
            rhs(t + h, tmp, ref, K[5])
            for j in range(4):
                y_new[j] = y[j] + h * (_B1 * K[0, j] + _B3 * K[2, j] + _B4 * K[3, j] + _B5 * K[4, j] + _B6 * K[5, j])
            rhs(t + h, y_new, ref, K[6])
            for j in range(4):
                scale[j] = atol + max(abs(y[j]), abs(y_new[j])) * rtol
                err[j] = h * (
                    _E1 * K[0, j] + _E3 * K[2, j] + _E4 * K[3, j] + _E5 * K[4, j] + _E6 * K[5, j] + _E7 * K[6, j]
                )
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


@_njit(_ROWS_SIG, cache=True, nogil=True, error_model="numpy")
def integrate_rows(
    rhs,
    x0s,
    ref,
    t0,
    t_final,
    rtol,
    atol,
    guard,
    sample_times,
    max_steps,
    rows,
    x_final,
    status,
    t_end,
    n_accepted,
    n_rejected,
    samples,
):
    """The trajectories x0s[rows]; results written in place at the same rows.

    Releases the GIL, so several threads can run disjoint row sets at once (acrobotctl.integrate
    does that).

    Parameters
    ----------
    rhs : FunctionType(RHS_SIG)
        The closed loop's compiled ``rhs(t, x, ref, out)``.
    x0s : ndarray, shape (n, 4)
        Initial states.
    ref : ndarray, shape (7,)
        The reference and gains passed to ``rhs``.
    t0, t_final : float
        Start and end time [s].
    rtol, atol : float
        Tolerances of the Dormand-Prince 5(4) error control (scipy's RK45 rule).
    guard : float
        A run stops (status 1) where |theta1| or |theta2| reaches it, at t0 or after an accepted step [rad].
    sample_times : ndarray, shape (m,)
        Increasing times of the dense-output samples [s].
    max_steps : int
        Accepted steps after which a run stops (status 4).
    rows : ndarray of int64, shape (k,)
        The rows of ``x0s`` to integrate.
    x_final : ndarray, shape (n, 4)
        Out: the state at t_end.
    status : ndarray of int64, shape (n,)
        Out: 0 finished, 1 guard, 2 non-finite, 3 step underflow, 4 max steps.
    t_end : ndarray, shape (n,)
        Out: the time of the last accepted step.
    n_accepted, n_rejected : ndarray of int64, shape (n,)
        Out: the step counts.
    samples : ndarray, shape (n, m, 4)
        Out: the states at ``sample_times``, NaN after an early exit.

    Returns
    -------
    None
        Every result is written into the output arrays at the given rows.
    """
    for k in range(rows.shape[0]):
        i = rows[k]
        st, te, na, nr = _trajectory(
            rhs, x0s[i], ref, t0, t_final, rtol, atol, guard, sample_times, max_steps, x_final[i], samples[i]
        )
        status[i] = st
        t_end[i] = te
        n_accepted[i] = na
        n_rejected[i] = nr
