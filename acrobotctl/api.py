"""The Python interface, for notebooks and scripts: the same configuration, stages and cache as the CLI.

Examples
--------
>>> from acrobotctl import api
>>> p = api.load("ucb", overrides={"roa.grid": 41})      # doctest: +SKIP
>>> lin = api.run("controllability", p, results="results")  # doctest: +SKIP
>>> lin.A == lin.to_dict()["A"]                          # doctest: +SKIP
True

``api.run`` returns the typed artifact the CLI would write (``acrobotctl controllability --params ucb
--set roa.grid=41``), from the same results folder: a fresh artifact is read, not recomputed.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping

from acrobotctl.artifacts import Artifact
from acrobotctl.options import Config

__all__ = ["load", "run", "stages", "statespace", "load_system", "systems", "design", "Config", "Artifact"]


def load(params: str = "balanced", overrides: Mapping[str, Any] | None = None, **flags: Any) -> Config:
    """A parameter set with the options of every stage resolved.

    Parameters
    ----------
    params : str
        A shipped set (``"balanced"``, ``"ucb"``) or the path of a YAML parameter file.
    overrides : mapping of str to value, optional
        ``{"STAGE.KEY": value}``, as ``--set STAGE.KEY=VALUE`` on the command line (the value as a
        Python object, not YAML text). They take precedence over the file's stage sections.

    Returns
    -------
    Config
        The parameter set and every stage's options; invalid options raise
        :class:`~acrobotctl.errors.ConfigError` listing every problem.
    """
    from acrobotctl.config import load_params
    from acrobotctl.errors import ConfigError
    from acrobotctl.options import OPTIONS, resolve

    config = resolve(load_params(params), flags={})
    problems = []
    by_stage: dict[str, dict[str, Any]] = {}
    for name, value in (overrides or {}).items():
        stage, dot, key = str(name).partition(".")
        if not dot or stage not in OPTIONS:
            problems.append(f"override {name!r}: must be 'STAGE.KEY' with STAGE one of {', '.join(OPTIONS)}")
            continue
        by_stage.setdefault(stage, {})[key] = value
    if problems:
        raise ConfigError(problems[0] if len(problems) == 1 else f"{len(problems)} problems in overrides", problems)
    for stage, changes in by_stage.items():
        config = config.with_options(stage, **changes)
    return config


def run(
    stage: str,
    config: Config | str,
    *,
    results: str | Path = "results",
    force: bool = False,
    log: Callable[[str], None] | None = None,
    **options: Any,
) -> Artifact:
    """Run one stage (and what it needs) with caching, exactly as the command line does.

    Parameters
    ----------
    stage : str
        A stage name: ``equilibrium``, ``controllability``, ``exact-check``, ``output``,
        ``synthesize``, ``simulate``, ``roa``.
    config : Config or str
        From :func:`load`, or a parameter-set name or path (then every option has its default or
        the file's value).
    results : str or Path, optional
        The results folder (default ``results``, as the CLI).
    force : bool, optional
        Recompute this stage even when a fresh artifact is stored.
    log : callable, optional
        Receives the cache and progress messages (the CLI prints them on stderr).
    **options
        Options of this stage for this run only (e.g. ``scenario="tracking"`` for ``simulate``).

    Returns
    -------
    Artifact
        The stage's typed artifact (for example :class:`~acrobotctl.artifact_types.Linearization`);
        ``to_dict()`` is what ``--json`` prints.
    """
    from acrobotctl.pipeline import Runner, Store

    if isinstance(config, str):
        config = load(config)
    runner = Runner(
        config=config, store=Store(Path(results), config.params.name), force=force, log=log or (lambda message: None)
    )
    return runner.run(stage, options or None)


def stages() -> list[tuple[str, str]]:
    """(name, summary) of every stage, in pipeline order."""
    from acrobotctl.pipeline import STAGES

    return [(s.name, s.summary) for s in STAGES.values()]


def statespace(config: Config | str = "balanced", x1: float = 0.0):
    """The linearization at a point of the inverted equilibrium manifold as a python-control system.

    Parameters
    ----------
    config : Config or str
        From :func:`load`, or a parameter-set name or path.
    x1 : float, optional
        The manifold parameter theta2 (rad): the operating point is x_e = (-beta(x1), x1, 0, 0) with
        the torque u_e that holds it. Default 0, the upright point.

    Returns
    -------
    control.StateSpace
        x' = A x + B u, y = C x + D u in deviations from (x_e, u_e): states ``theta1, theta2,
        theta1dot, theta2dot`` (rad, rad/s), input ``tau`` (N m), output ``y``, the artificial output
        h of Section 4.3. A keeps the trim term u_e dg/dx (Section 3.1).

    Raises
    ------
    ImportError
        When python-control is not installed (``pip install 'acrobotctl[control]'``).

    Examples
    --------
    >>> import control                                   # doctest: +SKIP
    >>> sys = api.statespace("ucb", x1=0.5)              # doctest: +SKIP
    >>> control.poles(sys)                               # doctest: +SKIP
    """
    import math

    try:
        import control
    except ImportError:
        raise ImportError(
            "api.statespace needs python-control: pip install 'acrobotctl[control]' (or pip install control)"
        ) from None
    from acrobotctl.errors import ConfigError
    from acrobotctl.model.acrobot import STATE_NAMES
    from acrobotctl.model.linearization import linearization_on_manifold

    if isinstance(config, str):
        config = load(config)
    if isinstance(x1, bool) or not isinstance(x1, (int, float)) or not math.isfinite(x1) or abs(x1) > math.pi:
        raise ConfigError(f"x1 = {x1!r} must be a finite angle in [-pi, pi] (rad)")
    lin = linearization_on_manifold(config.params, float(x1))
    return control.ss(
        lin.A,
        lin.B,
        lin.C,
        lin.D,
        states=list(STATE_NAMES),
        inputs=["tau"],
        outputs=["y"],
        name="acrobot_" + config.params.name.replace(".", "_"),  # python-control names have no dots
    )


def load_system(system: str | Path):
    """A 2-DOF, single-input mechanical system from its Lagrangian system file, derived.

    Parameters
    ----------
    system : str or Path
        A shipped system (``"pendubot"``, ``"ball-and-beam"``, ``"cart-pole"``, ``"reaction-wheel"``,
        ``"acrobot-spong"``, ``"acrobot-ucb"``; see :func:`systems`) or the path of a system file
        (``model: lagrangian``; README, "Your own system").

    Returns
    -------
    acrobotctl.model.lagrangian.LagrangianSystem
        ``f``, ``g`` (sympy, x = (q1, q2, q1_dot, q2_dot), input ``u``), ``M``, ``C``, ``G``, ``D``, ``B`` of
        M q'' + C q' + G + D q' = B u; ``linearize()`` (exact A, b at ``upright``), ``transfer_functions()``,
        ``manifold`` (the equilibrium manifold), ``manifold_points(values)``,
        ``controllability_along_manifold(values)``, ``controllability_determinant_on_manifold()`` (closed form),
        ``rhs(x, u)``.

    Raises
    ------
    ConfigError
        Listing every problem of the file (unknown symbols, a kinetic energy that is not a positive definite
        quadratic form in the velocities, no equilibrium at ``upright``, ...).

    Examples
    --------
    >>> sys = api.load_system("pendubot")               # doctest: +SKIP
    >>> A, b = sys.linearize()                          # doctest: +SKIP
    >>> sys.manifold.other_closed_form                  # doctest: +SKIP
    """
    from acrobotctl.model.lagrangian import load_system as _load

    return _load(Path(system) if isinstance(system, Path) else system)


def systems() -> list[str]:
    """The names of the shipped system files (``systems/``)."""
    from acrobotctl.model.lagrangian import available_systems

    return available_systems()


def design(system, poles=(-3.5, -3.5, -3.5, -3.5)):
    """The linear, gain-scheduled and nonlinear controllers of Section 5 for a system file (as ``synthesize``).

    Parameters
    ----------
    system : LagrangianSystem, str or Path
        A derived system (:func:`load_system`), or what :func:`load_system` takes.
    poles : sequence of complex
        The closed-loop poles (the memo's four at -3.5 by default).

    Returns
    -------
    acrobotctl.model.generic_control.GenericDesign
        ``controllers[name].law(t, x, (amplitude, omega, offset))`` for one state or a (4, N) batch,
        ``domain``, ``gains`` and ``checks``; run them with ``generic_control.simulate(system, d, name, x0)``
        and map their regions of attraction with ``generic_control.roa_grid(system, d, name)``.

    Raises
    ------
    StageError
        Where the method does not apply (eq. (14) without a solution at upright).

    Examples
    --------
    >>> from acrobotctl.model import generic_control       # doctest: +SKIP
    >>> sys = api.load_system("cart-pole")                  # doctest: +SKIP
    >>> d = api.design(sys, poles=(-2, -3, -4, -5))         # doctest: +SKIP
    >>> generic_control.simulate(sys, d, "nonlinear", x0=[0, 0.2, 0, 0])["status"]   # doctest: +SKIP
    'ok'
    """
    from acrobotctl.model import generic_control

    if not hasattr(system, "spec"):
        system = load_system(system)
    return generic_control.design(system, poles)
