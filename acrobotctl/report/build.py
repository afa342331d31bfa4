"""Build the report: run the stages (cached), draw the figures, write the tables, render, swap into place.

What the report contains, section by section, is decided here (:func:`plan_sections`);
what a figure or table looks like is in figures.py / tables.py; how it becomes HTML
and PDF is in render.py.

Missing stages. Each stage is run on its own; when it raises, every figure and table
that needs it shows a "not available: <why>" box and the rest of the report is still
written. The outcome of each stage is one of

* ``computed`` / ``reused``: the artifact is there;
* ``not implemented``: the stage raised :class:`~acrobotctl.errors.NotImplementedStage`
  (its issue has not landed). This is not a failure of the report: the command lists
  the missing sections on stderr and exits 0;
* ``failed``: any other error (a StageError, a ConfigError in a stage's options, an
  artifact without a key the report reads, or an unexpected exception in a stage).
  The report is still written, and the command exits 3 (stage failure) so that CI and
  scripts notice.

Atomic output: everything is written into a temporary folder beside the target
(``.<name>.tmp-XXXX``) and swapped in at the end (old folder renamed aside, new one
renamed into place, old one deleted), so a run that fails half-way never leaves a
half-written report; the previous report stays.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from acrobotctl import leftovers
from acrobotctl.config import Params, load_params
from acrobotctl.errors import AcrobotctlError, CacheError, NotImplementedStage
from acrobotctl.model.memo import LISTING_BETA_FIT, is_table1_actual
from acrobotctl.report import tables as T

MEMO_SETS = ("balanced", "ucb")  # the two columns of Table 1, in the memo's order (left, right)
FORMATS = ("html", "pdf")


@dataclass
class Outcome:
    """What happened to one stage run (artifact or the reason there is none)."""

    stage: str
    artifact_name: str
    params_name: str
    state: str  # computed | reused | not implemented | failed
    artifact: dict | None = None
    reason: str = ""
    options: dict | None = None  # normalized stage options (None when the options were rejected)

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
    table: T.Table | None
    id: str
    title: str
    unavailable: Unavailable | None = None


@dataclass
class Section:
    id: str
    title: str
    memo_ref: str
    intro: str = ""
    items: list[Any] = field(default_factory=list)  # FigureItem | TableItem, in display order
    facts: list[tuple[str, str]] = field(default_factory=list)
    claims: list[tuple[str, bool, str]] = field(default_factory=list)  # memo claims: (label, agrees, anchor of its card)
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
    up_to_date: bool = False
    saved_unavailable: list[tuple[str, Unavailable]] = field(default_factory=list)

    @property
    def failed(self) -> list[Outcome]:
        return [o for o in self.outcomes if o.state == "failed"]

    @property
    def missing(self) -> list[Outcome]:
        return [o for o in self.outcomes if not o.ok]

    def unavailable_items(self) -> list[tuple[str, Unavailable]]:
        if self.up_to_date:
            return list(self.saved_unavailable)
        out = []
        for s in self.sections:
            for it in s.items:
                if it.unavailable is not None:
                    out.append((it.id, it.unavailable))
        return out

    @property
    def any_failure(self) -> bool:
        return bool(self.failed) or any(u.failed for _, u in self.unavailable_items())


class Collector:
    """Runs stages for one parameter set through its own Runner and records each outcome."""

    def __init__(self, params: Params, results: Path, force: bool, log: Callable[[str], None], config=None):
        from acrobotctl.options import resolve
        from acrobotctl.pipeline import Runner, Store

        self.config = config if config is not None else resolve(params)
        self.params = self.config.params
        self.log = log
        self.runner = Runner(config=self.config, store=Store(Path(results), self.params.name), force=force,
                             log=lambda m: log(f"  {self.params.name}/{m}"))
        self.outcomes: dict[tuple[str, str], Outcome] = {}

    def get(self, stage: str, options: dict | None = None) -> Outcome:
        from acrobotctl import pipeline

        options = options or {}
        normalized = None
        try:
            cfg = self.runner.configured(stage, options)
            resolved = cfg.resolved(stage)
            normalized = resolved.to_dict()
            art_name = pipeline.stage(stage).label(resolved)
        except Exception:  # options rejected: reported below by run()
            art_name = stage
        key = (stage, art_name)
        if key in self.outcomes:
            return self.outcomes[key]
        n_computed, n_reused = len(self.runner.computed), len(self.runner.reused)
        try:
            artifact = self.runner.run(stage, options).to_dict()
        except CacheError:
            raise  # the results folder cannot be written: no report at all (exit 4), not one of failure boxes
        except NotImplementedStage as exc:
            out = Outcome(stage, art_name, self.params.name, "not implemented", reason=str(exc))
            self.log(f"  {self.params.name}/{art_name}: not available ({exc})")
        except AcrobotctlError as exc:
            out = Outcome(stage, art_name, self.params.name, "failed", reason=str(exc))
            self.log(f"  {self.params.name}/{art_name}: FAILED: {exc}")
        except Exception as exc:  # a bug in a stage must not take the whole report down
            out = Outcome(stage, art_name, self.params.name, "failed",
                          reason=f"internal error in stage {stage}: {type(exc).__name__}: {exc}")
            self.log(f"  {self.params.name}/{art_name}: FAILED (internal error): {type(exc).__name__}: {exc}")
        else:
            state = "computed" if art_name in self.runner.computed[n_computed:] else "reused"
            out = Outcome(stage, art_name, self.params.name, state, artifact=artifact, options=normalized)
        self.outcomes[key] = out
        return out


def simulate_options(params: Params, scenario: str) -> dict:
    """The simulate stage's options for a scenario of the parameter file (all controllers)."""
    return {"scenario": scenario}


def _why(outcomes: list[Outcome]) -> Unavailable:
    bad = list({(o.params_name, o.artifact_name): o for o in outcomes if not o.ok}.values())
    failed = any(o.state == "failed" for o in bad)
    reason = "; ".join(f"{o.params_name}/{o.artifact_name}: {o.reason}" for o in bad)
    return Unavailable(", ".join(f"{o.params_name}/{o.artifact_name}" for o in bad), reason, failed)


def comparison_sets(params: Params) -> list[Params]:
    """The sets drawn side by side in Figs. 4 and 6: the memo's two (balanced left, ucb right), and this
    set first when it is neither."""
    others = []
    for name in MEMO_SETS:
        if name == params.name:
            others.append(params)
        else:
            others.append(load_params(name))
    if params.name not in MEMO_SETS:
        others.insert(0, params)
    return others


def figure(item: FigureItem, needs: list[Outcome], draw: Callable[[], Any], out_dir: Path) -> FigureItem:
    """Draw and save one figure, or record why it is not available."""
    from acrobotctl.report import figures as F

    if any(not o.ok for o in needs):
        item.unavailable = _why(needs)
        return item
    try:
        fig = draw()
    except T.MissingData as exc:
        item.unavailable = Unavailable(item.id, str(exc), failed=True)
        return item
    except Exception as exc:  # an artifact shaped differently than documented: show it, fail the run
        item.unavailable = Unavailable(item.id, f"cannot draw from the artifact: {type(exc).__name__}: {exc}", True)
        return item
    rel = f"figures/{item.id}.svg"
    F.save_svg(fig, out_dir / rel)
    item.file = rel
    return item


def motion_figure(params: Params, name: str, sc, o: Outcome, names, out_dir: Path) -> FigureItem:
    """The filmstrip of one simulation (page and PDF) and its animated GIF (HTML)."""
    from acrobotctl.report import motion as M

    item = figure(FigureItem(
        f"motion_{name}", f"{sc.figure}m" if sc.figure else "m", f"The acrobot moving ({name})",
        f"{sc.description or name}: the acrobot at the same {M.FILMSTRIP_POSES} instants under each controller, "
        "chosen at equal fractions of the motion (so the fast swing gets most of them); links and point masses to "
        "scale, the bar's pivot as a dot. The HTML version also plays the runs side by side.",
        "Not in the memo (its Fig. 2 shows poses along the equilibrium manifold, not a run). A run that diverged "
        "is drawn up to where it stopped."),
        [o], lambda: M.fig_filmstrip(params, o.artifact, names), out_dir)
    if item.unavailable is None:
        rel = f"figures/{item.id}.gif"
        try:
            M.write_gif(params, o.artifact, out_dir / rel, names)
            item.animation = rel
        except (T.MissingData, KeyError, ValueError, IndexError) as exc:
            item.unavailable = Unavailable(item.id, f"cannot animate the artifact: {type(exc).__name__}: {exc}", True)
    return item


def table(table_id: str, title: str, needs: list[Outcome], build: Callable[[], T.Table | None]) -> TableItem | None:
    if any(not o.ok for o in needs):
        return TableItem(None, table_id, title, _why(needs))
    try:
        t = build()
    except T.MissingData as exc:
        return TableItem(None, table_id, title, Unavailable(table_id, str(exc), failed=True))
    except Exception as exc:  # an artifact shaped differently than documented: show it, fail the run
        return TableItem(None, table_id, title, Unavailable(
            table_id, f"cannot build the table from the artifact: {type(exc).__name__}: {exc}", True))
    if t is None:
        return None
    return TableItem(t, t.id, t.title)


EXTRA_CONTROLLERS = ("Every controller of the synthesize stage is drawn: the memo's linear, gain-scheduled and "
                     "nonlinear, and any further reading (nonlinear-listing: approximate.m as printed; see the "
                     "controllers' approximation table).")


# The parameter set each of the memo's Section 5 figures uses ("except as noted, ... the special set of
# parameters": balanced; Figs. 12-13 and 15 are for the UC Berkeley acrobot).
MEMO_FIGURE_SET = {"9": "balanced", "10": "balanced", "11": "balanced", "12": "ucb", "13": "ucb", "15": "ucb"}


def other_set_note(number: str, params: Params) -> str:
    memo_set = MEMO_FIGURE_SET.get(number)
    if memo_set is None or memo_set == params.name:
        return ""
    return f" The memo's Fig. {number} is for the {memo_set} set; this is the same computation for {params.name}."


def _diverged_note(o: Outcome) -> str:
    """' Diverged: nonlinear at t = 0.412 s.' from a simulate artifact, or ''."""
    if not o.ok or not isinstance(o.artifact.get("controllers"), dict):
        return ""
    bad = [(n, r.get("t_end")) for n, r in o.artifact["controllers"].items()
           if isinstance(r, dict) and r.get("status") == "diverged"]
    if not bad:
        return ""
    return " Diverged (left |x1|, |x2| < 3, or the integrator failed): " + ", ".join(
        f"{n} at t = {T.format_value(t)} s" for n, t in bad) + "."


def scenario_figure_id(name: str, figure_no: str) -> str:
    return f"fig{int(figure_no):02d}_{name}" if figure_no.isdigit() else f"scenario_{name}"


def plan_sections(params: Params, get: Callable[..., Outcome], get_other: Callable[[Params, str], Outcome],
                  out_dir: Path) -> list[Section]:
    """Run what each section needs and build its figures and tables (in memo order)."""
    from acrobotctl.report import figures as F

    eq = get("equilibrium")
    ctrb = get("controllability")
    exact = get("exact-check")
    output = get("output")
    synth = get("synthesize")
    sims = [(name, sc, get("simulate", simulate_options(params, name))) for name, sc in params.scenarios.items()]
    roa = get("roa")
    sets = comparison_sets(params)
    eq_sets = [(p, eq if p is params else get_other(p, "equilibrium")) for p in sets]
    ctrb_sets = [(p, ctrb if p is params else get_other(p, "controllability")) for p in sets]
    names: list[str] = []
    if synth.ok:
        names = T.controller_names(synth.artifact)
    for _, _, s in sims:
        if s.ok and isinstance(s.artifact.get("controllers"), dict):
            names += list(s.artifact["controllers"])
    names = list(dict.fromkeys(names))
    set_names = " and ".join(p.name for p in sets)

    sections: list[Section] = []

    s = Section("system", "System description", "Section 2, Table 1, Fig. 1")
    s.items.append(table("table01_parameters", "Table 1: acrobot parameters", [],
                         lambda: T.parameters_table([params] + [p for p in sets if p is not params])))
    s.items.append(figure(FigureItem(
        "fig01_acrobot", "1", "The acrobot",
        "Links, joints, point masses and the angle conventions, drawn to scale from the parameters. θ1 is the "
        "angle of link 1 from the upright vertical, θ2 the angle of link 2 relative to link 1; the hip torque τ "
        "acts between the links. Positions: p1 = l1 (sin θ1, cos θ1), p2 = p1 + l2 (sin(θ1+θ2), cos(θ1+θ2)).",
        "The memo's Fig. 1 is a sketch of a gymnast; this is a to-scale drawing of the point-mass model "
        "(masses drawn with areas proportional to m1, m2). With x to the right, as drawn, positive angles turn "
        "clockwise (the convention fixed in acrobotctl/model/acrobot.py; the dynamics are the same either way)."), [], lambda: F.fig_acrobot(params), out_dir))
    sections.append(s)

    s = Section("equilibrium", "Equilibrium set", "Section 2, Figs. 2 and 4")
    if eq.ok:
        rng = eq.artifact.get("theta1_range")
        if rng is not None:
            s.facts.append(("θ1 range over which the inverted acrobot can balance [rad]", T.format_value(rng)))
        if eq.artifact.get("theta1_gap"):
            s.facts.append(("θ1 gap (no inverted equilibrium) [rad]", T.format_value(eq.artifact["theta1_gap"])))
    s.items.append(figure(FigureItem(
        "fig02_poses", "2", "Motion along the inverted equilibrium manifold",
        "Equilibrium poses with the centre of mass (+) above the pivot, for evenly spaced θ2 of the inverted "
        "component of the equilibrium artifact.",
        "The memo draws a swing-up-like sequence by hand; here the poses are computed equilibria of this set."),
        [eq], lambda: F.fig_poses(params, eq.artifact), out_dir))
    s.items.append(figure(FigureItem(
        "fig04_equilibria", "4", "Equilibrium sets",
        f"Equilibria (θ1, θ2) with zero velocity for {set_names}: the inverted component (centre of mass above "
        "the bar) and the hanging one; the shaded band is the θ1 range of the inverted component.",
        "Same content as the memo (balanced left, ucb right); θ1 is wrapped to [-π, π]."),
        [o for _, o in eq_sets], lambda: F.fig_equilibria([(p, o.artifact) for p, o in eq_sets]), out_dir))
    sections.append(s)

    s = Section("linearization", "Linearization about the upright point", "Section 3.1, Fig. 6")
    s.items.append(table("linearization", "Linearization", [ctrb], lambda: T.linearization_table(ctrb.artifact)))
    s.items.append(table("transfer_function", "Transfer function", [ctrb],
                         lambda: T.transfer_function_table(ctrb.artifact)))
    s.items.append(figure(FigureItem(
        "fig06_ctrb_det", "6", "Determinant of the controllability matrix versus θ2",
        f"det C, C = [b, Ab, A²b, A³b] (eq. (5)), of the Jacobian linearization at each point of the inverted equilibrium manifold, "
        f"{set_names}; dashed red lines: where it vanishes.",
        "Same content as the memo (balanced left, ucb right)."),
        [o for _, o in ctrb_sets], lambda: F.fig_ctrb_det([(p, o.artifact) for p, o in ctrb_sets]), out_dir))
    sections.append(s)

    s = Section("exact", "Feedback linearization: involutivity", "Section 3.2, eq. (8), exact.m")
    s.items.append(table("involutivity", "Involutivity determinants", [exact],
                         lambda: T.involutivity_table(exact.artifact)))
    sections.append(s)

    s = Section("output", "The artificial output function", "Section 4.3, output.m")
    if output.ok and output.artifact.get("h"):
        s.facts.append(("h(x)", str(output.artifact["h"])))
    s.items.append(table("output_function", "Output function", [output],
                         lambda: T.output_function_table(output.artifact)))
    sections.append(s)

    s = Section("controllers", "Controllers", "Section 5, linear.m, schedule.m, approximate.m")
    s.items.append(table("controllers", "Controller gains and closed-loop poles", [synth],
                         lambda: T.controller_table(synth.artifact)))
    for tid, title, fn in (("closed_loop", "Closed-loop characteristic polynomial", T.closed_loop_table),
                           ("controller_approximations", "Approximations", T.controller_terms_table)):
        item = table(tid, title, [synth], lambda fn=fn: fn(synth.artifact))
        if item is not None:
            s.items.append(item)
    s.items.append(figure(FigureItem(
        "fig_linear_gain", "5.1", "The linear controller's effective gain along the equilibrium manifold",
        "c0 A0³ g(x_e(x1)) / (c0 A0³ b0): the factor by which the hip torque reaches the fourth derivative of the "
        "linear controller's output at the equilibrium x_e(x1), relative to the upright point where its gains "
        "were designed (synthesize.linear_effective_gain).",
        "Not in the memo, which states the effect in words (Section 5.1: 'the linear controller sees a reduced "
        "effective gain at system configurations away from the nominal operating point')."),
        [synth], lambda: F.fig_linear_gain([(params, synth.artifact)]), out_dir))
    sections.append(s)

    stab = [(n, sc, o) for n, sc, o in sims if sc.amplitude == 0]
    track = [(n, sc, o) for n, sc, o in sims if sc.amplitude != 0]

    s = Section("stability", "Stabilization", "Section 5.1, Figs. 9 and 10")
    for name, sc, o in stab:
        s.items.append(figure(FigureItem(
            scenario_figure_id(name, sc.figure), sc.figure, f"Stability comparison ({name})",
            f"{sc.description or name}: x1 = θ2 (left) and the centre-of-mass angle x2 = θ1 + β(θ2) (right) "
            f"under each controller; x0 = {T.format_value(list(sc.x0))}.",
            "x2 uses the exact β(θ2) of eq. (20) (θ2/2 for balanced, as the memo's caption says); a diverged run "
            "ends with ×. " + EXTRA_CONTROLLERS + other_set_note(sc.figure, params) + _diverged_note(o)),
            [o, eq], lambda o=o: F.fig_stability(o.artifact, eq.artifact, names), out_dir))
    s.items.append(figure(FigureItem(
        "fig10_roa", "10", "Region of attraction (dθ/dt = 0 slice): the 16 rays of attraction.m",
        "For each controller, the radius up to which each of 16 rays of initial states s (cos φ, sin φ, 0, 0) "
        "is stable (bisection to 0.01), joined into a polygon; the area is in the legend.",
        "The memo shows the linear and nonlinear polygons only; every controller of the synthesize stage is "
        "drawn, with the inverted equilibrium manifold for orientation." + other_set_note("10", params)),
        [roa], lambda: F.fig_roa_rays(roa.artifact, eq.artifact if eq.ok else None, names), out_dir))
    s.items.append(figure(FigureItem(
        "fig10b_roa_grid", "10b", "Region of attraction (dθ/dt = 0 slice): dense map",
        "Each point of an N × N grid of initial states (θ1, θ2, 0, 0) classified as converged, undecided or "
        "diverged (criterion in roa.json), with the controller's 16-ray polygon and the inverted manifold.",
        "Not in the memo (an extension asked for in its Section 5.4): it shows the whole slice, long and thin "
        "along the equilibrium manifold, which 16 rays sample coarsely."),
        [roa], lambda: F.fig_roa_grid(roa.artifact, eq.artifact if eq.ok else None, names), out_dir))
    s.items.append(table("roa_rays", "Region of attraction: radius per ray", [roa],
                         lambda: T.roa_rays_table(roa.artifact)))
    s.items.append(table("roa_areas", "Region of attraction: areas", [roa], lambda: T.roa_area_table(roa.artifact)))
    sections.append(s)

    s = Section("tracking", "Tracking", "Sections 5.2-5.3, Figs. 11-13")
    for name, sc, o in track:
        s.items.append(figure(FigureItem(
            scenario_figure_id(name, sc.figure), sc.figure, f"Tracking comparison ({name}, ω = {sc.omega:g} rad/s)",
            f"{sc.description or name}. Upper: the output ξ1 = h(x) of Section 4.3 and the reference "
            f"y_d = {sc.amplitude:g} sin({sc.omega:g} t){' + ' + format(sc.offset, 'g') if sc.offset else ''}; "
            "lower: the error y − y_d.",
            "Same quantities as the memo. " + EXTRA_CONTROLLERS + other_set_note(sc.figure, params)
            + _diverged_note(o)),
            [o], lambda o=o: F.fig_tracking(o.artifact, names), out_dir))
    s.items.append(table("metrics", "Stability and tracking metrics", [o for _, _, o in sims],
                         lambda: T.metrics_table([(n, dict(o.artifact, figure=sc.figure)) for n, sc, o in sims])))
    sections.append(s)

    s = Section("motion", "The acrobot moving", "Sections 5.1-5.3 (every simulation above)")
    for name, sc, o in sims:
        s.items.append(figure(FigureItem(
            f"states_{name}", f"{sc.figure}u" if sc.figure else "u", f"Joint angles and hip torque ({name})",
            f"{sc.description or name}: θ1(t), θ2(t) and the hip torque u(t) under each controller"
            + ("; lowest panel: the tracking error |y − y_d| on a log scale." if sc.amplitude else "."),
            "Not in the memo, which plots the balancing coordinates and the output only." + _diverged_note(o)),
            [o], lambda o=o: F.fig_states_and_input(o.artifact, names), out_dir))
        s.items.append(motion_figure(params, name, sc, o, names, out_dir))
    sections.append(s)

    s = Section("beta", "Balancing coordinates", "Appendix A, eq. (20), Fig. 15")
    if eq.ok:
        if eq.artifact.get("beta_slope") is not None:
            s.facts.append(("β'(0) (memo: l2 m2 / (l1 m1 + (l1 + l2) m2))", T.format_value(eq.artifact["beta_slope"])))
        fit = eq.artifact.get("beta_fit")
        if isinstance(fit, dict):
            s.facts.append(("odd quintic fit α1, α3, α5 (range)", T.format_value(
                [fit.get("alpha1"), fit.get("alpha3"), fit.get("alpha5")]) + f" ({T.format_value(fit.get('range'))})"))
    s.items.append(figure(FigureItem(
        "fig15_beta", "15", f"β versus θ2 ({params.name})",
        "The centre-of-mass offset β(θ2) of eq. (20) (σ = θ1 + β), its slope at 0, our odd quintic least-squares "
        "fit" + (" and the polynomial of the listings ({:g} θ2 + {:g} θ2³ − {:g} θ2⁵)".format(
            LISTING_BETA_FIT[0], LISTING_BETA_FIT[1], -LISTING_BETA_FIT[2])
                 if is_table1_actual(params) else "") + "; right: polynomial minus β.",
        "The memo plots β for ucb only; the fit-error panel is added." if is_table1_actual(params) else
        "The memo's Fig. 15 is for ucb; this is the same plot for this parameter set."),
        [eq], lambda: F.fig_beta(params, eq.artifact), out_dir))
    sections.append(s)

    own = [eq, ctrb, exact, output, synth] + [o for _, _, o in sims] + [roa]
    others = [o for _, o in eq_sets + ctrb_sets if o not in own]
    claim_arts = {f"{o.params_name}/{o.artifact_name}": o.artifact for o in own + others if o.ok}
    s = Section("errata", "Errata and reproduced results", "all sections")
    s.intro = ("Every memo claim recorded by the stages: a result the memo prints or states, beside what we computed. "
               "Internal checks of the computation are listed separately and not counted here. "
               "Claims of stages that are not available are missing from both tables.")
    s.items.append(table("errata", "Errata", [], lambda: T.errata_table(claim_arts)))
    s.items.append(table("reproduced", "Reproduced", [], lambda: T.reproduced_table(claim_arts)))
    sections.append(s)
    s = Section("checks", "Internal checks", "not results of the memo")
    s.intro = ("Consistency and design checks of the computation itself (two routes to the same number, a derivation "
               "re-checked numerically). A failing check points at a bug or a broken assumption here, not at the memo.")
    s.items.append(table("checks", "Internal checks", [], lambda: T.checks_table(claim_arts)))
    sections.append(s)

    # Each section lists the claims of its stages, linked to their cards (same order as the tables).
    home = {"equilibrium": "equilibrium", "controllability": "linearization", "exact-check": "exact",
            "output": "output", "synthesize": "controllers", "roa": "stability"}
    for n, sc, o in sims:
        home[o.artifact_name] = "stability" if sc.amplitude == 0 else "tracking"
    by_id = {sec.id: sec for sec in sections}
    counters = {True: 0, False: 0, "check": 0}
    for art_key, c in T.collect_claims(claim_arts):
        agrees = c.get("agrees")
        if agrees not in (True, False):
            continue
        memo = T.is_memo_claim(c)
        slot = agrees if memo else "check"
        counters[slot] += 1
        set_name, art_name = art_key.split("/", 1)
        sec = by_id.get(home.get(art_name, ""))
        if sec is None:
            continue
        anchor = (f"{'reproduced' if agrees else 'errata'}-{counters[slot]}" if memo else f"checks-{counters[slot]}")
        label = c.get("id", "") if set_name == params.name else f"{c.get('id', '')} ({set_name})"
        (sec.claims if memo else sec.checks).append((label, agrees, anchor))
    return sections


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
MARK_TEXT = (MARK_FIRST_LINE + "\n"
             "This folder was written by `acrobotctl report`. The command replaces a folder only when it holds\n"
             "this file (or is empty); anything else given as --out is refused and left untouched.\n")


def has_mark(folder: Path) -> bool:
    """Whether ``folder`` holds our mark (a regular file, not a link, whose first line is ours)."""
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
    lies inside it, and a place where no folder can be created."""
    from acrobotctl.errors import ConfigError

    shown = str(out)
    if shown in ("", "."):
        raise ConfigError(f"--out '{shown}': the current folder cannot be the report folder "
                          "(the report replaces its folder); give a folder of its own, e.g. --out report")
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
        raise ConfigError(f"--out {shown}: is the current folder or contains it; give a folder of its own "
                          "for the report")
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
            raise ConfigError(f"--out {shown}: is not empty and was not written by acrobotctl report (no {MARK_FILE} "
                              "in it); the report replaces its folder, so choose a new or empty folder")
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
        raise ConfigError(f"--out {shown}: cannot create the report folder in {parent} "
                          f"({exc.strerror or exc})") from None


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


REPORT_VERSION = 1  # bump when the report's content changes for the same artifacts (beyond code edits)


def stamp_path(results: Path, params_name: str, out: Path) -> Path:
    """Where the up-to-date stamp of the report in ``out`` lives: in the results directory, beside the artifacts
    it was built from (not in the report folder, which holds only output and is committed for the golden sets;
    the stamp has machine-specific paths and file times)."""
    import hashlib

    tag = hashlib.sha256(str(Path(out).resolve()).encode()).hexdigest()[:16]
    return Path(results) / params_name / f".report-stamp-{tag}.json"


def gather(params: Params, get: Callable[..., Outcome], get_other: Callable[[Params, str], Outcome]) -> None:
    """Run (or reuse) every stage the report reads, in pipeline order; plan_sections then hits the memo."""
    for stage in ("equilibrium", "controllability", "exact-check", "output", "synthesize"):
        get(stage)
    for name in params.scenarios:
        get("simulate", simulate_options(params, name))
    get("roa")
    for p in comparison_sets(params):
        if p is not params:
            get_other(p, "equilibrium")
            get_other(p, "controllability")


def _code_digest(template_dir: Path | None) -> str:
    """Hash of the report's own code and templates: an edit to either rebuilds the report."""
    import hashlib

    from acrobotctl.report import render

    h = hashlib.sha256()
    files = sorted(Path(__file__).parent.glob("*.py"))
    tdirs = [template_dir] if template_dir is not None else render.template_dirs()[:1]
    for d in tdirs:
        files += sorted(p for p in Path(d).iterdir() if p.suffix in (".j2", ".css", ".html"))
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def report_stamp(params: Params, outcomes: list[Outcome], formats: tuple[str, ...], template_dir: Path | None) -> str:
    """Everything the report's bytes depend on: artifacts (by key and content hash), parameters (all fields,
    also name and description), formats, the report code and the versions of the libraries that draw."""
    from dataclasses import asdict
    from importlib.metadata import PackageNotFoundError, version

    from acrobotctl import __version__
    from acrobotctl.artifacts import sha256_of

    libs = {}
    for lib in ("matplotlib", "jinja2", "weasyprint", "pydyf"):
        try:
            libs[lib] = version(lib)
        except PackageNotFoundError:
            libs[lib] = None
    p = asdict(params)
    p.pop("source", None)
    return sha256_of({
        "report_version": REPORT_VERSION,
        "package_version": __version__,
        "code": _code_digest(template_dir),
        "libraries": libs,
        "params": p,
        "formats": sorted(formats),
        "outcomes": [[o.params_name, o.artifact_name, o.ok,
                      (o.artifact or {}).get("meta", {}).get("key"),
                      (o.artifact or {}).get("meta", {}).get("content_sha256"),
                      "" if o.ok else o.state, o.reason] for o in outcomes],
    })


def _file_digests(folder: Path) -> dict[str, str]:
    import hashlib

    return {str(f.relative_to(folder)): hashlib.sha256(f.read_bytes()).hexdigest()
            for f in sorted(folder.rglob("*")) if f.is_file()}


def _up_to_date(out: Path, stamp: str, stamp_file: Path) -> dict | None:
    """The stamp file's content when ``out`` was built from exactly these inputs and is unmodified, else None."""
    import json

    try:
        saved = json.loads(stamp_file.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(saved, dict) or saved.get("stamp") != stamp:
        return None
    try:
        if _file_digests(out) != saved.get("files"):
            return None
    except OSError:
        return None
    return saved


def _write_stamp(path: Path, text: str) -> None:
    """Atomic (temporary file + rename); a stamp that cannot be written only costs a rebuild next time."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".report-stamp.{leftovers.tag()}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except OSError:
        pass


def _input_records(outcomes: list[Outcome], results: Path) -> list[dict] | None:
    """What the quick up-to-date check compares: each artifact's key, and its file's path, size and mtime.
    None (no quick check) when a stage was not available: it may have landed since."""
    from acrobotctl.pipeline import Store

    records = []
    for o in outcomes:
        if not o.ok or o.options is None:
            return None
        meta = o.artifact.get("meta", {})
        path = Store(Path(results), o.params_name).path(o.stage, meta.get("key", ""))
        try:
            st = os.stat(path)
        except OSError:
            return None
        meta = o.artifact.get("meta", {})
        records.append({"params": o.params_name, "stage": o.stage, "options": o.options, "artifact": o.artifact_name,
                        "key": meta.get("key"), "content": meta.get("content_sha256"),
                        "path": str(path.resolve()), "size": st.st_size, "mtime_ns": st.st_mtime_ns})
    return records


def _quick_up_to_date(params: Params, out: Path, results: Path, formats: tuple[str, ...],
                      template_dir: Path | None, log: Callable[[str], None]):
    """(saved stamp, outcomes) when the report in ``out`` is current, decided without reading the artifacts.

    Every artifact's expected key is recomputed from the parameters and options (stage_key), and its file
    must have the size and modification time it had when the report was built (a stat cache, as make and
    git use: the pipeline verified the content then, and a file that was not touched since is the same).
    Anything else (a key changed, a file touched, a stage that was missing) falls back to the full path,
    which reads and verifies every artifact through the Runner.
    """
    import json

    from acrobotctl.pipeline import Store, stage_key

    stamp_file = stamp_path(results, params.name, out)
    try:
        saved = json.loads(stamp_file.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    records = saved.get("inputs") if isinstance(saved, dict) else None
    if not records:
        return None
    sets = {p.name: p for p in comparison_sets(params)}
    sets[params.name] = params
    outcomes = []
    for rec in records:
        p = sets.get(rec.get("params"))
        if p is None:
            return None
        try:
            from acrobotctl.options import resolve

            cfg = resolve(p)
            if rec["stage"] == "simulate":
                cfg = cfg.with_options("simulate", scenario=rec["options"]["scenario"])
            key = stage_key(rec["stage"], cfg)
            path = Store(Path(results), p.name).path(rec["stage"], key)
            st = os.stat(path)
        except Exception:
            return None
        if (key != rec["key"] or str(path.resolve()) != rec["path"] or st.st_size != rec["size"]
                or st.st_mtime_ns != rec["mtime_ns"]):
            return None
        outcomes.append(Outcome(rec["stage"], rec["artifact"], p.name, "reused", options=rec["options"],
                                artifact={"meta": {"key": key, "content_sha256": rec["content"]}}))
    stamp = report_stamp(params, outcomes, formats, template_dir)
    if _up_to_date(out, stamp, stamp_file) is None:
        return None
    for o in outcomes:
        log(f"  {o.params_name}/{o.artifact_name}: reused (unchanged since the report was built)")
    return saved, outcomes


def build_report(params: Params | str, *, out: Path | None = None, results: Path = Path("results"),
                 formats: tuple[str, ...] = FORMATS, force: bool = False,
                 log: Callable[[str], None] = lambda m: None, template_dir: Path | None = None,
                 config=None) -> ReportResult:
    """Run the stages, write figures/, tables/, report.html and report.pdf into ``out`` atomically.

    When ``out`` already holds a report built from the same inputs (same artifact keys and contents,
    parameters, formats, report code and library versions; files unmodified) nothing is redrawn: the
    result has ``up_to_date = True``. ``force`` recomputes the stages and rebuilds.
    """
    import json

    from acrobotctl.report import render

    if isinstance(params, str):
        params = load_params(params)
    out = Path(out) if out is not None else Path("reports") / params.name
    bad = [f for f in formats if f not in FORMATS]
    if bad:
        from acrobotctl.errors import ConfigError

        raise ConfigError(f"--format: unknown format '{bad[0]}' (choose from {', '.join(FORMATS)})")
    formats = tuple(f for f in FORMATS if f in formats)
    check_out(out, results)  # before any stage runs: a refused --out leaves everything untouched
    own = Collector(params, results, force, log, config=config)
    others: dict[str, Collector] = {}

    def get_other(p: Params, stage: str) -> Outcome:
        if p.name not in others:
            others[p.name] = Collector(p, results, force, log)
        return others[p.name].get(stage)

    def all_outcomes() -> list[Outcome]:
        return list(own.outcomes.values()) + [o for c in others.values() for o in c.outcomes.values()]

    quick = None if force else _quick_up_to_date(params, out, results, formats, template_dir, log)
    if quick is not None:
        saved, outcomes = quick
        log(f"  report: up to date ({out}), nothing redrawn")
        return ReportResult(out, params, outcomes, [], formats, figures=saved.get("figures", []),
                            tables=saved.get("tables", []), up_to_date=True,
                            saved_unavailable=[(i, Unavailable(w, r, f)) for i, w, r, f in saved.get("unavailable", [])])
    gather(params, own.get, get_other)
    stamp = report_stamp(params, all_outcomes(), formats, template_dir)
    stamp_file = stamp_path(results, params.name, out)
    saved = None if force else _up_to_date(out, stamp, stamp_file)
    if saved is not None:
        log(f"  report: up to date ({out}), nothing redrawn")
        result = ReportResult(out, params, all_outcomes(), [], formats, figures=saved.get("figures", []),
                              tables=saved.get("tables", []), up_to_date=True,
                              saved_unavailable=[(i, Unavailable(w, r, f)) for i, w, r, f in saved.get("unavailable", [])])
        return result

    check_out(out, results)  # again: the folder may have changed while the stages ran
    created: list[Path] = []
    try:
        _make_parents(out.parent, created)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-{leftovers.tag()}-", dir=out.parent))
    except OSError as exc:
        _remove_created(created)
        from acrobotctl.errors import ConfigError

        raise ConfigError(f"--out {out}: cannot create the report folder ({exc.strerror or exc})") from None
    leftovers.remove_dead(out.parent, leftovers.report_tmp_pattern(out.name), dirs=True, log=log)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it 0700; the report is an ordinary folder
    try:
        (tmp / MARK_FILE).write_text(MARK_TEXT, encoding="utf-8", newline="\n")
        (tmp / "figures").mkdir()
        (tmp / "tables").mkdir()
        sections = plan_sections(params, own.get, get_other, tmp)
        tables_written = []
        for s in sections:
            for it in s.items:
                if isinstance(it, TableItem) and it.table is not None:
                    (tmp / "tables" / f"{it.id}.csv").write_text(T.to_csv(it.table), encoding="utf-8", newline="\n")
                    (tmp / "tables" / f"{it.id}.md").write_text(T.to_markdown(it.table), encoding="utf-8",
                                                                 newline="\n")
                    tables_written.append(it.id)
        result = ReportResult(out, params, all_outcomes(), sections, formats,
                              figures=[it.file for s in sections for it in s.items
                                       if isinstance(it, FigureItem) and it.file],
                              tables=tables_written)
        html = render.render_html(result, template_dir=template_dir)
        if formats:
            (tmp / "report.html").write_text(html, encoding="utf-8", newline="\n")
        if "pdf" in formats:
            log("  report: rendering PDF ...")
            render.write_pdf(tmp / "report.html", tmp / "report.pdf")
        if "html" not in formats and (tmp / "report.html").exists():
            (tmp / "report.html").unlink()
        stamp_text = json.dumps({
            "stamp": stamp, "out": str(out.resolve()), "figures": result.figures, "tables": result.tables,
            "unavailable": [[i, u.what, u.reason, u.failed] for i, u in result.unavailable_items()],
            "inputs": _input_records(result.outcomes, results),
            "files": _file_digests(tmp)}, indent=1, sort_keys=True) + "\n"
        _swap_into_place(tmp, out)
        _write_stamp(stamp_file, stamp_text)
    except BaseException as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        _remove_created(created)
        if isinstance(exc, OSError):
            from acrobotctl.errors import ConfigError

            raise ConfigError(f"--out {out}: cannot write the report ({exc.strerror or exc})") from None
        raise
    return result
