"""Benchmark: a per-trajectory solve_ivp loop against the batch integrator, on the same initial conditions.

Run from a checkout:  python benchmarks/roa_bench.py [--n 10000] [--subset 100] [--params balanced]

For each controller, in one process:
  * the batch integrator (acrobotctl.integrate) on n initial conditions of the theta-dot = 0 slice
    (an evenly spaced grid over the default window), warm: compiled code loaded first, its time
    reported as compile time;
  * a loop of scipy.integrate.solve_ivp (RK45, the same rtol/atol, terminal events at |theta| = 3,
    the closed loop's Python rhs) on an evenly spaced subset of the same initial conditions; its
    per-trajectory time is extrapolated to n (said so in the output);
  * trajectories per second of both, the ratio, and the agreement on the subset (classification,
    and the largest difference of the states at t = 1 s).
Then the 101 x 101 grid for the three controllers (the roa stage's grid code) in fresh subprocesses:
cold (empty numba and JIT caches: everything compiled) and warm (the caches the cold run left).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from acrobotctl import integrate as I  # noqa: E402
from acrobotctl.options import RoaOptions  # noqa: E402
from acrobotctl.stages import roa  # noqa: E402


def synth_artifact(params: str, results: Path):
    from acrobotctl.config import load_params
    from acrobotctl.pipeline import Runner, Store

    p = load_params(params)
    return Runner(params=p, store=Store(results, p.name), log=lambda m: print(f"  [{m}]", file=sys.stderr)).run(
        "synthesize", {}
    )


def initial_conditions(n: int) -> np.ndarray:
    side = int(round(math.sqrt(n)))
    t1, t2 = roa.grid_axes(tuple(RoaOptions().window), side)
    T1, T2 = np.meshgrid(t1, t2, indexing="ij")
    x0 = np.zeros((T1.size, 4))
    x0[:, 0] = T1.ravel()
    x0[:, 1] = T2.ravel()
    return x0


def solve_ivp_loop(rhs, x0s: np.ndarray, ref, rtol: float, atol: float):
    """The loop a user would write: solve_ivp per initial condition, terminal events at the guard."""
    from scipy.integrate import solve_ivp

    from acrobotctl.integrate import scipy_fun

    fun = scipy_fun(rhs, ref)

    def hit1(t, x):
        return roa.GUARD - abs(x[0])

    def hit2(t, x):
        return roa.GUARD - abs(x[1])

    hit1.terminal = hit2.terminal = True
    classes, at1 = [], []
    for x0 in x0s:
        sol = solve_ivp(
            fun, (0.0, roa.HORIZON), x0, method="RK45", rtol=rtol, atol=atol, events=(hit1, hit2), dense_output=True
        )
        if sol.status == 0:
            cls = roa.STATUS_CONVERGED if np.max(np.abs(sol.y[:, -1])) < roa.CONVERGED_TOL else roa.STATUS_UNDECIDED
        else:
            cls = roa.STATUS_DIVERGED  # event (guard) or failure
        classes.append(cls)
        at1.append(sol.sol(1.0) if sol.t[-1] >= 1.0 else np.full(4, np.nan))
    return np.array(classes), np.array(at1)


def bench_controller(name: str, synth, x0s: np.ndarray, subset: int, rtol: float, atol: float) -> dict:
    from acrobotctl.config import load_params
    from acrobotctl.model.controllers import closed_loop_source

    src = closed_loop_source(load_params(synth.meta["params_name"]), name)  # derived, never the artifact's text
    ref = roa.regulation_ref(roa._gains(synth, name))
    bi = I.batch_integrator(src)
    compile_s = bi.compile()
    res = bi.integrate(x0s, ref=ref, t_final=roa.HORIZON, rtol=rtol, atol=atol, guard=roa.GUARD, sample_times=[1.0])
    best = res.seconds
    for _ in range(2):  # best of three warm runs (the machine is shared)
        again = bi.integrate(
            x0s, ref=ref, t_final=roa.HORIZON, rtol=rtol, atol=atol, guard=roa.GUARD, sample_times=[1.0]
        )
        best = min(best, again.seconds)
    ours = roa.classify(res.status, res.x_final)
    idx = np.linspace(0, len(x0s) - 1, subset).round().astype(int)
    py = I.python_closed_loop(src)
    started = time.perf_counter()
    theirs, at1 = solve_ivp_loop(py["rhs"], x0s[idx], ref, rtol, atol)
    loop_s = time.perf_counter() - started
    both = np.all(np.isfinite(at1), axis=1) & np.all(np.isfinite(res.samples[idx, 0]), axis=1)
    diff = float(np.max(np.abs(at1[both] - res.samples[idx, 0][both]))) if both.any() else float("nan")
    per_loop = loop_s / subset
    per_batch = best / len(x0s)
    return {
        "controller": name,
        "n": len(x0s),
        "batch_seconds": best,
        "batch_traj_per_s": len(x0s) / best,
        "compile_seconds": compile_s,
        "loop_subset": subset,
        "loop_seconds_subset": loop_s,
        "loop_traj_per_s": 1.0 / per_loop,
        "loop_seconds_extrapolated": per_loop * len(x0s),
        "ratio": per_loop / per_batch,
        "classification_mismatches": int(np.sum(theirs != ours[idx])),
        "max_state_diff_t1": diff,
        "classes": {k: int(np.sum(ours == v)) for k, v in roa.STATUS_CODES.items()},
    }


GRID_SNIPPET = r"""
import json, sys, time
t0 = time.perf_counter()
from acrobotctl.stages import roa
from acrobotctl.config import load_params
from acrobotctl.model.controllers import closed_loop_source
from acrobotctl.artifact_types import ControllerSet
synth = ControllerSet.from_dict(json.load(open(sys.argv[1])))
names = sys.argv[2].split(",")
params = load_params(synth.meta["params_name"])
t1 = time.perf_counter()
data = roa.estimate_region_of_attraction({c: closed_loop_source(params, c) for c in names},
                                         {c: roa.regulation_ref(roa._gains(synth, c)) for c in names},
                                         method="grid", grid=101)
t2 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "grid_s": t2 - t1, "area": data["grid"]["area"]}))
"""


def grid_subprocess(synth_path: Path, names: list[str], numba_cache: Path, jit_cache: Path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(numba_cache), ACROBOTCTL_JIT_CACHE=str(jit_cache))
    started = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", GRID_SNIPPET, str(synth_path), ",".join(names)],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        cwd=REPO,
    )
    wall = time.perf_counter() - started
    info = json.loads(out.stdout.strip().splitlines()[-1])
    info["wall_s"] = wall
    return info


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="balanced")
    ap.add_argument("--results", type=Path, default=REPO / "results")
    ap.add_argument("--n", type=int, default=10000, help="trajectories for the batch integrator (a square grid)")
    ap.add_argument("--subset", type=int, default=100, help="trajectories for the solve_ivp loop")
    ap.add_argument("--controllers", default="linear,schedule,nonlinear")
    ap.add_argument("--rtol", type=float, default=RoaOptions().rtol)
    ap.add_argument("--atol", type=float, default=RoaOptions().atol)
    ap.add_argument("--no-grid", action="store_true", help="skip the 101 x 101 cold/warm subprocess runs")
    ap.add_argument("--json", action="store_true", help="print the figures as JSON too")
    args = ap.parse_args(argv)

    import numba

    names = [c for c in args.controllers.split(",") if c]
    print(
        f"machine: {os.cpu_count()} cores, numba {numba.__version__} with {numba.get_num_threads()} threads "
        f"({numba.threading_layer() if hasattr(numba, 'threading_layer') else '?'}), "
        f"load average {os.getloadavg()[0]:.2f}"
        if hasattr(os, "getloadavg")
        else ""
    )
    synth = synth_artifact(args.params, args.results)
    x0s = initial_conditions(args.n)
    print(
        f"{len(x0s)} initial conditions (grid over theta1 x theta2 = {tuple(RoaOptions().window)}, zero velocity), "
        f"10 s, RK45 rtol {args.rtol:g} atol {args.atol:g}"
    )
    print(
        "solve_ivp loop: measured on an evenly spaced subset of "
        f"{args.subset} and extrapolated per trajectory to {len(x0s)}"
    )
    rows = []
    header = (
        f"{'controller':<18}{'batch traj/s':>14}{'loop traj/s':>13}{'ratio':>9}{'compile s':>11}"
        f"{'batch s':>9}{'loop s (extrap.)':>18}{'class. diff':>13}{'max|dx(1s)|':>13}"
    )
    print(header)
    for name in names:
        r = bench_controller(name, synth, x0s, args.subset, args.rtol, args.atol)
        rows.append(r)
        print(
            f"{name:<18}{r['batch_traj_per_s']:>14.0f}{r['loop_traj_per_s']:>13.1f}{r['ratio']:>9.0f}"
            f"{r['compile_seconds']:>11.2f}{r['batch_seconds']:>9.3f}{r['loop_seconds_extrapolated']:>18.1f}"
            f"{r['classification_mismatches']:>8d}/{r['loop_subset']:<4d}{r['max_state_diff_t1']:>13.2e}"
        )
    grid = {}
    if not args.no_grid:
        with tempfile.TemporaryDirectory(prefix="roa-bench-") as tmp:
            tmp = Path(tmp)
            synth_path = tmp / "synthesize.json"
            synth_path.write_text(json.dumps(synth.to_dict()))
            cold = grid_subprocess(synth_path, names, tmp / "numba", tmp / "jit")
            warm = grid_subprocess(synth_path, names, tmp / "numba", tmp / "jit")
        grid = {"cold": cold, "warm": warm}
        for label, g in grid.items():
            print(
                f"101 x 101 grid, {len(names)} controllers, {label:<4} caches: {g['grid_s']:.2f} s "
                f"(compile + run, in process; {g['import_s']:.2f} s imports; {g['wall_s']:.2f} s process wall)"
            )
    if args.json:
        print(json.dumps({"controllers": rows, "grid": grid}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
