"""Motion pictures of a simulation: the filmstrip and the animated GIF, on hand-made simulate artifacts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobotctl.config import load_params
from acrobotctl.report import motion as M


def _run(t, theta1, theta2, status="ok"):
    t = np.asarray(t, dtype=float)
    x = np.vstack([theta1, theta2, np.zeros_like(t), np.zeros_like(t)])
    return {"status": status, "t": t.tolist(), "x": x.tolist(), "t_end": float(t[-1])}


@pytest.fixture
def sim():
    t = np.linspace(0.0, 5.0, 251)
    swing = 0.2 * np.exp(-t) * np.cos(3 * t)
    t_div = t[t <= 0.8]
    return {"t_final": 5.0, "controllers": {
        "linear": _run(t, -swing / 2, swing),
        "nonlinear": _run(t_div, np.linspace(0, 2.9, t_div.size), np.zeros(t_div.size), status="diverged")}}


def test_filmstrip_has_one_row_per_controller_and_marks_the_divergence(sim):
    fig = M.fig_filmstrip(load_params("balanced"), sim)
    axes = fig.get_axes()
    assert len(axes) == 2
    texts = [t.get_text() for t in axes[1].texts]
    assert any(t.startswith("diverged at t = 0.8") for t in texts)
    assert "stopped" in texts  # instants after the end of the diverged run
    assert not any(t.startswith("diverged") for t in (x.get_text() for x in axes[0].texts))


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

    out = M.write_gif(load_params("balanced"), sim, tmp_path / "a.gif")
    with Image.open(tmp_path / "a.gif") as im:
        assert im.n_frames == out["frames"] == 51  # 5 s at 10 frames per second, both ends included
    long = {"t_final": 80.0, "controllers": {"linear": _run(np.linspace(0, 80, 401), np.zeros(401),
                                                             0.1 * np.sin(np.linspace(0, 80, 401)))}}
    out = M.write_gif(load_params("balanced"), long, tmp_path / "b.gif")
    assert out["frames"] == M.GIF_FRAMES_MAX and out["speedup"] == pytest.approx(800 / 99)
    assert math.isclose(out["seconds"], 80.0)
