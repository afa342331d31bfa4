"""Benchmark: the 4-D region-of-attraction volume by Monte-Carlo, against a solve_ivp loop on the same states.

Run from a checkout:  python benchmarks/montecarlo_bench.py [--samples 1000000] [--subset 200] [--params balanced]

For each controller, in one process:
  * the roa stage's Monte-Carlo code (``roa.montecarlo_volume``: the batch integrator on ``--samples`` uniform
    states of the default box, the stage's chunks and classification), warm: the compiled code is loaded
    first (its time reported as compile time);
  * a loop of scipy.integrate.solve_ivp (RK45, the same rtol/atol, terminal events at the guard, the closed
    loop's Python rhs) on the first ``--subset`` of the same states; its per-trajectory time is
    extrapolated to ``--samples`` (said so in the output);
  * trajectories per second of both, the ratio, and the classification mismatches on the subset.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "benchmarks"))

from roa_bench import solve_ivp_loop, synth_artifact  # noqa: E402

from acrobotctl import integrate as I  # noqa: E402
from acrobotctl.options import RoaOptions  # noqa: E402
from acrobotctl.stages import roa  # noqa: E402


def bench_controller(name: str, synth, samples: int, subset: int, opts: RoaOptions) -> dict:
    from acrobotctl.config import load_params
    from acrobotctl.model.controllers import closed_loop_source

    src = closed_loop_source(load_params(synth.meta["params_name"]), name)  # derived, never the artifact's text
    ref = roa.regulation_ref(roa._gains(synth, name))
    runner = roa.ClosedLoopRunner(src, ref, rtol=opts.rtol, atol=opts.atol)
    compile_s = runner.integrator.compile()
    started = time.perf_counter()
    mc = roa.montecarlo_volume({name: runner}, box=opts.box, samples=samples, seed=opts.seed)
    batch_s = time.perf_counter() - started

    x0s = next(roa.sample_box(opts.box, min(subset, samples), opts.seed))  # the first states of the same draw
    ours = roa.ClosedLoopRunner(src, ref, rtol=opts.rtol, atol=opts.atol).run(x0s)[0]
    py = I.python_closed_loop(src)
    started = time.perf_counter()
    theirs, _ = solve_ivp_loop(py["rhs"], x0s, ref, opts.rtol, opts.atol)
    loop_s = time.perf_counter() - started
    per_loop = loop_s / len(x0s)
    return {
        "controller": name,
        "samples": samples,
        "batch_seconds": batch_s,
        "batch_traj_per_s": samples / batch_s,
        "compile_seconds": compile_s,
        "loop_subset": len(x0s),
        "loop_traj_per_s": 1.0 / per_loop,
        "loop_seconds_extrapolated": per_loop * samples,
        "ratio": per_loop / (batch_s / samples),
        "classification_mismatches": int(np.sum(theirs != ours)),
        "volume": mc["volume"][name],
        "volume_ci95": mc["volume_ci95"][name],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--params", default="balanced")
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--subset", type=int, default=200)
    ap.add_argument("--controllers", default="linear,nonlinear")
    ap.add_argument("--rtol", type=float, default=RoaOptions().rtol)
    ap.add_argument("--atol", type=float, default=RoaOptions().atol)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    opts = RoaOptions(rtol=args.rtol, atol=args.atol)
    synth = synth_artifact(args.params, args.results)
    rows = [bench_controller(c, synth, args.samples, args.subset, opts) for c in args.controllers.split(",")]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(
        f"4-D Monte-Carlo, {args.params}, box {opts.box}, rtol {opts.rtol:g}, atol {opts.atol:g}, "
        f"{I.get_workers()} threads, load average {os.getloadavg()[0]:.1f}; "
        f"solve_ivp on the first {args.subset} states, extrapolated"
    )
    print(
        f"{'controller':<12} {'samples':>9} {'batch s':>9} {'traj/s':>10} {'loop traj/s':>12} "
        f"{'loop s (extrap.)':>17} {'ratio':>8} {'mismatch':>9} {'volume [95 %]':>24}"
    )
    for r in rows:
        lo, hi = r["volume_ci95"]
        print(
            f"{r['controller']:<12} {r['samples']:>9} {r['batch_seconds']:>9.2f} {r['batch_traj_per_s']:>10.0f} "
            f"{r['loop_traj_per_s']:>12.1f} {r['loop_seconds_extrapolated']:>17.0f} {r['ratio']:>7.0f}x "
            f"{r['classification_mismatches']:>9} {r['volume']:>9.4g} [{lo:.4g}, {hi:.4g}]"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
