"""What a built report is made of: sections of figures and tables, the stage outcomes behind them.

Plain data, shared by build.py (which fills it) and render.py (which turns it into HTML): neither of
those two imports the other's module for it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acrobotctl.config import Params
from acrobotctl.report.tables import Table


@dataclass
class Outcome:
    """What happened to one stage run: its typed artifact, or the reason there is none."""

    stage: str
    artifact_name: str
    params_name: str
    state: str  # computed | reused | not implemented | failed
    artifact: Any = None  # the stage's typed artifact (acrobotctl.artifact_types)
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.artifact is not None


@dataclass
class Unavailable:
    what: str
    reason: str
    failed: bool


@dataclass
class FigureItem:
    id: str
    number: str  # memo figure number, "" for figures of our own
    title: str
    caption: str
    differs: str
    file: str = ""  # relative path, set when written
    unavailable: Unavailable | None = None
    animation: str = ""  # relative path of an animated GIF shown beside the figure in the HTML (not the PDF)


@dataclass
class TableItem:
    table: Table | None
    id: str
    title: str
    unavailable: Unavailable | None = None
    equations: list[tuple[str, Any]] = field(default_factory=list)  # (label, inline SVG markup) above the table
    rows_in_html: bool = True  # False: the document shows the formulas instead of the rows (files keep them)


@dataclass
class Section:
    id: str
    title: str
    memo_ref: str
    intro: str = ""
    items: list[Any] = field(default_factory=list)  # FigureItem | TableItem, in display order
    facts: list[tuple[str, str]] = field(default_factory=list)
    claims: list[tuple[str, bool, str]] = field(
        default_factory=list
    )  # memo claims: (label, agrees, anchor of its card)
    checks: list[tuple[str, bool, str]] = field(default_factory=list)  # kind "check": (label, passes, anchor)


@dataclass
class ReportResult:
    out: Path
    params: Params
    outcomes: list[Outcome]
    sections: list[Section]
    formats: tuple[str, ...]
    figures: list[str]
    tables: list[str]

    @property
    def failed(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.state == "failed"]

    @property
    def missing(self) -> list[Outcome]:
        return [o for o in self.outcomes if not o.ok]

    def unavailable_items(self) -> list[tuple[str, Unavailable]]:
        return [(it.id, it.unavailable) for s in self.sections for it in s.items if it.unavailable is not None]

    @property
    def any_failure(self) -> bool:
        return bool(self.failed) or any(u.failed for _, u in self.unavailable_items())
