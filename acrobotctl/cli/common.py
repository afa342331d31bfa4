"""Shared CLI plumbing: common options, error handling, running one stage and printing it.

Imports stay light here (no sympy, no matplotlib): `acrobotctl --help` must be fast.
"""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path
from typing import Callable, Optional

import typer

from acrobotctl.errors import EXIT_INTERRUPTED, EXIT_TERMINATED, EXIT_USAGE, AcrobotctlError, Terminated


def folder_arg(value) -> "Path | str":
    """A folder option: a Path, or "" when the text is empty (refused by handle_errors: Path("") would be the
    current folder, and an empty --results would silently write ./<params-name>/).

    Parameters
    ----------
    value : Path or str
        The option's value as typer passes it.

    Returns
    -------
    Path or str
        ``value`` as a Path, or ``""`` when its text is empty or only whitespace.
    """
    if isinstance(value, Path):
        return value
    return Path(value) if str(value).strip() else ""


ParamsOpt = typer.Option(
    "balanced",
    "--params",
    "-p",
    metavar="NAME|FILE",
    help="Parameter set: balanced, ucb, or a path to a YAML file; every command but roa also takes a Lagrangian "
    "system (pendubot, cart-pole, ... in systems/, or a system file).",
)
ResultsOpt = typer.Option(
    Path("results"),
    "--results",
    parser=folder_arg,
    metavar="DIR",
    help="Results directory (artifacts go to RESULTS/<params-name>/).",
)
ForceOpt = typer.Option(
    False,
    "--force",
    help="Recompute this command's stage even if its stored artifact is fresh "
    "(its upstream stages are still reused when fresh).",
)
JsonOpt = typer.Option(False, "--json", help="Print the artifact as JSON on stdout instead of a summary.")
QuietOpt = typer.Option(False, "--quiet", "-q", help="No progress or cache messages on stderr.")
SetOpt = typer.Option(
    None,
    "--set",
    metavar="STAGE.KEY=VALUE",
    help="Set an option of any stage (repeatable; VALUE is YAML), e.g. --set roa.grid=41. "
    "Precedence: the command's own flags, then --set, then the parameter file's "
    "section, then the default.",
)


def err(msg: str) -> None:
    """Print a message on stderr.

    Parameters
    ----------
    msg : str
        The line to print (a newline is appended).
    """
    typer.echo(msg, err=True)


def handle_errors(fn: Callable) -> Callable:
    """Turn AcrobotctlError into 'error: ...' on stderr and its exit code; Ctrl-C into exit 130, SIGTERM
    into exit 143 (both unwind normally, so every temporary file and folder is removed).

    Parameters
    ----------
    fn : callable
        A command function; its ``results`` and ``out`` keyword arguments, when ``""``, are refused.

    Returns
    -------
    callable
        ``fn`` wrapped; it raises ``typer.Exit`` with ``EXIT_USAGE`` for an empty folder option, the error's
        ``exit_code`` for an AcrobotctlError, ``EXIT_INTERRUPTED`` (130) on Ctrl-C and ``EXIT_TERMINATED`` (143)
        on SIGTERM.
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        for name in ("results", "out"):
            if isinstance(kwargs.get(name), str):  # folder_arg's "" (an empty folder option)
                err(f"error: --{name}: must not be empty; give a folder, e.g. --{name} {name}")
                raise typer.Exit(EXIT_USAGE)
        previous = _catch_sigterm()
        try:
            return fn(*args, **kwargs)
        except AcrobotctlError as exc:
            problems = getattr(exc, "problems", None)
            if problems and len(problems) > 1:
                for line in problems:
                    err(f"error: {line}")
            else:
                err(f"error: {exc}")
            raise typer.Exit(exc.exit_code) from None
        except Terminated:
            err("terminated (SIGTERM): stopped cleanly; no partial artifact or report was written")
            raise typer.Exit(EXIT_TERMINATED) from None
        except KeyboardInterrupt:
            err("interrupted: stopped cleanly; no partial artifact was written")
            raise typer.Exit(EXIT_INTERRUPTED) from None
        finally:
            _restore_sigterm(previous)

    return wrapper


def _importing(frame) -> bool:
    """Whether the main thread is inside an import (importlib's frames are on its stack)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _on_sigterm(signum, frame):
    # An exception raised inside a module's import can leave a C extension half-initialised (an
    # ImportError, then a crash when the interpreter finalises): wait until the import is over, by sending
    # the signal again shortly, and only then unwind.
    if _importing(frame):
        import os
        import signal
        import threading

        timer = threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGTERM))
        timer.daemon = True
        timer.start()
        return
    raise Terminated()


def _catch_sigterm():
    """Handle SIGTERM like SIGINT while a command runs (main thread only; returns the previous handler)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "SIGTERM"):
        return None
    try:
        return signal.signal(signal.SIGTERM, _on_sigterm)
    except (ValueError, OSError):
        return None


def _restore_sigterm(previous) -> None:
    if previous is None:
        return
    import signal

    try:
        signal.signal(signal.SIGTERM, previous)
    except (ValueError, OSError):
        pass


def make_config(params_spec: str, sets: list[str] | None = None, flags: dict | None = None, quiet: bool = False):
    """The parameter set and every stage's options: flags > --set > the file's sections > defaults.

    Parameters
    ----------
    params_spec : str
        A shipped parameter set's name (``balanced``, ``ucb``) or the path to a YAML file.
    sets : list of str, optional
        ``--set`` assignments, each ``STAGE.KEY=VALUE`` (VALUE is YAML); None means none.
    flags : dict, optional
        The command's own flags, ``{stage: {key: value}}``; None means none.
    quiet : bool, default False
        If True, do not note on stderr that a file is not the shipped set its results are named after.

    Returns
    -------
    Config
        The loaded parameters (``.params``) and every stage's resolved options.

    Raises
    ------
    ConfigError
        If the parameter set cannot be found, read or validated, or an option is invalid.
    """
    from acrobotctl.config import load_params, params_name_for
    from acrobotctl.options import resolve

    config = resolve(load_params(params_spec), sets=sets or (), flags=flags or {})
    p = config.params
    if not quiet and p.name != params_name_for(Path(p.source)):
        err(
            f"note: {p.source} is not the shipped set '{params_name_for(Path(p.source))}'; its results and report "
            f"folders are named '{p.name}'"
        )
    return config


def make_runner(
    params_spec: str, results: Path, force: bool, quiet: bool, sets: list[str] | None = None, flags: dict | None = None
):
    """A Runner for the resolved configuration, storing artifacts under ``results/<params-name>/``.

    Parameters
    ----------
    params_spec : str
        A shipped parameter set's name or the path to a YAML file.
    results : Path
        The results directory.
    force : bool
        If True, recompute the requested stage even when its stored artifact is fresh.
    quiet : bool
        If True, log no progress or cache messages (and no parameter-file note) on stderr.
    sets : list of str, optional
        ``--set`` assignments, each ``STAGE.KEY=VALUE``; None means none.
    flags : dict, optional
        The command's own flags, ``{stage: {key: value}}``; None means none.

    Returns
    -------
    Runner
        The runner; its log writes to stderr unless ``quiet``.

    Raises
    ------
    ConfigError
        If the configuration is invalid (see `make_config`).
    """
    from acrobotctl.pipeline import Runner, Store

    config = make_config(params_spec, sets, flags, quiet)
    log = (lambda m: None) if quiet else err
    return Runner(config=config, store=Store(Path(results), config.params.name), force=force, log=log)


def print_artifact(artifact, as_json: bool, summarize: Optional[Callable] = None) -> None:
    """Print an artifact on stdout, as JSON or as its summary.

    Parameters
    ----------
    artifact : Artifact
        The artifact to print.
    as_json : bool
        If True, print ``artifact.to_dict()`` as JSON (NaN and infinities are refused).
    summarize : callable, optional
        ``summarize(artifact) -> str``, the stage's summary, printed with long lines wrapped by
        `wrap_lines`; None prints JSON.
    """
    if as_json or summarize is None:
        sys.stdout.write(json.dumps(artifact.to_dict(), indent=1, allow_nan=False) + "\n")
    else:
        sys.stdout.write(wrap_lines(summarize(artifact).rstrip("\n")) + "\n")


def wrap_lines(text: str, width: int = 100) -> str:
    """Lines longer than ``width`` wrapped at spaces, continued with four more spaces of indent.

    Parameters
    ----------
    text : str
        The text, possibly several lines.
    width : int, default 100
        The longest line kept as is, in characters.

    Returns
    -------
    str
        The text with its long lines wrapped (each keeps its own leading indent), without a final newline.
    """
    import textwrap

    out = []
    for line in text.splitlines():
        if len(line) <= width:
            out.append(line)
            continue
        indent = line[: len(line) - len(line.lstrip())]
        out += textwrap.wrap(
            line.strip(), width=width, initial_indent=indent, subsequent_indent=indent + "    ", break_on_hyphens=False
        )
    return "\n".join(out)


def run_stage_command(
    stage: str,
    params_spec: str,
    results: Path,
    force: bool,
    as_json: bool,
    quiet: bool,
    sets: list[str] | None = None,
    flags: dict | None = None,
):
    """Resolve the configuration, run one stage (and what it needs) and print its artifact.

    Parameters
    ----------
    stage : str
        The stage's name in the stage registry.
    params_spec : str
        A shipped parameter set's name or the path to a YAML file.
    results : Path
        The results directory.
    force : bool
        If True, recompute this stage even when its stored artifact is fresh (upstream stages are reused when
        fresh).
    as_json : bool
        If True, print the artifact as JSON instead of the stage's summary.
    quiet : bool
        If True, no progress or cache messages on stderr.
    sets : list of str, optional
        ``--set`` assignments, each ``STAGE.KEY=VALUE``; None means none.
    flags : dict, optional
        This stage's own flags, ``{key: value}``; None means none.

    Returns
    -------
    Artifact
        The stage's artifact.

    Raises
    ------
    AcrobotctlError
        If the configuration is invalid or a stage fails.
    """
    from acrobotctl.pipeline import stage as stage_row

    runner = make_runner(params_spec, results, force, quiet, sets, {stage: flags or {}})
    artifact = runner.run(stage)
    print_artifact(artifact, as_json, stage_row(stage).summarize)
    return artifact
