"""The acrobot report: where a cold ``acrobotctl report`` spends its time, and the animation writer against
matplotlib's own (the baseline).

    python benchmarks/report_bench.py                 # ucb
    python benchmarks/report_bench.py --params balanced

In one process, with an empty results folder in a temporary directory:

1. **stages**: every artifact the report needs, computed (``build_report`` with no documents: the stages,
   then figures/ and tables/);
2. **html**: the report again from the stored artifacts, HTML only (figures, typesetting, animations);
3. **pdf**: the PDF from that HTML (WeasyPrint);
4. **animation**: ``motion.write_gif`` for the tracking run against the baseline it replaced, matplotlib's
   ``FuncAnimation`` saved with ``PillowWriter`` (a full redraw and a median cut per frame), same frames.

The sum of 1-3 is close to the cold ``acrobotctl report`` (which draws the figures once, not twice).
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def baseline_gif(params, sim, path: Path) -> None:
    """The former writer, as it was: FuncAnimation + PillowWriter (every frame redrawn whole and quantized on
    its own)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.figure import Figure

    from acrobotctl.report import figures as F
    from acrobotctl.report import motion as M

    names = ()

    runs = M._runs(sim, names)
    t_final = float(sim.t_final or max(F.arr(r["t"])[-1] for _, r in runs))
    natural = max(2, int(math.ceil(t_final * M.GIF_FPS)) + 1)
    frames = min(natural, M.GIF_FRAMES_MAX)
    times = np.linspace(0.0, t_final, frames)
    speedup = (t_final * M.GIF_FPS) / max(frames - 1, 1)
    reach = params.l1 + params.l2
    positions = {name: M._positions(run) for name, run in runs}
    y_lo = min(-0.15 * reach, M._lowest(positions) - 0.12 * reach)
    with F.plt.rc_context(F.RC):
        fig = Figure(figsize=(2.2 * len(runs), 0.45 + 2.2 * (1.15 * reach - y_lo) / (2.3 * reach)))
        axes = fig.subplots(1, len(runs), squeeze=False)[0]
        fig.subplots_adjust(left=0.01, right=0.99, bottom=0.14, top=0.86, wspace=0.04)
        artists = []
        for (name, run), ax in zip(runs, axes, strict=False):
            style = F.controller_style(name, [n for n, _ in runs])
            ax.set_aspect("equal")
            ax.set_xlim(-1.15 * reach, 1.15 * reach)
            ax.set_ylim(y_lo, 1.15 * reach)
            ax.set_xticks([])
            ax.set_yticks([])
            for spine in ax.spines.values():
                spine.set_visible(False)
            ax.set_title(style["label"], fontsize=9)
            ax.plot([-0.3 * reach, 0.3 * reach], [0, 0], color="0.4", lw=3)
            (line,) = ax.plot([], [], color=style["color"], lw=2.2, marker="o", ms=4, mfc="white")
            label = ax.text(0.02, 0.02, "", transform=ax.transAxes, fontsize=7)
            artists.append((run, positions[name], line, label))
        clock = fig.text(0.5, 0.01, "", ha="center", fontsize=8)

        def draw(k):
            tq = float(times[k])
            for run, pos, line, label in artists:
                i, past = M._sample_at(run, tq)
                p0, p1, p2 = M._points(pos, i)
                line.set_data([p0[0], p1[0], p2[0]], [p0[1], p1[1], p2[1]])
                if past or (M._stopped(run) and tq >= F.arr(run["t"])[-1]):
                    line.set_color(M.DIVERGED_COLOR)
                    label.set_text(f"diverged at {float(run.get('t_end') or tq):.3g} s")
                    label.set_color(M.DIVERGED_COLOR)
            clock.set_text(f"t = {tq:5.2f} s" + (f"  (x{speedup:.2g} speed)" if speedup > 1.01 else ""))
            return []

        anim = FuncAnimation(fig, draw, frames=frames, blit=False)
        path.parent.mkdir(parents=True, exist_ok=True)
        anim.save(str(path), writer=PillowWriter(fps=M.GIF_FPS), dpi=M.GIF_DPI)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", default="ucb")
    a = ap.parse_args()
    from acrobotctl import api
    from acrobotctl.report import motion as M
    from acrobotctl.report.build import build_report
    from acrobotctl.report.render import write_pdf

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        cfg = api.load(a.params)
        t0 = time.perf_counter()
        build_report(config=cfg, out=tmp / "r0", results=tmp / "res", formats=())
        t_stages = time.perf_counter() - t0
        t0 = time.perf_counter()
        build_report(config=cfg, out=tmp / "r1", results=tmp / "res", formats=("html",))
        t_html = time.perf_counter() - t0
        t0 = time.perf_counter()
        write_pdf(tmp / "r1" / "report.html", tmp / "r1" / "report.pdf")
        t_pdf = time.perf_counter() - t0
        sim = api.run("simulate", cfg, results=tmp / "res", scenario="tracking")
        t0 = time.perf_counter()
        M.write_gif(cfg.params, sim, tmp / "new.gif")
        t_new = time.perf_counter() - t0
        t0 = time.perf_counter()
        baseline_gif(cfg.params, sim, tmp / "old.gif")
        t_old = time.perf_counter() - t0
    print(f"load average at start {load:.2f}; parameter set {a.params}; an empty results folder")
    print(f"stages (+ figures, tables)  {t_stages:7.1f} s")
    print(f"html from stored artifacts  {t_html:7.1f} s")
    print(f"pdf from the html           {t_pdf:7.1f} s")
    print(f"animation (tracking run)    {t_new:7.2f} s   baseline FuncAnimation+PillowWriter {t_old:6.2f} s")
    print(f"                                        ratio baseline / ours {t_old / t_new:5.1f}")


if __name__ == "__main__":
    main()
