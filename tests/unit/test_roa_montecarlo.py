"""The 4-D region-of-attraction volume by Monte-Carlo (roa --method montecarlo).

Expected values: closed forms. The toy closed loop of ``roa_support`` (theta_k' = -theta_k + theta_k^3/r^2,
velocities' = -velocities) converges within 10 s exactly when |theta1|, |theta2| < b(r)
(``toy_converged_bound``) and the velocities are below 1e-3 e^10 (~22 rad/s); so in a box with angle
half-width a > b the converged share is (b/a)^2, and the ratio between two radii is (b1/b2)^2. The
Wilson interval is checked against the textbook value for 50 of 100 (0.4038, 0.5962).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobotctl.options import parse
from acrobotctl.stages import roa
from tests.unit.roa_support import TOY_R, TOY_SOURCE, toy_converged_bound

BOX = [0.8, 0.8, 1.0, 1.0]


def _runner(source=TOY_SOURCE):
    return roa.ClosedLoopRunner(source, [0.0] * 7, rtol=1e-8, atol=1e-10)


def test_wilson_interval_textbook_value():
    lo, hi = roa.wilson_interval(50, 100)
    assert (round(lo, 4), round(hi, 4)) == (0.4038, 0.5962)
    assert roa.wilson_interval(0, 100)[0] == 0.0 and roa.wilson_interval(100, 100)[1] == 1.0


def test_paired_ratio_of_identical_sets_is_exactly_one():
    ratio, lo, hi = roa.paired_ratio_interval(300, 300, 300, 1000)
    assert ratio == 1.0 and lo == pytest.approx(1.0, abs=1e-12) and hi == pytest.approx(1.0, abs=1e-12)


def test_paired_ratio_interval_against_a_bootstrap():
    # Nested sets (a inside b, as for two radii): a seeded bootstrap of the paired indicators, written here.
    rng = np.random.default_rng(11)
    n = 4000
    u = rng.random(n)
    a, b = u < 0.2, u < 0.35
    ratio, lo, hi = roa.paired_ratio_interval(int(a.sum()), int(b.sum()), int((a & b).sum()), n)
    boots = []
    for _ in range(2000):
        idx = rng.integers(0, n, n)
        boots.append(a[idx].sum() / b[idx].sum())
    blo, bhi = np.percentile(boots, [2.5, 97.5])
    assert ratio == pytest.approx(a.sum() / b.sum())
    assert lo == pytest.approx(blo, rel=0.02) and hi == pytest.approx(bhi, rel=0.02)


def test_toy_volume_matches_the_closed_form():
    b = toy_converged_bound()
    exact = (b / BOX[0]) ** 2
    mc = roa.montecarlo_volume({"toy": _runner()}, box=BOX, samples=20000, seed=3)
    lo, hi = mc["fraction_ci95"]["toy"]
    assert lo < exact < hi
    assert mc["fraction"]["toy"] == pytest.approx(exact, rel=0.03)
    assert mc["box_volume"] == pytest.approx(np.prod(2 * np.array(BOX)))
    assert sum(mc["counts"]["toy"].values()) == 20000


def test_ratio_between_two_closed_loops_matches_the_closed_form():
    r2 = 0.4
    small = TOY_SOURCE.replace(f"R2 = {TOY_R!r} * {TOY_R!r}", f"R2 = {r2!r} * {r2!r}")
    assert small != TOY_SOURCE
    mc = roa.montecarlo_volume({"big": _runner(), "small": _runner(small)}, box=BOX, samples=20000, seed=5)
    exact = (toy_converged_bound(r=r2) / toy_converged_bound()) ** 2
    assert mc["ratio"]["reference"] == "big"
    lo, hi = mc["ratio"]["ci95"]["small"]
    assert lo < exact < hi
    # Same states for both: every state converged under 'small' converged under 'big' (nested regions).
    assert mc["ratio"]["both_converged"]["small"] == mc["counts"]["small"]["converged"]


def test_the_sample_is_seeded_and_does_not_depend_on_the_threads():
    from acrobotctl import integrate as I

    first = roa.montecarlo_volume({"toy": _runner()}, box=BOX, samples=3000, seed=9)
    old = I.get_workers()
    try:
        I.set_workers(1)
        again = roa.montecarlo_volume({"toy": _runner()}, box=BOX, samples=3000, seed=9)
    finally:
        I.set_workers(old)
    other = roa.montecarlo_volume({"toy": _runner()}, box=BOX, samples=3000, seed=10)
    assert first == again
    assert other["counts"] != first["counts"]


def test_precision_claim_can_fail():
    few = roa.montecarlo_volume({"toy": _runner()}, box=BOX, samples=200, seed=1)
    many = roa.montecarlo_volume({"toy": _runner()}, box=BOX, samples=20000, seed=1)
    assert not roa._montecarlo_claim(few).agrees  # +-10 % needs ~ (1.96/0.1)^2 (1-p)/p samples
    assert roa._montecarlo_claim(many).agrees


@pytest.mark.parametrize(
    "raw, words",
    [
        ({"box": [1, 1, 2]}, "4"),
        ({"box": [0, 1, 2, 2]}, "positive"),
        ({"box": [3, 1, 2, 2]}, "guard"),
        ({"box": [1, 1, 2, 1e9]}, "at most"),
        ({"samples": 10}, "[100,"),
        ({"samples": 10**9}, "[100,"),
        ({"seed": -1}, "[0,"),
    ],
)
def test_bad_sampling_options_are_refused(raw, words):
    from acrobotctl.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        parse("roa", {"method": "montecarlo", **raw})
    assert words in str(err.value)


def test_sampling_options_enter_the_key_only_for_montecarlo():
    assert "samples" not in parse("roa", {"samples": 500}).to_dict()
    assert parse("roa", {"method": "montecarlo", "samples": 500}).to_dict()["samples"] == 500


@pytest.mark.slow
def test_balanced_4d_volumes_and_their_order(stage_artifact):
    # Section 5.4: "the nonlinear controllers constructed here result in a small *decrease* in the region of
    # attraction, at least in the slice of the state space presented". Asked of the 4-D box: the nonlinear
    # controller's volume below the linear one's, the paired 95 % interval of their ratio below 1; the
    # estimates precise to +-10 % (the precision claim).
    art = stage_artifact("balanced", "roa", {"method": "montecarlo", "controllers": "linear,nonlinear,lqr"})
    mc = art["montecarlo"]
    assert {c["id"]: c["agrees"] for c in art["claims"]}["roa.montecarlo.precision"]
    assert mc["ratio"]["reference"] == "linear"
    assert mc["volume"]["nonlinear"] < mc["volume"]["linear"]
    assert mc["ratio"]["ci95"]["nonlinear"][1] < 1.0
    assert math.isclose(sum(mc["counts"]["linear"].values()), mc["samples"])
