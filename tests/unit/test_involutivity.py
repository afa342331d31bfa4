"""Stage 'exact-check' (involutivity, eq. (8)) against an independent sympy route and toy systems.

Independent route: brackets built here from their definition, the state substituted as exact
rationals and evaluated with sympy's evalf (no lambdify, no mpmath determinant), then each bracket
projected onto Delta = span{g, ad_f g, ad_f^2 g} by least squares; a zero residual means the
bracket lies in Delta (its determinant vanishes).
"""

from __future__ import annotations

import json

import mpmath
import pytest
import sympy as sp

from acrobotctl.artifact_types import InvolutivityCheck
from acrobotctl.config import load_params
from acrobotctl.model.linearization import system_for
from acrobotctl.model.system import ControlAffineSystem
from acrobotctl.options import parse
from acrobotctl.stages import involutivity

REQUIRED_POINTS = ([0.1, 0.2, 0.3, 0.4], [0.3, -0.2, 0.1, 0.5])  # from the issue


@pytest.fixture(scope="module")
def art(stage_artifact):
    return {name: stage_artifact(name, "exact-check") for name in ("balanced", "ucb")}


def _claim(artifact, cid):
    found = [c for c in artifact["claims"] if c["id"] == cid]
    assert found, f"claim {cid} missing"
    return found[0]


def _bracket(a, b, x):
    # [a, b] = (db/dx) a - (da/dx) b, written out here
    return sp.Matrix(
        [sum(sp.diff(b[i], x[k]) * a[k] - sp.diff(a[i], x[k]) * b[k] for k in range(len(x))) for i in range(len(x))]
    )


def _projection_residuals(system, point, labels=("d1", "d2", "d3")):
    x = list(system.states)
    g = system.g
    c2 = _bracket(system.f, g, x)
    c3 = _bracket(system.f, c2, x)
    subs = {s: sp.Rational(str(v)) for s, v in zip(x, point, strict=False)}
    mpmath.mp.dps = 60

    def ev(vec):
        return mpmath.matrix([mpmath.mpf(str(sp.N(sp.sympify(e).xreplace(subs), 70))) for e in vec])

    D = [ev(v) for v in (g, c2, c3)]
    Dm = mpmath.matrix(4, 3)
    for j in range(3):
        for i in range(4):
            Dm[i, j] = D[j][i]
    out = {}
    for label, (a, b) in {"d1": (g, c2), "d2": (c2, c3), "d3": (g, c3)}.items():
        if label not in labels:
            continue
        B = ev(_bracket(a, b, x))
        coef = mpmath.lu_solve(Dm.T * Dm, Dm.T * B)
        out[label] = float(mpmath.norm(B - Dm * coef) / mpmath.norm(B))
    return out


def test_independent_sympy_route_d1_d3(art):
    """ucb at (0.3, -0.2, 0.1, 0.5): [g, ad_f g] and [g, ad_f^2 g] lie in Delta."""
    res = _projection_residuals(system_for(load_params("ucb")), REQUIRED_POINTS[1], labels=("d1", "d3"))
    assert res["d1"] < 1e-40 and res["d3"] < 1e-40
    p = next(p for p in art["ucb"]["points"] if p["x"] == REQUIRED_POINTS[1])
    assert p["verdict"]["d1"] == "zero" and p["verdict"]["d3"] == "zero"


@pytest.mark.slow
def test_independent_sympy_route_all(art):
    """ucb at (0.1, 0.2, 0.3, 0.4): also [ad_f g, ad_f^2 g], which does not lie in Delta (evalf of ~90 kB: slow)."""
    res = _projection_residuals(system_for(load_params("ucb")), REQUIRED_POINTS[0])
    assert res["d1"] < 1e-40 and res["d3"] < 1e-40
    assert res["d2"] > 1e-4
    p = next(p for p in art["ucb"]["points"] if p["x"] == REQUIRED_POINTS[0])
    assert p["verdict"] == {"d1": "zero", "d2": "nonzero", "d3": "zero"}
    assert p["d2_projection"]["residual_rel"] == pytest.approx(res["d2"], rel=1e-9)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_required_points_and_verdicts(art, name):
    a = art[name]
    xs = [p["x"] for p in a["points"]]
    for req in REQUIRED_POINTS:
        assert req in xs
    for p in a["points"]:
        # d1, d3 vanish to the working precision and keep shrinking with more digits
        for lab in ("d1", "d3"):
            assert abs(p[f"{lab}_rel"]) < 1e-40 and abs(p[f"{lab}_rel_high_precision"]) < 1e-70
            assert p[f"{lab}_projection"]["residual_rel"] < 1e-40
        assert p["full_rank"] is True
    for req in REQUIRED_POINTS:
        p = next(q for q in a["points"] if q["x"] == req)
        assert abs(p["d2_rel"]) > 1e-6 and p["d2_rel"] == pytest.approx(p["d2_rel_high_precision"], rel=1e-12)
    assert a["linearizable"] is False
    assert a["nonzero"] == {"d1": False, "d2": True, "d3": False}
    assert "(db/dx) a - (da/dx) b" in a["bracket_convention"]
    assert "mpmath" in a["route"]


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_claims(art, name):
    c = _claim(art[name], "exact-check.second_bracket_determinant")
    assert c["agrees"] is False  # the memo says the [g, ad_f^2 g] determinant is nonzero; it is zero
    assert _claim(art[name], "exact-check.not_linearizable")["agrees"] is True


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_artifact_small_and_strict_json(art, name):
    text = json.dumps(art[name], allow_nan=False)
    assert len(text) < 200_000
    assert isinstance(art[name]["fields"]["g"]["expr"], str)
    assert art[name]["brackets"]["d1"]["bracket"] == "[g, ad_f g]"
    assert art[name]["brackets"]["d2"]["omitted"] is True and art[name]["brackets"]["d2"]["expr"] is None
    # the stored strings are the real fields: g parses back and matches the model
    g = sp.Matrix(sp.sympify(art[name]["fields"]["g"]["expr"]))
    x = sp.symbols("theta1 theta2 theta1dot theta2dot", real=True)
    g_model = system_for(load_params(name)).g
    at = {s: v for s, v in zip(x, (0.3, -0.2, 0.1, 0.5), strict=False)}
    at_model = {s: v for s, v in zip(system_for(load_params(name)).states, (0.3, -0.2, 0.1, 0.5), strict=False)}
    for i in range(4):
        assert float(g[i].subs({sp.Symbol(str(k)): v for k, v in at.items()})) == pytest.approx(
            float(g_model[i].subs(at_model)), rel=1e-12
        )
    assert "exact-check" in involutivity.summarize(InvolutivityCheck.from_dict(art[name]))


def test_convention_on_a_linear_system():
    """For f = A x, g = b the convention gives ad_f g = -A b and ad_f^2 g = A^2 b (Isidori)."""
    x = sp.symbols("y1:5")
    A = sp.Matrix([[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [-1, -2, -3, -4]])
    b = sp.Matrix([0, 0, 0, 1])
    system = ControlAffineSystem(states=x, f=A * sp.Matrix(x), g=b, u=sp.Symbol("u"), state_names=tuple(map(str, x)))
    chain, _ = involutivity.bracket_fields(system)
    assert chain[1] == -A * b and chain[2] == A * A * b


def test_generic_system_that_is_linearizable():
    """A chain of integrators with nonlinear last row, z4' = sin(z1) z2 + (2 + cos z1) u: linearizable."""
    x = sp.symbols("z1:5", real=True)
    z1, z2, z3, z4 = x
    # Brunovsky chain with a nonlinear drift in the last row and a state-dependent input gain:
    f = sp.Matrix([z2, z3, z4, sp.sin(z1) * z2])
    g = sp.Matrix([0, 0, 0, 2 + sp.cos(z1)])
    system = ControlAffineSystem(states=x, f=f, g=g, u=sp.Symbol("u"), state_names=tuple(map(str, x)))
    data = involutivity.involutivity_of(system, points=[[0.1, 0.2, 0.3, 0.4], [1.0, -1.0, 0.5, 2.0]], dps=30)
    assert data["linearizable"] is True
    assert data["rank_condition_holds"] is True


def test_generic_system_that_is_not():
    """n = 3: f = (w3 + w2^2, 0, 0), g = (0, e^w1, 1); [g, ad_f g] leaves span{g, ad_f g}."""
    x = sp.symbols("w1:4", real=True)
    w1, w2, w3 = x
    f = sp.Matrix([w3 + w2**2, 0, 0])  # brackets produce directions the 2-D span misses
    g = sp.Matrix([0, sp.exp(w1), 1])
    system = ControlAffineSystem(states=x, f=f, g=g, u=sp.Symbol("u"), state_names=tuple(map(str, x)))
    data = involutivity.involutivity_of(system, points=[[0.1, 0.2, 0.3]], dps=30)
    assert data["nonzero"]["d1"] is True
    assert data["linearizable"] is False


@pytest.mark.parametrize(
    "bad", [{"points": []}, {"points": [[1, 2, 3]]}, {"dps": 5}, {"dps": True}, {"max_expr_chars": -1}, {"foo": 1}]
)
def test_bad_options(bad):
    from acrobotctl.errors import ConfigError

    with pytest.raises(ConfigError):
        parse("exact-check", bad)


@pytest.mark.parametrize("name", ["balanced", "ucb"])
def test_ad_chain_at_equilibria(art, name):
    """ad_f^j g(x0) = (-A)^j b needs f(x0) = 0: with the trim in the drift it holds for every j; without it only
    for j <= 1 (Dg f(x0) = -u0 Dg g is A's trim term), and at the upright point (u0 = 0) for every j."""
    ad = art[name]["ad_chain_at_equilibria"]
    assert max(ad["max_rel_diff"]["trim_function"]) < 1e-12 and max(ad["max_rel_diff"]["frozen_trim"]) < 1e-12
    assert ad["max_rel_diff"]["untrimmed"][0] < 1e-12 and ad["max_rel_diff"]["untrimmed"][1] < 1e-12
    assert ad["max_rel_diff"]["untrimmed"][2] > 0.01 and ad["max_rel_diff"]["untrimmed"][3] > 0.01
    for p in ad["points"]:
        if abs(p["u0"]) < 1e-9:
            assert max(p["untrimmed_rel_diff"]) < 1e-12
    verdicts = {c["id"]: c["agrees"] for c in art[name]["claims"]}
    assert verdicts["exact-check.ad_chain_trimmed"] is True
    assert verdicts["exact-check.condition_i_agrees_with_linearization"] is True
    assert verdicts["exact-check.untrimmed_ad_chain_formula"] is True
