"""The report of a Lagrangian system file (acrobotctl.report.system_report and ``report --params SYSTEM``).

Expected findings come from derivations, not from the report's output:

* reaction wheel: M is constant and V depends on the pendulum angle only, so y = d11 q1 + I2 q2 has relative
  degree 4 (tests/unit/test_system_findings.py): exactly linearizable, and since the manifold is q1 = 0 for every
  wheel angle q2 the linearization (and det C != 0 at upright) is the same at every point of it;
* pendubot: not exactly linearizable (a bracket determinant is nonzero near upright, test_system_findings); at
  q1 = +-pi/2 on the manifold (q2 = -q1) cos q2 = 0 removes the coupling from the passive equation, so the
  absolute angle of link 2 obeys an input-free linear equation there: det C = 0 and eq. (14) has no solution at
  exactly those two points;
* two decoupled bodies (a'' = u, b'' = sin b): the b-subsystem never sees u, so det C = 0 at upright, the rank
  condition fails, and eq. (14) has no solution anywhere (the output summary raises).
"""

from __future__ import annotations

import math
import re
import shutil
import sys
import types
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from acrobotctl.errors import ConfigError
from acrobotctl.model.lagrangian import controllability_summary, derive, load_system, validate_system
from acrobotctl.report import system_report as SR

SYSTEMS = Path(__file__).resolve().parents[2] / "systems"
REPORTS = Path(__file__).resolve().parents[2] / "reports"
QUESTIONS = ("controllable", "linearizable", "output", "degree")  # the findings box's order

from test_system_findings import DECOUPLED  # noqa: E402  (the same uncontrollable test system)


@pytest.fixture
def no_controllers(monkeypatch):
    """The controllers module absent, whether or not it is installed (None in sys.modules halts its import)."""
    monkeypatch.setitem(sys.modules, SR.CONTROL_MODULE, None)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """built(name) -> (result, html text): one html-only report per system, without the controllers."""
    cache = {}

    def get(name):
        if name not in cache:
            with pytest.MonkeyPatch.context() as mp:
                mp.setitem(sys.modules, SR.CONTROL_MODULE, None)
                out = tmp_path_factory.mktemp("reports") / name
                result = SR.build_system_report(load_system(name), out=out, formats=("html",))
            cache[name] = (result, (out / "report.html").read_text(encoding="utf-8"))
        return cache[name]

    return get


def _answers(result) -> dict:
    return dict(zip(QUESTIONS, result.findings, strict=True))


class _Text(HTMLParser):
    """The document's visible text: everything outside <style> and the typeset formulas' <svg>."""

    def __init__(self):
        super().__init__()
        self.skip = 0
        self.parts: list[str] = []

    def handle_starttag(self, tag, attrs):
        self.skip += tag in ("style", "svg")

    def handle_endtag(self, tag):
        self.skip -= tag in ("style", "svg")

    def handle_data(self, data):
        if not self.skip:
            self.parts.append(data)


def visible_text(html: str) -> str:
    parser = _Text()
    parser.feed(html)
    return " ".join(parser.parts)


# ---------------------------------------------------------------- the document


def test_the_report_is_written_for_a_shipped_system(built):
    result, html = built("reaction-wheel")
    out = result.out
    assert (out / ".acrobotctl-report").is_file() and (out / "report.html").is_file()
    assert not (out / "report.pdf").exists()  # html only
    assert result.documents == [out / "report.html"]
    assert sorted(result.figures) == ["figures/det.svg", "figures/manifold.svg", "figures/output.svg"]
    for rel in result.figures:
        assert (out / rel).stat().st_size > 0 and f'src="{rel}"' in html
    text = visible_text(html)
    for title in (
        "Findings",
        "Equilibrium manifold",
        "Controllability along the manifold",
        "Exact linearization",
        "Artificial output",
        "Controllers, stabilization runs and region of attraction",
    ):
        assert title in text, title
    assert "Spong, P. Corke and R. Lozano" in text  # the file's source citation
    assert "apply to those sets only" in text  # the memo's own claims are not judged
    assert html.count('<svg class="math"') >= 2 + 2  # T, V and the two transfer functions typeset
    assert not list(out.parent.glob(".reaction-wheel.tmp-*"))  # the temporary folder was renamed into place


def test_the_same_system_gives_the_same_bytes(built, tmp_path, no_controllers):
    result, html = built("reaction-wheel")
    again = SR.build_system_report(load_system("reaction-wheel"), out=tmp_path / "again", formats=("html",))
    assert (again.out / "report.html").read_text(encoding="utf-8") == html
    for rel in result.figures:
        assert (again.out / rel).read_bytes() == (result.out / rel).read_bytes(), rel


@pytest.mark.parametrize("name", ["reaction-wheel", "pendubot"])
def test_no_python_or_sympy_syntax_in_the_text(built, name):
    _, html = built(name)
    for bad in ("**", "Derivative(", "sqrt("):
        assert bad not in html, bad
    text = visible_text(html)
    assert not re.search(r"[\w)]\*[\w(]", text), re.search(r".{30}[\w)]\*[\w(].{30}", text)


# ---------------------------------------------------------------- the findings


def test_reaction_wheel_findings(built):
    answers = _answers(built("reaction-wheel")[0])
    assert answers["controllable"].yes is True  # the same linearization along the whole manifold
    assert answers["linearizable"].yes is True and answers["linearizable"].answer.startswith("Yes")
    assert answers["output"].yes is True and "all 241 samples" in answers["output"].answer
    assert answers["degree"].yes is True and answers["degree"].answer.startswith("4")


def test_pendubot_findings(built):
    answers = _answers(built("pendubot")[0])
    assert answers["linearizable"].yes is False and answers["linearizable"].answer.startswith("No")
    assert answers["controllable"].yes is False and "-1.571, 1.571" in answers["controllable"].answer
    assert answers["output"].yes is False and "239 of 241" in answers["output"].answer
    assert "-1.571, 1.571" in answers["output"].answer
    assert answers["degree"].yes is True


def test_det_c_vanishes_where_link_two_decouples():
    """On the 241-sample grid of [-pi, pi] the points q1 = +-pi/2 are samples; det C touches 0 there without
    changing sign (float64 gives ~1e-31 against ~4e3 at upright), and nowhere else."""
    data = controllability_summary(load_system("pendubot"), SR.SAMPLES)
    zeros = SR.vanishing(data["det_along_manifold"], data["uncontrollable_near"])
    np.testing.assert_allclose(zeros, [-math.pi / 2, math.pi / 2], atol=1e-12)


def _dets(pairs):
    return [{"parameter": p, "det": d} for p, d in pairs]


def test_vanishing_counts_sign_changes_and_touching_zeros():
    points = _dets([(0, 4.0), (1, 1e-12), (2, 3.0), (3, -1.0), (4, None), (5, 2.0)])
    assert SR.vanishing(points, crossings=[2.75]) == [1, 2.75]
    # exact zeros: the summary reports each as a crossing; one run of them is one place
    points = _dets([(0, 4.0), (1, 0.0), (2, 0.0), (3, 3.0)])
    assert SR.vanishing(points, crossings=[1.0, 2.0]) == [1]
    assert not SR.identically_zero(points)


def test_det_c_zero_everywhere_is_said_once():
    points = _dets([(0, 0.0), (1, 0.0), (2, None), (3, 0.0)])
    assert SR.vanishing(points, crossings=[0.0, 1.0]) == [] and SR.identically_zero(points)


def test_a_summary_that_fails_is_a_section_not_a_crash(tmp_path, no_controllers):
    system = derive(validate_system(dict(DECOUPLED)))
    result = SR.build_system_report(system, out=tmp_path / "decoupled", formats=("html",))
    assert set(result.failed) == {"output"} and "no solution anywhere" in result.failed["output"]
    answers = _answers(result)
    assert answers["controllable"].yes is False and "not controllable" in answers["controllable"].answer
    assert "det C = 0 along the whole sampled manifold" in visible_text(
        (result.out / "report.html").read_text(encoding="utf-8")
    )
    assert answers["linearizable"].yes is False and "rank condition fails" in answers["linearizable"].answer
    assert answers["output"].yes is None and answers["degree"].yes is None
    text = visible_text((result.out / "report.html").read_text(encoding="utf-8"))
    assert "Not everything could be computed" in text and "no solution anywhere" in text
    assert "figures/output.svg" not in result.figures and "figures/manifold.svg" in result.figures


# ---------------------------------------------------------------- the controllers section


def test_without_the_controllers_module_the_section_says_why(built):
    result, html = built("reaction-wheel")
    assert result.controllers.startswith("The controllers of Section 5 are not available for this system")
    assert "is not installed" in result.controllers
    assert result.controllers in visible_text(html).replace("\n", " ")


def _fake_module(monkeypatch, design=None, simulate=None):
    module = types.ModuleType(SR.CONTROL_MODULE)
    module.design = design
    module.simulate = simulate
    monkeypatch.setitem(sys.modules, SR.CONTROL_MODULE, module)


def test_a_design_that_raises_is_one_sentence(monkeypatch, tmp_path):
    def design(system, poles):
        raise RuntimeError("no interval where eq. (14) is solvable\nsecond line")

    _fake_module(monkeypatch, design=design)
    result = SR.build_system_report(load_system("reaction-wheel"), out=tmp_path / "r", formats=("html",))
    assert result.controllers == (
        "The controllers of Section 5 are not available for this system: the design failed "
        "(RuntimeError: no interval where eq. (14) is solvable)."
    )
    assert len(result.figures) == 3 and not result.failed  # the rest is written


def test_a_design_that_does_not_apply_says_so_in_its_own_words(monkeypatch, tmp_path):
    from acrobotctl.errors import StageError

    def design(system, poles):
        raise StageError("synthesize: eq. (14) has no solution at upright")

    _fake_module(monkeypatch, design=design)
    result = SR.build_system_report(load_system("reaction-wheel"), out=tmp_path / "r", formats=("html",))
    assert result.controllers.endswith("the design failed (synthesize: eq. (14) has no solution at upright).")


def test_the_controllers_section_follows_the_planned_interface(monkeypatch, tmp_path):
    """A stand-in with the planned interface: x(t) = x0 e^{-t} for 'linear', a run that stops for 'nonlinear',
    and a simulate that raises for 'schedule'."""
    calls = []

    def design(system, poles):
        calls.append(tuple(poles))
        return types.SimpleNamespace(
            controllers={"linear": object(), "schedule": object(), "nonlinear": object()},
            domain=(-1.25, 1.5),
            checks=[{"id": "synthesize.linear.poles_at_upright", "ok": True, "text": "poles as asked"}],
        )

    def simulate(system, d, name, x0=None, t_final=10.0, dt=0.02):
        if name == "schedule":
            raise ValueError("law undefined")
        t = np.arange(0.0, t_final + dt / 2, dt)
        x = np.outer([0.0, 0.2, 0.0, 0.0], np.exp(-t))
        if name == "nonlinear":
            t, x = t[:50], x[:, :50]
        return {
            "t": t,
            "x": x,
            "u": -x[1],
            "status": "ok" if name == "linear" else "left the domain",
            "t_end": float(t[-1]),
        }

    _fake_module(monkeypatch, design=design, simulate=simulate)
    result = SR.build_system_report(load_system("reaction-wheel"), out=tmp_path / "r", formats=("html",))
    assert calls == [SR.POLES] and result.controllers == ""
    assert "figures/runs.svg" in result.figures and (result.out / "figures/runs.svg").is_file()
    text = visible_text((result.out / "report.html").read_text(encoding="utf-8"))
    assert "q2 in [-1.25, 1.5]" in text  # the design interval of the manifold parameter (the wheel angle)
    assert "left the domain (to t = 0.98 s)" in text and "ok (to t = 10 s)" in text
    assert "failed (ValueError: law undefined)" in text
    assert "synthesize.linear.poles_at_upright" in text and "pass" in text


def result_roa(result):
    return [r for r in result.roa.values() if "error" not in r]


def test_the_real_controllers_module(tmp_path):
    """The controllers section drawn with acrobotctl.model.generic_control itself (about 10 s: three runs)."""
    pytest.importorskip(SR.CONTROL_MODULE)
    result = SR.build_system_report(load_system("reaction-wheel"), out=tmp_path / "r", formats=("html",))
    assert result.controllers == "" and not result.failed
    assert "figures/runs.svg" in result.figures and (result.out / "figures/runs.svg").is_file()
    text = visible_text((result.out / "report.html").read_text(encoding="utf-8"))
    for name in ("linear", "schedule", "nonlinear"):
        assert f"run: {name}" in text, name
        assert f"region of attraction: {name}" in text, name
    assert "figures/roa.svg" in result.figures and (result.out / "figures/roa.svg").is_file()
    assert "design interval" in text and "not available for this system" not in text
    # upright itself is in every region of attraction: the centre of the odd-sized grid converged
    assert all(r["status"][SR.ROA_POINTS // 2][SR.ROA_POINTS // 2] == 1 for r in result_roa(result))


# ---------------------------------------------------------------- the output folder and the command line


def test_a_users_file_in_the_out_folder_is_never_deleted(cli, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me", encoding="utf-8")
    res = cli("report", "--params", "reaction-wheel", "--format", "html", "--out", str(out))
    assert res.exit_code == 2
    assert "not empty and was not written by acrobotctl report" in res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]
    assert (out / "notes.txt").read_text(encoding="utf-8") == "keep me"
    with pytest.raises(ConfigError, match="not empty"):
        SR.build_system_report(load_system("reaction-wheel"), out=out, formats=("html",))
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_the_command_writes_and_replaces_its_own_report(cli, tmp_path, no_controllers):
    out = tmp_path / "wheel"
    for _ in range(2):  # the second run replaces the first report (it holds the mark)
        res = cli("report", "--params", "reaction-wheel", "--format", "html", "--out", str(out), "--quiet")
        assert res.exit_code == 0, res.stderr
        assert res.stdout.splitlines() == [str(out / "report.html")]
        assert res.stderr == ""


def test_a_user_system_file_and_the_default_folder(cli, tmp_path, monkeypatch, no_controllers):
    monkeypatch.chdir(tmp_path)
    shutil.copy(SYSTEMS / "reaction-wheel.yaml", tmp_path / "wheel.yaml")
    res = cli("report", "--params", "wheel.yaml", "--format", "html")
    assert res.exit_code == 0, res.stderr
    assert res.stdout.strip() == str(Path("reports") / "reaction-wheel" / "report.html")  # the file's name: key
    assert (tmp_path / "reports" / "reaction-wheel" / ".acrobotctl-report").is_file()


def test_a_system_named_like_a_parameter_set_gets_its_own_folder():
    from acrobotctl.cli.systems import report_folder_name

    assert report_folder_name("ucb") == "ucb-system" and report_folder_name("balanced") == "balanced-system"
    assert report_folder_name("pendubot") == "pendubot"


def test_a_system_file_with_a_problem_is_exit_2_and_one_line(cli, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text((SYSTEMS / "reaction-wheel.yaml").read_text().replace("* g * cos(q1)", "* gg * cos(q1)"))
    out = tmp_path / "out"
    res = cli("report", "--params", str(path), "--format", "html", "--out", str(out))
    assert res.exit_code == 2
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "unknown symbol 'gg'" in lines[0], lines
    assert "Traceback" not in res.stderr and not out.exists()


@pytest.mark.parametrize(
    "args, word",
    [(["--set", "roa.grid=41"], "--set"), (["--format", "html,docx"], "unknown format 'docx'")],
)
def test_options_that_do_not_apply_are_refused(cli, tmp_path, args, word):
    out = tmp_path / "out"
    res = cli("report", "--params", "reaction-wheel", "--out", str(out), *args)
    assert res.exit_code == 2 and word in res.stderr
    assert len([line for line in res.stderr.splitlines() if line.strip()]) == 1 and not out.exists()


def test_force_is_noted_not_refused(cli, tmp_path, no_controllers):
    res = cli("report", "--params", "reaction-wheel", "--format", "html", "--out", str(tmp_path / "o"), "--force")
    assert res.exit_code == 0 and "--force has no effect" in res.stderr


def test_a_failed_summary_exits_3_with_the_report_written(cli, tmp_path, no_controllers):
    import yaml

    path = tmp_path / "decoupled.yaml"
    path.write_text(yaml.safe_dump(DECOUPLED))
    out = tmp_path / "out"
    res = cli("report", "--params", str(path), "--format", "html", "--out", str(out), "--quiet")
    assert res.exit_code == 3 and (out / "report.html").is_file()
    assert res.stderr.strip().startswith("error: decoupled/output:") and "no solution anywhere" in res.stderr


def test_the_acrobot_report_is_not_routed_to_the_system_report():
    from acrobotctl.cli.systems import system_file

    assert system_file("ucb") is None and system_file("balanced") is None
    assert system_file("pendubot") is not None
    assert (REPORTS / "ucb" / "tables").is_dir() and (REPORTS / "balanced" / "tables").is_dir()


def test_the_pdf_is_written_beside_the_html(tmp_path, no_controllers):
    result = SR.build_system_report(load_system("reaction-wheel"), out=tmp_path / "r", formats=("pdf", "html"))
    assert result.formats == ("html", "pdf") and result.documents == [
        tmp_path / "r" / "report.html",
        tmp_path / "r" / "report.pdf",
    ]
    assert (tmp_path / "r" / "report.pdf").read_bytes().startswith(b"%PDF")


def test_multi_letter_names_are_typeset_so_that_products_read_unambiguously():
    # Juxtaposed factors 'lp mp' would read as four symbols l, p, m, p. The rule (written here): one letter or
    # a Greek name keeps sympy's form (with its index); a short name is a letter with an index, as physics
    # writes m_p and l_c1; a longer word is upright.
    assert SR._name_tex("g") == "g" and SR._name_tex("m1") == "m_{1}" and SR._name_tex("alpha") == r"\alpha"
    assert SR._name_tex("theta2") == r"\theta_{2}"
    assert SR._name_tex("mp") == "m_{p}" and SR._name_tex("lc1") == "l_{c1}" and SR._name_tex("Jr") == "J_{r}"
    assert SR._name_tex("mass") == r"\mathrm{mass}"
    spec = types.SimpleNamespace(
        coordinates=["theta", "alpha"],
        parameters={"mp": 0.024, "lp": 0.0645, "g": 9.81, "Jr": 5.7e-5},
        kinetic="Jr*theta_dot**2/2 + mp*lp**2*alpha_dot**2/2",
        potential="mp*g*lp*cos(alpha)",
    )
    (t_label, t_svg), (v_label, v_svg) = SR.energy_formulas(spec)
    assert (t_label, v_label) == ("T", "V") and "<svg" in t_svg and "<svg" in v_svg
    names = SR._latex_names(spec)
    assert sorted(names.values()) == sorted(
        [r"\theta", r"\alpha", "m_{p}", "l_{p}", "g", "J_{r}", r"\dot{\theta}", r"\dot{\alpha}"]
    )
