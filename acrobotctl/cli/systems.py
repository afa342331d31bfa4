"""``equilibrium`` and ``controllability`` for a Lagrangian system file (``model: lagrangian``).

The generic results (acrobotctl.model.lagrangian) are computed and printed directly; nothing is cached in
the results folder, and every other command refuses a system file (exit 3: it needs the acrobot model of
Table 1). Imports of sympy wait until a system file is actually given, so ``--help`` stays fast.
"""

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
    """Print the generic results of ``stage`` (``equilibrium`` or ``controllability``) for a system file.

    Parameters
    ----------
    stage : str
        ``"equilibrium"`` or ``"controllability"``.
    path : Path
        The system file.
    as_json : bool
        Print the results as JSON instead of a summary.
    sets : list of str or None
        ``--set`` assignments: refused (the stage options are the acrobot pipeline's).
    samples : int or None
        Manifold samples (default 361 for equilibrium, 61 for controllability).
    refused : dict
        ``{option: value}`` of options that apply to the acrobot model only; any given one is refused.

    Raises
    ------
    ConfigError
        For an option that does not apply, or a system file that fails validation.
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
    else:
        data = controllability_summary(system, samples or 61)
        text = _controllability_text(data)
    if as_json:
        sys.stdout.write(json.dumps(data, indent=1, allow_nan=False) + "\n")
    else:
        from acrobotctl.cli.common import wrap_lines

        sys.stdout.write(wrap_lines(text) + "\n")


def _g(value) -> str:
    return "nan" if value is None else f"{value:.6g}"


def _equilibrium_text(data: dict) -> str:
    p, o = data["manifold_parameter"], data["other"]
    closed = data["other_closed_form"]
    lines = [
        f"{data['system']}: equilibrium manifold (q_dot = 0, dV/dq = B u_e), parameterized by {p}",
        f"  source: {data['source']}",
        f"  equation: {data['equation']} = 0",
        f"  {o} = {closed}" if closed is not None else f"  {o}: found numerically, continued from upright",
        f"  u_e = {data['trim']}",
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
