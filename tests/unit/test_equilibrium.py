"""Stage 'equilibrium' against the memo's printed results and derivations written here.

Independent references: reference_acrobot (numpy, memo eqs. (1)-(3) corrected), the centre-of-mass
geometry of Fig. 14, the memo's eq. (20) and slope formula, the listing's alpha values.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import reference_acrobot as ref

from acrobotctl.artifact_types import EquilibriumManifold
from acrobotctl.config import load_params
from acrobotctl.errors import ConfigError
from acrobotctl.options import parse
from acrobotctl.stages import equilibrium

RESIDUAL_ATOL = 1e-10  # f is O(100); roundoff of the numpy reference
LISTING_ALPHA = (0.4397, 0.00108799, -0.0018839)  # approximate.m / schedule.m


@pytest.fixture(scope="module")
def art(stage_artifact):
    return {name: stage_artifact(name, "equilibrium", {"samples": 361}) for name in ("balanced", "ucb")}


def _claim(artifact, cid):
    found = [c for c in artifact["claims"] if c["id"] == cid]
    assert found, f"claim {cid} missing"
    return found[0]


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_components_are_equilibria_with_the_trim(art, name):
    p = load_params(name)
    e = ref.coefficients(p)["e"]
    a = art[name]
    for comp in ("inverted", "hanging"):
        c = a[comp]
        assert len(c["theta2"]) == 361
        assert c["theta2"][0] == pytest.approx(-math.pi) and c["theta2"][-1] == pytest.approx(math.pi)
        for th1, th2, u in zip(c["theta1"], c["theta2"], c["trim"], strict=False):
            assert u == pytest.approx(-e * math.sin(th1 + th2), abs=1e-12)
            assert np.max(np.abs(ref.xdot(p, [th1, th2, 0, 0], u))) < RESIDUAL_ATOL
    assert a["residual_max"] < RESIDUAL_ATOL


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_inverted_has_centre_of_mass_above_hanging_below(art, name):
    p = load_params(name)
    for comp, sign in (("inverted", 1), ("hanging", -1)):
        c = art[name][comp]
        for th1, th2 in zip(c["theta1"][1:-1], c["theta2"][1:-1], strict=False):
            x, y = ref.centre_of_mass(p, th1, th2)
            assert abs(x) < 1e-12 and sign * y > 0


def test_printed_equilibrium_equations_are_wrong(ucb, art):
    """Memo: u0 = +e sin(th1+th2) and d sin th2 = -e sin(th1+th2). Neither makes f + g u0 vanish."""
    k = ref.coefficients(ucb)
    th2 = 0.8
    th1 = art["ucb"]["inverted"]["theta1"][int(np.argmin(np.abs(np.asarray(art["ucb"]["inverted"]["theta2"]) - th2)))]
    th2 = art["ucb"]["inverted"]["theta2"][int(np.argmin(np.abs(np.asarray(art["ucb"]["inverted"]["theta2"]) - th2)))]
    assert np.max(np.abs(ref.xdot(ucb, [th1, th2, 0, 0], +k["e"] * math.sin(th1 + th2)))) > 1.0
    # the printed second equation: d sin th2 + e sin(th1 + th2) = 0 does not hold on the set ...
    assert abs(k["d"] * math.sin(th2) + k["e"] * math.sin(th1 + th2)) > 1.0
    # ... the corrected one does
    assert abs(k["d"] * math.sin(th1) + k["e"] * math.sin(th1 + th2)) < 1e-12
    assert _claim(art["ucb"], "equilibrium.equations")["agrees"] is False


def test_balanced_set_memo_statement(art):
    """Section 2: balanced equilibria are th1 + th2/2 = 0, = pi, and th2 = +-pi (every th1)."""
    a = art["balanced"]
    inv = np.asarray(a["inverted"]["theta1"]) + np.asarray(a["inverted"]["theta2"]) / 2
    assert np.max(np.abs(inv)) < 1e-12
    hang = np.asarray(a["hanging"]["theta1"]) + np.asarray(a["hanging"]["theta2"]) / 2 - math.pi
    assert np.max(np.abs(np.angle(np.exp(1j * hang)))) < 1e-12
    p = load_params("balanced")
    e = ref.coefficients(p)["e"]
    for th1 in np.linspace(-3, 3, 13):  # the th2 = pi line, independently
        assert np.max(np.abs(ref.xdot(p, [th1, math.pi, 0, 0], -e * math.sin(th1 + math.pi)))) < 1e-10
    assert a["theta2_pi_line_residual"] < 1e-10
    assert _claim(a, "equilibrium.balanced_set")["agrees"] is True


def test_ucb_theta2_pi_line_is_not_equilibria(art, ucb):
    e = ref.coefficients(ucb)["e"]
    assert np.max(np.abs(ref.xdot(ucb, [1.0, math.pi, 0, 0], -e * math.sin(1.0 + math.pi)))) > 1.0
    assert art["ucb"]["theta2_pi_line_residual"] > 1.0


def test_connected_iff_d_equals_e(art, ucb):
    assert art["balanced"]["connected"] is True
    assert art["ucb"]["connected"] is False
    # Closest approach of the centre of mass to the bar, from the geometry: th2 = pi, th1 = 0.
    x, y = ref.centre_of_mass(ucb, 0.0, math.pi)
    assert art["ucb"]["cm_distance_min"] == pytest.approx(math.hypot(x, y), abs=1e-12)
    assert art["ucb"]["cm_distance_min"] == pytest.approx(0.1, abs=1e-12)  # (7*0.5 - 8*0.25)/15
    assert art["balanced"]["cm_distance_min"] == pytest.approx(0.0, abs=1e-12)
    for name in ("balanced", "ucb"):
        assert _claim(art[name], "equilibrium.connected_iff_d_eq_e")["agrees"] is True


def test_ucb_theta1_gap(art, ucb):
    """The inverted UCB acrobot holds only |th1| <= asin(e/d) (d = 73.5, e = 58.8: asin(0.8))."""
    k = ref.coefficients(ucb)
    half = math.asin(k["e"] / k["d"])
    assert half == pytest.approx(math.asin(0.8))
    lo, hi = art["ucb"]["theta1_range"]
    assert hi == pytest.approx(half, abs=1e-4) and lo == pytest.approx(-half, abs=1e-4)
    # brute force over a fine theta2 grid with the geometry: th1 = -atan2(x_cm offset) ...
    th2 = np.linspace(-math.pi, math.pi, 200001)
    best = np.max(np.arctan2(k["e"] * np.sin(th2), k["d"] + k["e"] * np.cos(th2)))
    assert best == pytest.approx(half, abs=1e-9)
    assert art["ucb"]["theta1_gap"] and _claim(art["ucb"], "equilibrium.theta1_gap")["agrees"] is True
    assert art["balanced"]["theta1_gap"] == []


def test_symmetries(art, ucb):
    """(-th1, -th2) maps equilibria to equilibria; the printed (pi + th1, pi + th2) does not."""
    k = ref.coefficients(ucb)
    c = art["ucb"]["inverted"]
    i = 100
    th1, th2 = c["theta1"][i], c["theta2"][i]

    def G1(a1, a2):
        return -k["d"] * math.sin(a1) - k["e"] * math.sin(a1 + a2)

    assert abs(G1(-th1, -th2)) < 1e-12
    assert abs(G1(math.pi + th1, th2)) < 1e-12
    assert abs(G1(math.pi + th1, math.pi + th2)) > 1.0
    sym = art["ucb"]["symmetry_residuals"]
    assert sym["(-th1, -th2)"] < 1e-9 and sym["(pi + th1, pi + th2)"] > 1.0
    assert _claim(art["ucb"], "equilibrium.symmetry")["agrees"] is False


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_beta_is_eq20(art, name):
    """Appendix A, eq. (20), written out here (arcsin form); exclude the 0/0 points (d = e, th2 = +-pi)."""
    p = load_params(name)
    th2 = np.asarray(art[name]["beta"]["theta2"])
    beta = np.asarray(art[name]["beta"]["beta"])
    den = np.sqrt(
        p.l2**2 * p.m2**2 + (p.m1 + p.m2) ** 2 * p.l1**2 + 2 * p.l1 * p.l2 * p.m2 * (p.m1 + p.m2) * np.cos(th2)
    )
    ok = den > 1e-9
    eq20 = np.arcsin(p.m2 * p.l2 * np.sin(th2[ok]) / den[ok])
    # arcsin is ill-conditioned near +-1 (balanced, th2 -> +-pi): 1e-12 away from there, 1e-9 overall
    np.testing.assert_allclose(beta[ok], eq20, rtol=0, atol=1e-9)
    inner = np.abs(th2[ok]) < 3.0
    np.testing.assert_allclose(beta[ok][inner], eq20[inner], rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_beta_slope(art, name):
    p = load_params(name)
    memo = p.l2 * p.m2 / (p.l1 * p.m1 + (p.l1 + p.l2) * p.m2)  # Appendix A
    s = art[name]["beta_slope"]
    assert s["closed_form"] == pytest.approx(memo, rel=1e-12)
    assert s["numeric"] == pytest.approx(memo, rel=1e-8)
    th2 = np.asarray(art[name]["beta"]["theta2"])
    beta = np.asarray(art[name]["beta"]["beta"])
    mid = len(th2) // 2
    fd = (beta[mid + 1] - beta[mid - 1]) / (th2[mid + 1] - th2[mid - 1])  # from the sampled curve
    assert fd == pytest.approx(memo, rel=1e-3)
    assert _claim(art[name], "equilibrium.beta_slope")["agrees"] is True


def test_ucb_beta_fit_reproduces_the_listing(art):
    fit = art["ucb"]["beta_fit"]
    got = (fit["alpha1"], fit["alpha3"], fit["alpha5"])
    for g, want in zip(got, LISTING_ALPHA, strict=False):
        assert g == pytest.approx(want, rel=1e-3)
    assert fit["range"][0] == pytest.approx(-fit["range"][1])
    # An independent continuous least-squares fit over the recorded range: exact Gram matrix of
    # (x, x^3, x^5) on [-R, R] and the moments of beta by adaptive quadrature (scipy.integrate.quad).
    from scipy.integrate import quad

    p = load_params("ucb")
    k = ref.coefficients(p)
    R = fit["range"][1]
    powers = (1, 3, 5)
    gram = np.array([[2 * R ** (i + j + 1) / (i + j + 1) for j in powers] for i in powers])
    beta = lambda x: math.atan2(k["e"] * math.sin(x), k["d"] + k["e"] * math.cos(x))
    rhs = np.array(
        [quad(lambda x, i=i: x**i * beta(x), -R, R, epsabs=1e-14, epsrel=1e-13, limit=200)[0] for i in powers]
    )
    np.testing.assert_allclose(got, np.linalg.solve(gram, rhs), rtol=1e-9)
    assert _claim(art["ucb"], "equilibrium.beta_fit_listing")["agrees"] is True


def test_balanced_beta_is_linear(art):
    fit = art["balanced"]["beta_fit"]
    assert fit["alpha1"] == pytest.approx(0.5, abs=1e-12)
    assert abs(fit["alpha3"]) < 1e-12 and abs(fit["alpha5"]) < 1e-12


def test_section42_x2_formula_is_sin_beta(art):
    """Section 4.2 prints x2 = th1 + e sin th2 / sqrt(d^2 + e^2 + 2ed cos th2): that is sin(beta)."""
    c = _claim(art["balanced"], "equilibrium.x2_section42")
    assert c["agrees"] is False
    # balanced: the printed formula gives sin(th2/2); at th2 = 2 that differs from th2/2 = 1 by 1 - sin 1
    assert c["computed"]["max |printed - (theta1 + beta)|"] >= 1 - math.sin(1) - 1e-9


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_artifact_is_strict_json_and_claims_are_complete(art, name):
    json.dumps(art[name], allow_nan=False)
    for c in art[name]["claims"]:
        assert set(c) >= {"id", "memo", "computed", "agrees", "note"}
        assert isinstance(c["agrees"], bool)
        if not c["agrees"]:
            assert c["note"], c["id"]
    assert "equilibrium" in equilibrium.summarize(EquilibriumManifold.from_dict(art[name]))


@pytest.mark.parametrize(
    "bad", [{"samples": 2}, {"samples": "x"}, {"fit_range": 4.0}, {"fit_range": -1}, {"sample": 3}]
)
def test_bad_options(bad):
    with pytest.raises(ConfigError):
        parse("equilibrium", bad)


def test_bad_samples_through_cli(cli, results):
    res = cli("equilibrium", "--samples", "2")
    assert res.exit_code == 2 and "samples" in res.stderr and "Traceback" not in res.output
    assert not list(results.rglob("*.json"))


def test_M_positive_definite_claim(art):
    # det M = (a + b + 2c cos)(b) - (b + c cos)^2 = ab - c^2 cos^2 >= ab - c^2 = m1 m2 l1^2 l2^2 (by hand)
    c = _claim(art["ucb"], "equilibrium.model_M_positive_definite")
    assert c["agrees"] is True and c["computed"]["lower_bound"] == "l1**2*l2**2*m1*m2"


def test_model_claims_eq1_to_3(art):
    """Eqs. (1) and (2) are reproduced; eq. (3)'s second row has the wrong sign (test_model derives it)."""
    for name in ("balanced", "ucb"):
        assert _claim(art[name], "equilibrium.model_eq1_M")["agrees"] is True
        assert _claim(art[name], "equilibrium.model_eq2_C")["agrees"] is True
        c = _claim(art[name], "equilibrium.model_eq3_G")
        assert c["agrees"] is False
        assert c["computed"]["derived_minus_printed"][0] == ["0"]
        assert "sin(theta1 + theta2)" in c["computed"]["derived_minus_printed"][1][0]


def test_components_counted_on_the_samples(art):
    """Section 2: one component for d = e, two otherwise, counted numerically (not set from d and e)."""
    assert art["balanced"]["components"]["count"] == 1
    assert art["ucb"]["components"]["count"] == 2
    assert art["balanced"]["connected"] is True and art["ucb"]["connected"] is False
    # ucb: each component is one closed curve (plus the line's isolated equilibria at theta1 = 0 and pi)
    assert sorted(map(tuple, art["ucb"]["components"]["curves"])) == [
        ("hanging", "theta2 = pi line"),
        ("inverted", "theta2 = pi line"),
    ]


def test_theta1_gap_is_measured(art, ucb):
    """The widest uncovered theta1 interval: 2 pi - 2 asin(e/d) for UCB (by hand: asin(0.8) = 0.9273);
    for balanced the line theta2 = pi covers every theta1 up to its 5 degree sampling."""
    k = ref.coefficients(ucb)
    cov = art["ucb"]["theta1_coverage"]
    assert cov["largest_uncovered_width"] == pytest.approx(2 * math.pi - 2 * math.asin(k["e"] / k["d"]), abs=1e-3)
    assert art["balanced"]["theta1_coverage"]["largest_uncovered_width"] <= math.radians(5) + 1e-12
    assert _claim(art["ucb"], "equilibrium.theta1_gap")["agrees"] is True
    assert _claim(art["balanced"], "equilibrium.theta1_gap")["agrees"] is True


def test_fig15_beta_nearly_linear_below_pi_over_2(art, ucb):
    """Fig. 15: the tangent slope e/(d + e) = 4/9 against beta = atan2(e sin, d + e cos); the largest deviation on
    |theta2| <= pi/2 is at the ends, 4/9 * pi/2 - atan(0.8) = 0.02339 (by hand), under the 0.05 rad tolerance."""
    k = ref.coefficients(ucb)
    want = (k["e"] / (k["d"] + k["e"])) * math.pi / 2 - math.atan2(k["e"], k["d"])
    bl = art["ucb"]["beta_linear"]
    assert bl["max_abs_error"] == pytest.approx(want, rel=1e-9)
    assert _claim(art["ucb"], "equilibrium.beta_linear_fig15")["agrees"] is True
    assert bl["max_abs_error_whole_circle"] == pytest.approx(4 / 9 * math.pi, rel=1e-9)  # beta(pi) = 0


def test_no_constant_verdicts_left(art):
    """Every claim has a kind; memo claims have a basis (the registry test checks that each can fail)."""
    for name in ("balanced", "ucb"):
        for c in art[name]["claims"]:
            assert c["kind"] in ("memo", "check")
            assert c["kind"] == "check" or c["basis"], c["id"]
