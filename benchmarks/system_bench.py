"""System files: the cold report of each shipped system, and the batch ROA integrator against a solve_ivp loop.

    python benchmarks/system_bench.py                     # every shipped system, 9 x 9 grids
    python benchmarks/system_bench.py --systems pendubot --grid 15 --no-report

For each system, in one process:

1. **design**: ``generic_control.design`` (the three controllers, from the derived system);
2. **batch**: ``generic_control._roa_runs`` on a grid x grid map at the default step (one RK4 batch; the
   ``roa`` command runs it twice, at the step and at half of it), per controller;
3. **baseline**: ``generic_control.simulate`` (scipy solve_ivp, rtol 1e-9) from the same initial states, one
   after the other; the **ratio** is baseline time / batch time, and **agree** counts the points both
   classify alike (the roa criterion applied to the adaptive run's final state);
4. **report** (unless ``--no-report``): ``build_system_report`` into a temporary folder, HTML and PDF, from
   loading the file (the cold report of ``acrobotctl report --params SYSTEM``).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def _classify_adaptive(gc, system, d, name, x0) -> int:
    run = gc.simulate(system, d, name, x0=x0, t_final=gc.HORIZON)
    up = np.array([float(v) for v in system.spec.upright] + [0.0, 0.0])
    dev = np.abs(run["x"] - up[:, None])
    if run["status"] != "ok" or np.max(dev[:2]) >= gc.GUARD:
        return gc.DIVERGED
    return gc.CONVERGED if np.max(dev[:, -1]) < gc.CONVERGED_TOL else gc.UNDECIDED


def bench(name: str, grid: int, report: bool) -> dict:
    from acrobotctl.model import generic_control as gc
    from acrobotctl.model.lagrangian import load_system

    t0 = time.perf_counter()
    system = load_system(name)
    t_load = time.perf_counter() - t0
    t0 = time.perf_counter()
    d = gc.design(system)
    t_design = time.perf_counter() - t0
    out = {"system": name, "load_s": t_load, "design_s": t_design, "controllers": {}}
    window = gc.default_window(system)
    for c in gc.CONTROLLERS:
        t0 = time.perf_counter()
        batch = gc._roa_runs(system, d, c, window=window, points=grid, step=gc.STEP)
        t_batch = time.perf_counter() - t0
        t0 = time.perf_counter()
        agree = 0
        for i, q2 in enumerate(batch["q2"]):
            for j, q1 in enumerate(batch["q1"]):
                agree += _classify_adaptive(gc, system, d, c, [q1, q2, 0.0, 0.0]) == batch["status"][i, j]
        t_loop = time.perf_counter() - t0
        out["controllers"][c] = {
            "batch_s": t_batch,
            "loop_s": t_loop,
            "ratio": t_loop / t_batch,
            "agree": f"{agree}/{grid * grid}",
        }
    if report:
        from acrobotctl.report.system_report import build_system_report

        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            build_system_report(load_system(name), out=Path(tmp) / "r", formats=("html", "pdf"))
            out["report_s"] = time.perf_counter() - t0
    return out


def main() -> None:
    from acrobotctl.model.lagrangian import available_systems

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--systems", default=",".join(available_systems()))
    ap.add_argument("--grid", type=int, default=9)
    ap.add_argument("--no-report", action="store_true")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows = [bench(n.strip(), a.grid, not a.no_report) for n in a.systems.split(",") if n.strip()]
    if a.json:
        print(json.dumps({"load_average": load, "grid": a.grid, "systems": rows}, indent=1))
        return
    print(f"load average at start {load:.2f}; {a.grid} x {a.grid} grids, one RK4 batch at {0.01:g} s per map")
    print(f"{'system':16} {'design s':>9} {'report s':>9}  controller  batch s  solve_ivp s  ratio  agree")
    for r in rows:
        first = True
        for c, v in r["controllers"].items():
            head = (
                f"{r['system']:16} {r['design_s']:9.1f} {r.get('report_s', float('nan')):9.1f}" if first else " " * 36
            )
            print(f"{head}  {c:10} {v['batch_s']:8.2f} {v['loop_s']:12.2f} {v['ratio']:6.1f}  {v['agree']}")
            first = False


if __name__ == "__main__":
    main()
