"""Sweeps: the study's validation, the product of its axes, points as ordinary cached artifacts
(resumed, reused when computed by hand), byte-stable tables, Dask against in-process, the store's
index under concurrent processes."""

from __future__ import annotations

import csv
import io
import json
import multiprocessing
import textwrap

import pytest
import sweep_support  # noqa: E402  (tests/unit is on the path: the fixtures below)

from acrobotctl import api
from acrobotctl import sweep as S
from acrobotctl.errors import ConfigError
from acrobotctl.pipeline import Store

seeded_store, seeded, small_study = sweep_support.seeded_store, sweep_support.seeded, sweep_support.small_study


def rows_of(text: str) -> list[dict]:
    return list(csv.DictReader(io.StringIO(text)))


def study_file(tmp_path, text: str, name: str = "study.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


# ------------------------------------------------------------------------------------ validation


def test_the_shipped_pole_study_is_valid():
    from pathlib import Path

    study = S.load_study(Path(__file__).resolve().parents[2] / "studies" / "poles.yaml")
    poles = dict(study.axes)["synthesize.poles"]
    assert len(poles) >= 12
    assert dict(study.axes)["params"] == ("balanced", "ucb")
    assert study.controllers == ("linear", "schedule", "nonlinear", "lqr")  # the memo's three and the baseline
    assert len(study.points) == 2 * len(poles)
    reals = [p for p in poles if all(isinstance(v, (int, float)) for v in p)]
    assert any(len(set(p)) == 1 for p in reals) and any(len(set(p)) == 4 for p in reals)
    assert any(any(isinstance(v, str) and "j" in v for v in p) for p in poles), "complex pairs"
    flat = [complex(str(v).replace(" ", "")) if isinstance(v, str) else complex(v) for p in poles for v in p]
    assert min(v.real for v in flat) == -10 and max(v.real for v in flat) == -1
    assert {m.name for m in study.metrics} >= {"roa_area_rays", "roa_area_grid", "rms_w1", "rms_w05", "rms_w025"}
    omegas = sorted(r.options.get("omega") for r in study.runs if r.stage == "simulate")
    assert omegas == [0.25, 0.5, 1.0]


def test_every_problem_at_once_one_line_each(tmp_path):
    path = study_file(
        tmp_path,
        """\
        params: balanced
        colour: blue
        axes:
          roa.grid: [1, 41]
          roa.nonsense: [1]
          m2: [-8]
        stages:
          roa: {stage: roa}
          bad: {stage: nowhere}
        metrics:
          area: roa.grid.area.{controller}
          lost: nosuchrun.x
          wrong: roa.nokey.linear
        """,
    )
    with pytest.raises(ConfigError) as info:
        S.load_study(path)
    lines = info.value.problems
    text = "\n".join(lines)
    assert len(lines) >= 7, text
    assert all(line.startswith(str(path)) for line in lines), text
    for fragment in (
        "unknown key 'colour'",
        "axes.roa.grid[0] = 1 must be an integer in [2, 1001]",
        "unknown option 'roa.nonsense'",
        "axes.m2[0] = -8 must be a positive finite number",
        "stages.bad.stage = 'nowhere' must be a stage",
        "give the study a 'controllers' list",
        "no run named 'nosuchrun'",
        "has no key 'nokey'",
    ):
        assert fragment in text, (fragment, text)


def test_aliases_refused_and_points_capped(tmp_path):
    path = study_file(
        tmp_path,
        """\
        params: balanced
        axes:
          roa.grid: &g [3, 5]
          output.samples: *g
        stages: [roa]
        metrics: {a: roa.grid.n}
        """,
    )
    with pytest.raises(ConfigError, match="anchor '&g' is not allowed"):
        S.load_study(path)
    values = ", ".join(str(v) for v in range(3, 203))
    path = study_file(
        tmp_path,
        f"""\
        params: balanced
        axes:
          roa.grid: [{values}]
          output.samples: [{values}]
        stages: [roa]
        metrics: {{a: roa.grid.n}}
        """,
    )
    with pytest.raises(ConfigError, match=r"the product has 40000 points \(200 x 200\); at most 10000"):
        S.load_study(path)
    too_long = ", ".join(str(v) for v in range(3, 3 + S.MAX_AXIS_VALUES + 1))
    path = study_file(
        tmp_path, f"params: balanced\naxes: {{roa.grid: [{too_long}]}}\nstages: [roa]\nmetrics: {{a: roa.grid.n}}\n"
    )
    with pytest.raises(ConfigError, match=f"has {S.MAX_AXIS_VALUES + 1} values; at most {S.MAX_AXIS_VALUES}"):
        S.load_study(path)
    big = tmp_path / "big.yaml"
    big.write_text("# " + "x" * S.MAX_STUDY_BYTES + "\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="at most 1000000"):
        S.load_study(big)


def test_point_problems_name_the_point(tmp_path):
    path = study_file(
        tmp_path,
        """\
        params: balanced
        axes:
          simulate.scenario: [tracking, tracking-slow]
        stages: [simulate]
        metrics: {t: simulate.t_final}
        """,
    )
    with pytest.raises(ConfigError) as info:
        S.load_study(path)
    assert any(
        "point 1 (simulate.scenario='tracking-slow')" in line and "unknown scenario" in line
        for line in info.value.problems
    )


def test_physical_axes_and_the_set_axis_make_the_configuration(tmp_path):
    path = study_file(
        tmp_path,
        """\
        params: balanced
        axes:
          params: [balanced, ucb]
          m2: [7.5, 8]
        stages: [roa]
        metrics: {a: roa.grid.n}
        """,
    )
    study = S.load_study(path)
    assert [p.values for p in study.points] == [("balanced", 7.5), ("balanced", 8), ("ucb", 7.5), ("ucb", 8)]
    configs = [S.point_config(p) for p in study.points]
    assert [(c.params.name, c.params.m2) for c in configs] == [
        ("balanced", 7.5),
        ("balanced", 8.0),
        ("ucb", 7.5),
        ("ucb", 8.0),
    ]
    assert configs[2].params.l2 == 0.75, "the other physical parameters are the set's own"
    bad = study_file(tmp_path, "params: balanced\naxes: {m2: [1000]}\nstages: [roa]\nmetrics: {a: roa.grid.n}\n")
    with pytest.raises(ConfigError, match="ratio m2/m1 = 125 is outside the supported range"):
        S.load_study(bad)


# ------------------------------------------------------------------------------ running points


def test_product_rows_and_metrics_equal_single_runs(small_study, seeded):
    study = S.load_study(small_study)
    done = S.run_points(study, seeded, scheduler="none")
    header, rows = S.table_rows(study, done.points)
    table = rows_of(S.to_csv(study, header, rows))
    assert header == ["point", "roa.grid", "simulate.omega", "controller", "roa_area_grid", "rms", "max_error"]
    assert len(table) == 2 * 2 * 2, "2 x 2 points, 2 controllers"
    assert [(r["roa.grid"], r["simulate.omega"], r["controller"]) for r in table[:4]] == [
        ("3", "1", "linear"),
        ("3", "1", "nonlinear"),
        ("3", "0.5", "linear"),
        ("3", "0.5", "nonlinear"),
    ], "the first axis varies slowest"
    # The same configuration through the Python interface: the single run reads the artifact the sweep wrote.
    config = api.load(
        "balanced",
        overrides={
            "roa.grid": 5,
            "roa.method": "grid",
            "roa.controllers": ["linear", "nonlinear"],
            "simulate.omega": 0.5,
        },
    )
    lines = []
    roa = api.run("roa", config, results=seeded, log=lines.append)
    sim = api.run(
        "simulate",
        config,
        results=seeded,
        log=lines.append,
        scenario="tracking",
        t_final=4,
        controllers=["linear", "nonlinear"],
    )
    assert not any("computing" in m for m in lines), lines
    point = done.points[3]  # roa.grid = 5, simulate.omega = 0.5
    for c in ("linear", "nonlinear"):
        assert point.values[c]["roa_area_grid"] == roa.grid["area"][c]
        assert point.values[c]["rms"] == sim.controllers[c]["metrics"]["rms_error"]
    # an independent reading of the grid area: converged points / N^2 x window area (36 rad^2)
    counts = roa.grid["counts"]["linear"]
    assert point.values["linear"]["roa_area_grid"] == pytest.approx(counts["converged"] / 25 * 36.0, rel=1e-12)


def test_rerun_reuses_everything_and_gives_the_same_bytes(small_study, seeded, tmp_path):
    study = S.load_study(small_study)
    first = S.run_points(study, seeded, scheduler="none")
    assert first.computed == 2 + 2, "two roa variants (the grid), two simulate variants (omega)"
    S.write_outputs(study, first, tmp_path / "a", formats=("html",))
    second = S.run_points(study, seeded, scheduler="none")
    assert second.computed == 0 and second.reused > 0
    S.write_outputs(study, second, tmp_path / "b", formats=("html",))
    for name in ("table.csv", "report.html", "figures/rms--simulate.omega.svg"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_an_interrupted_sweep_resumes(small_study, seeded, monkeypatch):
    study = S.load_study(small_study)
    real = S.run_point

    def interrupted(study, point, results, **kw):
        if point.index == 2:
            raise KeyboardInterrupt
        return real(study, point, results, **kw)

    monkeypatch.setattr(S, "run_point", interrupted)
    with pytest.raises(KeyboardInterrupt):
        S.run_points(study, seeded, scheduler="none")
    monkeypatch.setattr(S, "run_point", real)
    done = S.run_points(study, seeded, scheduler="none")
    # Points 0 and 1 (grid 3, omega 1 and 0.5) were stored before the interruption; point 2 computes the
    # grid-5 region, which point 3 then reuses with point 1's simulate run.
    assert [p.computed for p in done.points] == [0, 0, 1, 0]


def test_a_point_computed_by_hand_is_reused(small_study, seeded):
    study = S.load_study(small_study)
    config = api.load(
        "balanced", overrides={"roa.grid": 3, "roa.method": "grid", "roa.controllers": ["linear", "nonlinear"]}
    )
    api.run("roa", config, results=seeded)
    api.run("simulate", config, results=seeded, scenario="tracking", t_final=4, controllers=["linear", "nonlinear"])
    done = S.run_points(study, seeded, scheduler="none")
    assert done.points[0].computed == 0 and done.points[0].reused >= 2


def test_dask_local_cluster_gives_the_in_process_table(small_study, seeded, tmp_path):
    from distributed import LocalCluster

    study = S.load_study(small_study)
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0") as cluster:
        on_dask = S.run_points(study, seeded, scheduler=cluster.scheduler_address)
    in_process = S.run_points(study, seeded, scheduler="none")
    assert in_process.computed == 0, "the workers wrote every artifact to the shared store"
    a = S.to_csv(study, *S.table_rows(study, on_dask.points))
    b = S.to_csv(study, *S.table_rows(study, in_process.points))
    assert a == b
    index = Store(seeded, "balanced").index()["artifacts"]
    assert sum(e["stage"] == "roa" for e in index.values()) >= 1 and all(
        (seeded / "balanced" / e["path"]).is_file() for e in index.values()
    )


def test_shared_runs_are_found_once():
    from pathlib import Path

    study = S.load_study(Path(__file__).resolve().parents[2] / "studies" / "poles.yaml")
    shared = S.shared_runs(study)
    stages = [s for s, *_ in shared]
    assert stages.count("output") == 2, "one output per parameter set, shared by all its points"
    assert "synthesize" not in stages, "every point has its own poles"


# ---------------------------------------------------------------------------------- the outputs


def test_outputs_never_touch_a_users_files(small_study, seeded, tmp_path):
    study = S.load_study(small_study)
    done = S.run_points(study, seeded, scheduler="none")
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    S.write_outputs(study, done, out, formats=())
    assert (out / "notes.txt").read_text() == "mine" and (out / "table.csv").is_file()
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "table.csv").write_text("a user's table")
    with pytest.raises(ConfigError, match="not written by acrobotctl sweep"):
        S.write_outputs(study, done, foreign, formats=())
    assert (foreign / "table.csv").read_text() == "a user's table"


def test_cells_are_formatted_for_diffs():
    assert S.format_cell(0.1 + 0.2) == "0.3"
    assert S.format_cell(-0.0) == "0"
    assert S.format_cell(None) == "nan" and S.format_cell(float("nan")) == "nan"
    assert S.format_cell(["-2+1j", "-2-1j", -4, -3], "synthesize.poles") == "-4 -3 -2-1j -2+1j"


# ------------------------------------------------------------------------- the store, concurrently


def _write_many(root: str, worker: int, n: int) -> None:
    store = Store(root, "balanced")
    for i in range(n):
        key = f"{worker:02d}{i:02d}" + "0" * 60
        store.write("equilibrium", key, {"meta": {"key": key}, "worker": worker}, label=f"w{worker}-{i}")


def test_index_updates_from_concurrent_processes_are_not_lost(tmp_path):
    workers, n = 4, 25
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_write_many, args=(str(tmp_path), w, n)) for w in range(workers)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    index = json.loads((tmp_path / "balanced" / "index.json").read_text())["artifacts"]
    assert len(index) == workers * n, "every process's entries are in the index"
    assert sorted(p.name for p in (tmp_path / "balanced").iterdir()) == ["equilibrium", "index.json"]


def test_parquet_holds_the_csvs_rows_at_full_precision(small_study, seeded, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    study = S.load_study(small_study)
    done = S.run_points(study, seeded, scheduler="none")
    S.write_outputs(study, done, tmp_path / "out", formats=())
    table = pq.read_table(tmp_path / "out" / "table.parquet").to_pydict()
    rows = rows_of((tmp_path / "out" / "table.csv").read_text())
    assert table["controller"] == [r["controller"] for r in rows]
    assert table["roa.grid"] == [r["roa.grid"] for r in rows]
    assert table["rms"] == [done.points[i // 2].values[c]["rms"] for i, c in enumerate(table["controller"])]


def test_progress_counts_points_and_gives_an_eta(small_study, seeded):
    lines = []
    S.run_points(S.load_study(small_study), seeded, scheduler="none", progress=lines.append)
    shown = [line for line in lines if line.strip()]
    assert [line.split()[1] for line in shown] == ["1/4", "2/4", "3/4", "4/4"]
    assert all(line.startswith("\rsweep: ") and "ETA" in line for line in shown) and lines[-1] == "\n"


def test_the_scheduler_comes_from_the_flag_then_the_environment(monkeypatch):
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    assert S.scheduler_address(None) == "local"
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://127.0.0.1:8786")
    assert S.scheduler_address(None) == "tcp://127.0.0.1:8786"
    assert S.scheduler_address("none") == "none"


def test_a_task_sets_the_integrators_and_numbas_threads():
    numba = pytest.importorskip("numba")
    from acrobotctl import integrate

    try:
        S.set_threads(1)
        assert integrate.get_workers() == 1 and numba.get_num_threads() == 1
    finally:
        integrate.set_workers(None)
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
