"""Motion pictures of a simulation: the filmstrip and the animated GIF, on hand-made simulate artifacts
(positions written out in the test from the geometry)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from report_support import positions, typed

from acrobotctl.artifact_types import Simulation
from acrobotctl.config import load_params
from acrobotctl.report import motion as M

BALANCED = load_params("balanced")


def _run(t, theta1, theta2, status="ok"):
    t = np.asarray(t, dtype=float)
    theta1, theta2 = np.broadcast_to(theta1, t.shape), np.broadcast_to(theta2, t.shape)
    x = np.vstack([theta1, theta2, np.zeros_like(t), np.zeros_like(t)])
    return {
        "status": status,
        "t": t.tolist(),
        "x": x.tolist(),
        "t_end": float(t[-1]),
        "positions": positions(theta1, theta2, BALANCED.l1, BALANCED.l2),
    }


@pytest.fixture
def sim():
    t = np.linspace(0.0, 5.0, 251)
    swing = 0.2 * np.exp(-t) * np.cos(3 * t)
    t_div = t[t <= 0.8]
    return typed(
        Simulation,
        t_final=5.0,
        controllers={
            "linear": _run(t, -swing / 2, swing),
            "nonlinear": _run(t_div, np.linspace(0, 2.9, t_div.size), np.zeros(t_div.size), status="diverged"),
        },
    )


def test_filmstrip_has_one_row_per_controller_and_marks_the_divergence(sim):
    fig = M.fig_filmstrip(BALANCED, sim)
    axes = fig.get_axes()
    assert len(axes) == 2
    texts = [t.get_text() for t in axes[1].texts]
    assert any(t.startswith("diverged at t = 0.8") for t in texts)
    assert "stopped" in texts  # instants after the end of the diverged run
    assert not any(t.startswith("diverged") for t in (x.get_text() for x in axes[0].texts))


def test_filmstrip_draws_the_recorded_positions():
    """A run at rest at theta = (0.3, -0.6): every pose is the hip and tip the artifact records."""
    t = np.linspace(0.0, 1.0, 11)
    run = _run(t, 0.3, -0.6)
    fig = M.fig_filmstrip(BALANCED, typed(Simulation, t_final=1.0, controllers={"linear": run}), poses=3)
    sticks = [ln for ln in fig.axes[0].get_lines() if len(ln.get_xdata()) == 3]
    hip = (BALANCED.l1 * math.sin(0.3), BALANCED.l1 * math.cos(0.3))
    tip = (hip[0] + BALANCED.l2 * math.sin(-0.3), hip[1] + BALANCED.l2 * math.cos(-0.3))
    step = 1.6 * (BALANCED.l1 + BALANCED.l2)
    assert len(sticks) == 3
    for k, line in enumerate(sticks):
        np.testing.assert_allclose(line.get_xdata(), np.array([0.0, hip[0], tip[0]]) + k * step, atol=1e-12)
        np.testing.assert_allclose(line.get_ydata(), [0.0, hip[1], tip[1]], atol=1e-12)


def test_filmstrip_times_follow_the_motion():
    """All the motion happens in the first second: equal fractions of it put the poses there, and the last
    pose is the end of the run."""
    t = np.linspace(0.0, 10.0, 1001)
    theta2 = np.where(t < 1.0, t, 1.0)  # moves at unit speed until t = 1, then rests
    runs = [("linear", _run(t, np.zeros_like(t), theta2))]
    times = M.filmstrip_times(runs, 5)
    np.testing.assert_allclose(times, [0.0, 0.25, 0.5, 0.75, 10.0], atol=0.011)


def test_gif_is_animated_and_capped(tmp_path, sim):
    from PIL import Image

    out = M.write_gif(BALANCED, sim, tmp_path / "a.gif")
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == out["frames"] == 51  # 5 s at 10 frames per second, both ends included
    t = np.linspace(0, 80, 401)
    long = typed(Simulation, t_final=80.0, controllers={"linear": _run(t, np.zeros(401), 0.1 * np.sin(t))})
    out = M.write_gif(BALANCED, long, tmp_path / "b.gif")
    assert out["frames"] == M.GIF_FRAMES_MAX and out["speedup"] == pytest.approx(800 / 99)
    assert math.isclose(out["seconds"], 80.0)


def test_a_run_without_positions_is_missing_data():
    from acrobotctl.report.tables import MissingData

    run = _run(np.linspace(0, 1, 5), 0.0, 0.1)
    del run["positions"]
    with pytest.raises(MissingData, match="positions"):
        M.fig_filmstrip(BALANCED, typed(Simulation, t_final=1.0, controllers={"linear": run}))


def test_gif_palette_keeps_frequent_colours_exact_and_maps_rare_ones_to_the_nearest():
    # Two frames: a white page, a blue bar, and the anti-aliased edges of four lines (four ramps from white to
    # a colour, 255 levels each: over 1000 colours, each a few pixels). Expected by construction: white and
    # the bar exact; every other colour within a few levels of itself (256 palette entries over 4 ramps).
    h, w = 60, 400
    ink = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40)]
    frames = []
    for k in range(2):
        f = np.full((h, w, 3), 255, np.uint8)
        f[5:15, 50 + 10 * k : 150 + 10 * k] = ink[0]
        level = np.linspace(0.0, 1.0, 255)
        for r, c in enumerate(ink):
            ramp = 255 + level[:, None] * (np.array(c) - 255.0)
            f[30 + r, :255] = np.round(ramp).astype(np.uint8)
        frames.append(f)
    out = M._paletted(frames)
    assert len(out) == 2
    for f, im in zip(frames, out, strict=True):
        assert im.mode == "P" and len(im.getpalette()) <= 3 * 256
        rgb = np.asarray(im.convert("RGB")).astype(int)
        assert (rgb[0, 0] == 255).all() and tuple(rgb[10, 100]) == ink[0]
        err = np.abs(rgb - f.astype(int)).max()
        assert 0 < err <= 12, err  # colours had to merge, none by much


def test_gif_palette_is_exact_for_few_colours():
    f = np.full((10, 10, 3), 255, np.uint8)
    f[2:4, 2:8] = (214, 39, 40)
    f[6, :] = np.arange(10)[:, None] * 20  # 10 greys
    (im,) = M._paletted([f])
    assert (np.asarray(im.convert("RGB")) == f).all()
