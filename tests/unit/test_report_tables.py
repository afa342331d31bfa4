"""Table builders and writers on small hand-written artifacts (expected values derived in the test)."""

from __future__ import annotations

import math

import pytest
from report_support import typed

from acrobotctl.artifact_types import (
    ControllerSet,
    EquilibriumManifold,
    Linearization,
    OutputFunction,
    RegionOfAttraction,
)
from acrobotctl.artifacts import Claim
from acrobotctl.report import tables as T


def test_csv_header_units_fixed_order_newlines():
    t = T.Table(
        "x",
        "X",
        [T.Column("theta", "rad"), T.Column("name"), T.Column("value")],
        [[-0.0, "a,b", 1 / 3], [math.pi, 'say "hi"', None]],
    )
    text = T.to_csv(t)
    assert text == 'theta [rad],name,value\n0,"a,b",0.333333\n3.14159,"say ""hi""",nan\n'
    assert "\r" not in text and text.endswith("\n")


def test_markdown_escapes_pipes_and_ends_with_newline():
    t = T.Table("x", "Title", [T.Column("a", "m"), T.Column("b")], [["x|y", 2.0]], caption="cap")
    md = T.to_markdown(t)
    assert md == "## Title\n\n| a [m] | b |\n|---|---|\n| x\\|y | 2 |\n\ncap\n"


def test_row_width_mismatch_is_an_error():
    t = T.Table("x", "X", [T.Column("a")], [[1, 2]])
    with pytest.raises(T.MissingData, match="2 cells for 1 columns"):
        T.to_csv(t)


def test_missing_key_names_artifact_and_path():
    with pytest.raises(T.MissingData, match=r"controllability.json has no key 'transfer_function'"):
        T.transfer_function_table(typed(Linearization, meta={"artifact": "controllability"}, A=[], b=[]))
    with pytest.raises(T.MissingData, match=r"controllability.json has no key 'transfer_function.gain'"):
        T.transfer_function_table(
            typed(
                Linearization,
                meta={"artifact": "controllability"},
                transfer_function={"num": [1.0], "den": [1.0, 0.0], "zeros": [], "poles": [0.0]},
            )
        )


def test_transfer_function_rows_sorted_and_gain():
    # theta1/tau for balanced as the foundation derived it: -3(s^2 - 20/3) / (4 (s^4 - 60 s^2 + 400)).
    # Zeros +-sqrt(20/3) = +-2.58199; poles: s^2 = 30 +- sqrt(500) (quadratic formula in s^2).
    z = math.sqrt(20 / 3)
    p2 = [30 - math.sqrt(500), 30 + math.sqrt(500)]
    poles = [math.sqrt(p2[1]), -math.sqrt(p2[0]), math.sqrt(p2[0]), -math.sqrt(p2[1])]
    # gain: the leading coefficient of num over that of den, -3/4 / 1
    art = typed(
        Linearization,
        transfer_function={
            "num": [-0.75, 0.0, 5.0],
            "den": [1.0, 0.0, -60.0, 0.0, 400.0],
            "zeros": [z, -z],
            "poles": poles,
            "gain": -3 / 4,
        },
    )
    t = T.transfer_function_table(art)
    cells = t.cells()
    zeros = [r for r in cells if r[0] == "zero"]
    assert [r[2] for r in zeros] == ["-2.58199", "2.58199"]
    pole_vals = [float(r[2]) for r in cells if r[0] == "pole"]
    assert pole_vals == sorted(pole_vals) and len(pole_vals) == 4
    assert cells[-1][0].startswith("gain") and cells[-1][2] == "-0.75"


def test_areas_are_the_roa_artifacts_not_recomputed():
    """The polygon column shows rays.polygon_area as stored (here deliberately not the area of the radii),
    the grid columns grid.area and grid.counts."""
    roa = typed(
        RegionOfAttraction,
        rays={"angles": [0.0, math.pi], "radius": {"linear": [0.1, 0.1]}, "polygon_area": {"linear": 1.25}},
        grid={
            "area": {"linear": 2.5},
            "counts": {"linear": {"converged": 3, "undecided": 1, "diverged": 5}},
            "n": 3,
            "window": [-3.0, 3.0, -3.0, 3.0],
        },
    )
    assert T.roa_area_table(roa).cells() == [["linear", "1.25", "2.5", "3", "1", "5"]]


def test_table1_takes_a_to_e_from_the_equilibrium_artifacts(balanced, ucb):
    # Section 2: a = (m1 + m2) l1^2, b = m2 l2^2, c = m2 l1 l2, d = g (m1 + m2) l1, e = g m2 l2; for ucb
    # (l1, l2, m1, m2, g) = (0.5, 0.75, 7, 8, 9.8): a = 3.75, b = 4.5, c = 3, d = 73.5, e = 58.8.
    eq_ucb = typed(EquilibriumManifold, coefficients={"a": 3.75, "b": 4.5, "c": 3.0, "d": 73.5, "e": 58.8})
    eq_bal = typed(EquilibriumManifold, coefficients={"a": 4.0, "b": 8.0, "c": 4.0, "d": 80.0, "e": 80.0})
    t = T.parameters_table([(ucb, eq_ucb), (balanced, eq_bal)])
    assert t.headers[2:4] == ["ucb", "balanced"]
    rows = {r[0]: r[2:4] for r in t.cells()}
    assert rows["l2"] == ["0.75", "1"] and rows["a"] == ["3.75", "4"] and rows["e"] == ["58.8", "80"]


def _claim(**kw):
    return Claim(**{"note": "", "where": "", "affects": "", **kw})


def _claims_artifacts():
    return {
        "ucb/equilibrium": typed(
            EquilibriumManifold,
            claims=[
                _claim(id="b.second", memo="x", computed="y", agrees=True, where="S2", tolerance=1e-9),
                _claim(
                    id="a.first",
                    memo={"u0": "e sin"},
                    computed={"u0": "-e sin"},
                    agrees=False,
                    note="sign of G2",
                    where="S2",
                    tolerance=None,
                    affects="Fig. 4",
                ),
            ],
        ),
        "ucb/roa": typed(
            RegionOfAttraction,
            claims=[
                _claim(
                    id="roa.area",
                    memo="small decrease",
                    computed=[0.3, 0.15],
                    agrees=False,
                    note="larger decrease",
                    where="S5.4",
                    affects="Fig. 10",
                ),
            ],
        ),
    }


def test_errata_has_exactly_the_disagreeing_claims_in_stage_then_id_order():
    t = T.errata_table(_claims_artifacts())
    cells = t.cells()
    assert [r[0] for r in cells] == ["a.first", "roa.area"]
    row = dict(zip(t.headers, cells[0], strict=True))
    assert (row["sets"], row["where in the memo"], row["affects"]) == ("ucb", "S2", "Fig. 4")
    assert (row["memo says"], row["we find"], row["why (derivation)"]) == ("u0 e sin", "u0 -e sin", "sign of G2")
    assert row["consequence"] == "changes a figure"  # no summary of its own: 'affects' names a figure
    assert cells[1][6] == "[0.3, 0.15]"
    assert t.headers == [
        "claim",
        "sets",
        "where in the memo",
        "consequence",
        "in short",
        "memo says",
        "we find",
        "why (derivation)",
        "affects",
    ]


def test_reproduced_has_exactly_the_agreeing_claims():
    cells = T.reproduced_table(_claims_artifacts()).cells()
    assert [r[0] for r in cells] == ["b.second"]
    assert cells[0][1] == "ucb" and cells[0][5] == "1e-09"


def test_only_memo_claims_count_and_checks_get_their_own_table():
    arts = _claims_artifacts()
    arts["ucb/output"] = typed(
        OutputFunction,
        claims=[
            _claim(
                id="output.svd",
                memo="(check) two routes",
                computed="2e-14",
                agrees=True,
                where="S4.3",
                tolerance=1e-9,
                kind="check",
                basis=["d"],
            ),
            _claim(
                id="output.broken",
                memo="(check) two routes",
                computed="3",
                agrees=False,
                note="bug",
                where="S4.3",
                kind="check",
            ),
            _claim(id="output.h", memo="h", computed="h", agrees=True, where="S4.3", kind="memo", basis=["h"]),
        ],
    )
    assert [r[0] for r in T.errata_table(arts).cells()] == ["a.first", "roa.area"]
    assert [r[0] for r in T.reproduced_table(arts).cells()] == ["b.second", "output.h"]
    checks = T.checks_table(arts)
    assert [r[0] for r in checks.cells()] == ["output.broken", "output.svd"]
    assert [r[5] for r in checks.cells()] == ["NO", "yes"]
    assert checks.id == "checks"


def test_output_function_table_samples_include_both_ends_and_null_rows():
    x1 = [-math.pi + i * 2 * math.pi / 360 for i in range(361)]
    c = [[1.0, 6 + 4 * math.cos(v), 0.0, 0.0] for v in x1]
    c[0] = None  # the artifact stores null where the linearization is uncontrollable
    t = T.output_function_table(typed(OutputFunction, x1=x1, c=c, h="x1 + (6 + 4 cos x1) x2"))
    cells = t.cells()
    assert len(cells) == 13
    assert cells[0] == ["-3.14159", "nan", "nan", "nan", "nan"]
    assert cells[6][0] == "0" and cells[6][2] == "10"  # 6 + 4 cos 0
    assert cells[-1][0] == "3.14159" and cells[-1][2] == "2"  # 6 + 4 cos pi


def test_claim_values_hide_round_off_digits_but_keep_real_numbers():
    # Residuals are machine noise: their digits must not reach the committed tables.
    assert T.claim_cell({"residual": 8.7e-14, "max": 117.6, "zero": 0.0}) == "residual: <1e-7; max: 117.6; zero: 0"
    assert T.claim_cell("max |a - b| = 2.487e-14 over 361 samples") == "max |a - b| = <1e-7 over 361 samples"
    assert T.claim_cell("rel. error 1.30e-08 at x1 = 0") == "rel. error <1e-7 at x1 = 0"
    assert T.claim_cell("error 3.5e-07, slope 0.444, fit 2.01e-05") == "error 3.5e-07, slope 0.444, fit 2.01e-05"
    assert T.claim_cell([9.9e-8, 1.0e-7]) == "[<1e-7, 1e-07]"


def test_controllers_in_the_memo_order_then_by_name():
    assert T.controller_order(["nonlinear-listing", "nonlinear", "schedule", "linear", "aa"]) == [
        "linear",
        "schedule",
        "nonlinear",
        "aa",
        "nonlinear-listing",
    ]
    roa = typed(
        RegionOfAttraction, rays={"angles": [0.0, 3.14159], "radius": {"nonlinear": [0.1, 0.2], "linear": [0.3, 0.4]}}
    )
    assert T.roa_rays_table(roa).headers == ["ray", "angle [rad]", "radius linear [rad]", "radius nonlinear [rad]"]


def test_controller_names_are_the_stages_order():
    synth = typed(
        ControllerSet,
        controller_names=["linear", "schedule", "nonlinear", "nonlinear-listing"],
        controllers={"nonlinear": {}, "linear": {}},
    )
    assert T.controller_names(synth) == ["linear", "schedule", "nonlinear", "nonlinear-listing"]
