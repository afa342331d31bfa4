"""Stage roa: attraction.m's bisection, the toy system whose region is known in closed form, the grid
classification, the x -> -x symmetry of the acrobot's region in the artifact, options and claims.

Independent references: the listing's loop re-derived by hand (dyadic answers), and the closed-form
solution of theta' = -theta + theta^3/r^2 (roa_support).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import roa_support as sup

from acrobotctl.errors import ConfigError
from acrobotctl.options import parse
from acrobotctl.stages import roa

# ------------------------------------------------------------------ the bisection itself


def test_bisection_trial_sequence_is_the_listings():
    """For(scale = 0; bad - good > 0.01; scale = good + (bad - good)/2) with stable iff s < 0.3,
    by hand: 0 good, 0.5 bad, 0.25 good, 0.375 bad, 0.3125 bad, 0.28125 good, 0.296875 good,
    0.3046875 bad; then bad - good = 1/128 <= 0.01: return 0.296875."""
    tried = []

    def stable(scales, rows):
        tried.append(float(scales[0]))
        return scales < 0.3

    good, levels = roa.bisect_rays(stable, 1)
    assert tried == [0.0, 0.5, 0.25, 0.375, 0.3125, 0.28125, 0.296875, 0.3046875]
    assert good[0] == 0.296875 and levels == 8 == roa.trials_per_ray()


@pytest.mark.parametrize("boundary", [0.05, 0.3, 0.5 + 1e-9, 0.77, 0.991])
def test_bisection_returns_largest_multiple_of_1_128_below_the_boundary(boundary):
    good, _ = roa.bisect_rays(lambda s, r: s < boundary, 3)
    assert np.all(good == math.floor(boundary * 128) / 128)


def test_bisection_edge_cases():
    # unstable at the equilibrium itself: the first trial (scale = min = 0) sets bad = 0 and stops
    good, levels = roa.bisect_rays(lambda s, r: np.zeros(len(s), bool), 2)
    assert np.all(good == 0.0) and levels == 1
    # everything stable: s = 1 is never tried, the answer is 1 - 1/128
    good, _ = roa.bisect_rays(lambda s, r: np.ones(len(s), bool), 2)
    assert np.all(good == 1 - 1 / 128)


def test_ray_directions():
    angles, dirs = roa.ray_directions()
    np.testing.assert_allclose(angles, [(i - 1) * 2 * math.pi / 16 for i in range(1, 17)], rtol=0, atol=1e-15)
    np.testing.assert_allclose(dirs, np.column_stack([np.cos(angles), np.sin(angles)]), atol=1e-15)
    assert np.array_equal(dirs[8:], -dirs[:8])  # exact mirror images


def test_grid_axes_are_exact_mirrors():
    t1, t2 = roa.grid_axes((-3.0, 3.0, -2.2, 2.2), 101)
    assert np.array_equal(t1, -t1[::-1]) and np.array_equal(t2, -t2[::-1])
    assert t1[0] == -3.0 and t1[-1] == 3.0 and t1[50] == 0.0
    np.testing.assert_allclose(np.diff(t1), 0.06, rtol=1e-12)


def test_polygon_area_of_a_circle_approximation():
    angles, _ = roa.ray_directions()
    # regular 16-gon of circumradius r: area = 8 r^2 sin(2 pi / 16)
    assert roa.polygon_area(np.full(16, 0.5), angles) == pytest.approx(8 * 0.25 * math.sin(math.pi / 8), rel=1e-14)


# ------------------------------------------------------------------ the toy system (closed form)


def _expected_ray(phi: float, bound: float) -> float:
    """The listing's answer for stable(s) <=> s |cos phi| < bound and s |sin phi| < bound."""
    c, s = abs(math.cos(phi)), abs(math.sin(phi))
    boundary = min(bound / c if c > 1e-12 else math.inf, bound / s if s > 1e-12 else math.inf)
    return min(math.floor(boundary * 128) / 128, 1 - 1 / 128) if boundary < 1 else 1 - 1 / 128


def test_rays_on_toy_system_match_closed_form():
    bound = sup.toy_converged_bound()  # |theta0| below this converges within 1e-3 by t = 10 s
    assert 0.4998 < bound < sup.TOY_R
    data = roa.estimate_region_of_attraction({"toy": sup.TOY_SOURCE}, {"toy": [0.0] * 7}, method="rays")
    angles = data["rays"]["angles"]
    expected = [_expected_ray(a, bound) for a in angles]
    assert data["rays"]["radius"]["toy"].tolist() == expected
    # the bisection's boundary points are inside the true region
    assert np.all(np.abs(data["rays"]["boundary"]["toy"]) < bound)


def test_grid_on_toy_system_matches_closed_form():
    # Window chosen so that grid points land in all three classes, including the thin band
    # bound <= |theta| < r (still inside the region, but not within 1e-3 after 10 s: undecided).
    bound = sup.toy_converged_bound()
    n = 9
    mid = 0.5 * (bound + sup.TOY_R)
    lo = -mid * 4 / 3  # axis points: lo + k (2|lo|)/8 = ... contains +-mid at k = 1, 7
    data = roa.estimate_region_of_attraction(
        {"toy": sup.TOY_SOURCE}, {"toy": [0.0] * 7}, method="grid", grid=n, window=(lo, -lo, lo, -lo)
    )
    t1 = np.asarray(data["grid"]["theta1"])
    assert np.any(np.isclose(np.abs(t1), mid, rtol=0, atol=1e-12))
    status = np.asarray(data["grid"]["status"]["toy"])
    for i, a in enumerate(t1):
        for j, b in enumerate(t1):
            worst = max(abs(a), abs(b))
            expected = (
                roa.STATUS_CONVERGED
                if worst < bound
                else roa.STATUS_UNDECIDED
                if worst < sup.TOY_R
                else roa.STATUS_DIVERGED
            )
            assert status[i, j] == expected, (a, b)
    counts = data["grid"]["counts"]["toy"]
    assert counts["undecided"] > 0 and counts["converged"] > 0 and counts["diverged"] > 0
    cell = (2 * -lo) ** 2 / n**2
    assert data["grid"]["area"]["toy"] == pytest.approx(counts["converged"] * cell, rel=1e-14)


def test_toy_closed_form_solution_is_what_the_integrator_computes():
    from acrobotctl.integrate import batch_integrator

    res = batch_integrator(sup.TOY_SOURCE).integrate(
        [[0.3, -0.45, 0.0, 0.0]], ref=np.zeros(7), t_final=4.0, rtol=1e-10, atol=1e-12, sample_times=[1.0, 4.0]
    )
    for k, t in enumerate([1.0, 4.0]):
        assert res.samples[0, k, 0] == pytest.approx(sup.toy_theta(0.3, t), abs=1e-8)
        assert res.samples[0, k, 1] == pytest.approx(sup.toy_theta(-0.45, t), abs=1e-8)


# ------------------------------------------------------------------ options


@pytest.mark.parametrize(
    "options, message",
    [
        ({"grid": 0}, "--grid"),
        ({"grid": 10**6}, "--grid"),
        ({"grid": "many"}, "--grid"),
        ({"window": [-3.5, 3, -3, 3]}, "outside"),
        ({"window": [1, -1, -3, 3]}, "theta1min"),
        ({"window": [1, 2, 3]}, "4 comma-separated numbers"),
        ({"window": "a,b,c,d"}, "window"),
        ({"controllers": "linear,bogus"}, "unknown controller 'bogus'"),
        ({"method": "circles"}, "--method"),
        ({"rtol": 0.5}, "--rtol"),
        ({"workers": 2}, "unknown option 'roa.workers'"),
    ],
)
def test_bad_options(options, message):
    with pytest.raises(ConfigError) as exc:
        parse("roa", options)
    assert any(message in p for p in exc.value.problems), exc.value.problems


def test_options_defaults_and_grid_only_keys():
    opts = parse("roa", {}).to_dict()
    assert opts == {
        "controllers": ["all"],
        "method": "both",
        "rtol": 1e-8,
        "atol": 1e-10,
        "grid": 101,
        "window": [-3.0, 3.0, -3.0, 3.0],
    }
    # rays do not depend on the grid settings, so they stay out of the key
    assert parse("roa", {"method": "rays", "grid": 51}).to_dict() == {
        "controllers": ["all"],
        "method": "rays",
        "rtol": 1e-8,
        "atol": 1e-10,
    }
    assert parse("roa", {"controllers": "nonlinear,linear"}).controllers == ["linear", "nonlinear"]


# ------------------------------------------------------------------ the acrobot (stage through the pipeline)


@pytest.fixture(scope="module")
def roa_artifact(request, tmp_path_factory):
    from acrobotctl.config import load_params
    from acrobotctl.pipeline import Runner, Store

    sup.balanced_synth(sup.results_dir_for(request))
    runner = Runner(params=load_params("balanced"), store=Store(sup.synth_results_folder(), "balanced"))
    return runner.run(
        "roa", {"method": "both", "grid": 21, "controllers": "linear,schedule,nonlinear"}, force=True
    ).to_dict()


def test_artifact_keys(roa_artifact):
    a = roa_artifact
    assert a["controllers"] == ["linear", "schedule", "nonlinear"]
    assert len(a["rays"]["angles"]) == 16
    for c in a["controllers"]:
        assert len(a["rays"]["radius"][c]) == 16
        st = np.asarray(a["grid"]["status"][c])
        assert st.shape == (21, 21) and set(np.unique(st)) <= {-1, 0, 1}
        assert a["grid"]["area"][c] >= 0
    assert a["criterion"]["guard"] == 3.0 and a["criterion"]["converged_tol"] == 1e-3
    assert a["integrator"]["rtol"] == 1e-8 and a["tolerances"]["atol"] == 1e-10
    assert {c["id"] for c in a["claims"]} == {
        "roa.not_noticeably_different",
        "roa.small_decrease",
        "roa.two_descriptions",
        "roa.uniform_about_manifold",
    }
    assert "workers" not in a["meta"]["options"]


def test_region_is_symmetric_under_x_to_minus_x(roa_artifact):
    """The closed loops are odd for y_d = 0, so the slice is symmetric under (theta1, theta2) -> -(theta1, theta2)."""
    a = roa_artifact
    for c in a["controllers"]:
        r = a["rays"]["radius"][c]
        assert r[:8] == r[8:], c
        st = np.asarray(a["grid"]["status"][c])
        assert np.array_equal(st, st[::-1, ::-1]), c
        assert a["grid"]["symmetric"][c] is True


def test_region_contains_the_origin_neighbourhood_and_follows_the_manifold(roa_artifact):
    """Every controller stabilizes the upright point, and the region is longer along the equilibrium
    manifold theta1 = -theta2/2 (balanced: beta = theta2/2) than across it."""
    a = roa_artifact
    angles = np.asarray(a["rays"]["angles"])
    along = int(np.argmin(np.abs(angles - (math.pi - math.atan(2.0)))))  # direction (-1, 2)/sqrt(5): 116.6 deg
    for c in a["controllers"]:
        r = np.asarray(a["rays"]["radius"][c])
        assert np.all(r > 0), c
        assert r[along] > 2 * r[0], c  # 112.5 deg ray (nearest to the manifold) vs the theta1 axis
        st = np.asarray(a["grid"]["status"][c])
        assert st[10, 10] == roa.STATUS_CONVERGED  # the origin


def test_claims_carry_measured_numbers(roa_artifact):
    for cl in roa_artifact["claims"]:
        assert cl["kind"] == "memo" and cl["basis"] and cl["where"] and cl["tolerance"]
        if cl["id"] not in ("roa.not_noticeably_different", "roa.small_decrease"):
            continue
        comp = cl["computed"]
        assert set(comp) == {"ray polygon area", "grid area"}
        for m in comp.values():
            assert set(m["area"]) == {"linear", "schedule", "nonlinear"}
            assert all(isinstance(v, float) for v in m["relative_to_linear"].values())
        assert cl["where"] and cl["tolerance"]


def test_roa_verdicts_follow_the_linear_vs_nonlinear_areas(roa_artifact):
    """attraction.m compares linear and nonlinear: the verdicts are functions of those two areas alone, with
    the stated thresholds (10 % for "not noticeably different", a decrease below 20 % for "small decrease")."""
    a = roa_artifact
    area = a["rays"]["polygon_area"]
    r = area["nonlinear"] / area["linear"] - 1
    got = {c["id"]: c["agrees"] for c in a["claims"]}
    assert got["roa.not_noticeably_different"] == (abs(r) <= 0.10)
    assert got["roa.small_decrease"] == (-0.20 < r < 0)
    assert got["roa.two_descriptions"] == (-0.10 <= r < 0)
    # Changing only the schedule controller's area changes no verdict.
    import copy

    data = copy.deepcopy({k: v for k, v in a.items() if k not in ("meta", "claims")})
    data["rays"]["polygon_area"]["schedule"] *= 10
    again = {c.id: c.agrees for c in roa.judge(None, {}, data)}
    assert again == got


def test_width_along_manifold_counts_converged_points_per_column():
    """A hand-made 5 x 5 status map: column j's width is (converged points in it) x the theta1 step."""
    theta = np.linspace(-1.0, 1.0, 5)
    st = np.full((5, 5), roa.STATUS_DIVERGED)
    st[1:4, 2] = roa.STATUS_CONVERGED  # 3 points in the middle column
    st[2, 1] = st[2, 3] = roa.STATUS_CONVERGED  # 1 point in the neighbours
    w = roa.width_along_manifold(theta, theta, {"c": st}, x1_range=(-0.5, 0.5))
    assert w["x1"] == [-0.5, 0.0, 0.5]
    np.testing.assert_allclose(w["width"]["c"], [0.5, 1.5, 0.5])
    assert w["max_over_min"]["c"] == pytest.approx(3.0)
