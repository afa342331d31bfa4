"""Figures: the data they plot (not their pixels), one colour per controller everywhere, byte-stable SVG."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobotctl.report import figures as F
from acrobotctl.report.tables import MissingData


def _sim(names, n=50, diverge=()):
    t = np.linspace(0, 5, n)
    out = {}
    for k, name in enumerate(names):
        x = np.vstack([0.1 * k * np.exp(-t), 0.2 * np.exp(-t), -0.1 * np.exp(-t), -0.2 * np.exp(-t)])
        out[name] = {"t": t.tolist(), "x": x.tolist(), "y": (np.sin(t) + 0.01 * k).tolist(),
                     "y_d": np.sin(t).tolist(), "status": "diverged" if name in diverge else "ok",
                     "t_end": 5.0}
    return {"controllers": out}


EQ = {"beta": {"theta2": np.linspace(-math.pi, math.pi, 9).tolist(),
               "beta": (np.linspace(-math.pi, math.pi, 9) / 2).tolist()},   # balanced: beta = theta2/2
      "inverted": {"theta2": [-1.0, 0.0, 1.0], "theta1": [0.5, 0.0, -0.5]},
      "coefficients": {"d": 80.0, "e": 80.0}}  # balanced: d = e = 80 N m


def _lines(fig):
    return [(ax, line) for ax in fig.axes for line in ax.get_lines() if not line.get_label().startswith("_")]


def test_one_colour_per_controller_in_every_figure():
    names = ["nonlinear", "linear", "schedule", "nonlinear-listing"]
    figs = [F.fig_stability(_sim(names), EQ, names), F.fig_tracking(_sim(names), names)]
    seen: dict[str, set] = {}
    for fig in figs:
        for _, line in _lines(fig):
            seen.setdefault(line.get_label().split(" (")[0], set()).add(line.get_color())
    for label in ("linear", "gain-scheduled", "nonlinear", "nonlinear-listing"):
        assert len(seen[label]) == 1, (label, seen[label])
    colours = [next(iter(seen[lab])) for lab in ("linear", "gain-scheduled", "nonlinear", "nonlinear-listing")]
    assert len(set(colours)) == 4


def test_stability_plots_theta2_and_the_centre_of_mass_angle():
    fig = F.fig_stability(_sim(["linear"]), EQ, ["linear"])
    left, right = fig.axes[0], fig.axes[1]
    t = np.linspace(0, 5, 50)
    (l1,) = [ln for ln in left.get_lines() if ln.get_label() == "linear"]
    (r1,) = [ln for ln in right.get_lines() if ln.get_label() == "linear"]
    np.testing.assert_allclose(l1.get_ydata(), 0.2 * np.exp(-t))
    # x2 = theta1 + beta(theta2) = 0 + theta2/2: for d = e, atan2(e sin th2, d + e cos th2) = th2/2
    np.testing.assert_allclose(r1.get_ydata(), 0.1 * np.exp(-t), atol=1e-12)
    assert "x1 = θ2" in left.get_ylabel() and "[rad]" in right.get_ylabel()
    assert left.get_xlabel() == "time [s]"


def test_tracking_error_panel_is_y_minus_yd():
    fig = F.fig_tracking(_sim(["linear", "schedule"]), ["linear", "schedule"])
    lower = fig.axes[1]
    errs = [ln.get_ydata() for ln in lower.get_lines() if len(ln.get_ydata()) == 50]
    np.testing.assert_allclose(errs[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(errs[1], 0.01)


def test_roa_polygon_goes_through_the_ray_end_points():
    angles = [i * 2 * math.pi / 16 for i in range(16)]
    radius = [0.1 + 0.05 * (i % 3) for i in range(16)]
    roa = {"rays": {"angles": angles, "radius": {"linear": radius}}}
    fig = F.fig_roa_rays(roa, None, ["linear"])
    (line,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith("linear")]
    np.testing.assert_allclose(line.get_xdata()[:16], np.array(radius) * np.cos(angles))
    np.testing.assert_allclose(line.get_ydata()[:16], np.array(radius) * np.sin(angles))
    assert line.get_xdata()[16] == line.get_xdata()[0]  # closed


def test_status_codes_follow_the_artifacts_legend():
    codes = {"converged": 1, "diverged": -1, "undecided": 0}
    np.testing.assert_array_equal(F.status_codes([[1, -1], [0, 1]], codes), [[2, 0], [1, 2]])
    np.testing.assert_array_equal(F.status_codes([["converged", "diverged"]]), [[2, 0]])


def test_missing_key_is_reported_not_crashed():
    with pytest.raises(MissingData, match="controllers"):
        F.fig_tracking({"meta": {"artifact": "simulate-tracking"}})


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
    for run in sim["controllers"].values():
        run["u"] = (np.cos(np.array(run["t"])) * 3).tolist()
    sim["amplitude"] = 1.0
    fig = F.fig_states_and_input(sim)
    axes = fig.axes
    assert len(axes) == 4 and axes[3].get_yscale() == "log"
    lin = sim["controllers"]["linear"]
    first = [line for line in axes[0].get_lines() if line.get_label() == "linear"][0]
    np.testing.assert_allclose(first.get_ydata(), lin["x"][0])
    torque = [line for line in axes[2].get_lines() if line.get_label() == "linear"][0]
    np.testing.assert_allclose(torque.get_ydata(), lin["u"])
    err = [line for line in axes[3].get_lines() if line.get_label() == "nonlinear"][0]
    np.testing.assert_allclose(err.get_ydata(), 0.01)  # |y - y_d| of the hand-made run
    sim["amplitude"] = 0.0
    assert len(F.fig_states_and_input(sim).axes) == 3  # regulation: no error panel


def test_rays_that_reach_s_max_are_marked_as_capped():
    angles = (np.arange(16) * 2 * math.pi / 16).tolist()
    r = [0.2] * 16
    r[5] = r[13] = 1 - 1 / 128  # the whole ray was stable: attraction.m reports 1 - 1/128
    roa = {"controllers": ["linear"], "rays": {"angles": angles, "radius": {"linear": r}, "s_max": 1.0, "eps": 0.01}}
    fig = F.fig_roa_rays(roa, None)
    marks = [c for c in fig.axes[0].collections if c.get_label().startswith("capped")]
    assert len(marks) == 1 and len(marks[0].get_offsets()) == 2
    roa["rays"]["radius"]["linear"] = [0.2] * 16
    assert not [c for c in F.fig_roa_rays(roa, None).axes[0].collections if c.get_label().startswith("capped")]
