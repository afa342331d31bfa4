"""Shared set-up for the report tests: one real ucb report per test session, on cached artifacts.

The results directory lives in pytest's cache (``.pytest_cache/d/acrobotctl-report-results``), so a
second test session reuses every artifact (the pipeline checks each key, so a changed stage is
recomputed, never trusted stale). The first session on a fresh clone computes the stages once (a cold
ucb report, about 40 s on the 2-core machine); later ones take a few seconds.
"""

from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path

_BUILT: dict = {}

# What the memo's figures and tables become for ucb (file stems; see acrobotctl/report/build.py).
UCB_FIGURES = [
    "fig01_acrobot",
    "fig02_poses",
    "fig04_equilibria",
    "fig06_ctrb_det",
    "fig09_stability",
    "fig10_roa",
    "fig10b_roa_grid",
    "fig11_tracking",
    "fig12_tracking-fast",
    "fig13_tracking-slow",
    "fig15_beta",
]
UCB_TABLES = [
    "table01_parameters",
    "linearization",
    "transfer_function",
    "involutivity",
    "output_function",
    "controllers",
    "closed_loop",
    "controller_approximations",
    "metrics",
    "roa_rays",
    "roa_areas",
    "pole_study",  # the shipped pole study's table for the set
    "errata",
    "reproduced",
    "checks",
]


def shared_results(config) -> Path:
    """pytest's cache folder for the artifacts; a per-process temporary folder without the cache plugin."""
    cache = getattr(config, "cache", None)
    if cache is not None:
        return Path(cache.mkdir("acrobotctl-report-results"))
    if "results" not in _BUILT:
        import tempfile

        _BUILT["results"] = Path(tempfile.mkdtemp(prefix="acrobotctl-report-results-"))
    return _BUILT["results"]


def ucb_report(config, tmp_path_factory):
    """(ReportResult, out folder) of one full ucb report (HTML and PDF), built once per session."""
    if "ucb" not in _BUILT:
        from acrobotctl.report.build import build_report

        out = tmp_path_factory.mktemp("report") / "ucb"
        result = build_report("ucb", out=out, results=shared_results(config), formats=("html", "pdf"))
        _BUILT["ucb"] = (result, out)
    return _BUILT["ucb"]


class LinkParser(HTMLParser):
    """Collects every src/href, every id, and whether any <script> or event-handler attribute appears."""

    def __init__(self):
        super().__init__()
        self.links: list[str] = []
        self.ids: set[str] = set()
        self.duplicate_ids: list[str] = []
        self.scripts = 0
        self.handlers: list[str] = []
        self.open_tags: list[str] = []
        self.errors: list[str] = []

    VOID = {"meta", "link", "img", "br", "hr", "input", "col", "source"}

    def handle_starttag(self, tag, attrs):
        if tag == "script":
            self.scripts += 1
        for k, v in attrs:
            if k in ("src", "href") and v:
                self.links.append(v)
            if k == "id" and v:
                if v in self.ids:
                    self.duplicate_ids.append(v)
                self.ids.add(v)
            if k.startswith("on"):
                self.handlers.append(k)
        if tag not in self.VOID:
            self.open_tags.append(tag)

    def handle_endtag(self, tag):
        if tag in self.VOID:
            return
        if not self.open_tags or self.open_tags[-1] != tag:
            self.errors.append(f"</{tag}> closes <{self.open_tags[-1] if self.open_tags else None}>")
            if tag in self.open_tags:
                while self.open_tags and self.open_tags.pop() != tag:
                    pass
            return
        self.open_tags.pop()


def parse_html(text: str) -> LinkParser:
    p = LinkParser()
    p.feed(text)
    p.close()
    return p


def typed(cls, meta: dict | None = None, claims=(), **fields):
    """A typed artifact of ``cls`` (acrobotctl.artifact_types) holding only ``fields``; every other field is
    ABSENT, as for a key the stage did not write (the hand-made artifacts of the figure and table tests)."""
    from acrobotctl.artifacts import ABSENT

    unknown = set(fields) - set(cls.field_names())
    assert not unknown, f"{cls.__name__} has no field {sorted(unknown)}"
    return cls(
        meta=meta or {"artifact": cls.STAGE, "stage": cls.STAGE},
        claims=tuple(claims),
        **{name: fields.get(name, ABSENT) for name in cls.field_names()},
    )


def positions(theta1, theta2, l1: float, l2: float) -> dict:
    """Hip and tip, 2 x N [m], written out here from the acrobot's geometry (x right, y up; angles from the
    upright vertical, theta2 relative to link 1): the oracle of the motion and pose tests."""
    import numpy as np

    th1, th2 = np.asarray(theta1, dtype=float), np.asarray(theta2, dtype=float)
    hip = np.array([l1 * np.sin(th1), l1 * np.cos(th1)])
    tip = hip + np.array([l2 * np.sin(th1 + th2), l2 * np.cos(th1 + th2)])
    return {"hip": hip.tolist(), "tip": tip.tolist()}
