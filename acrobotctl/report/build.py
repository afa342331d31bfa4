"""Build the report: read the artifacts (cached stages), render the section table, swap into place.

What the report contains is declared as data in sections.py (every section, figure and table with
its inputs and its draw function); this module renders that table with one loop
(:func:`plan_sections`). What a figure or table looks like is in figures.py / motion.py /
tables.py, how it becomes HTML and PDF in render.py; the built document's data classes are in
document.py (render.py reads those and imports nothing from here).

Artifacts. One :class:`~acrobotctl.pipeline.Runner` per parameter set, configured from the
:class:`~acrobotctl.options.Config` the command resolved (the other sets of Figs. 4 and 6 get the
same stage options), reads every artifact the report needs; a stored artifact is reused, a missing
one computed. Figures and tables only read the typed artifacts: nothing is recomputed here, and
there is no cache of the report itself: it is drawn again from the artifacts on every run.

Missing stages. Each stage is run on its own; when it raises, every figure and table that needs it
shows a "not available: <why>" box and the rest of the report is still written. The outcome of each
stage is one of

* ``computed`` / ``reused``: the artifact is there;
* ``not implemented``: the stage raised :class:`~acrobotctl.errors.NotImplementedStage`. This is not
  a failure of the report: the command lists the missing sections on stderr and exits 0;
* ``failed``: any other error (a StageError, a ConfigError in a stage's options, or an unexpected
  exception in a stage). The report is still written, and the command exits 3 (stage failure) so
  that CI and scripts notice.

An artifact without a nested key a figure reads (:class:`~acrobotctl.report.tables.MissingData`)
also gets a failure box (exit 3). Any other exception while drawing from an available artifact is
a bug in the report: it is not boxed; the build stops with :class:`DrawError` (exit 3, one line
naming the figure or table) and the previous report stays.

Atomic output: everything is written into a temporary folder beside the target
(``.<name>.tmp-XXXX``) and swapped in at the end (old folder renamed aside, new one renamed into
place, old one deleted), so a run that fails half-way never leaves a half-written report.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

from acrobotctl import leftovers
from acrobotctl.config import Params, load_params
from acrobotctl.errors import AcrobotctlError, CacheError, ConfigError, NotImplementedStage, StageError
from acrobotctl.report import sections as S
from acrobotctl.report import tables as T
from acrobotctl.report.document import FigureItem, Outcome, ReportResult, Section, TableItem, Unavailable

__all__ = [
    "FigureItem",
    "Outcome",
    "ReportResult",
    "Section",
    "TableItem",
    "Unavailable",
    "build_report",
    "check_out",
    "has_mark",
    "plan_sections",
]

# The two columns of Table 1, in the memo's order (left, right), and the shipped set holding each.
MEMO_SETS = (("Balanced Value", "balanced"), ("Actual Value", "ucb"))
FORMATS = ("html", "pdf")


class DrawError(StageError):
    """Drawing a figure or table from an available, well-formed artifact raised: a bug in the report (exit 3)."""


class Collector:
    """Runs stages for one parameter set through its own Runner and records each outcome."""

    def __init__(self, config, results: Path, force: bool, log: Callable[[str], None]):
        from acrobotctl.pipeline import Runner, Store

        self.config = config
        self.params = config.params
        self.log = log
        self.runner = Runner(
            config=config,
            store=Store(Path(results), self.params.name),
            force=force,
            log=lambda m: log(f"  {self.params.name}/{m}"),
        )
        self.outcomes: dict[tuple[str, str], Outcome] = {}

    def get(self, stage: str, options: dict | None = None) -> Outcome:
        """Run (or reuse) one stage of this set, once per variant; a failure becomes a failed outcome.

        Parameters
        ----------
        stage : str
            The stage.
        options : dict, optional
            Raw option values for that stage, e.g. ``{"scenario": name}``; None means none.

        Returns
        -------
        Outcome
            Computed, reused, failed or not implemented (the same object on a second call for the variant).

        Raises
        ------
        CacheError
            If the results folder cannot be written.
        """
        from acrobotctl import pipeline

        options = options or {}
        try:
            art_name = pipeline.stage(stage).label(self.runner.configured(stage, options).resolved(stage))
        except AcrobotctlError:  # options rejected: reported below by run()
            art_name = stage
        key = (stage, art_name)
        if key in self.outcomes:
            return self.outcomes[key]
        n_computed = len(self.runner.computed)
        try:
            artifact = self.runner.run(stage, options)
        except CacheError:
            raise  # the results folder cannot be written: no report at all (exit 4), not one of failure boxes
        except NotImplementedStage as exc:
            out = Outcome(stage, art_name, self.params.name, "not implemented", reason=str(exc))
            self.log(f"  {self.params.name}/{art_name}: not available ({exc})")
        except AcrobotctlError as exc:
            out = Outcome(stage, art_name, self.params.name, "failed", reason=str(exc))
            self.log(f"  {self.params.name}/{art_name}: FAILED: {exc}")
        except Exception as exc:  # a bug in one stage: its sections show the failure, the rest is still drawn
            out = Outcome(
                stage,
                art_name,
                self.params.name,
                "failed",
                reason=f"internal error in stage {stage}: {type(exc).__name__}: {exc}",
            )
            self.log(f"  {self.params.name}/{art_name}: FAILED (internal error): {type(exc).__name__}: {exc}")
        else:
            state = "computed" if art_name in self.runner.computed[n_computed:] else "reused"
            out = Outcome(stage, art_name, self.params.name, state, artifact=artifact)
        self.outcomes[key] = out
        return out


def comparison_sets(params: Params) -> list[Params]:
    """The sets drawn side by side in Figs. 4 and 6: the memo's two Table 1 columns (balanced left, ucb
    right; this set in its column when it has those values), and this set first when it has neither.

    Parameters
    ----------
    params : Params
        The report's parameter set.

    Returns
    -------
    list of Params
        Two sets, or three when ``params`` is neither Table 1 column.
    """
    from acrobotctl.model.memo import table1_column

    column = table1_column(params)
    others = [params if col == column else load_params(shipped) for col, shipped in MEMO_SETS]
    if column is None:
        others.insert(0, params)
    return others


OWN_STAGES = ("equilibrium", "controllability", "exact-check", "output", "synthesize", "simulate", "roa")
OTHER_SET_STAGES = ("equilibrium", "controllability")  # what Figs. 4 and 6 (and Table 1) read of the other sets


@dataclasses.dataclass
class Gathered:
    """Every outcome the report reads, by (set name, input name); input names as in sections.py."""

    params: Params
    sets: list[Params]
    outcomes: dict[tuple[str, str], Outcome]

    def artifacts(self) -> dict:
        return {k: o.artifact for k, o in self.outcomes.items()}


def gather(config, results: Path, force: bool, log: Callable[[str], None], progress=None) -> Gathered:
    """Run (or reuse) every stage the report reads, in pipeline order: this set's stages (simulate once per
    scenario of the parameter file), then the other sets' equilibrium and controllability. ``progress``
    (an :class:`acrobotctl.progress.Progress`, optional) is told the number of stages and each one's start.

    Parameters
    ----------
    config : Config
        The resolved configuration of the report's set (the other sets get its options).
    results : Path
        The results directory.
    force : bool
        If True, recompute every stage.
    log : callable
        ``log(message)`` for progress and cache messages.
    progress : Progress, optional
        None reports nothing.

    Returns
    -------
    Gathered
        The outcomes by ``(set name, input name)``, ``simulate:<scenario>`` for each scenario.

    Raises
    ------
    CacheError
        If the results folder cannot be written.
    """
    params = config.params
    own = Collector(config, results, force, log)
    outcomes: dict[tuple[str, str], Outcome] = {}
    sets = comparison_sets(params)
    others = [p for p in sets if p.name != params.name]
    if progress is not None:
        progress.plan(len(OWN_STAGES) - 1 + len(params.scenarios) + len(OTHER_SET_STAGES) * len(others))
    for stage in OWN_STAGES:
        if stage == "simulate":
            for name in params.scenarios:
                if progress is not None:
                    progress.stage(f"{params.name}/simulate {name}")
                outcomes[(params.name, f"simulate:{name}")] = own.get("simulate", {"scenario": name})
        else:
            if progress is not None:
                progress.stage(f"{params.name}/{stage}")
            outcomes[(params.name, stage)] = own.get(stage)
    for p in others:
        other = Collector(dataclasses.replace(config, params=p), results, force, log)
        for stage in OTHER_SET_STAGES:
            if progress is not None:
                progress.stage(f"{p.name}/{stage}")
            outcomes[(p.name, stage)] = other.get(stage)
    return Gathered(params, sets, outcomes)


# ------------------------------------------------------------------------ rendering the section table


def _scenario_matches(kind: str, sc) -> bool:
    return kind == "all" or (kind == "stability") == (sc.amplitude == 0)


def _keys(name: str, ctx: S.Context) -> list[tuple[str, str]]:
    """The (set, input) keys an input name of sections.py stands for in this context."""
    stage, _, pattern = name.partition("@")
    own = ctx.params.name
    if stage == "simulate":
        if not pattern:
            return [(own, f"simulate:{ctx.name}")]
        return [(own, f"simulate:{n}") for n, sc in ctx.scenarios if _scenario_matches(pattern, sc)]
    if pattern == "sets":
        return [(p.name, stage) for p in ctx.sets]
    return [(own, stage)]


def _why(outcomes: list[Outcome]) -> Unavailable:
    bad = list({(o.params_name, o.artifact_name): o for o in outcomes if not o.ok}.values())
    failed = any(o.state == "failed" for o in bad)
    reason = "; ".join(f"{o.params_name}/{o.artifact_name}: {o.reason}" for o in bad)
    return Unavailable(", ".join(f"{o.params_name}/{o.artifact_name}" for o in bad), reason, failed)


def _bug(what: str, exc: Exception) -> DrawError:
    cause, seen = exc, set()
    while cause is not None and id(cause) not in seen:  # an interruption a library wrapped stays one
        if isinstance(cause, KeyboardInterrupt):
            raise cause
        seen.add(id(cause))
        cause = cause.__cause__ or cause.__context__
    detail = str(exc).splitlines()[0][:200] if str(exc) else ""
    return DrawError(
        f"report: {what} could not be drawn from its artifacts ({type(exc).__name__}"
        f"{': ' + detail if detail else ''}); this is a bug in the report, nothing was written"
    )


def _contexts(spec: S.Item, ctx: S.Context) -> list[S.Context]:
    if not spec.scenarios:
        return [ctx]
    return [
        dataclasses.replace(ctx, scenario=(n, sc)) for n, sc in ctx.scenarios if _scenario_matches(spec.scenarios, sc)
    ]


def render_item(spec: S.Item, ctx: S.Context, outcomes: dict, out_dir: Path):
    """One figure or table of the section table: drawn and saved, or the reason it is not available.

    Parameters
    ----------
    spec : Item
        The item's row of the section table.
    ctx : Context
        The artifacts and, for a per-scenario item, its scenario.
    outcomes : dict
        The gathered outcomes by ``(set name, input name)``.
    out_dir : Path
        The report folder being written; figures go to ``figures/<id>.svg`` (and ``.gif``).

    Returns
    -------
    FigureItem or TableItem or None
        The item, with ``unavailable`` set when an input is missing or malformed; None for a table whose
        draw function gives none.

    Raises
    ------
    DrawError
        If drawing from available, well-formed artifacts raises (a bug in the report).
    """
    item_id = S.text(spec.id, ctx)
    needs = [outcomes[k] for name in spec.inputs for k in _keys(name, ctx)]
    if spec.kind == "figure":
        item = FigureItem(item_id, S.text(spec.number, ctx), S.text(spec.title, ctx), "", "")
    else:
        item = TableItem(None, item_id, S.text(spec.title, ctx))
    if any(not o.ok for o in needs):
        item.unavailable = _why(needs)
        return item
    try:
        drawn = spec.draw(ctx)
        if spec.kind == "figure":
            item.caption, item.differs = S.text(spec.caption, ctx), S.text(spec.differs, ctx)
    except T.MissingData as exc:  # the artifact is not shaped as documented: boxed, and the run fails
        item.unavailable = Unavailable(item_id, str(exc), failed=True)
        return item
    except Exception as exc:
        raise _bug(f"{spec.kind} {item_id}", exc) from exc
    if spec.kind == "table":
        if drawn is None:
            return None
        out = TableItem(drawn, drawn.id, drawn.title, rows_in_html=spec.rows_in_html)
        if spec.equations is not None:
            try:
                out.equations = typeset(spec.equations(ctx))
            except T.MissingData:
                out.rows_in_html = True
            except Exception as exc:
                raise _bug(f"the formulas of table {item_id}", exc) from exc
        return out
    from acrobotctl.report import figures as F

    item.file = f"figures/{item_id}.svg"
    F.save_svg(drawn, out_dir / item.file)
    if spec.animate is not None:
        rel = f"figures/{item_id}.gif"
        try:
            spec.animate(ctx, out_dir / rel)
        except T.MissingData as exc:
            item.unavailable = Unavailable(item_id, f"cannot animate the artifact: {exc}", True)
            return item
        except Exception as exc:
            raise _bug(f"the animation of figure {item_id}", exc) from exc
        item.animation = rel
    return item


def typeset(formulas) -> list[tuple[str, object]]:
    """[(label, LaTeX)] -> [(label, inline SVG markup)].

    Parameters
    ----------
    formulas : iterable of (str, str or math.Display)
        Labels and LaTeX formulas (or displayed lines with matrices).

    Returns
    -------
    list of (str, markupsafe.Markup)
        The labels and the formulas as inline SVG.
    """
    import markupsafe

    from acrobotctl.report import math as M

    return [(label, markupsafe.Markup(M.svg(tex) if isinstance(tex, str) else tex.svg())) for label, tex in formulas]


def _controller_names(ctx: S.Context) -> list[str]:
    names: list[str] = []
    synth = ctx.get("synthesize")
    if synth is not None:
        names = T.controller_names(synth)
    for _, _, sim in ctx.sims():
        if sim is not None and isinstance(sim.controllers, dict):
            names += list(sim.controllers)
    return list(dict.fromkeys(names))


def plan_sections(gathered: Gathered, out_dir: Path, table: tuple[S.SectionSpec, ...] = S.SECTIONS) -> list[Section]:
    """Render the section table: every item drawn (in memo order), and each section's claims listed.

    Parameters
    ----------
    gathered : Gathered
        The outcomes of every stage the report reads.
    out_dir : Path
        The report folder being written.
    table : tuple of SectionSpec, optional
        The section table (default: ``sections.SECTIONS``).

    Returns
    -------
    list of Section
        The sections with their items, facts, claims and checks.

    Raises
    ------
    DrawError
        If an item cannot be drawn from available, well-formed artifacts.
    """
    params = gathered.params
    ctx = S.Context(params, gathered.sets, gathered.artifacts(), list(params.scenarios.items()), [])
    ctx.names = _controller_names(ctx)
    outcomes = gathered.outcomes
    sections: list[Section] = []
    for spec in table:
        sec = Section(spec.id, spec.title, spec.memo_ref, intro=spec.intro)
        if spec.facts is not None and all(outcomes[k].ok for name in spec.facts_inputs for k in _keys(name, ctx)):
            try:
                sec.facts = [
                    (k, typeset([("", v.tex)])[0][1] if isinstance(v, S.Tex) else v) for k, v in spec.facts(ctx)
                ]
            except T.MissingData:
                sec.facts = []
            except Exception as exc:
                raise _bug(f"the facts of section {spec.id}", exc) from exc
        if spec.by_scenario:  # every item of one scenario together (a run's plots beside its filmstrip)
            order = [
                (item_spec, dataclasses.replace(ctx, scenario=(n, sc)))
                for n, sc in ctx.scenarios
                for item_spec in spec.items
                if item_spec.scenarios and _scenario_matches(item_spec.scenarios, sc)
            ]
            order += [(item_spec, ctx) for item_spec in spec.items if not item_spec.scenarios]
        else:
            order = [(item_spec, c) for item_spec in spec.items for c in _contexts(item_spec, ctx)]
        for item_spec, c in order:
            item = render_item(item_spec, c, outcomes, out_dir)
            if item is not None:
                sec.items.append(item)
        sections.append(sec)
    _list_claims(table, sections, ctx, outcomes)
    return sections


def _list_claims(table, sections: list[Section], ctx: S.Context, outcomes: dict) -> None:
    """Each section lists the claims of its stages, linked to their cards (same order as the tables)."""
    home = {}
    for spec in table:
        for name in spec.claims_from:
            stage, _, pattern = name.partition("@")
            keys = _keys(name, ctx) if stage == "simulate" else [k for k in outcomes if k[1] == stage]
            for k in keys:
                o = outcomes[k]
                home[f"{o.params_name}/{o.artifact_name}"] = spec.id
    from acrobotctl.report.errata import errata

    by_id = {sec.id: sec for sec in sections}
    claims = T.collect_claims(S.claim_artifacts(ctx))
    # An erratum is one card for every set it was found for (the errata table's order); listed once per section.
    merged = {e.id: (i + 1, e.sets) for i, e in enumerate(errata(claims))}
    counters = {True: 0, "check": 0}
    for art_key, c in claims:
        memo = T.is_memo_claim(c)
        if not (memo and not c.agrees):
            slot = c.agrees if memo else "check"
            counters[slot] += 1
        sec = by_id.get(home.get(art_key, ""))
        if sec is None:
            continue
        set_name = art_key.split("/", 1)[0]
        if memo and not c.agrees:
            number, sets = merged[c.id]
            label = c.id if sets == [ctx.params.name] else f"{c.id} ({', '.join(sets)})"
            if any(a == f"errata-{number}" for _, _, a in sec.claims):
                continue
            sec.claims.append((label, False, f"errata-{number}"))
            continue
        anchor = f"reproduced-{counters[True]}" if memo else f"checks-{counters['check']}"
        label = c.id if set_name == ctx.params.name else f"{c.id} ({set_name})"
        (sec.claims if memo else sec.checks).append((label, c.agrees, anchor))


# ------------------------------------------------------------------------ the output folder


def _swap_into_place(tmp: Path, out: Path) -> None:
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-{leftovers.tag()}-", dir=out.parent))
        os.replace(out, old / out.name)
    try:
        os.replace(tmp, out)
    except BaseException:  # (also SIGINT/SIGTERM between the two renames) put the previous report back
        if old is not None and not os.path.lexists(out):
            os.replace(old / out.name, out)
            shutil.rmtree(old, ignore_errors=True)
        raise
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


# The report folder's mark: `report --out DIR` replaces DIR only when it holds this file (written by us, into
# every report) or is empty. Its content is fixed (no paths, no dates), so the committed reports stay stable.
MARK_FILE = ".acrobotctl-report"
MARK_FIRST_LINE = "acrobotctl-report 1"
MARK_TEXT = (
    MARK_FIRST_LINE + "\n"
    "This folder was written by `acrobotctl report`. The command replaces a folder only when it holds\n"
    "this file (or is empty); anything else given as --out is refused and left untouched.\n"
)


def has_mark(folder: Path) -> bool:
    """Whether ``folder`` holds our mark (a regular file, not a link, whose first line is ours).

    Parameters
    ----------
    folder : Path
        The folder.

    Returns
    -------
    bool
        False also when the mark cannot be read.
    """
    mark = Path(folder) / MARK_FILE
    try:
        if mark.is_symlink() or not mark.is_file():
            return False
        with open(mark, encoding="utf-8", errors="replace") as fh:
            return fh.readline(200).rstrip("\n") == MARK_FIRST_LINE
    except OSError:
        return False


def check_out(out: Path, results: Path) -> None:
    """Refuse (ConfigError, exit 2; nothing touched) an --out that the report must not replace.

    Allowed: a path that does not exist yet (its missing parents are created), an empty folder, or a folder
    holding our mark. Refused: a file, a symbolic link, a non-empty folder without the mark, the root, the
    home folder, the current folder or one that contains it, a folder that contains the results folder or
    lies inside it, and a place where no folder can be created.

    Parameters
    ----------
    out : Path
        The report folder (``--out``).
    results : Path
        The results directory.

    Raises
    ------
    ConfigError
        If ``out`` is one of the refused places.
    """
    from acrobotctl.errors import ConfigError

    shown = str(out)
    if shown in ("", "."):
        raise ConfigError(
            f"--out '{shown}': the current folder cannot be the report folder "
            "(the report replaces its folder); give a folder of its own, e.g. --out report"
        )
    try:
        real = Path(os.path.abspath(out)).resolve()
        cwd = Path.cwd().resolve()
        res = Path(os.path.abspath(results)).resolve()
        home = Path(os.path.expanduser("~")).resolve()
    except (OSError, RuntimeError) as exc:
        raise ConfigError(f"--out {shown}: cannot resolve the path ({exc})") from None
    if real == Path(real.anchor):
        raise ConfigError(f"--out {shown}: is the root folder; give a folder of its own for the report")
    if real == home:
        raise ConfigError(f"--out {shown}: is your home folder; give a folder of its own for the report")
    if real == cwd or real in cwd.parents:
        raise ConfigError(
            f"--out {shown}: is the current folder or contains it; give a folder of its own " "for the report"
        )
    if real == res or real in res.parents:
        raise ConfigError(f"--out {shown}: contains the results folder {results}; give a folder outside it")
    if res in real.parents:
        raise ConfigError(f"--out {shown}: is inside the results folder {results}; give a folder outside it")
    if os.path.islink(out):
        raise ConfigError(f"--out {shown}: is a symbolic link; give the folder itself")
    if os.path.lexists(real):
        if not real.is_dir():
            raise ConfigError(f"--out {shown}: is a file, not a report folder; the report will not replace it")
        try:
            entries = os.listdir(real)
        except OSError as exc:
            raise ConfigError(f"--out {shown}: cannot read the folder ({exc.strerror or exc})") from None
        if entries and not has_mark(real):
            raise ConfigError(
                f"--out {shown}: is not empty and was not written by acrobotctl report (no {MARK_FILE} "
                "in it); the report replaces its folder, so choose a new or empty folder"
            )
    parent = real.parent
    while not os.path.lexists(parent) and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise ConfigError(f"--out {shown}: {parent} is not a folder; cannot create the report folder there")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"--out {shown}: cannot create the report folder in {parent} (permission denied)")
    try:  # the real test (access() says yes to root everywhere, also in /proc): make and remove a folder there
        os.rmdir(tempfile.mkdtemp(prefix=f".acrobotctl-probe-{leftovers.tag()}-", dir=parent))
    except OSError as exc:
        raise ConfigError(
            f"--out {shown}: cannot create the report folder in {parent} " f"({exc.strerror or exc})"
        ) from None


def _make_parents(folder: Path, created: list[Path]) -> None:
    """mkdir -p ``folder``, recording in ``created`` (deepest first) the folders it made, to remove them again
    when the build fails."""
    missing = []
    p = Path(folder)
    while not os.path.lexists(p) and p != p.parent:
        missing.append(p)
        p = p.parent
    for d in reversed(missing):
        os.mkdir(d)
        created.insert(0, d)


def _remove_created(created: list[Path]) -> None:
    for d in created:
        try:
            os.rmdir(d)
        except OSError:
            break


def _formats(formats) -> tuple[str, ...]:
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        raise ConfigError(f"--format: unknown format '{bad[0]}' (choose from {', '.join(FORMATS)})")
    return tuple(f for f in FORMATS if f in formats)


def build_report(
    params: Params | str | None = None,
    *,
    out: Path | None = None,
    results: Path = Path("results"),
    formats: tuple[str, ...] | None = None,
    force: bool = False,
    log: Callable[[str], None] = lambda m: None,
    template_dir: Path | None = None,
    config=None,
    progress=None,
) -> ReportResult:
    """Read the artifacts, write figures/, tables/, report.html and report.pdf into ``out`` atomically.

    ``config`` is the resolved configuration (parameters and every stage's options, as the command line
    gives them); without it, the parameter set's own (``params``: a Params or a set name). ``formats``
    defaults to the configuration's ``report.formats``. ``force`` recomputes the stages. ``progress`` (an
    :class:`acrobotctl.progress.Progress`) is told each stage's start and the drawing of the documents.

    Parameters
    ----------
    params : Params or str, optional
        The parameter set or a set name; used only when ``config`` is None.
    out : Path, optional
        The report folder; None means ``reports/<params-name>``.
    results : Path, default Path("results")
        The results directory.
    formats : tuple of str, optional
        Documents to write, from ``html`` and ``pdf``; None means ``report.formats``; empty writes only the
        figures and tables.
    force : bool, default False
        If True, recompute every stage.
    log : callable, optional
        ``log(message)`` for progress messages; by default nothing is logged.
    template_dir : Path, optional
        The template folder; None means the installed templates.
    config : Config, optional
        The resolved configuration; None means the parameter set's own.
    progress : Progress, optional
        None reports nothing.

    Returns
    -------
    ReportResult
        What was written: the folder, the outcomes, the sections, the figure and table files.

    Raises
    ------
    ConfigError
        If ``out`` is refused (see `check_out`), a format is unknown, or the folder cannot be written.
    CacheError
        If the results folder cannot be written.
    DrawError
        If an item cannot be drawn from available, well-formed artifacts.
    StageError
        If the PDF is asked for and WeasyPrint cannot load its libraries.
    """
    from acrobotctl.options import resolve
    from acrobotctl.report import render

    if config is None:
        if isinstance(params, str):
            params = load_params(params)
        config = resolve(params)
    params = config.params
    out = Path(out) if out is not None else Path("reports") / params.name
    formats = _formats(config.of("report").formats if formats is None else formats)
    check_out(out, results)  # before any stage runs: a refused --out leaves everything untouched
    gathered = gather(config, results, force, log, progress)
    outcomes = list(gathered.outcomes.values())

    check_out(out, results)  # again: the folder may have changed while the stages ran
    created: list[Path] = []
    try:
        _make_parents(out.parent, created)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{leftovers.tag()}-", dir=out.parent))
    except OSError as exc:
        _remove_created(created)
        raise ConfigError(f"--out {out}: cannot create the report folder ({exc.strerror or exc})") from None
    leftovers.remove_dead(out.parent, leftovers.report_tmp_pattern(out.name), dirs=True, log=log)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; the report is an ordinary folder
    try:
        (tmp / MARK_FILE).write_text(MARK_TEXT, encoding="utf-8", newline="\n")
        (tmp / "figures").mkdir()
        (tmp / "tables").mkdir()
        if progress is not None:
            progress.stage("drawing figures and tables")
        sections = plan_sections(gathered, tmp)
        tables_written = []
        for s in sections:
            for it in s.items:
                if isinstance(it, TableItem) and it.table is not None:
                    (tmp / "tables" / f"{it.id}.csv").write_text(T.to_csv(it.table), encoding="utf-8", newline="\n")
                    (tmp / "tables" / f"{it.id}.md").write_text(T.to_markdown(it.table), encoding="utf-8", newline="\n")
                    tables_written.append(it.id)
        result = ReportResult(
            out,
            params,
            outcomes,
            sections,
            formats,
            figures=[it.file for s in sections for it in s.items if isinstance(it, FigureItem) and it.file],
            tables=tables_written,
        )
        html = render.render_html(result, template_dir=template_dir)
        if formats:
            (tmp / "report.html").write_text(html, encoding="utf-8", newline="\n")
        if "pdf" in formats:
            if progress is not None:
                progress.stage("rendering the PDF")
            log("  report: rendering PDF ...")
            render.write_pdf(tmp / "report.html", tmp / "report.pdf")
        if "html" not in formats and (tmp / "report.html").exists():
            (tmp / "report.html").unlink()
        _swap_into_place(tmp, out)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_created(created)
        if isinstance(exc, OSError):
            raise ConfigError(f"--out {out}: cannot write the report ({exc.strerror or exc})") from None
        raise
    return result
