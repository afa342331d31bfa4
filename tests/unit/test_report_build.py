"""The built report: HTML parses and links only existing files, every figure and table is there, the
PDF carries the table titles as text, tables are byte-identical across runs, SVG is byte-stable,
hostile strings are escaped, missing/failed stages render as boxes, a drawing bug stops the build,
output is swapped in atomically; the section table and the module layout (no import cycle)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from report_support import UCB_FIGURES, UCB_TABLES, parse_html, shared_results, ucb_report


@pytest.fixture(scope="module")
def built(pytestconfig, tmp_path_factory):
    return ucb_report(pytestconfig, tmp_path_factory)


def test_all_stages_available_and_nothing_missing(built):
    result, _ = built
    assert not result.failed, [o.reason for o in result.failed]
    assert not result.unavailable_items(), result.unavailable_items()


def test_html_parses_and_references_only_existing_relative_files(built):
    _, out = built
    html = (out / "report.html").read_text(encoding="utf-8")
    p = parse_html(html)
    assert not p.errors, p.errors[:5]
    assert p.open_tags == [], p.open_tags
    assert p.duplicate_ids == [], p.duplicate_ids
    files = [link for link in p.links if not link.startswith("#")]
    assert files, "no figure or table links"
    for link in files:
        assert "://" not in link and not link.startswith("/"), f"non-relative link {link}"
        assert (out / link).is_file(), f"{link} referenced but missing"
    for link in (x for x in p.links if x.startswith("#")):
        assert link[1:] in p.ids, f"dangling anchor {link}"


def test_every_figure_and_table_listed_is_present(built):
    result, out = built
    p = parse_html((out / "report.html").read_text(encoding="utf-8"))
    for fig in UCB_FIGURES:
        assert (out / "figures" / f"{fig}.svg").is_file(), fig
        assert f"figures/{fig}.svg" in p.links, fig
        assert fig in p.ids
    for tab in UCB_TABLES:
        assert (out / "tables" / f"{tab}.csv").is_file(), tab
        assert (out / "tables" / f"{tab}.md").is_file(), tab
        assert tab in p.ids
    assert sorted(result.tables) == sorted(UCB_TABLES)


def test_an_animation_and_a_filmstrip_per_simulation(built):
    from PIL import Image

    from acrobotctl.config import load_params

    _, out = built
    p = parse_html((out / "report.html").read_text(encoding="utf-8"))
    for name in load_params("ucb").scenarios:
        assert f"figures/motion_{name}.svg" in p.links and f"figures/motion_{name}.gif" in p.links, name
        with Image.open(out / "figures" / f"motion_{name}.gif") as im:
            assert im.n_frames > 10, name


def test_figures_appear_in_memo_order(built):
    _, out = built
    html = (out / "report.html").read_text(encoding="utf-8")
    positions = [html.index(f'id="{fig}"') for fig in UCB_FIGURES]
    assert positions == sorted(positions)


def test_pdf_has_text_with_every_table_title(built):
    from pypdf import PdfReader

    result, out = built
    reader = PdfReader(str(out / "report.pdf"))
    text = " ".join(page.extract_text() for page in reader.pages)
    text = " ".join(text.split())  # line breaks inside titles
    assert len(reader.pages) > 5
    from acrobotctl.report.errata import reader_text

    # the document writes the titles' ASCII mathematics as people do (theta1 -> θ1)
    titles = [
        reader_text(it.table.title) for s in result.sections for it in s.items if getattr(it, "table", None) is not None
    ]
    assert len(titles) == len(UCB_TABLES)
    for title in titles:
        assert " ".join(title.split()) in text, f"table title not in the PDF text: {title!r}"


def test_pdf_links_are_internal_only(built):
    """No link annotation points into the (temporary, then deleted) build folder: the PDF's bytes must not
    depend on where it was built."""
    from pypdf import PdfReader

    _, out = built
    uris = []
    for page in PdfReader(str(out / "report.pdf")).pages:
        for annot in page.get("/Annots") or []:
            action = annot.get_object().get("/A")
            if action is not None and "/URI" in action:
                uris.append(str(action["/URI"]))
    assert uris == []


def test_csv_files_are_well_formed(built):
    _, out = built
    for f in (out / "tables").glob("*.csv"):
        data = f.read_bytes()
        assert data.endswith(b"\n") and b"\r" not in data, f.name
        assert b"seconds" not in data and b"timing" not in data, f"{f.name} must not contain timings"


def test_two_consecutive_runs_give_identical_tables_and_figures(built, pytestconfig, tmp_path):
    from acrobotctl.report.build import build_report

    _, out = built
    second = tmp_path / "again"
    build_report("ucb", out=second, results=shared_results(pytestconfig), formats=("html",))
    for sub in ("tables", "figures"):
        names = sorted(p.name for p in (out / sub).iterdir())
        assert names == sorted(p.name for p in (second / sub).iterdir())
        for name in names:
            assert (out / sub / name).read_bytes() == (second / sub / name).read_bytes(), f"{sub}/{name} differs"
    # The HTML is byte-stable too (no dates, no timings in it).
    assert (out / "report.html").read_bytes() == (second / "report.html").read_bytes()


def test_svg_has_no_date_and_a_fixed_salt(built):
    _, out = built
    svg = (out / "figures" / "fig01_acrobot.svg").read_text(encoding="utf-8")
    assert "<dc:date>" not in svg
    assert "acrobotctl" in svg  # creator metadata we set


def test_hostile_name_and_description_are_escaped(pytestconfig, tmp_path, built):
    """A parameter file named like an HTML tag, with a script in its description, renders as text."""
    from acrobotctl.config import load_params
    from acrobotctl.report.build import build_report

    hostile = "<img src=x onerror=alert(1)>"
    src = Path(load_params("ucb").source).read_text(encoding="utf-8")
    src = src.replace(
        'description: "UC Berkeley acrobot (Table 1, actual values)"',
        "description: \"<script>alert(1)</script> & 'quotes'\"",
    )
    assert "<script>" in src
    path = tmp_path / f"{hostile}.yaml"
    path.write_text(src, encoding="utf-8")
    # Same physical parameters as ucb, so the cached ucb artifacts are valid for it (keys hash the
    # physics, not the name): copy them under the new name instead of recomputing.
    params = load_params(str(path))
    assert params.name == "_img_src_x_onerror_alert_1__"  # a file name becomes a folder name: sanitized
    results = tmp_path / "results"
    shutil.copytree(shared_results(pytestconfig) / "ucb", results / params.name)
    for name in ("ucb", "balanced"):
        shutil.copytree(shared_results(pytestconfig) / name, results / name)
    out = tmp_path / "out"
    build_report(params, out=out, results=results, formats=("html",))
    html = (out / "report.html").read_text(encoding="utf-8")
    assert "<script>alert(1)</script>" not in html
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in html
    assert "<img src=x" not in html and params.name in html
    p = parse_html(html)
    assert p.scripts == 0 and p.handlers == []


def test_missing_and_failed_stages_render_as_boxes(monkeypatch, pytestconfig, tmp_path, built):
    from acrobotctl.errors import NotImplementedStage, StageError
    from acrobotctl.pipeline import Runner
    from acrobotctl.report.build import build_report

    real_run = Runner.run

    def run(self, name, options=None, **kw):
        if name == "roa":
            raise NotImplementedStage("stage 'roa' is not implemented yet (test)")
        if name == "exact-check":
            raise StageError("exact-check: determinant is NaN at x = (0.1, 0.2, 0.3, 0.4) (test)")
        return real_run(self, name, options, **kw)

    monkeypatch.setattr(Runner, "run", run)
    out = tmp_path / "out"
    result = build_report("ucb", out=out, results=shared_results(pytestconfig), formats=("html",))
    html = (out / "report.html").read_text(encoding="utf-8")
    missing = dict(result.unavailable_items())
    assert set(missing) == {"fig10_roa", "fig10b_roa_grid", "roa_rays", "roa_areas", "involutivity"}
    assert not missing["fig10_roa"].failed and missing["involutivity"].failed
    assert result.any_failure  # exact-check failed for a real reason
    assert "Figure 10 not available" in html and "not implemented yet (test)" in html
    assert "determinant is NaN" in html
    assert not (out / "tables" / "roa_rays.csv").exists()
    assert (out / "tables" / "metrics.csv").exists()  # the rest still renders


def test_failed_render_leaves_previous_report_untouched(monkeypatch, pytestconfig, tmp_path, built):
    from acrobotctl.report import render
    from acrobotctl.report.build import build_report

    _, good = built
    out = tmp_path / "ucb"
    shutil.copytree(good, out)
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}

    def boom(*a, **k):
        raise RuntimeError("disk full (test)")

    monkeypatch.setattr(render, "write_pdf", boom)
    with pytest.raises(RuntimeError, match="disk full"):
        build_report("ucb", out=out, results=shared_results(pytestconfig), formats=("pdf",))
    after = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    assert after == before
    assert [p.name for p in tmp_path.iterdir()] == ["ucb"], "temporary folder left behind"


def test_a_drawing_bug_stops_the_build_and_names_the_figure(monkeypatch, pytestconfig, tmp_path, built):
    """An exception while drawing from available artifacts is not boxed: the build raises (exit 3) naming
    the figure, and the previous report stays."""
    from acrobotctl.errors import EXIT_STAGE
    from acrobotctl.report import figures as F
    from acrobotctl.report.build import DrawError, build_report

    _, good = built
    out = tmp_path / "ucb"
    shutil.copytree(good, out)
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()}

    def broken(*a, **k):
        return 1 / 0

    monkeypatch.setattr(F, "fig_roa_rays", broken)
    with pytest.raises(DrawError, match=r"figure fig10_roa .*ZeroDivisionError") as info:
        build_report("ucb", out=out, results=shared_results(pytestconfig), formats=("html",))
    assert info.value.exit_code == EXIT_STAGE and "\n" not in str(info.value)
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["ucb"], "temporary folder left behind"


def test_an_artifact_without_a_key_a_figure_reads_is_boxed_as_failed(monkeypatch, pytestconfig, tmp_path, built):
    """MissingData (the artifact is not shaped as documented) stays a failure box: the rest is drawn."""
    from acrobotctl.report import figures as F
    from acrobotctl.report.build import build_report
    from acrobotctl.report.tables import MissingData

    def missing(*a, **k):
        raise MissingData("roa.json has no key 'rays.capped' (test)")

    monkeypatch.setattr(F, "fig_roa_rays", missing)
    result = build_report("ucb", out=tmp_path / "out", results=shared_results(pytestconfig), formats=("html",))
    boxed = dict(result.unavailable_items())
    assert set(boxed) == {"fig10_roa"} and boxed["fig10_roa"].failed and result.any_failure
    assert "has no key &#39;rays.capped&#39; (test)" in (tmp_path / "out" / "report.html").read_text(encoding="utf-8")


# --------------------------------------------------------------------------- the section table


def test_the_section_table_declares_every_item_once():
    from acrobotctl import pipeline
    from acrobotctl.report import sections as S

    known = set(pipeline.cached_stages())
    static_ids = []
    for sec in S.SECTIONS:
        for it in sec.items:
            assert it.kind in ("figure", "table"), it
            assert callable(it.draw), it
            if isinstance(it.id, str):
                static_ids.append(it.id)
            else:
                assert it.scenarios, f"a computed id needs a scenario: {it}"
            for name in (*it.inputs, *it.optional):
                stage, _, pattern = name.partition("@")
                assert stage in known and pattern in ("", "sets", "all", "stability", "tracking"), name
                assert stage != "simulate" or pattern or it.scenarios, f"'simulate' needs a scenario: {it}"
            if it.kind == "figure":
                assert it.caption and it.differs, f"figure {it.id} needs a caption and what differs"
    assert len(static_ids) == len(set(static_ids))
    assert len({s.id for s in S.SECTIONS}) == len(S.SECTIONS)
    # The registry's report row reads exactly the stages the table reads.
    assert set(pipeline.STAGES["report"].inputs) == S.stage_inputs()
    assert not pipeline.STAGES["report"].cached


def test_the_table_gives_the_memos_figures_and_tables_in_order(built):
    result, _ = built
    ids = [it.id for s in result.sections for it in s.items]
    assert [i for i in ids if i in UCB_FIGURES] == UCB_FIGURES
    assert sorted(i for i in ids if i in UCB_TABLES) == sorted(UCB_TABLES)


def test_a_section_table_of_ones_own_renders_with_the_same_loop(tmp_path, built):
    """plan_sections renders any table of items: inputs decide availability, draw decides the content."""
    from report_support import typed

    from acrobotctl.artifact_types import EquilibriumManifold
    from acrobotctl.config import load_params
    from acrobotctl.report import sections as S
    from acrobotctl.report import tables as T
    from acrobotctl.report.build import Gathered, Outcome, plan_sections

    p = load_params("balanced")
    eq = typed(EquilibriumManifold, coefficients={"d": 80.0, "e": 80.0})
    gathered = Gathered(
        p,
        [p],
        {
            ("balanced", "equilibrium"): Outcome("equilibrium", "equilibrium", "balanced", "reused", artifact=eq),
            ("balanced", "roa"): Outcome("roa", "roa", "balanced", "failed", reason="boom"),
        },
    )
    table = (
        S.SectionSpec(
            "s",
            "S",
            "ref",
            items=(
                S.table(
                    "d_and_e",
                    "d and e",
                    ["equilibrium"],
                    lambda c: T.Table(
                        "d_and_e",
                        "d and e",
                        [T.Column("d"), T.Column("e")],
                        [[c.get("equilibrium").coefficients["d"], c.get("equilibrium").coefficients["e"]]],
                    ),
                ),
                S.table("needs_roa", "needs roa", ["roa"], lambda c: 1 / 0),  # never drawn: its input failed
            ),
        ),
    )
    (sec,) = plan_sections(gathered, tmp_path, table)
    assert sec.items[0].table.cells() == [["80", "80"]]
    assert sec.items[1].table is None and sec.items[1].unavailable.failed
    assert "balanced/roa: boom" in sec.items[1].unavailable.reason


# --------------------------------------------------------------------------- module layout


def _imports(path: Path) -> set[str]:
    """Every module a file imports (top level or inside functions), as absolute names."""
    import ast

    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
            names.update(f"{node.module}.{a.name}" for a in node.names)
    return names


def test_no_import_cycle_in_the_report_package():
    """render.py reads the built document (document.py) and never imports build.py (or what imports it);
    the report's modules import each other without a cycle."""
    import acrobotctl.report as package

    folder = Path(package.__file__).parent
    modules = {f"acrobotctl.report.{p.stem}": p for p in folder.glob("*.py") if p.stem != "__init__"}
    graph = {m: {n for n in _imports(p) if n in modules and n != m} for m, p in modules.items()}
    assert "acrobotctl.report.build" not in graph["acrobotctl.report.render"]
    assert "acrobotctl.report.render" not in graph["acrobotctl.report.document"]

    def reach(start):
        seen, todo = set(), [start]
        while todo:
            for n in graph[todo.pop()]:
                if n not in seen:
                    seen.add(n)
                    todo.append(n)
        return seen

    for m in modules:
        assert m not in reach(m), f"import cycle through {m}"
    assert "acrobotctl.report.build" not in reach("acrobotctl.report.render")


def test_the_report_row_has_typed_options_and_is_never_run_by_the_runner(tmp_path):
    from acrobotctl import pipeline
    from acrobotctl.config import load_params
    from acrobotctl.errors import ConfigError, StageError
    from acrobotctl.options import ReportOptions, resolve

    config = resolve(load_params("ucb"), sets=["report.formats=pdf,html"])
    assert config.of("report") == ReportOptions(formats=["html", "pdf"])  # canonical order
    with pytest.raises(ConfigError, match="report.formats.*unknown format 'docx'"):
        resolve(load_params("ucb"), sets=["report.formats=[html,docx]"])
    assert pipeline.STAGES["report"].options is ReportOptions
    with pytest.raises(StageError, match="not a cached stage"):
        pipeline.Runner(config=config, store=pipeline.Store(tmp_path, "ucb")).run("report")
    assert "report" not in [name for name, _ in pipeline.needed(config)]
    assert list(tmp_path.iterdir()) == []


def test_the_side_by_side_sets_are_chosen_by_value_not_by_name(balanced, ucb):
    """Figs. 4 and 6 draw Table 1's two columns; a set with the ucb column's values (whatever its name) stands
    in that column, a set with other values is drawn first beside both."""
    from dataclasses import replace

    from acrobotctl.report.build import comparison_sets

    renamed = replace(ucb, name="my-copy")
    assert [p.name for p in comparison_sets(renamed)] == ["balanced", "my-copy"]
    other = replace(ucb, name="ucb", m1=6.0)  # named like the shipped set, different values
    assert [p.name for p in comparison_sets(other)] == ["ucb", "balanced", "ucb"]
    assert comparison_sets(other)[0] is other and comparison_sets(other)[2].m1 == 7.0


def test_the_acrobot_ucb_system_file_gives_every_table_of_ucb(pytestconfig, tmp_path, built):
    """systems/acrobot-ucb.yaml is the Table 1 acrobot written as a Lagrangian: its report has the same tables as
    the committed reports/ucb/tables (which CI keeps byte for byte), except the set's name."""
    from acrobotctl.config import load_params
    from acrobotctl.report.build import build_report

    params = load_params("acrobot-ucb")
    assert params.physical() == load_params("ucb").physical()  # the values of configs/ucb.yaml
    assert params.scenarios == load_params("ucb").scenarios
    results = tmp_path / "results"
    for name in ("ucb", "balanced"):
        shutil.copytree(shared_results(pytestconfig) / name, results / name)
    # stage keys hash the physics, not the name: the ucb artifacts are this set's
    shutil.copytree(shared_results(pytestconfig) / "ucb", results / params.name)
    out = tmp_path / "out"
    build_report(params, out=out, results=results, formats=())
    golden = Path(__file__).resolve().parents[2] / "reports" / "ucb" / "tables"
    names = sorted(p.name for p in golden.iterdir())
    assert sorted(p.name for p in (out / "tables").iterdir()) == names
    for name in names:
        mine = (out / "tables" / name).read_text(encoding="utf-8").replace("acrobot-ucb", "ucb")
        assert mine == (golden / name).read_text(encoding="utf-8"), name
