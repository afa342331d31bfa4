"""Every command but ``status`` for a Lagrangian system file (``model: lagrangian``): ``equilibrium``,
``controllability``, ``exact-check``, ``output``, ``synthesize``, ``simulate``, ``roa`` and ``report``.

The generic results (acrobotctl.model.lagrangian, acrobotctl.model.system_findings,
acrobotctl.model.generic_control) are computed and printed directly, or written as a report
(acrobotctl.report.system_report); nothing is cached in the results folder. Imports of sympy wait until a system
file is actually given, so ``--help`` stays fast."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from acrobotctl.errors import ConfigError

MAX_SAMPLES = 100_001


def system_file(params_spec: str) -> Path | None:
    """The path of ``--params`` when it is a Lagrangian system file, else None.

    Parameters
    ----------
    params_spec : str
        A shipped set's or system's name, or a path.

    Returns
    -------
    Path or None

    Raises
    ------
    ConfigError
        As ``load_params`` would: the name is unknown, or the file cannot be read or parsed.
    """
    from acrobotctl.config import read_yaml_file, resolve_params_path

    path = resolve_params_path(params_spec)
    raw = read_yaml_file(path)
    return path if isinstance(raw, dict) and raw.get("model") == "lagrangian" else None


def run_system_stage(stage: str, path: Path, as_json: bool, sets, samples, refused: dict) -> None:
    """Print the generic results of ``stage`` for a system file.

    Parameters
    ----------
    stage : str
        ``"equilibrium"``, ``"controllability"``, ``"exact-check"`` or ``"output"``.
    path : Path
        The system file.
    as_json : bool
        Print the results as JSON instead of a summary.
    sets : list of str or None
        ``--set`` assignments: refused (the stage options are the acrobot pipeline's).
    samples : int or None
        Manifold samples (default 361 for equilibrium, 61 for controllability and output; unused by
        exact-check).
    refused : dict
        ``{option: value}`` of options that apply to the acrobot model only; any given one is refused.

    Raises
    ------
    ConfigError
        For an option that does not apply, or a system file that fails validation.
    StageError
        Where the method does not apply (output: eq. (14) has no solution anywhere on the manifold).
    """
    from acrobotctl.model.lagrangian import controllability_summary, equilibrium_summary, load_system

    given = [name for name, value in refused.items() if value is not None] + (["--set"] if sets else [])
    if given:
        raise ConfigError(f"{', '.join(given)}: does not apply to a Lagrangian system file ({path})")
    if samples is not None and not 2 <= samples <= MAX_SAMPLES:
        raise ConfigError(f"--samples = {samples} must be in [2, {MAX_SAMPLES}]")
    system = load_system(path)
    if stage == "equilibrium":
        data = equilibrium_summary(system, samples or 361)
        text = _equilibrium_text(data)
    elif stage == "controllability":
        data = controllability_summary(system, samples or 61)
        text = _controllability_text(data)
    elif stage == "exact-check":
        from acrobotctl.model.system_findings import exact_check_summary

        data = exact_check_summary(system)
        text = _exact_check_text(data)
    else:
        from acrobotctl.model.system_findings import output_summary

        data = output_summary(system, samples or 61)
        text = _output_text(data)
    if as_json:
        sys.stdout.write(json.dumps(data, indent=1, allow_nan=False) + "\n")
    else:
        from acrobotctl.cli.common import wrap_lines

        sys.stdout.write(wrap_lines(text) + "\n")


def _g(value) -> str:
    return "nan" if value is None else f"{value:.6g}"


def _math(text: str) -> str:
    """sympy's spelling (2*x, x**2) in ordinary notation for the human summary; --json keeps sympy's strings."""
    from acrobotctl.report.errata import reader_text

    return reader_text(text)


def _equilibrium_text(data: dict) -> str:
    p, o = data["manifold_parameter"], data["other"]
    closed = data["other_closed_form"]
    lines = [
        f"{data['system']}: equilibrium manifold (q_dot = 0, dV/dq = B u_e), parameterized by {p}",
        f"  source: {data['source']}",
        f"  equation: {_math(data['equation'])} = 0",
        f"  {o} = {_math(closed)}" if closed is not None else f"  {o}: found numerically, continued from upright",
        f"  u_e = {_math(data['trim'])}",
        f"  upright {tuple(data['upright'])}: u_e = {data['upright_trim']:.6g}",
        f"  {data['coordinates'][0]:>12} {data['coordinates'][1]:>12} {'u_e':>12}",
    ]
    points = data["points"]
    step = max(1, (len(points) - 1) // 8)
    for point in points[::step]:
        lines.append(f"  {_g(point['q'][0]):>12} {_g(point['q'][1]):>12} {_g(point['u_e']):>12}")
    return "\n".join(lines)


def _controllability_text(data: dict) -> str:
    lines = [
        f"{data['system']}: Jacobian linearization at upright {tuple(data['upright'])}, u_e = "
        f"{data['upright_trim']:.6g} (states {', '.join(data['states'])})",
        "  A =",
    ]
    lines += ["    [" + ", ".join(f"{v:11.6g}" for v in row) + "]" for row in data["A"]]
    lines.append("  b = [" + ", ".join(f"{v:.6g}" for v in data["b"]) + "]")
    for name, tf in data["transfer_functions"].items():
        lines.append(
            f"  {name}/u = ({' '.join(f'{c:.6g}' for c in tf['num'])}) / ({' '.join(f'{c:.6g}' for c in tf['den'])})"
            "  (coefficients, highest power of s first)"
        )
    lines.append(f"  det [b, Ab, A^2 b, A^3 b] at upright = {data['det_upright']:.6g}")
    dets = [d["det"] for d in data["det_along_manifold"] if d["det"] is not None]
    if dets:
        lines.append(
            f"  along the manifold ({len(data['det_along_manifold'])} points): det in [{min(dets):.6g}, {max(dets):.6g}]"
        )
    crossings = data["uncontrollable_near"]
    lines.append(
        "  linearization uncontrollable near: " + ", ".join(f"{v:.6g}" for v in crossings)
        if crossings
        else "  no sign change of det along the sampled manifold"
    )
    return "\n".join(lines)


def _exact_check_text(data: dict) -> str:
    s = data["sampling"]
    lines = [
        f"{data['system']}: involutivity test of Section 3.2 about upright {tuple(data['upright'])} "
        f"(states {', '.join(data['states'])})",
        f"  convention: {data['bracket_convention']}",
        f"  rank condition (i): det [g, ad_f g, ad_f^2 g, ad_f^3 g] at upright = {data['rank_det_upright']:.6g} "
        f"(relative {data['rank_det_rel_upright']:.3g}): rank {data['rank_upright']}",
    ]
    if data["involutive"] is None:
        lines.append("  condition (i) fails at upright, so condition (ii) is not evaluated")
        lines.append("  exactly feedback-linearizable about upright: no")
        return "\n".join(lines)
    for lab, text in data["determinants"].items():
        symbolic = data["symbolic"][lab]
        lines.append(f"  {lab} = {text}" + (f" = {_math(symbolic)}" if symbolic is not None else ""))
    lines.append(
        f"  evaluated at upright and {s['count']} seeded states within {s['radius']:g} of it (seed {s['seed']}), "
        f"{s['dps']} and {s['dps'] + 30} digits:"
    )
    for p in data["points"]:
        vals = "  ".join(f"{lab} = {p[lab + '_rel']:+.3e} ({p['verdict'][lab]})" for lab in data["determinants"])
        lines.append(f"    x = ({', '.join(f'{v:.4g}' for v in p['x'])}): {vals}")
    big = data["largest"]
    lines.append(
        f"  involution condition (ii): {'holds' if data['involutive'] else 'fails'}; largest relative determinant "
        f"{big['determinant']} = {big['relative']:.3g} at x = ({', '.join(f'{v:.4g}' for v in big['x'])})"
    )
    lines.append(f"  exactly feedback-linearizable about upright: {'yes' if data['linearizable'] else 'no'}")
    return "\n".join(lines)


def _output_text(data: dict) -> str:
    co = data["coordinates"]
    lines = [
        f"{data['system']}: artificial output h = x1 + c2 x2 + c3 x3 + c4 x4 of eq. (14) along the manifold",
        f"  coordinates: x1 = {co['x1']}, x2 = {co['x2']}, x3 = {co['x3']}, x4 = {co['x4']}",
        f"  {'x1':>12} {'c2':>12} {'c3':>12} {'c4':>12}",
    ]
    points = data["points"]
    step = max(1, (len(points) - 1) // 12)
    for q in points[::step]:
        c = q["c"]
        cells = " ".join(f"{_g(v):>12}" for v in c[1:]) if c is not None else "  (no solution)"
        lines.append(f"  {_g(q['parameter']):>12} {cells}")
    missing = data["not_solvable"]
    if missing:
        where = ", ".join(f"{q['parameter']:.6g}" for q in missing)
        lines.append(
            f"  eq. (14) has no solution at x1 = {where} ({len(missing)} of {len(points)} samples): "
            f"{missing[0]['reason']}"
        )
    else:
        lines.append(f"  eq. (14) is solvable at all {len(points)} samples")
    up = data["upright"]
    if up["c"] is None:
        lines.append(f"  at upright x1 = {up['parameter']:.6g}: no solution ({up['reason']})")
    else:
        lines.append(
            f"  at upright x1 = {up['parameter']:.6g}: c = [{', '.join(f'{v:.6g}' for v in up['c'])}], "
            f"c A^k b (k = 0..3) = [{', '.join(f'{v:.3g}' for v in up['markov'])}], relative degree "
            f"{up['relative_degree'] if up['relative_degree'] is not None else 'undefined (c A^k b = 0 for all k)'}"
        )
    return "\n".join(lines)


def _controller_names(controller: str | None) -> list[str]:
    from acrobotctl.model.generic_control import CONTROLLERS

    if controller is None or controller.strip() == "all":
        return list(CONTROLLERS)
    names = [n.strip() for n in controller.split(",") if n.strip()]
    bad = [n for n in names if n not in CONTROLLERS]
    if bad or not names:
        raise ConfigError(
            f"--controller: {', '.join(bad) or controller!r} is not a controller of a system file "
            f"(choose from {', '.join(CONTROLLERS)}, or all)"
        )
    return names


def _design(path: Path, poles: str | None):
    from acrobotctl.model import generic_control
    from acrobotctl.model.lagrangian import load_system
    from acrobotctl.options import Invalid
    from acrobotctl.options import poles as check_poles

    try:
        wanted = check_poles(poles) if poles is not None else [[-3.5, 0.0]] * 4
    except Invalid as exc:
        raise ConfigError(f"--poles: {exc}") from None
    system = load_system(path)
    return system, generic_control.design(system, wanted)


def run_system_synthesize(path: Path, as_json: bool, poles: str | None, sets, refused: dict) -> None:
    """Print the three controllers of a system file: design interval, gains and the pole check at upright.

    Raises
    ------
    ConfigError
        For an option that does not apply, bad poles, or a system file that fails validation.
    StageError
        Where the method does not apply, or a controller's closed loop does not have the poles asked for.
    """
    from acrobotctl.errors import StageError
    from acrobotctl.model.controllers import format_complex
    from acrobotctl.report.errata import reader_number  # exact values exactly (K1 = 150.0625)

    given = [name for name, value in refused.items() if value is not None] + (["--set"] if sets else [])
    if given:
        raise ConfigError(f"{', '.join(given)}: does not apply to a Lagrangian system file ({path})")
    system, d = _design(path, poles)
    data = {
        "system": system.name,
        "coordinates": _coordinates(system),
        "domain": list(d.domain),
        "poles": [format_complex(p) for p in d.poles],
        "gains": d.gains,
        "controllers": {name: c.drops for name, c in d.controllers.items()},
        "checks": [
            {"id": c["id"], "ok": c["ok"], "text": c["text"], "charpoly_error": c["charpoly_error"]} for c in d.checks
        ],
    }
    if as_json:
        sys.stdout.write(json.dumps(data, indent=1, allow_nan=False) + "\n")
    else:
        from acrobotctl.cli.common import wrap_lines

        m = system.manifold.parameter
        lines = [
            f"{system.name}: the controllers of Section 5, designed on {m} in [{d.domain[0]:.6g}, {d.domain[1]:.6g}]",
            f"  poles {', '.join(data['poles'])}: "
            + ", ".join(f"{k} = {reader_number(v)}" for k, v in d.gains.items()),
        ]
        for name, drops in data["controllers"].items():
            lines.append(f"  {name}: {drops}")
        for c in d.checks:
            lines.append(f"  {'✓' if c['ok'] else '✗'} {c['id']}: {c['text']}")
        sys.stdout.write(wrap_lines("\n".join(lines)) + "\n")
    failed = [c["id"] for c in d.checks if not c["ok"]]
    if failed:
        raise StageError(
            f"synthesize: the closed loop at upright does not have the poles asked for ({', '.join(failed)})"
        )


def _max_abs(values) -> str:
    import numpy as np

    finite = np.asarray(values, dtype=float)[np.isfinite(values)]
    return f"{np.max(np.abs(finite)):.4g}" if finite.size else "undefined"


def _coordinates(system) -> dict:
    m = system.manifold
    p, o = str(m.parameter), str(m.other)
    return {"x1": p, "x2": f"{o} - {o}_e({p})", "x3": f"{p}_dot", "x4": f"{o}_dot - d{o}_e/d{p} {p}_dot"}


def _floats(text: str, n: int, what: str) -> list[float]:
    import math

    items = [v.strip() for v in text.split(",")]
    if len(items) != n:
        raise ConfigError(f"{what}: must be {n} comma-separated numbers; got {len(items)}")
    try:
        values = [float(v) for v in items]
    except ValueError:
        raise ConfigError(f"{what}: cannot read {text!r} as {n} numbers") from None
    if not all(math.isfinite(v) and abs(v) <= 1e3 for v in values):
        raise ConfigError(f"{what}: every value must be finite and at most 1000 in size")
    return values


def run_system_simulate(path: Path, as_json: bool, controller, x0, t_final, dt, reference, poles, sets, refused):
    """Run the controllers of a system file from x0 (default 0.2 off upright in the manifold parameter).

    Raises
    ------
    ConfigError
        For an option that does not apply or a bad value.
    StageError
        Where the method does not apply, or a run diverges or leaves the design interval.
    """
    import math

    from acrobotctl.errors import StageError
    from acrobotctl.model import generic_control
    from acrobotctl.options import MAX_T_FINAL

    given = [name for name, value in refused.items() if value is not None] + (["--set"] if sets else [])
    if given:
        raise ConfigError(f"{', '.join(given)}: does not apply to a Lagrangian system file ({path})")
    names = _controller_names(controller)
    start = _floats(x0, 4, "--x0") if x0 is not None else None
    t_final = 10.0 if t_final is None else t_final
    dt = 0.02 if dt is None else dt
    if not (math.isfinite(t_final) and 0 < t_final <= MAX_T_FINAL):
        raise ConfigError(f"--t-final: {t_final:g} s must be positive and at most {MAX_T_FINAL:g} s")
    if not (math.isfinite(dt) and 0 < dt <= t_final and t_final / dt <= 1e6):
        raise ConfigError(f"--dt: {dt:g} s must be positive, at most --t-final and give at most 10^6 samples")
    amplitude, omega, offset = reference
    system, d = _design(path, poles)
    k = system.q.index(system.manifold.parameter)
    ref = (
        amplitude or 0.0,
        omega or 0.0,
        float(system.spec.upright[k]) if offset is None else offset,
    )
    runs = {}
    for name in names:
        run = generic_control.simulate(system, d, name, x0=start, t_final=t_final, dt=dt, ref=ref)
        runs[name] = run
    if as_json:
        out = {
            "system": system.name,
            "x0": list(map(float, runs[names[0]]["x"][:, 0])),
            "reference": {"amplitude": ref[0], "omega": ref[1], "offset": ref[2]},
            "runs": {
                n: {
                    "status": r["status"],
                    "t_end": r["t_end"],
                    "t": r["t"].tolist(),
                    "x": [[float(v) if math.isfinite(v) else None for v in row] for row in r["x"]],
                    "u": [float(v) if math.isfinite(v) else None for v in r["u"]],
                }
                for n, r in runs.items()
            },
        }
        sys.stdout.write(json.dumps(out, allow_nan=False) + "\n")
    else:
        from acrobotctl.cli.common import wrap_lines

        x_start = runs[names[0]]["x"][:, 0]
        lines = [
            f"{system.name}: closed-loop runs from x0 = ({', '.join(f'{v:.6g}' for v in x_start)}), "
            + (f"y_d = {ref[0]:g} sin({ref[1]:g} t) + {ref[2]:g}" if ref[0] else f"regulation to x1 = {ref[2]:g}")
            + f", {t_final:g} s"
        ]
        for n, r in runs.items():
            final = r["x"][:, -1]
            lines.append(
                f"  {n}: {r['status']} at t = {r['t_end']:.4g} s; final state "
                f"({', '.join(f'{v:.3g}' for v in final)}), max |u| = {_max_abs(r['u'])}"
            )
        sys.stdout.write(wrap_lines("\n".join(lines)) + "\n")
    bad = [f"{n} {r['status']} at t = {r['t_end']:.4g} s" for n, r in runs.items() if r["status"] != "ok"]
    if bad:
        raise StageError(f"simulate: {'; '.join(bad)}")


MAX_ROA_GRID = 101


def run_system_roa(path: Path, as_json: bool, controller, grid, window, method, quiet: bool, sets, refused) -> None:
    """The region of attraction of upright (slice q' = 0) of a system file's controllers on a grid.

    Raises
    ------
    ConfigError
        For an option that does not apply or a bad value.
    StageError
        Where the method does not apply.
    """
    import numpy as np

    from acrobotctl.cli.common import err
    from acrobotctl.model import generic_control

    given = [name for name, value in refused.items() if value is not None] + (["--set"] if sets else [])
    if method is not None and method != "grid":
        given.append(f"--method {method} (a system file has the grid method only)")
    if given:
        raise ConfigError(f"{', '.join(given)}: does not apply to a Lagrangian system file ({path})")
    names = _controller_names(controller)
    points = 21
    if grid is not None:
        try:
            points = int(grid)
        except ValueError:
            raise ConfigError(f"--grid: cannot read {grid!r} as a whole number") from None
        if not 2 <= points <= MAX_ROA_GRID:
            raise ConfigError(f"--grid: {points} must be in [2, {MAX_ROA_GRID}]")
    box = _floats(window, 4, "--window") if window is not None else None
    if box is not None and not (box[0] < box[1] and box[2] < box[3]):
        raise ConfigError("--window: must be Q1MIN,Q1MAX,Q2MIN,Q2MAX with each minimum below its maximum")
    system, d = _design(path, None)
    box = box or list(generic_control.default_window(system))
    results = {}
    for name in names:
        if not quiet:
            err(f"roa {system.name}: {name} ({points} x {points} runs of {generic_control.HORIZON:g} s, twice)")
        results[name] = generic_control.roa_grid(system, d, name, window=box, points=points)
    q1, q2 = system.spec.coordinates
    if as_json:
        out = {
            "system": system.name,
            "window": {f"{q1}_min": box[0], f"{q1}_max": box[1], f"{q2}_min": box[2], f"{q2}_max": box[3]},
            "grid": points,
            "criterion": f"{generic_control.HORIZON:g} s; diverged when a coordinate leaves upright by "
            f"{generic_control.GUARD:g} or the law is undefined; converged within {generic_control.CONVERGED_TOL:g} "
            "of upright at the end; a point whose class changes at half the step is undecided",
            "controllers": {
                n: {
                    "area": r["area"],
                    "counts": r["counts"],
                    "step": r["step"],
                    "step_changed": r["step_changed"],
                    "status": np.asarray(r["status"]).tolist(),
                }
                for n, r in results.items()
            },
        }
        sys.stdout.write(json.dumps(out, allow_nan=False) + "\n")
        return
    from acrobotctl.cli.common import wrap_lines

    lines = [
        f"{system.name}: region of attraction of upright ({q1}_dot = {q2}_dot = 0), {points} x {points} grid "
        f"over {q1} in [{box[0]:g}, {box[1]:g}], {q2} in [{box[2]:g}, {box[3]:g}]"
    ]
    for n, r in results.items():
        c = r["counts"]
        lines.append(
            f"  {n}: area {r['area']:.4g} ({c['converged']} converged, {c['undecided']} undecided, "
            f"{c['diverged']} diverged; {r['step_changed']} changed class at half the step)"
        )
    sys.stdout.write(wrap_lines("\n".join(lines)) + "\n")


def report_folder_name(name: str) -> str:
    """The default report folder's name for a system: its name, with ``-system`` appended when a shipped
    parameter set has that name (reports/balanced and reports/ucb are the acrobot reports, never replaced by a
    system's)."""
    from acrobotctl.config import available_params

    return f"{name}-system" if name in available_params() else name


def run_system_report(
    path: Path, *, out: Path | None, formats: str | None, results: Path, force: bool, quiet: bool, sets
) -> None:
    """``report`` for a system file: write reports/<system name>/ (or ``out``) and print the documents' paths.

    Parameters
    ----------
    path : Path
        The system file.
    out : Path or None
        ``--out``; None means ``reports/<system name>/``.
    formats : str or None
        ``--format`` (comma-separated html, pdf); None means both.
    results : Path
        ``--results``: nothing is cached for a system file; only checked not to overlap the report folder.
    force : bool
        ``--force``: no effect (nothing is cached); noted on stderr.
    quiet : bool
        No progress messages on stderr.
    sets : list of str or None
        ``--set``: refused (its options are the acrobot pipeline's).

    Raises
    ------
    ConfigError
        For ``--set``, an unknown format, a refused output folder or an invalid system file (exit 2).
    typer.Exit
        With 0 when every summary was computed, 3 when one failed (the report is still written, with the reason
        in its section).
    """
    import typer

    from acrobotctl.cli.common import err
    from acrobotctl.errors import EXIT_OK, EXIT_STAGE
    from acrobotctl.model.lagrangian import load_system
    from acrobotctl.report.build import check_out
    from acrobotctl.report.system_report import FORMATS, build_system_report, check_formats

    if sets:
        raise ConfigError(
            f"--set: does not apply to a Lagrangian system file ({path}); its report has no stage options"
        )
    fmt = check_formats(FORMATS if formats is None else [f.strip() for f in formats.split(",") if f.strip()])
    if out is not None:
        check_out(out, results)  # refused before the system is derived (again before writing)
    log = (lambda m: None) if quiet else err
    if force and not quiet:
        err("note: --force has no effect for a system file (nothing is cached; every summary is computed)")
    system = load_system(path)
    folder = out if out is not None else Path("reports") / report_folder_name(system.name)
    result = build_system_report(system, out=folder, formats=fmt, log=log, results=results)
    if not quiet:
        wrote = ", ".join(f"report.{f}" for f in result.formats)
        err(f"wrote {result.out}/ ({wrote + '; ' if wrote else ''}{len(result.figures)} figures)")
    for doc in result.documents:
        if doc.is_file():
            typer.echo(str(doc))
    if result.failed:
        for name, why in result.failed.items():
            err(f"error: {system.name}/{name}: {why}")
        raise typer.Exit(EXIT_STAGE)
    raise typer.Exit(EXIT_OK)
