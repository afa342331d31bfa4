"""Benchmark: the pole study (studies/poles.yaml) on a local Dask cluster of 1 and then 2 workers.

Run from a checkout:  python benchmarks/bench_sweep.py [--full] [--poles N] [--grid N] [--sets balanced,ucb]

In one process, one run per worker count, each with a fresh results folder and fresh code caches
(NUMBA_CACHE_DIR, ACROBOTCTL_JIT_CACHE, ACROBOTCTL_CODE_CACHE: every run derives and compiles what it
needs, so the first run does not warm the second); ``--warm``: one set of caches for both, filled first by an
unmeasured run of one point; the workers are single-threaded processes (the
sweep's default sizing). Prints the time of each run, the speed-up, and whether the two tables are
byte-identical.

Reduced by default (the first 4 pole sets, the balanced set, a 21 x 21 grid); ``--full`` is the whole
study (14 pole sets x 2 sets, 101 x 101 grids: hours on 2 cores).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from acrobotctl import sweep as S  # noqa: E402
from acrobotctl.config import yaml_load  # noqa: E402

STUDY = REPO / "studies" / "poles.yaml"
CACHES = ("NUMBA_CACHE_DIR", "ACROBOTCTL_JIT_CACHE", "ACROBOTCTL_CODE_CACHE")


def reduced_study(full: bool, poles: int, grid: int, sets: list[str]) -> S.Study:
    raw = yaml_load(STUDY.read_text(encoding="utf-8"))
    if not full:
        raw["axes"]["params"] = sets
        raw["axes"]["synthesize.poles"] = raw["axes"]["synthesize.poles"][:poles]
        raw["stages"]["roa"]["set"]["grid"] = grid
    return S.validate_study(raw, where=str(STUDY), base_dir=STUDY.parent, name="poles")


def use_caches(folder: Path) -> None:
    for name in CACHES:  # inherited by the worker processes the cluster starts
        os.environ[name] = str(folder / name.lower())


def one_run(study: S.Study, workers: int, scratch: Path, warm: bool) -> tuple[float, str, S.SweepResult]:
    folder = scratch / f"workers-{workers}"
    use_caches(scratch / "warm" if warm else folder)
    started = time.perf_counter()
    done = S.run_points(study, folder / "results", scheduler="local", workers=workers)
    seconds = time.perf_counter() - started
    header, rows = S.table_rows(study, done.points)
    return seconds, S.to_csv(study, header, rows), done, stage_seconds(folder / "results")


def stage_seconds(results: Path) -> dict[str, float]:
    """Seconds each stage's computations took in all (the artifacts' meta.seconds), summed over the sets."""
    out: dict[str, float] = {}
    for path in sorted(results.glob("*/*/*.json")):
        meta = json.loads(path.read_text(encoding="utf-8")).get("meta", {})
        if "stage" in meta:
            out[meta["stage"]] = round(out.get(meta["stage"], 0.0) + float(meta.get("seconds", 0.0)), 2)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="the whole study (default: reduced)")
    ap.add_argument("--poles", type=int, default=4, help="pole sets of the reduced study (default 4)")
    ap.add_argument("--grid", type=int, default=21, help="grid points per axis of the reduced study (default 21)")
    ap.add_argument("--sets", default="balanced", help="parameter sets of the reduced study (default balanced)")
    ap.add_argument("--workers", default="1,2", help="worker counts, in order (default 1,2)")
    ap.add_argument(
        "--warm",
        action="store_true",
        help="share one set of code caches, filled first by an unmeasured run of one point (default: cold)",
    )
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    study = reduced_study(args.full, args.poles, args.grid, args.sets.split(","))
    counts = [int(w) for w in args.workers.split(",")]
    print(
        f"pole study ({'full' if args.full else 'reduced'}): {len(study.points)} points x {len(study.runs)} runs, "
        f"controllers {', '.join(study.controllers)}; load average {os.getloadavg()[0]:.2f}",
        file=sys.stderr,
    )
    out = {"points": len(study.points), "full": args.full, "warm": args.warm, "runs": {}}
    tables = {}
    with tempfile.TemporaryDirectory(prefix="acrobotctl-bench-sweep-") as scratch:
        if args.warm:  # derive and compile the closed loops once, outside the measured runs
            started = time.perf_counter()
            warmup = dataclasses.replace(study, points=study.points[:1])
            use_caches(Path(scratch) / "warm")
            S.run_points(warmup, Path(scratch) / "warm" / "results", scheduler="local", workers=1)
            print(f"warm-up (one point, not measured): {time.perf_counter() - started:.1f} s", file=sys.stderr)
        for w in counts:
            load = os.getloadavg()[0]
            seconds, table, done, per_stage = one_run(study, w, Path(scratch), args.warm)
            tables[w] = table
            out["runs"][w] = {
                "seconds": round(seconds, 2),
                "stage_runs_computed": done.computed,
                "stage_seconds": per_stage,
                "load_average_at_start": round(load, 2),
            }
            busy = ", ".join(f"{k} {v:.0f} s" for k, v in per_stage.items())
            print(
                f"{w} worker(s): {seconds:8.1f} s  ({done.computed} stage runs computed; computing: {busy}; "
                f"load average at start {load:.2f})",
                file=sys.stderr,
            )
    base = out["runs"][counts[0]]["seconds"]
    for w in counts[1:]:
        out["runs"][w]["speedup"] = round(base / out["runs"][w]["seconds"], 3)
        print(f"speed-up {counts[0]} -> {w} workers: {base / out['runs'][w]['seconds']:.2f}x", file=sys.stderr)
    out["tables_identical"] = len(set(tables.values())) == 1
    print(f"tables byte-identical: {out['tables_identical']}", file=sys.stderr)
    if args.json:
        print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
