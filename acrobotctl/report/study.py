"""The memo's open question, answered by the shipped pole study: its table and one paragraph in the report.

Section 5.4 ends: "the effect of the choice of poles on the region of attraction is not presented".
``studies/poles.yaml`` places 14 pole sets (real repeated, real distinct, complex pairs; -1 to -10) with
each controller, for both sets of Table 1; ``acrobotctl sweep studies/poles.yaml`` writes its table, and the
table shipped beside the study (``studies/poles.csv``) is the one the report cites. The report only reads it:
the paragraph is computed from the table's numbers (which pole set gives the largest and the smallest area,
how the area moves as four equal real poles go from -1 to -10), never written by hand.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from acrobotctl.report.tables import Column, Table

STUDY_NAME = "poles"
MEMO_POLES = "-3.5 -3.5 -3.5 -3.5"  # Section 5: all four poles at -3.5
MEMO_CONTROLLERS = ("linear", "schedule", "nonlinear")
BASELINE = "lqr"
POLES_KEY = "synthesize.poles"


def study_table_path() -> Path | None:
    """The shipped pole study's table: the installed package data, else a checkout's studies/.

    Returns
    -------
    Path or None
        ``poles.csv``, or None when it is not shipped.
    """
    here = Path(__file__).resolve().parents[1]
    candidates = [here / "studies" / f"{STUDY_NAME}.csv", here.parent / "studies" / f"{STUDY_NAME}.csv"]
    try:
        from importlib.resources import files

        candidates.insert(0, Path(str(files("acrobotctl.studies"))) / f"{STUDY_NAME}.csv")
    except (ModuleNotFoundError, TypeError, ValueError):
        pass
    return next((p for p in candidates if p.is_file()), None)


def read_rows(path: Path) -> list[dict]:
    """The study table's rows (strings as written by ``acrobotctl sweep``).

    Parameters
    ----------
    path : Path
        The CSV.

    Returns
    -------
    list of dict
        One per point and controller.
    """
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def _num(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _real_repeated(poles: str) -> float | None:
    """The value p of a pole set 'p p p p' of four equal real poles, else None."""
    parts = poles.split()
    if len(parts) == 4 and len(set(parts)) == 1 and "j" not in parts[0]:
        return float(parts[0])
    return None


def slowest_pole(poles: str) -> float:
    """The largest real part among the poles of a pole set as the table writes it ('-3-1j -3+1j -2-1j -2+1j')."""
    return max(complex(p).real for p in poles.split())


def by_poles(rows: list[dict], set_name: str, metric: str) -> dict[str, dict[str, float]]:
    """{poles: {controller: value}} for one parameter set, in the table's order.

    Parameters
    ----------
    rows : list of dict
        ``read_rows``.
    set_name : str
        The parameter set (the table's ``params`` column).
    metric : str
        A metric column, e.g. ``roa_area_grid``.

    Returns
    -------
    dict
        Pole sets (as written in the table) to each controller's value (nan where the run failed).
    """
    out: dict[str, dict[str, float]] = {}
    for r in rows:
        if r.get("params") == set_name:
            out.setdefault(r[POLES_KEY], {})[r["controller"]] = _num(r.get(metric, ""))
    return out


def _fmt(v: float) -> str:
    return f"{v:.3g}" if math.isfinite(v) else "n/a"


def finding(rows: list[dict], set_name: str) -> str:
    """One paragraph: what the choice of poles does to the grid area of the region of attraction (and tracking).

    Parameters
    ----------
    rows : list of dict
        ``read_rows``.
    set_name : str
        The parameter set.

    Returns
    -------
    str
        The paragraph; empty when the table has no row for the set.
    """
    area = by_poles(rows, set_name, "roa_area_grid")
    if MEMO_POLES not in area:
        return ""
    rms = by_poles(rows, set_name, "rms_w1")
    parts = [
        f"The shipped pole study (acrobotctl sweep studies/{STUDY_NAME}.yaml: {len(area)} pole sets from -1 to -10, "
        f"the 101 × 101 grid of the dθ/dt = 0 slice) addresses the question Section 5.4 leaves open, for the {set_name} "
        "set (grid areas of the region of attraction)."
    ]
    for c in MEMO_CONTROLLERS:
        vals = {p: v[c] for p, v in area.items() if math.isfinite(v.get(c, math.nan))}
        if not vals:
            continue
        hi, lo = max(vals, key=vals.get), min(vals, key=vals.get)
        parts.append(
            f"The {c} controller's area is {_fmt(area[MEMO_POLES][c])} rad² at the memo's poles, largest "
            f"({_fmt(vals[hi])}) at ({hi}) and smallest ({_fmt(vals[lo])}) at ({lo})."
        )
    equal = sorted(
        ((p, v) for p, v in ((_real_repeated(k), v) for k, v in area.items()) if p is not None), reverse=True
    )
    if len(equal) >= 3:  # four equal real poles, slowest (-1) first
        trends = []
        for c in MEMO_CONTROLLERS:
            vals = [v.get(c, math.nan) for _, v in equal]
            steps = [b - a for a, b in zip(vals, vals[1:], strict=False)]
            if all(d > 0 for d in steps):
                trends.append(f"the {c} controller's grows at every step ({_fmt(vals[0])} → {_fmt(vals[-1])})")
            elif all(d < 0 for d in steps):
                trends.append(f"the {c} controller's shrinks at every step ({_fmt(vals[0])} → {_fmt(vals[-1])})")
            else:
                top = max(range(len(vals)), key=lambda i: vals[i] if math.isfinite(vals[i]) else -math.inf)
                trends.append(
                    f"the {c} controller's is largest at {equal[top][0]:g} ({_fmt(vals[top])}) and "
                    f"{_fmt(vals[-1])} at {equal[-1][0]:g}"
                )
        ladder = ", ".join(f"{p:g}" for p, _ in equal)
        parts.append(f"With four equal poles ({ladder}), {'; '.join(trends)} rad².")
    below = {p: v.get("nonlinear", math.nan) < v.get("linear", math.nan) for p, v in area.items()}
    groups: dict[float, list[bool]] = {}
    for p, b in below.items():
        groups.setdefault(slowest_pole(p), []).append(b)
    by_slowest = ", ".join(f"{s:g}: {sum(g)} of {len(g)}" for s, g in sorted(groups.items(), reverse=True))
    parts.append(
        f"The nonlinear controller's area is below the linear one's (the decrease Section 5.4 reports at -3.5) at "
        f"{sum(below.values())} of {len(area)} pole sets; by the real part of the slowest pole: {by_slowest}."
    )
    base = area[MEMO_POLES].get(BASELINE, math.nan)
    if math.isfinite(base):
        parts.append(f"The LQR baseline (Q = I, R = 1, the same at every pole set) has {_fmt(base)} rad².")
    if MEMO_POLES in rms:
        e = {p: v.get("nonlinear", math.nan) for p, v in rms.items()}
        best = min((p for p in e if math.isfinite(e[p])), key=e.get, default=None)
        if best is not None:
            parts.append(
                f"Tracking at ω = 1 rad/s, the nonlinear controller's RMS error is {e[MEMO_POLES]:.3g} rad at the memo's "
                f"poles and smallest ({e[best]:.3g} rad) at ({best})."
            )
    return " ".join(parts)


def study_set_name(params) -> str:
    """The shipped set the study was run for whose physical parameters are ``params``'s (the study's rows
    depend on l1, l2, m1, m2, g only: the acrobot-ucb system file reads the ucb rows), else its own name."""
    from acrobotctl.config import available_params, load_params

    for name in available_params():
        try:
            if load_params(name).physical() == params.physical():
                return name
        except Exception:  # a shipped set that cannot be read is not a match
            continue
    return params.name


def pole_study_table(set_name: str, path: Path | None = None) -> Table | None:
    """The study's grid areas and tracking errors for one set, with the finding as its caption.

    Parameters
    ----------
    set_name : str
        The parameter set.
    path : Path, optional
        The study table (default: ``study_table_path()``).

    Returns
    -------
    Table or None
        One row per pole set; None when no shipped table has the set (a set of one's own: run the study).
    """
    path = path or study_table_path()
    if path is None:
        return None
    rows = read_rows(path)
    area = by_poles(rows, set_name, "roa_area_grid")
    if not area:
        return None
    rms = by_poles(rows, set_name, "rms_w1")
    names = [*MEMO_CONTROLLERS, BASELINE]
    cols = [Column("closed-loop poles")]
    cols += [Column(f"grid area, {c}", "rad^2") for c in names]
    cols += [Column(f"RMS error ω = 1, {c}", "rad") for c in MEMO_CONTROLLERS]

    def error(p: str, c: str):  # simulate records no RMS error for a run that diverged
        v = rms.get(p, {}).get(c, math.nan)
        return v if math.isfinite(v) else "diverged"

    body = [[p, *(area[p].get(c, math.nan) for c in names), *(error(p, c) for c in MEMO_CONTROLLERS)] for p in area]
    return Table(
        "pole_study",
        "The choice of poles: region of attraction and tracking (Section 5.4's open question)",
        cols,
        body,
        caption=finding(rows, set_name),
        sig=4,
    )
