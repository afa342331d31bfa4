"""The output function of Section 4.3 against the memo and an independent derivation."""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from acrobotctl.model import acrobot as ac
from acrobotctl.stages import output_function as of

TOL = 1e-9  # double-precision round-off on O(10) coefficients


def test_balanced_h_is_the_memos_closed_form(balanced):
    # Memo, Section 4.3 (output.m): h(x) = x1 + (6 + 4 cos x1) x2.
    h = of.output_closed_form(balanced)
    assert sp.simplify(h - (ac.x1 + (6 + 4 * sp.cos(ac.x1)) * ac.x2)) == 0


def _c2_independent(params, theta2: float) -> float:
    """c2 = -g3/g4 on the manifold, derived here from scratch.

    With y3 = theta2dot and y4 = theta1dot + beta'(theta2) theta2dot, the input field in
    balancing coordinates is (0, 0, q2, q1 + beta' q2) with q = M^-1 (0, 1); c must be
    orthogonal to A b = (g3, g4, 0, 0), so c2 = -g3/g4 (c1 = 1). M is the memo's eq. (1);
    beta is the angle of the centre of mass, differentiated numerically from the mass positions.
    """
    l1, l2, m1, m2 = params.l1, params.l2, params.m1, params.m2
    a, b, c = (m1 + m2) * l1**2, m2 * l2**2, m2 * l1 * l2
    M = np.array([[a + b + 2 * c * math.cos(theta2), b + c * math.cos(theta2)], [b + c * math.cos(theta2), b]])
    q = np.linalg.solve(M, [0.0, 1.0])

    def com_angle(th2):  # theta1 = 0: angle of the centre of mass from the vertical
        x = m1 * 0 + m2 * l2 * math.sin(th2)
        y = m1 * l1 + m2 * (l1 + l2 * math.cos(th2))
        return math.atan2(x, y)

    h = 1e-5
    dbeta = (com_angle(theta2 + h) - com_angle(theta2 - h)) / (2 * h)
    return -q[1] / (q[0] + dbeta * q[1])


@pytest.mark.parametrize("which", ["balanced", "ucb"])
def test_coefficients_match_independent_derivation(which, request):
    params = request.getfixturevalue(which)
    h = of.output_closed_form(params)
    c2 = sp.lambdify(ac.x1, sp.diff(h, ac.x2))
    for th2 in np.linspace(-2.5, 2.5, 11):
        assert c2(th2) == pytest.approx(_c2_independent(params, th2), rel=1e-8), f"c2 at theta2={th2}"
    assert sp.diff(h, ac.x3) == 0 and sp.diff(h, ac.x4) == 0
    assert sp.diff(h, ac.x1).subs(ac.x2, 0) == 1  # c1 = 1 (Lemma 2 normalization)


def test_artifact_keys_and_claims(stage_artifact, ucb):
    art = stage_artifact("ucb", "output")
    assert len(art["x1"]) == len(art["c"]) == 361
    row = art["c"][180]  # x1 = 0
    assert row[0] == 1.0
    assert row[1] == pytest.approx(_c2_independent(ucb, 0.0), rel=1e-8)
    # Every claim but the eq. (14) typo (test_eq14_printed_b0_is_a_typo) is reproduced.
    assert all(c["agrees"] for c in art["claims"] if c["id"] != "output.eq14_b0_typo"), [
        c for c in art["claims"] if not c["agrees"]
    ]
    assert {c["kind"] for c in art["claims"]} <= {"memo", "check"}


def test_eq14_printed_b0_is_a_typo(stage_artifact, balanced):
    """Eq. (14) read literally, [b(x1), A(x1) b0, A(x1)^2 b(x1)] with b0 = b(0), derived here from the numpy
    reference model (finite-difference A at (-theta2/2, theta2, 0, 0) with the trim) and the balanced
    balancing map y = (th2, th1 + th2/2, th2dot, th1dot + th2dot/2): its null vector is not the memo's
    c = (1, 6 + 4 cos x1, 0, 0) away from x1 = 0."""
    import reference_acrobot as ref

    e = ref.coefficients(balanced)["e"]
    T = np.array([[0, 1, 0, 0], [1, 0.5, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0.5]], dtype=float)

    def Ab(x1):
        th1, th2 = -x1 / 2, x1
        A, b = ref.jacobian(balanced, [th1, th2, 0, 0], -e * math.sin(th1 + th2))
        return T @ A @ np.linalg.inv(T), T @ b

    _, b0 = Ab(0.0)
    x1 = 2.0
    A, b = Ab(x1)
    U, _, _ = np.linalg.svd(np.column_stack([b, A @ b0, A @ A @ b]))
    c_printed = U[:, -1] / U[0, -1]
    c_memo = np.array([1.0, 6 + 4 * math.cos(x1), 0, 0])
    assert np.max(np.abs(c_memo @ np.column_stack([b, A @ b, A @ A @ b]))) < 1e-5  # the right construction
    gap = float(np.max(np.abs(c_printed - c_memo)))
    assert gap > 1.0
    art = stage_artifact("balanced", "output")
    claim = next(c for c in art["claims"] if c["id"] == "output.eq14_b0_typo")
    assert claim["agrees"] is False and claim["kind"] == "memo"
    assert claim["computed"]["max |c_printed - c|"] >= gap - 1e-4


def test_balanced_uncontrollable_points_have_no_c(stage_artifact, balanced):
    art = stage_artifact("balanced", "output")
    assert art["c"][0] is None and art["c"][-1] is None  # x1 = theta2 = -pi, pi
    assert art["singular_x1"] == pytest.approx([-math.pi, math.pi])
    assert art["c"][180][1] == pytest.approx(10.0, abs=TOL)  # 6 + 4 cos 0


def test_cli_json_is_valid_and_second_run_reuses(cli):
    import json

    first = cli("output", "--params", "ucb", "--json")
    assert first.exit_code == 0
    art = json.loads(first.stdout)
    assert art["h"].startswith("x1 + x2*")
    again = cli("output", "--params", "ucb")
    assert again.exit_code == 0 and "reused" in again.stderr
    assert "h(x) = " in again.stdout
