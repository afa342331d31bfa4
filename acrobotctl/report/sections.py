"""The report's contents, declared as data: every section, and in it every figure and table.

Each :class:`Item` names its file (``id``), the memo's number, its title and caption, the artifacts it
needs (``inputs``) and the function that draws it from them (``draw``). build.py renders the table with
one loop (:func:`acrobotctl.report.build.plan_sections`); nothing here runs a stage or writes a file.

Inputs are names of stages of this parameter set (``"equilibrium"``, ``"roa"``, ...) and three
patterns: ``"simulate"`` is the run of the item's own scenario (items with ``scenarios`` set are
repeated for each scenario of the parameter file that matches), ``"simulate@all"`` is every
scenario's run, and ``"<stage>@sets"`` is that stage for each parameter set drawn side by side in
Figs. 4 and 6 (the memo's two, and this one). An item whose inputs are not all available shows a
"not available" box with the reason; ``optional`` inputs are passed as ``None`` instead.

Texts (``id``, ``number``, ``title``, ``caption``, ``differs``) are strings or functions of the item's
:class:`Context`; captions are evaluated only when the inputs are available.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from acrobotctl.model.memo import is_table1_actual, table1_column
from acrobotctl.report import tables as T

EXTRA_CONTROLLERS = (
    "Every controller of the synthesize stage is drawn: the memo's linear, gain-scheduled and "
    "nonlinear, and any further reading (nonlinear-listing: approximate.m as printed; see the "
    "controllers' approximation table)."
)

# The parameter set each of the memo's Section 5 figures uses ("except as noted, ... the special set of
# parameters": balanced; Figs. 12-13 and 15 are for the UC Berkeley acrobot).
# The Table 1 column each memo figure was drawn for (and the shipped set that holds it).
MEMO_FIGURE_SET = {"9": "balanced", "10": "balanced", "11": "balanced", "12": "ucb", "13": "ucb", "15": "ucb"}
_COLUMN_OF_SET = {"balanced": "Balanced Value", "ucb": "Actual Value"}


@dataclass(frozen=True)
class Tex:
    """A formula (LaTeX, in mathtext's subset) as the value of a facts row: typeset in the document."""

    tex: str


@dataclass
class Context:
    """What an item's functions see: the parameter set, its artifacts, and the item's scenario."""

    params: Any
    sets: list  # Params drawn side by side (Figs. 4, 6)
    artifacts: dict  # (set name, input name) -> typed artifact or None; see Context.get
    scenarios: list  # (name, Scenario) of the parameter file, in its order
    names: list  # every controller drawn, in a fixed order (one colour each)
    scenario: tuple | None = None  # (name, Scenario) of a per-scenario item

    def get(self, stage: str):
        """This set's artifact of ``stage`` (``"simulate"``: of the item's scenario), or None.

        Parameters
        ----------
        stage : str
            An input name of the section table, e.g. ``"roa"`` or ``"simulate"``.

        Returns
        -------
        Artifact or None
            The typed artifact; None when it is not available.
        """
        if stage == "simulate":
            return self.artifacts.get((self.params.name, f"simulate:{self.scenario[0]}"))
        return self.artifacts.get((self.params.name, stage))

    def of_sets(self, stage: str) -> list:
        """(Params, artifact) of ``stage`` for each set drawn side by side.

        Parameters
        ----------
        stage : str
            A stage run for every set (``equilibrium`` or ``controllability``).

        Returns
        -------
        list of (Params, Artifact or None)
            In the order of ``sets``; None where the artifact is not available.
        """
        return [(p, self.artifacts.get((p.name, stage))) for p in self.sets]

    def sims(self) -> list:
        """(name, Scenario, Simulation) of every scenario."""
        return [(n, sc, self.artifacts.get((self.params.name, f"simulate:{n}"))) for n, sc in self.scenarios]

    @property
    def set_names(self) -> str:
        return " and ".join(p.name for p in self.sets)

    @property
    def name(self) -> str:
        return self.scenario[0]

    @property
    def sc(self):
        return self.scenario[1]


@dataclass(frozen=True)
class Item:
    """One figure or table of the report."""

    kind: str  # "figure" | "table"
    id: Any  # text: the file stem under figures/ or tables/
    title: Any  # text
    inputs: tuple[str, ...]
    draw: Callable[[Context], Any]  # -> matplotlib Figure (figure) | tables.Table or None (table: None = left out)
    number: Any = ""  # text: the memo's figure number ("" for a table)
    caption: Any = ""  # text
    differs: Any = ""  # text: what differs from the memo
    optional: tuple[str, ...] = ()  # inputs passed as None when they are not available
    scenarios: str = ""  # "": once; "stability" (amplitude 0), "tracking" (amplitude != 0), "all": once per scenario
    animate: Callable[..., Any] | None = None  # (Context, path) -> writes an animation beside the figure
    # (Context) -> [(label, LaTeX)]: formulas typeset above a table (the HTML and PDF; not its CSV/Markdown)
    equations: Callable[[Context], list] | None = None
    rows_in_html: bool = True  # False: the formulas say it all; the document shows them instead of the rows


@dataclass(frozen=True)
class SectionSpec:
    id: str
    title: str
    memo_ref: str
    items: tuple[Item, ...] = ()
    intro: str = ""
    facts: Callable[[Context], list] | None = None  # (label, value) rows above the items
    facts_inputs: tuple[str, ...] = ()
    claims_from: tuple[str, ...] = ()  # stages (own and other sets') whose claims are listed in this section
    by_scenario: bool = False  # per-scenario items scenario by scenario (all of one run together), not item by item


def figure(id, number, title, caption, differs, inputs, draw, **kw) -> Item:
    """A figure row of the section table.

    Parameters
    ----------
    id, number, title, caption, differs : str or callable
        Text, or ``f(Context) -> str``: the file stem, the memo's figure number, the title, the caption and
        what differs from the memo.
    inputs : iterable of str
        The input names it reads.
    draw : callable
        ``draw(Context) -> matplotlib.figure.Figure``.
    **kw
        Further fields of :class:`Item`.

    Returns
    -------
    Item
        The figure item.
    """
    return Item("figure", id, title, tuple(inputs), draw, number=number, caption=caption, differs=differs, **kw)


def table(id, title, inputs, draw, **kw) -> Item:
    """A table row of the section table.

    Parameters
    ----------
    id, title : str or callable
        Text, or ``f(Context) -> str``: the file stem and the title.
    inputs : iterable of str
        The input names it reads.
    draw : callable
        ``draw(Context) -> tables.Table or None`` (None: the table is left out).
    **kw
        Further fields of :class:`Item`.

    Returns
    -------
    Item
        The table item.
    """
    return Item("table", id, title, tuple(inputs), draw, **kw)


def text(value, ctx: Context) -> str:
    """The text of an item field.

    Parameters
    ----------
    value : str or callable
        Text, or ``f(Context) -> str``.
    ctx : Context
        The context it is drawn in.

    Returns
    -------
    str
        ``value(ctx)`` if callable, else ``value``.
    """
    return value(ctx) if callable(value) else value


# ----------------------------------------------------------------------------------- helpers


def other_set_note(number: str, params) -> str:
    """A caption note when the memo drew a figure for the other Table 1 set.

    Parameters
    ----------
    number : str
        The memo's figure number.
    params : Params
        The report's parameter set (compared by value with the Table 1 columns).

    Returns
    -------
    str
        A sentence with a leading space, or ``""`` when the memo's figure is for this set's column or is not
        tied to one set.
    """
    memo_set = MEMO_FIGURE_SET.get(number)
    if memo_set is None or _COLUMN_OF_SET[memo_set] == table1_column(params):  # decided by value, not name
        return ""
    return f" The memo's Fig. {number} is for the {memo_set} set; this is the same computation for {params.name}."


def _left_to_right(c: Context) -> str:
    """'here balanced (left) and ucb (right)': the sets drawn side by side, in their order."""
    names = [p.name for p in c.sets]
    places = ["left", "right"] if len(names) == 2 else ["left", "middle", "right"] if len(names) == 3 else []
    if len(places) != len(names):
        return "here " + ", ".join(names) + ", left to right"
    shown = [f"{n} ({where})" for n, where in zip(names, places, strict=True)]
    return "here " + ", ".join(shown[:-1]) + " and " + shown[-1]


def diverged_note(sim) -> str:
    """' Diverged: nonlinear at t = 0.412 s.' from a simulate artifact, or ''.

    Parameters
    ----------
    sim : Simulation or None
        A simulate artifact; None gives ``""``.

    Returns
    -------
    str
        A sentence with a leading space naming each diverged controller and its final time in s, or ``""``.
    """
    if sim is None or not isinstance(sim.controllers, dict):
        return ""
    bad = [
        (n, r.get("t_end")) for n, r in sim.controllers.items() if isinstance(r, dict) and r.get("status") == "diverged"
    ]
    if not bad:
        return ""
    return (
        " Diverged (left |x1|, |x2| < 3, or the integrator failed): "
        + ", ".join(f"{n} at t = {T.format_value(t)} s" for n, t in bad)
        + "."
    )


def scenario_figure_id(name: str, figure_no: str) -> str:
    """The file stem of a scenario's figure.

    Parameters
    ----------
    name : str
        The scenario's name.
    figure_no : str
        The memo's figure number of the scenario, or any non-digit text when it has none.

    Returns
    -------
    str
        ``fig<NN>_<name>`` (two-digit number) or ``scenario_<name>``.
    """
    return f"fig{int(figure_no):02d}_{name}" if figure_no.isdigit() else f"scenario_{name}"


def _poly(coefficients) -> str:
    """'0.4397 θ2 + 0.00108799 θ2³ − 0.0018839 θ2⁵' from (alpha1, alpha3, alpha5)."""
    out = ""
    for a, power in zip(coefficients, ("θ2", "θ2³", "θ2⁵"), strict=False):
        sign = "−" if a < 0 else "+"
        out += f"{'-' if a < 0 else ''}{abs(a):g} {power}" if not out else f" {sign} {abs(a):g} {power}"
    return out


def _fig(module: str):
    """The drawing module (matplotlib is imported only when a figure is drawn)."""
    import importlib

    return importlib.import_module(f"acrobotctl.report.{module}")


# ----------------------------------------------------------------------------------- facts


def _equilibrium_facts(c: Context) -> list:
    eq = c.get("equilibrium")
    out = []
    if eq.theta1_range is not None:
        out.append(("θ1 range over which the inverted acrobot can balance [rad]", T.format_value(eq.theta1_range)))
    if eq.theta1_gap:
        out.append(("θ1 gap (no inverted equilibrium) [rad]", T.format_value(eq.theta1_gap)))
    return out


def _output_facts(c: Context) -> list:
    from acrobotctl.report.errata import reader_text

    out = c.get("output")
    latex = getattr(out, "h_latex", None)
    if isinstance(latex, str) and latex:
        latex = latex.replace("\\frac", "\\dfrac")  # full-size fractions on a line of their own
        return [("the output function, in the balancing coordinates x1 = θ2, x2 = θ1 + β(θ2)", Tex(f"h(x) = {latex}"))]
    return [("h(x)", reader_text(out.h))] if out.h else []


def _model_facts(c: Context) -> list:
    """Eqs. (1)-(3) of Section 2 (the second entry of G with the sign of the errata) and the dynamics."""
    return [
        (
            "dynamics (Section 2)",
            Tex(r"M(\theta)\,\ddot{\theta} + C(\theta, \dot{\theta})\,\dot{\theta} + G(\theta) = (0,\ \tau)"),
        ),
        (
            "eq. (1): inertia",
            Tex(r"M_{11} = a + b + 2c\,\cos\theta_2,\quad M_{12} = M_{21} = b + c\,\cos\theta_2,\quad M_{22} = b"),
        ),
        (
            "eq. (2): Coriolis and centrifugal terms",
            Tex(
                r"C_{11} = -c\,\sin\theta_2\,\dot{\theta}_2,\quad C_{12} = -c\,\sin\theta_2\,(\dot{\theta}_1 + \dot{\theta}_2)"
            ),
        ),
        ("", Tex(r"C_{21} = c\,\sin\theta_2\,\dot{\theta}_1,\quad C_{22} = 0")),
        (
            "eq. (3): gravity (G2 with the sign derived from the potential; see the errata)",
            Tex(r"G_1 = -d\,\sin\theta_1 - e\,\sin(\theta_1 + \theta_2),\quad G_2 = -e\,\sin(\theta_1 + \theta_2)"),
        ),
    ]


def _roots_tex(roots) -> str:
    """'s = a, b ± c j' for the roots (sorted as in the tables), a repeated root once with its multiplicity."""
    from acrobotctl.report import math as M

    parts: list[str] = []
    counts: dict[str, int] = {}
    for re_, im in T._sorted_roots(roots):
        if re_ is None:
            text = r"\mathrm{nan}"
        elif abs(im or 0.0) < 1e-9 * max(1.0, abs(re_)):
            text = M.number(re_)
        else:
            text = f"{M.number(re_)} {'-' if im < 0 else '+'} {M.number(abs(im))}\\,j"
        if text not in counts:
            parts.append(text)
        counts[text] = counts.get(text, 0) + 1
    shown = [p + (f"\\ (\\times {counts[p]})" if counts[p] > 1 else "") for p in parts]
    return "s = " + ",\\ ".join(shown) if shown else r"\mathrm{none}"


def _transfer_function_equations(c: Context) -> list:
    from acrobotctl.report import math as M

    ctrb = c.get("controllability")
    num = T.need(ctrb, "transfer_function", "num")
    den = T.need(ctrb, "transfer_function", "den")
    return [
        ("θ1/τ", r"\dfrac{\theta_1(s)}{\tau(s)} = " + M.ratio(M.polynomial(num), M.polynomial(den))),
        ("zeros", _roots_tex(T.need(ctrb, "transfer_function", "zeros"))),
        ("poles", _roots_tex(T.need(ctrb, "transfer_function", "poles"))),
        (
            "gain",
            r"\lim_{s \to \infty}\ s^2\,\dfrac{\theta_1(s)}{\tau(s)} = "
            + M.number(T.need(ctrb, "transfer_function", "gain")),
        ),
    ]


def _linearization_equations(c: Context) -> list:
    """A and b of Section 3.1 as matrices, with the state order and det C."""
    from acrobotctl.report import math as M

    ctrb = c.get("controllability")
    A = T.need(ctrb, "A")
    b = [v[0] if isinstance(v, list) else v for v in T.need(ctrb, "b")]
    out = [
        (
            "state order",
            r"\dot{z} = A\,z + b\,v,\quad z = (\theta_1,\ \theta_2,\ \dot{\theta}_1,\ \dot{\theta}_2)",
        ),
        ("A [1/s²], b [1/(kg m²)]", M.Display(("A = ", M.Matrix.of(A), r",\qquad b = ", M.Matrix.of(b)))),
    ]
    if ctrb.ctrb_det is not None:
        out.append(("controllability", r"\det\,[b,\ Ab,\ A^2 b,\ A^3 b] = " + M.number(ctrb.ctrb_det)))
    return out


PHI_WIDTH = 330.0  # the widest line of a typeset φ_i [pt]: the equations' column of the A4 page at 10 pt
PHI_FONT = 10.0
PHI_MAX_LINES = 16  # a longer φ_i (φ4 of the truncated readings: thousands of characters) is described instead


def _phi_equations(c: Context) -> list:
    """φ1..φ4, L_f φ4 and L_g φ4 of each controller (the synthesize stage's expressions), typeset and wrapped to the
    page; a controller with the same φ as one shown before says so, an expression longer than PHI_MAX_LINES lines
    is described."""
    from acrobotctl.report import math as M

    synth = c.get("synthesize")
    ctrls = T.need(synth, "controllers")
    out = []
    seen: dict[tuple, str] = {}
    for name in T.controller_names(synth):
        ctrl = ctrls.get(name)
        if not isinstance(ctrl, dict):
            continue
        phis = tuple(ctrl.get(f"phi{i}") for i in range(1, 5))
        if not all(isinstance(p, str) and p for p in phis):
            continue
        rows: list[tuple[str, str, str]] = []  # (lhs, sympy string, what it is when too long to print)
        if phis in seen:
            out.append((name, rf"\varphi_1, \ldots, \varphi_4\ \mathrm{{as\ for\ {seen[phis]}}}"))
        else:
            seen[phis] = name
            rows += [
                (rf"\varphi_{i}", phi, "h(x)" if i == 1 else rf"L_f \varphi_{i - 1}\ \mathrm{{truncated\ as\ above}}")
                for i, phi in enumerate(phis, start=1)
            ]
        for key, lhs in (("Lf_phi4", r"L_f \varphi_4"), ("Lg_phi4", r"L_g \varphi_4")):
            if isinstance(ctrl.get(key), str) and ctrl[key]:
                rows.append((lhs, ctrl[key], ""))
        label = "" if phis in seen and seen[phis] != name else name
        for lhs, expr, what in rows:
            lines = M.wrapped(lhs, expr, PHI_WIDTH, PHI_FONT, max_lines=PHI_MAX_LINES)
            if not lines:
                lines = [
                    f"{lhs}{' = ' + what if what else ''}\\ "
                    rf"\mathrm{{(an\ expression\ of\ {len(expr)}\ characters,\ not\ printed)}}"
                ]
            for line in lines:
                indent = 2.0 if line.startswith(r"\qquad ") else 0.0  # a continuation line (\qquad = 2 em)
                body = line.removeprefix(r"\qquad ")
                out.append((label, M.Display((body,), fontsize=PHI_FONT, indent=indent)))
                label = ""
    return out


CHARPOLY_DIGITS = 7  # the closed-loop polynomials' coefficients, as typeset


def _closed_loop_equations(c: Context) -> list:
    """det(sI - J) of each controller's closed loop at each check point, and the requested polynomial."""
    from acrobotctl.report import math as M

    synth = c.get("synthesize")
    ctrls = T.need(synth, "controllers")
    checks_x1 = synth.check_x1 or []
    out = []
    want = synth.characteristic_polynomial
    if isinstance(want, list) and want:
        out.append(("requested", r"\det(sI - J) = " + M.polynomial(want)))
    for name in T.controller_names(synth):
        checks = (ctrls.get(name) or {}).get("closed_loop_checks") or []
        for i, chk in enumerate(checks):
            cp = chk.get("charpoly") if isinstance(chk, dict) else None
            if not isinstance(cp, list) or len(cp) != 5:
                continue
            x1 = chk.get("x1", checks_x1[i] if i < len(checks_x1) else None)
            where = r"x_1 = " + (M.number(x1) if isinstance(x1, (int, float)) else r"\mathrm{nan}")
            out.append((name if i == 0 else "", where + r":\quad " + M.polynomial(cp, sig=CHARPOLY_DIGITS)))
    if len(out) > 1:
        # J is by central differences (about 1e-8 relative): more digits would show its round-off as a
        # difference from the requested polynomial, fewer (6) would hide 150.0625 as 150.062
        out.insert(
            1, ("digits", rf"\mathrm{{to\ {CHARPOLY_DIGITS}\ significant\ digits\ (J\ by\ central\ differences)}}")
        )
    return out


def _controller_equations(c: Context) -> list:
    from acrobotctl.report import math as M

    synth = c.get("synthesize")
    gains = T.need(synth, "gains")
    if isinstance(gains, dict):
        gains = [gains[k] for k in sorted(gains)]
    law = r"v = y_d^{(4)} - K_1\,(\xi_1 - y_d) - K_2\,(\xi_2 - \dot{y}_d) - K_3\,(\xi_3 - \ddot{y}_d) - K_4\,(\xi_4 - y_d^{(3)})"
    out = [
        ("tracking law (Section 5)", law),
        ("gains", ",\\quad ".join(f"K_{i + 1} = {M.number(k)}" for i, k in enumerate(gains))),
    ]
    want = synth.characteristic_polynomial
    if isinstance(want, list) and want:
        out.append(("closed loop of the approximating system", r"\det(sI - A_K) = " + M.polynomial(want)))
    out.append(("requested poles", _roots_tex(T.need(synth, "poles"))))
    return out


def _beta_facts(c: Context) -> list:
    eq = c.get("equilibrium")
    from acrobotctl.report.errata import reader_value

    out = [("β'(0) (memo: l2 m2 / (l1 m1 + (l1 + l2) m2))", reader_value(eq.beta_slope))]
    fit = eq.beta_fit
    from acrobotctl.report import math as M

    a1, a3, a5 = (fit.get("alpha1"), fit.get("alpha3"), fit.get("alpha5"))
    if all(isinstance(a, (int, float)) for a in (a1, a3, a5)):
        poly = M.polynomial([a5, 0.0, a3, 0.0, a1, 0.0], var=r"\theta_2")
        lo_hi = fit.get("range")
        where = ""
        if isinstance(lo_hi, (list, tuple)) and len(lo_hi) == 2:
            where = f",\\quad {M.number(lo_hi[0])} \\leq \\theta_2 \\leq {M.number(lo_hi[1])}"
        out.append(("odd quintic least-squares fit", Tex(r"\beta(\theta_2) \approx " + poly + where)))
    return out


def _beta_caption(c: Context) -> str:
    params = c.params
    target = c.get("equilibrium").beta_fit["search"]["target"]  # the listings' alpha1, alpha3, alpha5
    return (
        "The centre-of-mass offset β(θ2) of eq. (20) (σ = θ1 + β), its slope at 0, our odd quintic least-squares "
        "fit"
        + (f" and the polynomial of the listings ({_poly(target)})" if is_table1_actual(params) else "")
        + "; right: polynomial minus β."
    )


def _beta_differs(c: Context) -> str:
    params = c.params
    return (
        "The memo plots β for ucb only; the fit-error panel is added."
        if is_table1_actual(params)
        else "The memo's Fig. 15 is for ucb; this is the same plot for this parameter set."
    )


def _table1(c: Context):
    own = [(c.params, c.get("equilibrium"))]
    return T.parameters_table(own + [(p, eq) for p, eq in c.of_sets("equilibrium") if p.name != c.params.name])


def _sine(sc) -> str:
    """'0.5 sin(0.25 t) + 0.1' as one writes it: no factor 1, no '+ 0'."""
    amplitude = "" if sc.amplitude == 1 else ("-" if sc.amplitude == -1 else f"{sc.amplitude:g} ")
    omega = "" if sc.omega == 1 else f"{sc.omega:g} "
    offset = f" + {sc.offset:g}" if sc.offset > 0 else (f" - {-sc.offset:g}" if sc.offset < 0 else "")
    return f"{amplitude}sin({omega}t){offset}"


def _tracking_caption(c: Context) -> str:
    sc = c.sc
    return (
        f"{sc.description or c.name}. Upper: the output ξ1 = h(x) of Section 4.3 and the reference "
        f"y_d = {_sine(sc)}; "
        "lower: the error y − y_d."
    )


def _motion_caption(c: Context) -> str:
    from acrobotctl.report.motion import FILMSTRIP_POSES

    return (
        f"{c.sc.description or c.name}: the acrobot at the same {FILMSTRIP_POSES} instants under each "
        "controller, chosen at equal fractions of the motion (so the fast swing gets most of them); links and "
        "point masses to scale, the bar's pivot as a dot. The HTML version also plays the runs side by side."
    )


# ----------------------------------------------------------------------------------- the report

SECTIONS: tuple[SectionSpec, ...] = (
    SectionSpec(
        "system",
        "System description",
        "Section 2, Table 1, Fig. 1",
        facts=_model_facts,
        items=(
            table("table01_parameters", "Table 1: acrobot parameters", ["equilibrium@sets"], _table1),
            figure(
                "fig01_acrobot",
                "1",
                "The acrobot",
                "Links, joints, point masses and the angle conventions, drawn to scale from the parameters. θ1 is the "
                "angle of link 1 from the upright vertical, θ2 the angle of link 2 relative to link 1; the hip torque "
                "τ acts between the links. Positions: p1 = l1 (sin θ1, cos θ1), p2 = p1 + l2 (sin(θ1+θ2), "
                "cos(θ1+θ2)).",
                "The memo's Fig. 1 is a sketch of a gymnast; this is a to-scale drawing of the point-mass model "
                "(masses drawn with areas proportional to m1, m2). With x to the right, as drawn, positive angles "
                "turn clockwise (the convention fixed in acrobotctl/model/acrobot.py; the dynamics are the same "
                "either way).",
                [],
                lambda c: _fig("figures").fig_acrobot(c.params),
            ),
        ),
    ),
    SectionSpec(
        "equilibrium",
        "Equilibrium set",
        "Section 2, Figs. 2 and 4",
        facts=_equilibrium_facts,
        facts_inputs=("equilibrium",),
        claims_from=("equilibrium",),
        items=(
            figure(
                "fig02_poses",
                "2",
                "Motion along the inverted equilibrium manifold",
                "Equilibrium poses with the centre of mass (+) above the pivot, for evenly spaced θ2 of the inverted "
                "component of the equilibrium artifact.",
                "The memo draws a swing-up-like sequence by hand; here the poses are computed equilibria of this set.",
                ["equilibrium"],
                lambda c: _fig("figures").fig_poses(c.params, c.get("equilibrium")),
            ),
            figure(
                "fig04_equilibria",
                "4",
                "Equilibrium sets",
                lambda c: f"Equilibria (θ1, θ2) with zero velocity for {c.set_names}: the inverted component (centre "
                "of mass above the bar) and the hanging one; the shaded band is the θ1 range of the inverted "
                "component.",
                lambda c: f"Same content as the memo, which shows the balanced and ucb sets; {_left_to_right(c)}. "
                "θ1 is wrapped to [-π, π].",
                ["equilibrium@sets"],
                lambda c: _fig("figures").fig_equilibria(c.of_sets("equilibrium")),
            ),
        ),
    ),
    SectionSpec(
        "linearization",
        "Linearization about the upright point",
        "Section 3.1, Fig. 6",
        claims_from=("controllability",),
        items=(
            table(
                "linearization",
                "Linearization",
                ["controllability"],
                lambda c: T.linearization_table(c.get("controllability")),
                equations=_linearization_equations,
                rows_in_html=False,
            ),
            table(
                "transfer_function",
                "Transfer function",
                ["controllability"],
                lambda c: T.transfer_function_table(c.get("controllability")),
                equations=_transfer_function_equations,
                rows_in_html=False,
            ),
            figure(
                "fig06_ctrb_det",
                "6",
                "Determinant of the controllability matrix versus θ2",
                lambda c: "det C, C = [b, Ab, A²b, A³b] (eq. (5)), of the Jacobian linearization at each point of the "
                f"inverted equilibrium manifold, {c.set_names}; dashed red lines: where it vanishes.",
                lambda c: f"Same content as the memo, which shows the balanced and ucb sets; {_left_to_right(c)}.",
                ["controllability@sets"],
                lambda c: _fig("figures").fig_ctrb_det(c.of_sets("controllability")),
            ),
        ),
    ),
    SectionSpec(
        "exact",
        "Feedback linearization: involutivity",
        "Section 3.2, eq. (8), exact.m",
        claims_from=("exact-check",),
        items=(
            table(
                "involutivity",
                "Involutivity determinants",
                ["exact-check"],
                lambda c: T.involutivity_table(c.get("exact-check")),
            ),
        ),
    ),
    SectionSpec(
        "output",
        "The artificial output function",
        "Section 4.3, output.m",
        facts=_output_facts,
        facts_inputs=("output",),
        claims_from=("output",),
        items=(
            table("output_function", "Output function", ["output"], lambda c: T.output_function_table(c.get("output"))),
        ),
    ),
    SectionSpec(
        "controllers",
        "Controllers",
        "Section 5, linear.m, schedule.m, approximate.m",
        claims_from=("synthesize",),
        items=(
            table(
                "controllers",
                "Controller gains and closed-loop poles",
                ["synthesize"],
                lambda c: T.controller_table(c.get("synthesize")),
                equations=_controller_equations,
                rows_in_html=False,
            ),
            table(
                "closed_loop",
                "Closed-loop characteristic polynomial",
                ["synthesize"],
                lambda c: T.closed_loop_table(c.get("synthesize")),
                equations=_closed_loop_equations,
                rows_in_html=False,
            ),
            table(
                "controller_approximations",
                "Approximations",
                ["synthesize"],
                lambda c: T.controller_terms_table(c.get("synthesize")),
                equations=_phi_equations,
            ),
            figure(
                "fig_linear_gain",
                "5.1",
                "The linear controller's effective gain along the equilibrium manifold",
                "c0 A0³ g(x_e(x1)) / (c0 A0³ b0): the factor by which the hip torque reaches the fourth derivative of "
                "the linear controller's output at the equilibrium x_e(x1), relative to the upright point where its "
                "gains were designed (computed by the synthesize stage).",
                "Not in the memo, which states the effect in words (Section 5.1: 'the linear controller sees a "
                "reduced effective gain at system configurations away from the nominal operating point').",
                ["synthesize"],
                lambda c: _fig("figures").fig_linear_gain([(c.params, c.get("synthesize"))]),
            ),
        ),
    ),
    SectionSpec(
        "stability",
        "Stabilization",
        "Section 5.1, Figs. 9 and 10",
        claims_from=("roa", "simulate@stability"),
        items=(
            figure(
                lambda c: scenario_figure_id(c.name, c.sc.figure),
                lambda c: c.sc.figure,
                lambda c: f"Stability comparison ({c.name})",
                lambda c: f"{c.sc.description or c.name}: x1 = θ2 (left) and the centre-of-mass angle x2 = θ1 + β(θ2) "
                f"(right) under each controller; x0 = {T.format_value(list(c.sc.x0))}.",
                lambda c: "x2 uses the exact β(θ2) of eq. (20) (θ2/2 for balanced, as the memo's caption says); a "
                "diverged run ends with ×. "
                + EXTRA_CONTROLLERS
                + other_set_note(c.sc.figure, c.params)
                + diverged_note(c.get("simulate")),
                ["simulate"],
                lambda c: _fig("figures").fig_stability(c.get("simulate"), c.names),
                scenarios="stability",
            ),
            figure(
                "fig10_roa",
                "10",
                "Region of attraction (dθ/dt = 0 slice): the 16 rays of attraction.m",
                "For each controller, the radius up to which each of 16 rays of initial states s (cos φ, sin φ, 0, 0) "
                "is stable (bisection to 0.01), joined into a polygon (one panel per controller, the linear "
                "controller's polygon shaded behind the others; the area above each panel); below, each ray's radius "
                "relative to the linear controller's. Circles mark capped rays: stable up to s = 1, where "
                "attraction.m stops searching.",
                lambda c: "The memo shows the linear and nonlinear polygons only; every controller of the synthesize "
                "stage is drawn, with the inverted equilibrium manifold for orientation."
                + other_set_note("10", c.params),
                ["roa"],
                lambda c: _fig("figures").fig_roa_rays(c.get("roa"), c.get("equilibrium"), c.names),
                optional=("equilibrium",),
            ),
            figure(
                "fig10b_roa_grid",
                "10b",
                "Region of attraction (dθ/dt = 0 slice): dense map",
                "Each point of an N × N grid of initial states (θ1, θ2, 0, 0) classified as converged, undecided or "
                "diverged (the criterion is recorded in the roa artifact), with the controller's 16-ray polygon and the inverted manifold.",
                "Not in the memo (an extension asked for in its Section 5.4): it shows the whole slice, long and thin "
                "along the equilibrium manifold, which 16 rays sample coarsely.",
                ["roa"],
                lambda c: _fig("figures").fig_roa_grid(c.get("roa"), c.get("equilibrium"), c.names),
                optional=("equilibrium",),
            ),
            table(
                "roa_rays", "Region of attraction: radius per ray", ["roa"], lambda c: T.roa_rays_table(c.get("roa"))
            ),
            table("roa_areas", "Region of attraction: areas", ["roa"], lambda c: T.roa_area_table(c.get("roa"))),
            # The shipped pole study's table for this set (left out for a set it was not run for).
            table(
                "pole_study",
                "The choice of poles",
                [],
                lambda c: _fig("study").pole_study_table(_fig("study").study_set_name(c.params)),
            ),
        ),
    ),
    SectionSpec(
        "tracking",
        "Tracking",
        "Sections 5.2-5.3, Figs. 11-13",
        claims_from=("simulate@tracking",),
        items=(
            figure(
                lambda c: scenario_figure_id(c.name, c.sc.figure),
                lambda c: c.sc.figure,
                lambda c: f"Tracking comparison ({c.name}, ω = {c.sc.omega:g} rad/s)",
                _tracking_caption,
                lambda c: "Same quantities as the memo. "
                + EXTRA_CONTROLLERS
                + other_set_note(c.sc.figure, c.params)
                + diverged_note(c.get("simulate")),
                ["simulate"],
                lambda c: _fig("figures").fig_tracking(c.get("simulate"), c.names),
                scenarios="tracking",
            ),
            table(
                "metrics",
                "Stability and tracking metrics",
                ["simulate@all"],
                lambda c: T.metrics_table([(n, sc.figure, sim) for n, sc, sim in c.sims()]),
            ),
        ),
    ),
    SectionSpec(
        "motion",
        "The acrobot moving",
        "Sections 5.1-5.3 (every simulation above)",
        by_scenario=True,
        items=(
            figure(
                lambda c: f"states_{c.name}",
                lambda c: f"{c.sc.figure}u" if c.sc.figure else "u",
                lambda c: f"Joint angles and hip torque ({c.name})",
                lambda c: f"{c.sc.description or c.name}: θ1(t), θ2(t) and the hip torque u(t) under each controller"
                + ("; lowest panel: the tracking error |y − y_d| on a log scale." if c.sc.amplitude else "."),
                lambda c: "Not in the memo, which plots the balancing coordinates and the output only."
                + diverged_note(c.get("simulate")),
                ["simulate"],
                lambda c: _fig("figures").fig_states_and_input(c.get("simulate"), c.names),
                scenarios="all",
            ),
            figure(
                lambda c: f"motion_{c.name}",
                lambda c: f"{c.sc.figure}m" if c.sc.figure else "m",
                lambda c: f"The acrobot moving ({c.name})",
                _motion_caption,
                "Not in the memo (its Fig. 2 shows poses along the equilibrium manifold, not a run). A run that "
                "diverged is drawn up to where it stopped.",
                ["simulate"],
                lambda c: _fig("motion").fig_filmstrip(c.params, c.get("simulate"), c.names),
                scenarios="all",
                animate=lambda c, path: _fig("motion").write_gif(c.params, c.get("simulate"), path, c.names),
            ),
        ),
    ),
    SectionSpec(
        "beta",
        "Balancing coordinates",
        "Appendix A, eq. (20), Fig. 15",
        facts=_beta_facts,
        facts_inputs=("equilibrium",),
        items=(
            figure(
                "fig15_beta",
                "15",
                lambda c: f"β versus θ2 ({c.params.name})",
                _beta_caption,
                _beta_differs,
                ["equilibrium"],
                lambda c: _fig("figures").fig_beta(c.params, c.get("equilibrium")),
            ),
        ),
    ),
    SectionSpec(
        "errata",
        "Errata and reproduced results",
        "all sections",
        intro="Every memo claim recorded by the stages: a result the memo prints or states, beside what we "
        "computed. Internal checks of the computation are listed separately and not counted here. "
        "Claims of stages that are not available are missing from both tables.",
        items=(
            table("errata", "Errata", [], lambda c: T.errata_table(claim_artifacts(c))),
            table("reproduced", "Reproduced", [], lambda c: T.reproduced_table(claim_artifacts(c))),
        ),
    ),
    SectionSpec(
        "checks",
        "Internal checks",
        "not results of the memo",
        intro="Consistency and design checks of the computation itself (two routes to the same number, a "
        "derivation re-checked numerically). A failing check points at a bug or a broken assumption "
        "here, not at the memo.",
        items=(table("checks", "Internal checks", [], lambda c: T.checks_table(claim_artifacts(c))),),
    ),
)

# Stages whose artifacts carry the claims of the errata, reproduced and checks tables, in their order: this
# set's stages (simulate once per scenario), then the other sets' equilibrium and controllability.
CLAIM_STAGES = ("equilibrium", "controllability", "exact-check", "output", "synthesize", "simulate@all", "roa")
OTHER_SET_CLAIM_STAGES = ("equilibrium", "controllability")


def claim_artifacts(c: Context) -> dict:
    """'<set>/<artifact name>' -> artifact, for every available artifact whose claims the report lists.

    Parameters
    ----------
    c : Context
        The report's context.

    Returns
    -------
    dict
        In the order of ``CLAIM_STAGES`` (every scenario's simulation), then the other sets' equilibrium and
        controllability.
    """
    out = {}
    for stage in CLAIM_STAGES:
        if stage == "simulate@all":
            for _, _, sim in c.sims():
                if sim is not None:
                    out[f"{c.params.name}/{sim.meta.get('artifact')}"] = sim
        elif c.get(stage) is not None:
            art = c.get(stage)
            out[f"{c.params.name}/{art.meta.get('artifact')}"] = art
    for stage in OTHER_SET_CLAIM_STAGES:
        for p, art in c.of_sets(stage):
            if p.name != c.params.name and art is not None:
                out[f"{p.name}/{art.meta.get('artifact')}"] = art
    return out


def stage_inputs() -> set[str]:
    """Every stage some item of the report reads (the report row's inputs in the stage registry)."""
    names = set()
    for s in SECTIONS:
        for name in (*s.facts_inputs, *s.claims_from, *(i for it in s.items for i in (*it.inputs, *it.optional))):
            names.add(name.split("@")[0])
    return names | {s.split("@")[0] for s in CLAIM_STAGES}
