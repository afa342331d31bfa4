"""Artifact -> matplotlib Figure, for the memo's Figs. 1, 2, 4, 6, 9-13 and 15, and the SVG writer.

Style, fixed here for every figure: the Agg backend; 9 pt text; figures 6.5 in
wide (the text width of an A4 page with 2 cm margins, so they are shown at
100 % in the PDF); axis labels with units; one colour and one line style per
controller throughout (:data:`CONTROLLER_STYLE`; the linear controller is dashed,
as in attraction.m); parameter sets always in the order balanced, ucb, others.

Byte stability: SVG is written with ``svg.hashsalt`` fixed (clip-path and glyph
ids), ``svg.fonttype = 'path'`` (text as outlines: no dependence on the viewer's
fonts) and metadata ``Date = None``; the same data give the same bytes.

Every figure function only reads typed artifacts (acrobotctl.artifact_types) and
Params (names; the schematic of Fig. 1) and draws what they hold: positions, the
balancing coordinate, polynomial values, areas, counts come from the stages. What
stays here is drawing: unit and axis choices, wrapping an angle to the plotted
range, breaking a line where it wraps, colours. A missing nested key raises
:class:`~acrobotctl.report.tables.MissingData`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from acrobotctl.model.memo import is_table1_actual, table1_column  # noqa: E402
from acrobotctl.report.tables import MissingData, need  # noqa: E402

WIDTH_IN = 6.5  # text width of A4 with 2 cm margins (170 mm)

RC = {
    "font.size": 9,
    "axes.titlesize": 9,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "lines.linewidth": 1.4,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "svg.hashsalt": "acrobotctl-report",
    "svg.fonttype": "path",
    "figure.dpi": 100,
    "savefig.bbox": None,  # every figure exactly WIDTH_IN wide: the same scale on the page
    "axes.spines.top": False,
    "axes.spines.right": False,
}

# One colour and line style per controller, in every figure (tab10 colours; colour-blind-safe pairs).
CONTROLLER_STYLE: dict[str, dict[str, Any]] = {
    "linear": {"color": "#1f77b4", "linestyle": "--", "label": "linear"},
    "schedule": {"color": "#ff7f0e", "linestyle": "-.", "label": "gain-scheduled"},
    "nonlinear": {"color": "#2ca02c", "linestyle": "-", "label": "nonlinear"},
}
EXTRA_COLOURS = ("#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf")
REFERENCE_STYLE = {"color": "0.25", "linestyle": ":", "linewidth": 1.2, "label": "reference y_d"}
SET_COLOURS = {"Balanced Value": "#444444", "Actual Value": "#7b3294"}  # by Table 1 column (values, not names)


def controller_style(name: str, all_names: Iterable[str] = ()) -> dict[str, Any]:
    """Style of a controller; names beyond the three of the memo get extra colours in sorted-name order.

    Parameters
    ----------
    name : str
        The controller.
    all_names : iterable of str, optional
        Every controller drawn in the report (fixes each one's colour).

    Returns
    -------
    dict
        ``color``, ``linestyle`` and ``label`` (a copy).
    """
    if name in CONTROLLER_STYLE:
        return dict(CONTROLLER_STYLE[name])
    extras = sorted(n for n in set(all_names) | {name} if n not in CONTROLLER_STYLE)
    i = extras.index(name)
    return {"color": EXTRA_COLOURS[i % len(EXTRA_COLOURS)], "linestyle": (0, (5, 1, 1, 1, 1, 1)), "label": name}


def ordered_controllers(names: Iterable[str]) -> list[str]:
    """The controllers in the memo's order, then any others by name.

    Parameters
    ----------
    names : iterable of str
        Controller names.

    Returns
    -------
    list of str
        See `tables.controller_order`.
    """
    from acrobotctl.report.tables import controller_order

    return controller_order(names)


def new_figure(height_in: float, ncols: int = 1, nrows: int = 1, **kw) -> tuple[Figure, Any]:
    """A figure of the report's width with a grid of axes, in the report's style.

    Parameters
    ----------
    height_in : float
        Height [in].
    ncols, nrows : int, default 1
        The grid.
    **kw :
        Passed to ``Figure.subplots``.

    Returns
    -------
    (Figure, numpy.ndarray of Axes)
        The figure and its axes, always 2-D (``nrows`` x ``ncols``).
    """
    with plt.rc_context(RC):
        fig = Figure(figsize=(WIDTH_IN, height_in), layout="constrained")
        axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def save_svg(fig: Figure, path: Path) -> None:
    """Write an SVG whose bytes depend only on the figure (fixed hash salt, no date).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    path : Path
        The file to write (its folder must exist).
    """
    with plt.rc_context(RC):
        fig.savefig(path, format="svg", metadata={"Date": None, "Creator": "acrobotctl (matplotlib)"})


def arr(values: Any) -> np.ndarray:
    """JSON list (with null for NaN) -> float array.

    Parameters
    ----------
    values : Any
        A number or a (nested) list; None entries become NaN.

    Returns
    -------
    numpy.ndarray
        A float array of the same shape.
    """
    return np.array(
        [np.nan if v is None else v for v in np.ravel(np.array(values, dtype=object))], dtype=float
    ).reshape(np.shape(np.array(values, dtype=object)))


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into [-pi, pi).

    Parameters
    ----------
    angle : array_like
        Angles [rad].

    Returns
    -------
    numpy.ndarray
        The wrapped angles [rad].
    """
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def break_jumps(x: np.ndarray, y: np.ndarray, limit: float = np.pi) -> tuple[np.ndarray, np.ndarray]:
    """Insert NaN where a wrapped curve jumps, so lines are not drawn across the plot.

    Parameters
    ----------
    x, y : numpy.ndarray
        The curve's coordinates (same length).
    limit : float, default pi
        A step larger than this in x or y is a jump.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        ``x`` and ``y`` with a NaN inserted after each jump.
    """
    jumps = np.where((np.abs(np.diff(x)) > limit) | (np.abs(np.diff(y)) > limit))[0]
    return np.insert(x, jumps + 1, np.nan), np.insert(y, jumps + 1, np.nan)


def plain(text: str) -> str:
    """A user string (a parameter file's name) as literal matplotlib text: '$' would start mathtext; bidi and
    control characters are shown as [U+XXXX], and a very long string is cut.

    Parameters
    ----------
    text : str
        The string (anything else is converted with ``str``).

    Returns
    -------
    str
        At most 200 characters (plus a note), ``$`` escaped; a leading ``_`` gets a space before it
        (matplotlib leaves a label starting with ``_`` out of the legend).
    """
    from acrobotctl.report.formatting import clip, neutralize

    out = clip(neutralize(str(text)), 200).replace("$", r"\$")
    return " " + out if out.startswith("_") else out


def outside_legend(fig: Figure, ax) -> None:
    """One legend above the panels, in one row where it fits, so it never covers a curve.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    ax : matplotlib.axes.Axes
        The axes whose labelled artists are listed.
    """
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper center", ncols=len(labels) if len(labels) <= 4 else 3, frameon=False)


def pi_ticks(ax, axis: str = "x", span: float = np.pi) -> None:
    """Five ticks from -span to span on one axis, labelled in multiples of pi when ``span`` is pi.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes.
    axis : {"x", "y"}, default "x"
        Which axis.
    span : float, default pi
        The largest tick [rad].
    """
    ticks = np.array([-1, -0.5, 0, 0.5, 1]) * span
    labels = ["-π", "-π/2", "0", "π/2", "π"] if span == np.pi else [f"{t:g}" for t in ticks]
    (ax.set_xticks if axis == "x" else ax.set_yticks)(ticks, labels)


# --- Figs. 1, 2 ----------------------------------------------------------------------------------

# Fig. 1 is a schematic of the conventions, drawn from the parameters alone (no stage output): one pose,
# chosen to show both angles positive; its hip and tip follow the model's convention (x right, y up).
SCHEMATIC_POSE = (0.35, 0.75)  # theta1, theta2 [rad]


def _schematic_points(params, theta1: float, theta2: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    p0 = np.zeros(2)
    p1 = params.l1 * np.array([math.sin(theta1), math.cos(theta1)])
    p2 = p1 + params.l2 * np.array([math.sin(theta1 + theta2), math.cos(theta1 + theta2)])
    return p0, p1, p2


def _draw_acrobot(ax, params, th1, th2, *, scale_mass=True, color="k", alpha=1.0, com=True):
    p0, p1, p2 = _schematic_points(params, th1, th2)
    mmax = max(params.m1, params.m2)
    ax.plot(
        [p0[0], p1[0], p2[0]], [p0[1], p1[1], p2[1]], color=color, lw=2.2, alpha=alpha, solid_capstyle="round", zorder=2
    )
    for p, m in ((p1, params.m1), (p2, params.m2)):
        size = 60 + 140 * (m / mmax if scale_mass else 1)
        ax.scatter([p[0]], [p[1]], s=size, color="white", edgecolor=color, linewidth=1.5, zorder=3, alpha=alpha)
    ax.scatter([0], [0], s=30, color=color, zorder=4, marker="o")
    if com:
        c = (params.m1 * p1 + params.m2 * p2) / (params.m1 + params.m2)
        ax.scatter([c[0]], [c[1]], s=40, marker="P", color="#d62728", zorder=5, alpha=alpha)
    return p0, p1, p2


def fig_acrobot(params) -> Figure:
    """Fig. 1: the acrobot drawn to scale from the parameters, with the angle conventions.

    Parameters
    ----------
    params : Params
        The parameter set (link lengths [m], masses [kg]).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    fig, axes = new_figure(3.6)
    ax = axes[0, 0]
    th1, th2 = SCHEMATIC_POSE
    p0, p1, p2 = _draw_acrobot(ax, params, th1, th2)
    reach = params.l1 + params.l2
    # bar (passive joint) and the upright reference
    ax.plot([-0.18 * reach, 0.18 * reach], [0, 0], color="0.3", lw=4, zorder=1)
    ax.plot([0, 0], [0, 1.05 * params.l1], color="0.5", lw=0.8, ls=":")
    ext = p1 + 0.55 * params.l2 * (p1 - p0) / params.l1
    ax.plot([p1[0], ext[0]], [p1[1], ext[1]], color="0.5", lw=0.8, ls=":")
    r1 = 0.45 * params.l1
    a = np.linspace(0, th1, 30)
    ax.plot(r1 * np.sin(a), r1 * np.cos(a), color="#1f77b4", lw=1.2)
    ax.annotate(
        "θ1",
        (r1 * math.sin(th1 / 2), r1 * math.cos(th1 / 2)),
        xytext=(6, 2),
        textcoords="offset points",
        color="#1f77b4",
    )
    r2 = 0.35 * params.l2
    a = np.linspace(th1, th1 + th2, 30)
    ax.plot(p1[0] + r2 * np.sin(a), p1[1] + r2 * np.cos(a), color="#ff7f0e", lw=1.2)
    mid = th1 + th2 / 2
    ax.annotate(
        "θ2",
        (p1[0] + r2 * math.sin(mid), p1[1] + r2 * math.cos(mid)),
        xytext=(6, 0),
        textcoords="offset points",
        color="#ff7f0e",
    )
    ax.annotate(
        f"m1 = {params.m1:g} kg (hip)\ntorque τ acts here",
        p1,
        xytext=(-95, 8),
        textcoords="offset points",
        ha="right",
        arrowprops={"arrowstyle": "-", "color": "0.5"},
    )
    ax.annotate(f"m2 = {params.m2:g} kg (tip)", p2, xytext=(-14, 12), textcoords="offset points", ha="right")
    ax.annotate(f"l1 = {params.l1:g} m", (p0 + p1) / 2, xytext=(10, -6), textcoords="offset points")
    ax.annotate(f"l2 = {params.l2:g} m", (p1 + p2) / 2, xytext=(10, -8), textcoords="offset points")
    ax.annotate("pivot (free joint on the bar)", (0, 0), xytext=(12, -14), textcoords="offset points")
    com = (params.m1 * p1 + params.m2 * p2) / (params.m1 + params.m2)
    ax.annotate(
        "centre of mass",
        com,
        xytext=(30, -34),
        textcoords="offset points",
        color="#d62728",
        arrowprops={"arrowstyle": "-", "color": "#d62728", "lw": 0.6},
    )
    ax.set_aspect("equal")
    ax.set_xlim(-1.25 * reach, 1.25 * reach)
    ax.set_ylim(-0.25 * reach, 1.08 * reach)
    ax.set_xlabel("horizontal position [m]")
    ax.set_ylabel("height above the bar [m]")
    ax.set_title(f"'{plain(params.name)}' to scale, drawn at θ1 = {th1:g} rad, θ2 = {th2:g} rad")
    return fig


def fig_poses(params, equilibrium) -> Figure:
    """Fig. 2: the equilibrium artifact's poses on the inverted manifold (centre of mass above the pivot).

    Parameters
    ----------
    params : Params
        The parameter set.
    equilibrium : EquilibriumManifold
        The equilibrium artifact.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    poses = need(equilibrium, "poses")
    picks, th1s = arr(poses["theta2"]), arr(poses["theta1"])
    hips, tips, coms = arr(poses["hip"]), arr(poses["tip"]), arr(poses["centre_of_mass"])
    n = len(picks)
    reach = params.l1 + params.l2
    spacing = 1.35 * reach
    # Height from the data's aspect ratio, so the equal-aspect axes fill the width.
    xext, yext = (n - 1) * spacing + 1.6 * reach, 1.85 * reach
    fig, axes = new_figure(WIDTH_IN * yext / xext + 0.45)
    ax = axes[0, 0]
    for k, (th2, th1) in enumerate(zip(picks, th1s, strict=False)):
        off = k * spacing
        p1, p2, c = hips[:, k], tips[:, k], coms[:, k]
        ax.plot([off, off + p1[0], off + p2[0]], [0.0, p1[1], p2[1]], color="k", lw=2)
        for p, m in ((p1, params.m1), (p2, params.m2)):
            ax.scatter(
                [off + p[0]], [p[1]], s=25 + 45 * m / max(params.m1, params.m2), color="white", edgecolor="k", zorder=3
            )
        ax.scatter([off + c[0]], [c[1]], marker="P", color="#d62728", s=30, zorder=4)
        ax.plot([off, off], [0, 1.05 * reach], color="0.6", lw=0.7, ls=":")
        ax.plot([off - 0.2, off + 0.2], [0, 0], color="0.3", lw=3)
        ax.text(off, -0.28 * reach, f"θ2 = {th2:.2f}\nθ1 = {th1:.2f}", ha="center", va="top", fontsize=7.5)
    ax.set_aspect("equal")
    ax.set_xlim(-0.8 * reach, (n - 1) * spacing + 0.8 * reach)
    ax.set_ylim(-0.75 * reach, 1.1 * reach)
    ax.set_yticks([0, params.l1, reach])
    ax.set_xticks([])
    ax.set_ylabel("height [m]")
    ax.grid(False)
    ax.set_title(f"'{plain(params.name)}': equilibrium poses (angles in rad)")
    return fig


# --- Figs. 4, 6 (both parameter sets) ------------------------------------------------------------


def fig_equilibria(sets: list[tuple[Any, Any]]) -> Figure:
    """Fig. 4: equilibrium sets in the (theta1, theta2) plane, one panel per parameter set.

    Parameters
    ----------
    sets : list of (Params, EquilibriumManifold)
        The sets drawn side by side.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    fig, axes = new_figure(3.2, ncols=len(sets), sharey=True)
    for ax, (params, eq) in zip(axes[0], sets, strict=False):
        for comp, colour, label in (
            ("inverted", "#d62728", "inverted (centre of mass above the bar)"),
            ("hanging", "#1f77b4", "hanging (centre of mass below the bar)"),
        ):
            part = need(eq, comp)
            t1, t2 = break_jumps(wrap(arr(part["theta1"])), arr(part["theta2"]))
            ax.plot(t1, t2, color=colour, label=label)
        d, e = need(eq, "coefficients", "d"), need(eq, "coefficients", "e")
        if eq.d_equals_e:
            for s in (-1, 1):
                ax.plot(
                    [-np.pi, np.pi],
                    [s * np.pi, s * np.pi],
                    color="#2ca02c",
                    lw=2.2,
                    label="θ2 = ±π, d = e: centre of mass on the pivot, every θ1" if s == 1 else None,
                )
        rng = eq.theta1_range
        if isinstance(rng, (list, tuple)) and len(rng) == 2 and None not in rng:
            ax.axvspan(rng[0], rng[1], color="#d62728", alpha=0.07, lw=0)
        ax.set_xlim(-np.pi, np.pi)
        ax.set_ylim(-np.pi * 1.05, np.pi * 1.05)
        pi_ticks(ax, "x")
        pi_ticks(ax, "y")
        ax.set_xlabel("θ1 [rad]")
        # d and e on a line of their own each when three sets share the width: titles never run into each other
        sep = "\n" if len(sets) > 2 else ", "
        ax.set_title(f"{plain(params.name)}\nd = {d:g} N m{sep}e = {e:g} N m", fontsize="medium")
    axes[0, 0].set_ylabel("θ2 [rad]")
    handles, labels = [], []
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=False):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside lower center", ncols=1, frameon=False)
    return fig


def fig_ctrb_det(sets: list[tuple[Any, Any]]) -> Figure:
    """Fig. 6: determinant of the controllability matrix along the inverted manifold versus theta2.

    Parameters
    ----------
    sets : list of (Params, Linearization)
        The sets drawn side by side (one panel each).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    fig, axes = new_figure(2.9, ncols=len(sets))
    for ax, (params, ctrb) in zip(axes[0], sets, strict=False):
        man = need(ctrb, "manifold")
        t2, det = arr(man["theta2"]), arr(man["det"])
        ax.plot(t2, det, color=SET_COLOURS.get(table1_column(params), "k"))
        for z in ctrb.det_zeros_theta2 or []:
            if z is not None:
                ax.axvline(z, color="#d62728", lw=0.8, ls="--")
        ax.axhline(0, color="0.4", lw=0.6)
        ax.set_xlim(-np.pi, np.pi)
        pi_ticks(ax, "x")
        ax.set_xlabel("θ2 [rad]")
        ax.set_title(plain(params.name))
    axes[0, 0].set_ylabel("det C  [kg⁻⁴ m⁻⁸ s⁻⁴]")
    return fig


# --- Section 5 -----------------------------------------------------------------------------------


def sim_runs(sim) -> dict[str, dict]:
    """A simulate artifact's runs, in the memo's controller order.

    Parameters
    ----------
    sim : Simulation
        A simulate artifact.

    Returns
    -------
    dict
        Controller name -> run.

    Raises
    ------
    MissingData
        If the artifact has no ``controllers`` or they are empty.
    """
    ctrls = need(sim, "controllers")
    if not isinstance(ctrls, dict) or not ctrls:
        raise MissingData(f"{sim.meta.get('artifact', 'simulate')}.json: 'controllers' is empty")
    return {n: ctrls[n] for n in ordered_controllers(ctrls)}


def _diverged_marks(ax, run: dict, t: np.ndarray, yv: np.ndarray, style: dict) -> None:
    if run.get("status") == "diverged" and len(t):
        ax.plot([t[-1]], [yv[-1]], marker="x", color=style["color"], ms=7, mew=2)


def _series(run: dict, key: str) -> np.ndarray:
    if not isinstance(run, dict) or key not in run:
        raise MissingData(f"simulate.json: a run has no key '{key}'")
    return arr(run[key])


def fig_stability(sim, all_names: Iterable[str] = ()) -> Figure:
    """Fig. 9: x1 = theta2 and the centre-of-mass angle x2 = theta1 + beta(theta2) under each controller
    (the balancing coordinates the simulate stage records).

    Parameters
    ----------
    sim : Simulation
        A simulate artifact.
    all_names : iterable of str, optional
        Every controller drawn in the report (fixes each one's colour).

    Returns
    -------
    matplotlib.figure.Figure
        x1 and x2 [rad] against t [s], one curve per controller.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    runs = sim_runs(sim)
    fig, axes = new_figure(2.9, ncols=2)
    for name, run in runs.items():
        st = controller_style(name, all_names)
        t = _series(run, "t")
        xb = _series(run, "x_balancing")
        ax_style = {"color": st["color"], "linestyle": st["linestyle"], "label": st["label"]}
        axes[0, 0].plot(t, xb[0], **ax_style)
        axes[0, 1].plot(t, xb[1], **ax_style)
        _diverged_marks(axes[0, 0], run, t, xb[0], st)
        _diverged_marks(axes[0, 1], run, t, xb[1], st)
    axes[0, 0].set_ylabel("x1 = θ2 [rad]")
    axes[0, 1].set_ylabel("x2 = θ1 + β(θ2) [rad]")
    for ax in axes[0]:
        ax.set_xlabel("time [s]")
        ax.axhline(0, color="0.4", lw=0.6)
    outside_legend(fig, axes[0, 0])
    return fig


def fig_tracking(sim, all_names: Iterable[str] = ()) -> Figure:
    """Figs. 11-13: output y = h(x) against y_d (upper) and the error y - y_d (lower).

    Parameters
    ----------
    sim : Simulation
        A simulate artifact.
    all_names : iterable of str, optional
        Every controller drawn in the report (fixes each one's colour).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    runs = sim_runs(sim)
    fig, axes = new_figure(4.2, nrows=2, sharex=True)
    ref_done = False
    for name, run in runs.items():
        st = controller_style(name, all_names)
        t = _series(run, "t")
        y = _series(run, "y")
        yd = _series(run, "y_d")
        if not ref_done:
            axes[0, 0].plot(t, yd, **REFERENCE_STYLE)
            ref_done = True
        kw = {"color": st["color"], "linestyle": st["linestyle"], "label": st["label"]}
        if run.get("status") == "diverged":
            kw["label"] += f" (diverged at t = {run.get('t_end', t[-1] if len(t) else float('nan')):.3g} s)"
        axes[0, 0].plot(t, y, **kw)
        axes[1, 0].plot(t, _series(run, "error"), **{k: v for k, v in kw.items() if k != "label"})
        _diverged_marks(axes[0, 0], run, t, y, st)
    axes[0, 0].set_ylabel("y = h(x) [rad]")
    axes[1, 0].set_ylabel("error y − y_d [rad]")
    axes[1, 0].set_xlabel("time [s]")
    axes[1, 0].axhline(0, color="0.4", lw=0.6)
    outside_legend(fig, axes[0, 0])
    return fig


def fig_linear_gain(sets: list[tuple[Any, Any]]) -> Figure:
    """Section 5.1: the linear controller's input gain along the manifold relative to its design at x1 = 0.

    Parameters
    ----------
    sets : list of (Params, ControllerSet)
        The sets drawn, with their synthesize artifacts.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    fig, axes = new_figure(2.8)
    ax = axes[0, 0]
    for params, synth in sets:
        prof = need(synth, "linear_effective_gain", "profile")
        ax.plot(
            arr(prof["x1"]),
            arr(prof["gain_ratio"]),
            color=SET_COLOURS.get(table1_column(params), "k"),
            label=plain(params.name),
        )
    ax.axhline(1.0, color="0.4", lw=0.6)
    ax.set_xlabel("x1 = θ2 on the equilibrium manifold [rad]")
    ax.set_ylabel("c0 A0³ g(x_e) / c0 A0³ b0")
    ax.legend(frameon=False)
    return fig


def fig_states_and_input(sim, all_names: Iterable[str] = ()) -> Figure:
    """theta1(t), theta2(t) and the hip torque u(t) of every run; for tracking, |y - y_d| on a log scale too.

    Parameters
    ----------
    sim : Simulation
        A simulate artifact.
    all_names : iterable of str, optional
        Every controller drawn in the report (fixes each one's colour).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    runs = sim_runs(sim)
    tracking = bool(sim.amplitude)
    fig, axes = new_figure(4.8 if tracking else 3.6, nrows=4 if tracking else 3, sharex=True)
    for name, run in runs.items():
        st = controller_style(name, all_names)
        t = _series(run, "t")
        x = _series(run, "x")
        u = _series(run, "u")
        kw = {"color": st["color"], "linestyle": st["linestyle"], "label": st["label"]}
        axes[0, 0].plot(t, x[0], **kw)
        axes[1, 0].plot(t, x[1], **kw)
        axes[2, 0].plot(t, u, **kw)
        for k, yv in ((0, x[0]), (1, x[1]), (2, u)):
            _diverged_marks(axes[k, 0], run, t, yv, st)
        if tracking:
            err = np.abs(_series(run, "error"))  # a log axis shows magnitudes; exact zeros are left out
            axes[3, 0].semilogy(t, np.where(err > 0, err, np.nan), **kw)
    axes[0, 0].set_ylabel("θ1 [rad]")
    axes[1, 0].set_ylabel("θ2 [rad]")
    axes[2, 0].set_ylabel("u = τ [N m]")
    if tracking:
        axes[3, 0].set_ylabel("|y − y_d| [rad]")
    axes[-1, 0].set_xlabel("time [s]")
    for ax in axes[:3, 0]:
        ax.axhline(0, color="0.4", lw=0.6)
    outside_legend(fig, axes[0, 0])
    return fig


def _manifold_line(equilibrium):
    if equilibrium is None or not equilibrium.inverted:
        return None
    return break_jumps(wrap(arr(equilibrium.inverted["theta1"])), arr(equilibrium.inverted["theta2"]))


def _closed(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x and y of a polygon's vertices (n x 2), the first repeated at the end so the outline closes."""
    return np.append(points[:, 0], points[0, 0]), np.append(points[:, 1], points[0, 1])


def fig_roa_rays(roa, equilibrium, all_names: Iterable[str] = ()) -> Figure:
    """Fig. 10: the 16-ray polygons of attraction.m as small multiples, one panel per controller with the
    linear controller's polygon shaded behind for comparison, and below them the radius of every ray per
    controller (where the polygons differ, ray by ray). Rays stable up to s = 1 are marked as capped.

    Parameters
    ----------
    roa : RegionOfAttraction
        A roa artifact.
    equilibrium : EquilibriumManifold
        The equilibrium artifact (the manifold drawn).
    all_names : iterable of str, optional
        Every controller drawn in the report (fixes each one's colour).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    from acrobotctl.report.tables import roa_controllers

    boundary = need(roa, "rays", "boundary")
    areas = need(roa, "rays", "polygon_area")
    capped_rays = need(roa, "rays", "capped")
    radius = need(roa, "rays", "radius")
    angles = arr(need(roa, "rays", "angles"))
    s_max = float(need(roa, "rays", "s_max"))
    names = ordered_controllers(roa_controllers(roa))
    ncols = min(len(names), 4)
    nrows = math.ceil(len(names) / ncols)
    with plt.rc_context(RC):
        fig = Figure(figsize=(WIDTH_IN, 2.2 * nrows + 2.3), layout="constrained")
        sub = fig.subfigures(2, 1, height_ratios=[2.2 * nrows, 2.3])
        axes = sub[0].subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
        ax_r = sub[1].subplots(1, 1)
    rmax = max(float(np.nanmax(np.abs(arr(boundary[n])))) for n in names)
    lim = 1.08 * max(rmax, 0.1)
    manifold = _manifold_line(equilibrium)
    reference = "linear" if "linear" in names else None
    capped_label = f"capped at s = {s_max:g} (stable further out)"
    for ax, name in zip(axes.ravel(), names, strict=False):
        st = controller_style(name, all_names)
        pts = arr(boundary[name])
        if reference is not None and name != reference:
            ax.fill(*_closed(arr(boundary[reference])), color="0.85", zorder=0, lw=0)
        label = f"{st['label']} (area {areas[name]:.3g} rad²)"
        ax.plot(*_closed(pts), color=st["color"], linestyle="-", marker=".", ms=4, lw=1.2, label=label)
        caps = [i for i, c in enumerate(capped_rays[name]) if c]
        if caps:
            ax.scatter(
                pts[caps, 0], pts[caps, 1], s=45, facecolor="none", edgecolor="k", lw=1.0, zorder=5, label=capped_label
            )
        if manifold is not None:
            ax.plot(*manifold, color="0.5", lw=0.7, ls=":")
        ax.set_title(f"{st['label']}\narea {areas[name]:.3g} rad²", color=st["color"], fontsize=8)
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("θ1(0) [rad]")
    for ax in axes[:, 0]:
        ax.set_ylabel("θ2(0) [rad]")
    for ax in axes.ravel()[len(names) :]:
        ax.set_visible(False)
    # Below: each ray's radius relative to the linear controller's (the difference the overlaid polygons hide);
    # without a linear controller, the radii themselves.
    ref = arr(radius[reference]) if reference is not None else None
    for name in names:
        st = controller_style(name, all_names)
        r = arr(radius[name])
        y = 100 * (r / ref - 1) if ref is not None else r
        ax_r.plot(np.degrees(angles), y, color=st["color"], linestyle=st["linestyle"], marker=".", label=st["label"])
        caps = [i for i, c in enumerate(capped_rays[name]) if c]
        if caps:
            ax_r.scatter(np.degrees(angles[caps]), y[caps], s=45, facecolor="none", edgecolor="k", zorder=5)
    ax_r.set_xticks(np.degrees(angles[::2]))
    ax_r.set_xlabel("ray angle φ [degrees]: initial state s (cos φ, sin φ, 0, 0)")
    ax_r.set_ylabel("radius relative to linear [%]" if ref is not None else "radius s")
    handles, labels = ax_r.get_legend_handles_labels()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    extra = [Line2D([], [], ls="none", marker="o", mfc="none", mec="k", label=capped_label)]
    if reference is not None:
        extra.append(Patch(color="0.85", label="linear controller's polygon"))
    if manifold is not None:
        extra.append(Line2D([], [], color="0.5", lw=0.7, ls=":", label="inverted equilibrium manifold"))
    sub[1].legend(handles=handles + extra, loc="outside lower center", ncols=3, frameon=False, fontsize=7)
    return fig


def fig_roa_grid(roa, equilibrium, all_names: Iterable[str] = ()) -> Figure:
    """Fig. 10b: the dense map of the theta-dot = 0 slice per controller (converged / undecided / diverged).

    Parameters
    ----------
    roa : RegionOfAttraction
        A roa artifact.
    equilibrium : EquilibriumManifold
        The equilibrium artifact (the manifold drawn).
    all_names : iterable of str, optional
        Every controller drawn in the report (fixes each one's colour).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from acrobotctl.report.tables import roa_controllers

    grid = need(roa, "grid")
    status = need(roa, "grid", "status")
    codes = grid.get("status_codes") or None
    names = [n for n in ordered_controllers(roa_controllers(roa)) if n in status]
    if not names:
        raise MissingData("roa.json: 'grid.status' has no controllers")
    th1 = arr(need(roa, "grid", "theta1"))
    th2 = arr(need(roa, "grid", "theta2"))
    boundary = need(roa, "rays", "boundary")
    counts = need(roa, "grid", "counts")
    ncols = min(len(names), 4)
    nrows = math.ceil(len(names) / ncols)
    fig, axes = new_figure(2.15 * nrows + 0.5, ncols=ncols, nrows=nrows, sharex=True, sharey=True)
    undecided_colour = "#e69138"  # strong: a handful of undecided points must stand out on the pale diverged area
    cmap = ListedColormap(["#f4cccc", undecided_colour, "#93c47d"])  # diverged, undecided, converged
    manifold = _manifold_line(equilibrium)
    d1 = (th1[-1] - th1[0]) / max(len(th1) - 1, 1) / 2
    d2 = (th2[-1] - th2[0]) / max(len(th2) - 1, 1) / 2
    for ax, name in zip(axes.ravel(), names, strict=False):
        code = status_codes(status[name], codes)
        # A raster image (embedded PNG), not N^2 vector rectangles: a 101 x 101 map as vectors is 8 MB of
        # SVG and takes WeasyPrint tens of seconds to lay out. status[i][j] is (theta1[i], theta2[j]).
        ax.imshow(
            code.T,
            origin="lower",
            cmap=cmap,
            vmin=-0.5,
            vmax=2.5,
            interpolation="nearest",
            extent=(th1[0] - d1, th1[-1] + d1, th2[0] - d2, th2[-1] + d2),
            aspect="auto",
        )
        # Undecided points are few and scattered: drawn as markers too, so that a single one can be seen.
        und = np.argwhere(code == STATUS_CODE["undecided"])
        if 0 < len(und) <= 200:  # more are seen in the map itself
            ax.scatter(th1[und[:, 0]], th2[und[:, 1]], s=9, color=undecided_colour, edgecolor="k", lw=0.3, zorder=4)
        if name in boundary:
            ax.plot(*_closed(arr(boundary[name])), color="k", lw=0.8)
        if manifold is not None:
            ax.plot(*manifold, color="0.3", lw=0.7, ls=":")
        ax.set_xlim(th1[0] - d1, th1[-1] + d1)
        ax.set_ylim(th2[0] - d2, th2[-1] + d2)
        n_und = int((counts.get(name) or {}).get("undecided", 0))
        ax.set_title(controller_style(name, all_names)["label"], color=controller_style(name, all_names)["color"])
        if n_und:
            ax.text(0.04, 0.04, f"{n_und} undecided", transform=ax.transAxes, fontsize=7, color="k")
        ax.grid(False)
        ax.set_aspect("equal")
    for ax in axes[-1]:
        ax.set_xlabel("θ1(0) [rad]")
    for ax in axes[:, 0]:
        ax.set_ylabel("θ2(0) [rad]")
    for ax in axes.ravel()[len(names) :]:
        ax.set_visible(False)
    fig.legend(
        handles=[
            Patch(color="#93c47d", label="converged"),
            Patch(color=undecided_colour, label="undecided"),
            Patch(color="#f4cccc", label="diverged"),
            matplotlib.lines.Line2D([], [], color="k", lw=0.8, label="16-ray polygon"),
            matplotlib.lines.Line2D([], [], color="0.3", lw=0.7, ls=":", label="inverted manifold"),
        ],
        loc="outside lower center",
        ncols=3,
        frameon=False,
    )
    return fig


STATUS_CODE = {"diverged": 0, "undecided": 1, "converged": 2}


def status_codes(status: Any, codes: dict | None = None) -> np.ndarray:
    """Grid status (strings, or integers with the artifact's ``status_codes`` legend) -> 0 diverged,
    1 undecided, 2 converged.

    Parameters
    ----------
    status : array_like
        The grid's status values; None and an unknown name count as undecided (with ``codes``, an unknown integer too).
    codes : dict, optional
        The artifact's ``status_codes``, status name -> integer; None means integers are taken as they are.

    Returns
    -------
    numpy.ndarray
        Float array of the same shape, values 0, 1 or 2.
    """
    by_int = {int(v): STATUS_CODE[k] for k, v in (codes or {}).items() if k in STATUS_CODE}
    a = np.array(status, dtype=object)
    out = np.empty(a.shape, dtype=float)
    for idx, v in np.ndenumerate(a):
        if isinstance(v, str):
            out[idx] = STATUS_CODE.get(v, 1)
        elif v is None:
            out[idx] = 1
        elif by_int:
            out[idx] = by_int.get(int(v), 1)
        else:
            out[idx] = float(v)
    return out


def fig_beta(params, equilibrium) -> Figure:
    """Fig. 15: beta versus theta2, with the slope at 0, our odd quintic fit and (ucb) the listing's polynomial,
    as the equilibrium artifact evaluates them on its beta grid.

    Parameters
    ----------
    params : Params
        The parameter set.
    equilibrium : EquilibriumManifold
        The equilibrium artifact.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    MissingData
        If an artifact lacks a field the figure reads.
    """
    beta = need(equilibrium, "beta")
    curves = need(equilibrium, "beta_curves")
    fit = need(equilibrium, "beta_fit")
    t2, b = arr(beta["theta2"]), arr(beta["beta"])
    fig, axes = new_figure(3.0, ncols=2, gridspec_kw={"width_ratios": [1.4, 1]})
    ax, axr = axes[0]
    ax.plot(t2, b, color="k", label="β(θ2), eq. (20)")
    slope = need(equilibrium, "beta_slope", "closed_form")
    ax.plot(
        arr(curves["theta2"]),
        arr(curves["tangent"]),
        color="0.55",
        lw=0.9,
        ls="--",
        label=f"slope at 0: {slope:.5g} θ2",
    )
    polys = [("our odd quintic fit", "fit", "#2ca02c", "-.")]
    if is_table1_actual(params):  # the listing's polynomial is for Table 1's actual values
        polys.append(("listing (approximate.m)", "listing", "#d62728", ":"))
    for label, key, colour, ls in polys:
        ax.plot(arr(curves["theta2"]), arr(curves[key]), color=colour, ls=ls, label=label)
        axr.plot(arr(curves["theta2"]), arr(curves[f"{key}_minus_beta"]), color=colour, ls=ls, label=label)
    rng = fit.get("range")
    if isinstance(rng, (list, tuple)) and len(rng) == 2:
        for axx in (ax, axr):
            axx.axvspan(rng[0], rng[1], color="#2ca02c", alpha=0.06, lw=0)
    ax.set_xlim(-np.pi, np.pi)
    pi_ticks(ax, "x")
    ax.set_xlabel("θ2 [rad]")
    ax.set_ylabel("β [rad]")
    ax.legend(frameon=False, fontsize=7, loc="upper left")
    axr.set_xlim(-np.pi / 2, np.pi / 2)
    axr.set_ylim(-0.03, 0.03)
    axr.set_xlabel("θ2 [rad]")
    axr.set_ylabel("polynomial − β [rad]")
    axr.set_title("fit error, |θ2| < π/2")
    return fig
