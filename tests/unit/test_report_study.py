"""The pole study the report cites (Section 5.4's open question): the shipped table, and the paragraph made from it."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest

from acrobotctl.report import study

REPO = Path(__file__).resolve().parents[2]
HEADER = ["point", "params", "synthesize.poles", "controller", "roa_area_rays", "roa_area_grid", "rms_w1"]


def _write(tmp_path, rows) -> Path:
    path = tmp_path / "poles.csv"
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(HEADER)
        w.writerows(rows)
    return path


def _toy(tmp_path) -> Path:
    # Three pole sets; the numbers are chosen so the answers are known by construction: the linear
    # controller's area grows as four equal poles get faster (1.0 at -1, 2.0 at -3.5, 3.0 at -10), the
    # nonlinear one's shrinks (1.5, 1.2, 0.5) and is below the linear one's at -3.5 and -10 only; the
    # schedule's peaks at -3.5 (1.1, 2.6, 2.5).
    area = {
        "-1 -1 -1 -1": (1.0, 1.1, 1.5, 9.0),
        study.MEMO_POLES: (2.0, 2.6, 1.2, 9.0),
        "-10 -10 -10 -10": (3.0, 2.5, 0.5, 9.0),
    }
    rms = {"-1 -1 -1 -1": 0.3, study.MEMO_POLES: 0.2, "-10 -10 -10 -10": 0.05}
    rows = []
    for i, (poles, vals) in enumerate(area.items()):
        for c, v in zip((*study.MEMO_CONTROLLERS, study.BASELINE), vals, strict=True):
            rows.append([i, "balanced", poles, c, v / 4, v, rms[poles]])
    return _write(tmp_path, rows)


def test_the_paragraph_names_the_extremes_and_the_trend_of_the_table(tmp_path):
    rows = study.read_rows(_toy(tmp_path))
    text = study.finding(rows, "balanced")
    assert "linear controller's area is 2 rad² at the memo's poles, largest (3) at (-10 -10 -10 -10)" in text
    assert "smallest (1) at (-1 -1 -1 -1)" in text
    assert "nonlinear controller's area is 1.2 rad² at the memo's poles, largest (1.5) at (-1 -1 -1 -1)" in text
    assert (
        "With four equal poles (-1, -3.5, -10), the linear controller's grows at every step (1 → 3); the schedule "
        "controller's is largest at -3.5 (2.6) and 2.5 at -10; the nonlinear controller's shrinks at every step "
        "(1.5 → 0.5) rad²." in text
    )
    assert "at 2 of 3 pole sets; by the real part of the slowest pole: -1: 0 of 1, -3.5: 1 of 1, -10: 1 of 1." in text
    assert "LQR baseline (Q = I, R = 1, the same at every pole set) has 9 rad²" in text
    assert "0.2 rad at the memo's poles and smallest (0.05 rad) at (-10 -10 -10 -10)" in text


def test_a_set_the_study_was_not_run_for_gets_no_table(tmp_path):
    path = _toy(tmp_path)
    assert study.finding(study.read_rows(path), "mine") == ""
    assert study.pole_study_table("mine", path) is None
    table = study.pole_study_table("balanced", path)
    assert [r[0] for r in table.rows] == ["-1 -1 -1 -1", study.MEMO_POLES, "-10 -10 -10 -10"]
    assert table.rows[2][1:5] == [3.0, 2.5, 0.5, 9.0] and table.caption.startswith("The shipped pole study")
    # simulate records no RMS error for a diverged run: the sweep writes nan, the table says so
    text = path.read_text(encoding="utf-8").splitlines()
    text[1] = text[1].rsplit(",", 1)[0] + ",nan"  # the first row: linear at -1
    path.write_text("\n".join(text) + "\n", encoding="utf-8")
    assert study.pole_study_table("balanced", path).rows[0][5:] == ["diverged", 0.3, 0.3]


def test_the_slowest_pole_is_the_largest_real_part():
    assert study.slowest_pole("-3-1j -3+1j -2-1j -2+1j") == -2.0
    assert study.slowest_pole("-10 -10 -1 -1") == -1.0
    assert study.slowest_pole(study.MEMO_POLES) == -3.5


def test_a_failed_run_is_not_counted_as_an_extreme(tmp_path):
    rows = study.read_rows(_toy(tmp_path))
    for r in rows:
        if r["controller"] == "linear" and r["synthesize.poles"] == "-10 -10 -10 -10":
            r["roa_area_grid"] = "nan"
    text = study.finding(rows, "balanced")
    assert "area is 2 rad² at the memo's poles, largest (2) at (-3.5 -3.5 -3.5 -3.5)" in text  # nan skipped


@pytest.mark.parametrize("set_name", ["balanced", "ucb"])
def test_the_shipped_table_is_from_the_same_code_as_the_committed_report(set_name):
    """The study's point at the memo's poles is the report's own run: its grid areas and its tracking error at
    omega = 1 must be the committed report's (reports/<set>/tables), to the table's 6 digits. A change of the
    region-of-attraction or simulation code that changes the report's numbers makes the shipped study stale."""
    path = study.study_table_path()
    assert path is not None and path.resolve() == (REPO / "studies" / "poles.csv").resolve()
    memo = study.by_poles(study.read_rows(path), set_name, "roa_area_grid")[study.MEMO_POLES]
    rms = study.by_poles(study.read_rows(path), set_name, "rms_w1")[study.MEMO_POLES]
    with open(REPO / "reports" / set_name / "tables" / "roa_areas.csv", encoding="utf-8") as fh:
        report_area = {r["controller"]: float(r["grid area [rad^2]"]) for r in csv.DictReader(fh)}
    with open(REPO / "reports" / set_name / "tables" / "metrics.csv", encoding="utf-8") as fh:
        report_rms = {
            r["controller"]: float(r["rms_error [rad]"]) for r in csv.DictReader(fh) if r["scenario"] == "tracking"
        }
    for c in study.MEMO_CONTROLLERS:
        assert math.isclose(memo[c], report_area[c], rel_tol=1e-5), (c, memo[c], report_area[c])
        assert math.isclose(rms[c], report_rms[c], rel_tol=1e-5), (c, rms[c], report_rms[c])


def test_the_shipped_table_covers_the_study_file():
    """Every point of studies/poles.yaml (its axes' product) and every controller has a row."""
    from acrobotctl.config import yaml_load

    raw = yaml_load((REPO / "studies" / "poles.yaml").read_text(encoding="utf-8"))
    rows = study.read_rows(study.study_table_path())
    n_points = len(raw["axes"]["params"]) * len(raw["axes"]["synthesize.poles"])
    assert len(rows) == n_points * len(raw["controllers"])
    assert {r["params"] for r in rows} == set(raw["axes"]["params"])
    assert all(math.isfinite(float(r["roa_area_grid"])) for r in rows)
