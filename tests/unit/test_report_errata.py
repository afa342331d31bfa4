"""The errata as the report words them: one entry per erratum, ranked by consequence, values for people."""

from __future__ import annotations

import re

from report_support import typed

from acrobotctl.artifact_types import EquilibriumManifold, Linearization
from acrobotctl.artifacts import Claim
from acrobotctl.report import errata as E
from acrobotctl.report import tables as T


def _claim(**kw):
    return Claim(**{"note": "", "where": "", "affects": "", "memo": "", **kw})


def _two_sets():
    """The memo's eq. (3) sign error found for both sets, a typo found for one, a figure erratum for one."""

    def eq3(computed, note):
        return _claim(id="equilibrium.model_eq3_G", computed=computed, agrees=False, note=note, where="eq. (3)")

    return {
        "balanced/equilibrium": typed(
            EquilibriumManifold,
            claims=[
                eq3({"derived_minus_printed": [[0], ["-2*g*l2*m2*sin(theta1 + theta2)"]]}, "G2 = -e sin, 160 here"),
                _claim(id="equilibrium.symmetry", computed={"max": 160.0}, agrees=False),
                _claim(id="equilibrium.ok", computed=1.0, agrees=True),
            ],
        ),
        "balanced/controllability": typed(
            Linearization,
            claims=[_claim(id="controllability.fig6_method", computed={"g_listing": 10.0}, agrees=False)],
        ),
        "ucb/equilibrium": typed(
            EquilibriumManifold,
            claims=[eq3({"derived_minus_printed": [[0], ["-2*g*l2*m2*sin(theta1 + theta2)"]]}, "G2 = -e sin, 117.6")],
        ),
        "ucb/controllability": typed(
            Linearization,
            claims=[_claim(id="controllability.det_zeros_theta2", computed={"det_zeros_theta2": []}, agrees=False)],
        ),
    }


def test_an_erratum_of_both_sets_is_one_row_with_both_sets():
    rows = T.errata_table(_two_sets()).rows
    ids = [r[0] for r in rows]
    assert len(ids) == len(set(ids)) == 4
    eq3 = rows[ids.index("equilibrium.model_eq3_G")]
    assert eq3[1] == "balanced, ucb"
    # the same value for both sets is written once; the derivation shown is the first set's, and says so
    assert eq3[6].count("sin(θ1 + θ2)") == 1 and "every set" in eq3[6]
    assert eq3[7].endswith("(The numbers in this derivation are for balanced.)")


def test_ranked_by_consequence_results_then_figures_then_text():
    rows = T.errata_table(_two_sets()).rows
    order = [r[3] for r in rows]
    ranks = [list(E.CONSEQUENCES.values()).index(c) for c in order]
    assert ranks == sorted(ranks)
    # eq. (3) changes everything downstream; Fig. 6's method a figure; Fig. 3's symmetries nothing computed
    assert [r[0] for r in rows] == [
        "equilibrium.model_eq3_G",
        "controllability.fig6_method",
        "controllability.det_zeros_theta2",
        "equilibrium.symmetry",
    ]


def test_values_are_written_for_people_not_as_keys_or_sympy():
    assert E.reader_value({"det_zeros_theta2": []}) == "zeros of det C in θ2 none"
    assert E.reader_value("(-l1 - l2)/(l1**2*l2*m1)") == "(-l1 - l2)/(l1² l2 m1)"
    assert E.reader_value("-g**2/(l1**6*l2**4)") == "-g²/(l1⁶ l2⁴)"
    assert E.reader_value({"A2b_is_zero": True, "Ab_is_zero": False}) == "A²b = 0 yes; Ab = 0 no"
    assert E.reader_value({"relative_to_linear": {"nonlinear": -0.2007}}) == "relative to linear: (nonlinear −20.1 %)"
    # the memo's own emphasis (*all*) is not a product
    assert E.reader_text('"*all* nonlinearities"') == '"*all* nonlinearities"'
    assert E.reader_text("theta1 + beta(theta2) +- pi") == "θ1 + β(θ2) ± π"


def test_exact_values_print_exactly():
    # Section 5: poles at -3.5 give (s + 3.5)^4 = s^4 + 14 s^3 + 73.5 s^2 + 171.5 s + 150.0625
    assert E.reader_number(3.5**4) == "150.0625"
    assert E.reader_number(171.5) == "171.5" and E.reader_number(14.0) == "14"
    assert E.reader_number(1 / 3) == "0.333333"


def test_no_test_suite_paths_in_reader_text():
    text = E.reader_text("the Drake/Gymnasium accelerations (tests/data); see tests/data/acrobot_xdot_ucb.csv")
    assert "tests/" not in text and not re.search(r"\.csv|\.json", text)


def test_every_erratum_has_a_summary_and_a_consequence():
    for key, (consequence, brief) in E.BRIEF.items():
        assert consequence in E.CONSEQUENCES, key
        assert brief.endswith(".") and "\n" not in brief and len(brief) < 240, key


def test_a_claim_without_a_summary_of_its_own_gets_its_derivations_first_sentence():
    consequence, brief = E.brief_of(
        "equilibrium.new_claim", "eq. (20) computes beta by atan2, e.g. on the branch d > 0. Then more.", ""
    )
    assert consequence == "text"  # nothing named as affected
    assert brief == "eq. (20) computes β by atan2, e.g. on the branch d > 0."
