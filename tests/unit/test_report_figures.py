"""Figures: the data they plot (not their pixels), one colour per controller everywhere, byte-stable SVG.

The artifacts are hand-made typed artifacts; each figure must plot what they hold (the stages record
the balancing coordinate, the error, the ray outline and areas), not recompute it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from report_support import typed

from acrobotctl.artifact_types import EquilibriumManifold, RegionOfAttraction, Simulation
from acrobotctl.report import figures as F
from acrobotctl.report.tables import MissingData


def _sim(names, n=50, diverge=(), amplitude=1.0):
    t = np.linspace(0, 5, n)
    out = {}
    for k, name in enumerate(names):
        x = np.vstack([0.1 * k * np.exp(-t), 0.2 * np.exp(-t), -0.1 * np.exp(-t), -0.2 * np.exp(-t)])
        xb = np.vstack([x[1], x[0] + x[1] / 2, x[3], x[2] + x[3] / 2])  # balanced set: beta = theta2/2
        y, yd = np.sin(t) + 0.01 * k, np.sin(t)
        out[name] = {
            "t": t.tolist(),
            "x": x.tolist(),
            "x_balancing": xb.tolist(),
            "y": y.tolist(),
            "y_d": yd.tolist(),
            "error": (y - yd).tolist(),
            "u": (3 * np.cos(t)).tolist(),
            "status": "diverged" if name in diverge else "ok",
            "t_end": 5.0,
        }
    return typed(Simulation, controllers=out, amplitude=amplitude, t_final=5.0)


def _lines(fig):
    return [(ax, line) for ax in fig.axes for line in ax.get_lines() if not line.get_label().startswith("_")]


def test_one_colour_per_controller_in_every_figure():
    names = ["nonlinear", "linear", "schedule", "nonlinear-listing"]
    figs = [F.fig_stability(_sim(names), names), F.fig_tracking(_sim(names), names)]
    seen: dict[str, set] = {}
    for fig in figs:
        for _, line in _lines(fig):
            seen.setdefault(line.get_label().split(" (")[0], set()).add(line.get_color())
    for label in ("linear", "gain-scheduled", "nonlinear", "nonlinear-listing"):
        assert len(seen[label]) == 1, (label, seen[label])
    colours = [next(iter(seen[lab])) for lab in ("linear", "gain-scheduled", "nonlinear", "nonlinear-listing")]
    assert len(set(colours)) == 4


def test_stability_plots_the_recorded_balancing_coordinates():
    fig = F.fig_stability(_sim(["linear"]), ["linear"])
    left, right = fig.axes[0], fig.axes[1]
    t = np.linspace(0, 5, 50)
    (l1,) = [ln for ln in left.get_lines() if ln.get_label() == "linear"]
    (r1,) = [ln for ln in right.get_lines() if ln.get_label() == "linear"]
    np.testing.assert_allclose(l1.get_ydata(), 0.2 * np.exp(-t))
    # x2 = theta1 + beta(theta2) = 0 + theta2/2 for the balanced set: the artifact's x_balancing row, as stored
    np.testing.assert_allclose(r1.get_ydata(), 0.1 * np.exp(-t), atol=1e-12)
    assert "x1 = θ2" in left.get_ylabel() and "[rad]" in right.get_ylabel()
    assert left.get_xlabel() == "time [s]"


def test_tracking_error_panel_is_the_recorded_error():
    fig = F.fig_tracking(_sim(["linear", "schedule"]), ["linear", "schedule"])
    lower = fig.axes[1]
    errs = [ln.get_ydata() for ln in lower.get_lines() if len(ln.get_ydata()) == 50]
    np.testing.assert_allclose(errs[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(errs[1], 0.01)


def _roa(radius: dict, capped: dict | None = None, **extra):
    angles = [i * 2 * math.pi / 16 for i in range(16)]
    boundary = {
        n: [[r * math.cos(a), r * math.sin(a)] for r, a in zip(rs, angles, strict=False)] for n, rs in radius.items()
    }
    # a regular 16-gon of radius r has area (16/2) r^2 sin(2 pi/16); the figures only show the stored number
    area = {n: 8 * rs[0] ** 2 * math.sin(math.pi / 8) for n, rs in radius.items()}
    rays = {
        "angles": angles,
        "radius": radius,
        "boundary": boundary,
        "polygon_area": area,
        "s_max": 1.0,
        "eps": 0.01,
        "capped": capped or {n: [False] * 16 for n in radius},
    }
    return typed(RegionOfAttraction, controllers=list(radius), rays=rays, **extra)


def test_roa_polygon_is_the_recorded_outline_and_area():
    radius = [0.1 + 0.05 * (i % 3) for i in range(16)]
    roa = _roa({"linear": radius})
    fig = F.fig_roa_rays(roa, None, ["linear"])
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith("linear")]
    angles = np.arange(16) * 2 * math.pi / 16
    np.testing.assert_allclose(line.get_xdata()[:16], np.array(radius) * np.cos(angles))
    np.testing.assert_allclose(line.get_ydata()[:16], np.array(radius) * np.sin(angles))
    assert line.get_xdata()[16] == line.get_xdata()[0]  # closed
    assert f"area {roa.rays['polygon_area']['linear']:.3g} rad²" in line.get_label()


def test_status_codes_follow_the_artifacts_legend():
    codes = {"converged": 1, "diverged": -1, "undecided": 0}
    np.testing.assert_array_equal(F.status_codes([[1, -1], [0, 1]], codes), [[2, 0], [1, 2]])
    np.testing.assert_array_equal(F.status_codes([["converged", "diverged"]]), [[2, 0]])


def test_missing_key_is_reported_not_crashed():
    with pytest.raises(MissingData, match="controllers"):
        F.fig_tracking(typed(Simulation, meta={"artifact": "simulate-tracking"}))
    run = {"t": [0.0, 1.0], "y": [0.0, 0.0], "y_d": [0.0, 0.0]}  # written before the stage recorded the error
    with pytest.raises(MissingData, match="error"):
        F.fig_tracking(typed(Simulation, controllers={"linear": run}))


def test_svg_bytes_are_stable(tmp_path, balanced):
    a, b = tmp_path / "a.svg", tmp_path / "b.svg"
    F.save_svg(F.fig_acrobot(balanced), a)
    F.save_svg(F.fig_acrobot(balanced), b)
    assert a.read_bytes() == b.read_bytes()
    text = a.read_text(encoding="utf-8")
    assert "<dc:date>" not in text and 'width="468pt"' in text  # 6.5 in: every figure the same width


def test_a_dollar_in_a_parameter_set_name_is_literal_text(tmp_path, balanced):
    import dataclasses

    odd = dataclasses.replace(balanced, name="x$^$y")  # as mathtext: a parse error (superscript of nothing)
    F.save_svg(F.fig_acrobot(odd), tmp_path / "odd.svg")  # mathtext would raise on an unbalanced '$'
    assert F.plain("a$b") == "a\\$b"


def test_states_and_input_plots_the_joint_angles_torque_and_log_error():
    sim = _sim(["linear", "nonlinear"])
    fig = F.fig_states_and_input(sim)
    axes = fig.axes
    assert len(axes) == 4 and axes[3].get_yscale() == "log"
    lin = sim.controllers["linear"]
    first = [line for line in axes[0].get_lines() if line.get_label() == "linear"][0]
    np.testing.assert_allclose(first.get_ydata(), lin["x"][0])
    torque = [line for line in axes[2].get_lines() if line.get_label() == "linear"][0]
    np.testing.assert_allclose(torque.get_ydata(), lin["u"])
    err = [line for line in axes[3].get_lines() if line.get_label() == "nonlinear"][0]
    np.testing.assert_allclose(err.get_ydata(), 0.01)  # |y - y_d| of the hand-made run
    assert len(F.fig_states_and_input(_sim(["linear"], amplitude=0.0)).axes) == 3  # regulation: no error panel


def test_rays_the_stage_marks_as_capped_are_circled():
    r = [0.2] * 16
    r[5] = r[13] = 1 - 1 / 128  # the whole ray was stable: attraction.m reports 1 - 1/128
    capped = [i in (5, 13) for i in range(16)]
    fig = F.fig_roa_rays(_roa({"linear": r}, {"linear": capped}), None)
    marks = [c for c in fig.axes[0].collections if c.get_label().startswith("capped")]
    assert len(marks) == 1 and len(marks[0].get_offsets()) == 2
    angles = np.arange(16) * 2 * math.pi / 16
    np.testing.assert_allclose(marks[0].get_offsets()[0], [r[5] * math.cos(angles[5]), r[5] * math.sin(angles[5])])
    assert not [
        c
        for c in F.fig_roa_rays(_roa({"linear": [0.2] * 16}), None).axes[0].collections
        if c.get_label().startswith("capped")
    ]


def test_poses_are_drawn_where_the_artifact_puts_them(balanced):
    from report_support import positions

    th2 = np.linspace(-2.4, 2.4, 7)
    th1 = -th2 / 2  # balanced: beta = theta2/2
    pos = positions(th1, th2, balanced.l1, balanced.l2)
    com = (balanced.m1 * np.array(pos["hip"]) + balanced.m2 * np.array(pos["tip"])) / (balanced.m1 + balanced.m2)
    eq = typed(
        EquilibriumManifold,
        poses={"theta2": th2.tolist(), "theta1": th1.tolist(), **pos, "centre_of_mass": com.tolist()},
    )
    fig = F.fig_poses(balanced, eq)
    sticks = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata()) == 3]
    assert len(sticks) == 7
    spacing = 1.35 * (balanced.l1 + balanced.l2)
    for k, line in enumerate(sticks):
        np.testing.assert_allclose(line.get_xdata(), np.array([0.0, pos["hip"][0][k], pos["tip"][0][k]]) + k * spacing)
        np.testing.assert_allclose(line.get_ydata(), [0.0, pos["hip"][1][k], pos["tip"][1][k]])


def test_a_name_starting_with_an_underscore_stays_in_the_legend():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1], label=F.plain("_my_set"))  # a sanitized file name such as "<x>.yaml" starts with _
    legend = ax.legend()
    assert [t.get_text().strip() for t in legend.get_texts()] == ["_my_set"]
    plt.close(fig)
