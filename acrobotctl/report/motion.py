"""Pictures of the acrobot moving: a filmstrip (for the page and the PDF) and an animated GIF (for the HTML).

Both are drawn from a ``simulate`` artifact's samples: the joint angles, and the hip and tip positions
the stage records for each sample (``controllers.<name>.positions``); nothing is integrated or
re-derived here. The stick figure is the memo's Fig. 2 style (links, point masses, the centre of mass); a run that
diverged is drawn up to where it stopped, and its last pose is marked in red with the time.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from acrobotctl.report import figures as F
from acrobotctl.report.tables import MissingData

FILMSTRIP_POSES = 9  # poses per controller, at equal fractions of the motion
GIF_FRAMES_MAX = 100  # frames per animation: longer runs are played faster (the speed-up is printed)
GIF_FPS = 10
GIF_DPI = 90
DIVERGED_COLOR = "#b00020"


def _runs(sim, names) -> list[tuple[str, dict]]:
    runs = F.sim_runs(sim)
    return [(n, runs[n]) for n in F.ordered_controllers(runs) if not names or n in names]


def _sample_at(run: dict, t_query: float) -> tuple[int, bool]:
    """(index of the sample shown at t_query, past_the_end): the first sample at or after t_query, the last
    one once the run stopped."""
    t = F.arr(run["t"])
    if t_query >= t[-1]:
        return len(t) - 1, t_query > t[-1] + 1e-9
    return int(np.searchsorted(t, t_query)), False


def _positions(run: dict) -> tuple[np.ndarray, np.ndarray]:
    """The run's hip and tip positions, 2 x N each [m] (row 0 horizontal, row 1 height), as the stage stored them."""
    pos = run.get("positions")
    if not isinstance(pos, dict) or "hip" not in pos or "tip" not in pos:
        raise MissingData("simulate.json: a run has no key 'positions'")
    return F.arr(pos["hip"]), F.arr(pos["tip"])


def _points(positions: tuple[np.ndarray, np.ndarray], i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pivot, hip and tip of sample i."""
    hip, tip = positions
    return np.zeros(2), hip[:, i], tip[:, i]


def _lowest(positions: dict) -> float:
    """Lowest height of a point mass over the runs [m] (the axes' lower limit)."""
    return min(float(np.nanmin(p[1])) for pair in positions.values() for p in pair)


def _stopped(run: dict) -> bool:
    return run.get("status") not in (None, "ok")


def filmstrip_times(runs: list[tuple[str, dict]], poses: int) -> np.ndarray:
    """Times at equal fractions of the motion (cumulative |d theta1| + |d theta2| over all runs), not of the clock:
    a regulation that is over in a second gets its poses in that second; the last pose is the end of the run.

    Parameters
    ----------
    runs : list of (str, dict)
        Controller name and run (``t`` [s], ``x`` 4 x N) of a simulate artifact.
    poses : int
        Number of times.

    Returns
    -------
    numpy.ndarray
        ``poses`` times [s], increasing, on the clock of the longest run; equally spaced when nothing moves.
    """
    t_ref = max((F.arr(r["t"]) for _, r in runs), key=len)
    motion = np.zeros(len(t_ref))
    for _, r in runs:
        t, x = F.arr(r["t"]), F.arr(r["x"])
        step = np.abs(np.diff(x[0])) + np.abs(np.diff(x[1]))
        cum = np.concatenate([[0.0], np.cumsum(np.nan_to_num(step))])
        motion += np.interp(t_ref, t, cum, right=cum[-1])
    if motion[-1] <= 0:
        return np.linspace(t_ref[0], t_ref[-1], poses)
    times = np.interp(np.linspace(0.0, motion[-1], poses), motion, t_ref)
    times[-1] = t_ref[-1]  # the last pose is where the runs ended (at rest, or stopped)
    return times


def fig_filmstrip(params, sim, names=(), poses: int = FILMSTRIP_POSES) -> Figure:
    """One row per controller: the acrobot at ``poses`` times, side by side (Fig. 2 style), the same times for all.

    Parameters
    ----------
    params : Params
        The parameter set (the link lengths ``l1``, ``l2`` [m] set the scale).
    sim : Simulation
        A simulate artifact.
    names : sequence of str, optional
        Controllers to draw; empty means every one.
    poses : int, default 9
        Poses per controller.

    Returns
    -------
    matplotlib.figure.Figure
        The filmstrip.

    Raises
    ------
    MissingData
        If a run has no stored ``positions``.
    """
    runs = _runs(sim, names)
    times = filmstrip_times(runs, poses)
    reach = params.l1 + params.l2
    step = 1.6 * reach
    positions = {name: _positions(run) for name, run in runs}
    y_lo = min(-0.15 * reach, _lowest(positions) - 0.12 * reach)
    fig, axes = F.new_figure(0.3 + 0.55 * len(runs) * (1.15 * reach - y_lo) / reach, nrows=len(runs))
    for (name, run), ax in zip(runs, axes[:, 0], strict=False):
        style = F.controller_style(name, [n for n, _ in runs])
        for k, tq in enumerate(times):
            i, past = _sample_at(run, float(tq))
            ax.plot([k * step - 1.1 * reach, k * step + 1.1 * reach], [0, 0], color="0.8", lw=0.6, zorder=0)
            if past:
                ax.text(k * step, 0.4 * reach, "stopped", ha="center", va="center", color=DIVERGED_COLOR, fontsize=7)
                continue
            p0, p1, p2 = _points(positions[name], i)
            off = np.array([k * step, 0.0])
            ax.plot(
                [p0[0] + off[0], p1[0] + off[0], p2[0] + off[0]],
                [p0[1], p1[1], p2[1]],
                color=style["color"],
                lw=1.8,
                solid_capstyle="round",
            )
            ax.scatter(
                [p1[0] + off[0], p2[0] + off[0]],
                [p1[1], p2[1]],
                s=14,
                color="white",
                edgecolor=style["color"],
                linewidth=1.0,
                zorder=3,
            )
            ax.scatter([off[0]], [0.0], s=8, color="k", zorder=4)
        if _stopped(run):
            t_end = float(run.get("t_end") or F.arr(run["t"])[-1])
            ax.text(
                1.0,
                1.0,
                f"diverged at t = {t_end:.3g} s",
                transform=ax.transAxes,
                ha="right",
                va="top",
                color=DIVERGED_COLOR,
                fontsize=8,
            )
        ax.set_aspect("equal")
        ax.set_xlim(-1.2 * reach, (poses - 1) * step + 1.2 * reach)
        ax.set_ylim(y_lo, 1.15 * reach)
        ax.set_yticks([])
        ax.set_xticks([k * step for k in range(poses)], [f"{tq:.3g} s" for tq in times])
        ax.set_ylabel(style["label"], rotation=0, ha="right", va="center")
        for spine in ("left", "right", "top"):
            ax.spines[spine].set_visible(False)
    axes[-1, 0].set_xlabel("time")
    return fig


def _paletted(frames: list[np.ndarray]) -> list:
    """RGB frames (H x W x 3 uint8) as palette images for a GIF, all on one palette: every colour exactly when
    there are at most 256, else the 128 most frequent exactly (the white page, the links' colours) and 128
    spread over the others by a median cut; a colour not in the palette (an anti-aliased edge) is drawn in
    its nearest palette colour.

    Pillow's quantizing onto a given palette is approximate (it turned the white page grey), and a median cut
    per frame cost most of an animation's time; this is exact where it matters and the colours stay steady
    from frame to frame."""
    from PIL import Image

    packed = [(f[..., 0].astype(np.int64) << 16) | (f[..., 1].astype(np.int64) << 8) | f[..., 2] for f in frames]
    colours, counts = np.unique(np.concatenate([p.ravel() for p in packed]), return_counts=True)
    rgb = np.stack([(colours >> 16) & 255, (colours >> 8) & 255, colours & 255], axis=1)
    if len(colours) <= 256:
        palette = rgb
    else:  # the 128 most frequent exactly, the others' spread by a median cut of the distinct colours
        order = np.argsort(-counts, kind="stable")
        rest = rgb[order[128:]].astype(np.uint8)[None, :, :]
        cut = Image.fromarray(rest).quantize(colors=128, method=Image.Quantize.MEDIANCUT)
        extra = np.asarray(cut.getpalette()[: 3 * 128], dtype=np.int64).reshape(-1, 3)
        palette = np.concatenate([rgb[np.sort(order[:128])], extra])
    distance = ((rgb[:, None, :] - palette[None, :, :]) ** 2).sum(axis=2)
    index = np.argmin(distance, axis=1).astype(np.uint8)  # colour -> palette entry (a kept colour -> itself)
    flat = [int(v) for v in palette.ravel()]
    out = []
    for p in packed:
        im = Image.fromarray(index[np.searchsorted(colours, p)], mode="P")
        im.putpalette(flat)
        out.append(im)
    return out


def write_gif(params, sim, path: Path, names=()) -> dict:
    """An animated GIF of every controller's run side by side; returns {frames, speedup, seconds}.

    Parameters
    ----------
    params : Params
        The parameter set (the link lengths set the scale).
    sim : Simulation
        A simulate artifact.
    path : Path
        The GIF to write (its folder is created).
    names : sequence of str, optional
        Controllers to draw; empty means every one.

    Returns
    -------
    dict
        ``frames`` (at most 100), ``speedup`` (simulated seconds per played second at 10 frames/s) and
        ``seconds`` (the simulated duration [s]).

    Raises
    ------
    MissingData
        If a run has no stored ``positions``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    runs = _runs(sim, names)
    t_final = float(sim.t_final or max(F.arr(r["t"])[-1] for _, r in runs))
    natural = max(2, int(math.ceil(t_final * GIF_FPS)) + 1)
    frames = min(natural, GIF_FRAMES_MAX)
    times = np.linspace(0.0, t_final, frames)
    speedup = (t_final * GIF_FPS) / max(frames - 1, 1)
    reach = params.l1 + params.l2
    positions = {name: _positions(run) for name, run in runs}
    y_lo = min(-0.15 * reach, _lowest(positions) - 0.12 * reach)
    with F.plt.rc_context(F.RC):
        fig = Figure(figsize=(2.2 * len(runs), 0.45 + 2.2 * (1.15 * reach - y_lo) / (2.3 * reach)), dpi=GIF_DPI)
        canvas = FigureCanvasAgg(fig)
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
            (line,) = ax.plot([], [], color=style["color"], lw=2.2, marker="o", ms=4, mfc="white", animated=True)
            label = ax.text(0.02, 0.02, "", transform=ax.transAxes, fontsize=7, animated=True)
            artists.append((run, positions[name], line, label))
        clock = fig.text(0.5, 0.01, "", ha="center", fontsize=8, animated=True)

        # The page (titles, ground) is drawn once; each frame restores it and draws only the moving parts
        # (blitting): a full redraw per frame made the GIFs most of an HTML report's time.
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        images = []
        for tq in times:
            tq = float(tq)
            canvas.restore_region(background)
            for run, pos, line, label in artists:
                i, past = _sample_at(run, tq)
                p0, p1, p2 = _points(pos, i)
                line.set_data([p0[0], p1[0], p2[0]], [p0[1], p1[1], p2[1]])
                if past or (_stopped(run) and tq >= F.arr(run["t"])[-1]):
                    line.set_color(DIVERGED_COLOR)
                    label.set_text(f"diverged at {float(run.get('t_end') or tq):.3g} s")
                    label.set_color(DIVERGED_COLOR)
                fig.draw_artist(line)
                fig.draw_artist(label)
            clock.set_text(f"t = {tq:5.2f} s" + (f"  (x{speedup:.2g} speed)" if speedup > 1.01 else ""))
            fig.draw_artist(clock)
            images.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
        frames_p = _paletted(images)
        path.parent.mkdir(parents=True, exist_ok=True)
        frames_p[0].save(path, save_all=True, append_images=frames_p[1:], duration=int(1000 / GIF_FPS), loop=0)
    return {"frames": frames, "speedup": speedup, "seconds": t_final}
