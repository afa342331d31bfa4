"""`acrobotctl synthesize` and `acrobotctl simulate` through the real CLI (typer's CliRunner)."""

from __future__ import annotations

import csv
import io
import math

import pytest


def test_synthesize_json_shape(cli):
    art = cli.json("synthesize", "--params", "balanced", "--quiet")
    assert art["gains"] == {"K1": 150.0625, "K2": 171.5, "K3": 73.5, "K4": 14.0}  # memo, Section 5 listings
    assert set(art["controllers"]) == {"linear", "schedule", "nonlinear", "nonlinear-listing", "lqr"}
    assert art["controller_names"] == ["linear", "schedule", "nonlinear", "nonlinear-listing"]  # what 'all' runs
    for c in art["controllers"].values():
        for key in ("phi1", "phi2", "phi3", "phi4", "Lf_phi4", "Lg_phi4", "drops", "source"):
            assert isinstance(c[key], str) and c[key], key
        assert "def control(t, x, ref):" in c["source"] and "def rhs(t, x, ref, out):" in c["source"]


def test_simulate_table_json_csv_and_cache_reuse(cli):
    first = cli("simulate", "--params", "balanced", "--scenario", "tracking", "--controller", "all")
    assert first.exit_code == 0, first.stderr
    for name in ("linear", "schedule", "nonlinear", "nonlinear-listing"):
        assert name in first.stdout
    assert "rms_error" in first.stdout and "max_error" in first.stdout
    assert "synthesize: computing" in first.stderr or "synthesize: computed" in first.stderr

    # A second scenario reuses the cached synthesize artifact (nothing symbolic is redone).
    second = cli("simulate", "--params", "balanced", "--scenario", "stability")
    assert second.exit_code == 0, second.stderr
    assert "synthesize: reused" in second.stderr and "synthesize: comput" not in second.stderr

    art = cli.json("simulate", "--params", "balanced", "--scenario", "tracking", "--quiet")
    assert art["meta"]["artifact"] == "simulate-tracking"
    run = art["controllers"]["linear"]
    n = len(run["t"])
    assert n == 1001 and len(run["x"]) == 4 and all(len(row) == n for row in run["x"])
    assert len(run["u"]) == len(run["y"]) == len(run["y_d"]) == n
    assert run["status"] == "ok" and run["t_end"] == 20.0
    assert set(run["metrics"]) >= {"rms_error", "max_error", "window"}

    res = cli(
        "simulate", "--params", "balanced", "--scenario", "tracking", "--controller", "schedule", "--csv", "--quiet"
    )
    assert res.exit_code == 0, res.stderr
    rows = list(csv.reader(io.StringIO(res.stdout)))
    assert rows[0][:5] == ["t", "theta1", "theta2", "theta1dot", "theta2dot"] and "y_d" in rows[0]
    assert len(rows) == 1 + 1001 and all(len(r) == len(rows[0]) for r in rows)
    assert float(rows[-1][0]) == pytest.approx(20.0)


def test_simulate_explicit_run_and_diverged_status(cli):
    art = cli.json(
        "simulate",
        "--params",
        "balanced",
        "--controller",
        "linear",
        "--x0",
        "0,0.8,0,0",
        "--amplitude",
        "0",
        "--omega",
        "1",
        "--offset",
        "0",
        "--t-final",
        "2",
        "--dt",
        "0.01",
        "--quiet",
    )
    run = art["controllers"]["linear"]
    assert run["status"] == "diverged" and run["t_end"] < 2 and run["metrics"]["rms_error"] is None
    assert art["meta"]["artifact"].startswith("simulate-custom-")


@pytest.mark.parametrize(
    "args, words",
    [
        (["--scenario", "tracking", "--controller", "pid"], "unknown controller 'pid'"),
        (["--scenario", "figure8"], "unknown scenario 'figure8'"),
        (["--scenario", "tracking-fast"], "unknown scenario 'tracking-fast'"),  # ucb only
        (["--x0", "0,0.2,0"], "--x0"),
        (
            ["--x0", "0,a,0,0", "--amplitude", "0", "--omega", "1", "--offset", "0", "--t-final", "1", "--dt", "0.1"],
            "x0[1]",
        ),
        (["--scenario", "tracking", "--t-final", "0"], "--t-final: option 't_final' = 0 must be positive"),
        (["--scenario", "tracking", "--dt", "-0.1"], "--dt: option 'dt' = -0.1 must be positive"),
        (["--scenario", "tracking", "--omega", "nan"], "finite"),
        (["--scenario", "tracking", "--csv"], "--csv prints one controller"),
        (["--scenario", "tracking", "--poles", "-1,-2,3,-4"], "left half plane"),
    ],
)
def test_simulate_bad_input_is_one_line_exit_2(cli, args, words):
    res = cli("simulate", "--params", "balanced", *args)
    assert res.exit_code == 2, (res.stdout, res.stderr)
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], res.stderr
    assert res.stdout == ""


@pytest.mark.parametrize(
    "poles, words",
    [
        ("-1,-2", "exactly 4"),
        ("-1,-2,-3,1", "left half plane"),
        ("-1+2j,-1,-2,-3", "conjugate"),
        ("x,-1,-2,-3", "cannot read"),
    ],
)
def test_synthesize_bad_poles(cli, poles, words):
    res = cli("synthesize", "--params", "balanced", f"--poles={poles}")
    assert res.exit_code == 2 and words in res.stderr and res.stderr.count("\n") == 1


def test_synthesize_other_poles(cli):
    # (s + 2)(s + 3)(s + 4)(s + 5) = s^4 + 14 s^3 + 71 s^2 + 154 s + 120, expanded by hand.
    art = cli.json("synthesize", "--params", "balanced", "--poles=-5,-4,-3,-2", "--quiet")
    assert [art["gains"][k] for k in ("K1", "K2", "K3", "K4")] == pytest.approx([120, 154, 71, 14], rel=1e-12)
    checks = art["controllers"]["nonlinear-listing"]["closed_loop_checks"]
    for c in checks:
        eig = sorted(e[0] for e in c["eigenvalues"])
        assert eig == pytest.approx([-5, -4, -3, -2], abs=1e-4), c["x1"]
    assert all(not math.isnan(v) for c in checks for v in c["charpoly"])


def test_control_cli_import_is_light():
    import subprocess
    import sys

    code = (
        "import sys\nimport acrobotctl.cli.control\n"
        "print(','.join(m for m in ('sympy', 'scipy', 'matplotlib', 'numpy') if m in sys.modules))"
    )
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and res.stdout.strip() == "", res.stdout + res.stderr


def test_simulate_without_a_scenario_runs_every_scenario(cli, tmp_path):
    """configs/balanced.yaml's two scenarios, shortened (t_final 0.5 s in every scenario through --set)."""
    res = cli("simulate", "--params", "balanced", "--set", "simulate.t_final=0.5", "--controller", "linear", "--json")
    assert res.exit_code == 0, res.stderr
    arts = __import__("json").loads(res.stdout)
    assert sorted(arts) == ["stability", "tracking"]
    assert all(a["t_final"] == 0.5 and list(a["controllers"]) == ["linear"] for a in arts.values())
    text = cli("simulate", "--params", "balanced", "--set", "simulate.t_final=0.5", "--controller", "linear")
    assert text.exit_code == 0 and "simulate stability" in text.stdout and "simulate tracking" in text.stdout


def test_version_and_plain_help(cli):
    from acrobotctl import __version__

    res = cli("--version", results=False)
    assert res.exit_code == 0 and res.stdout.strip() == f"acrobotctl {__version__}"
    helptext = cli("roa", "--help", results=False).stdout
    assert "<bool>" not in helptext and "<str>" not in helptext and "--grid N" in helptext
