"""Temporary files and folders of our own, named after the process that made them, and their clean-up.

Every write is atomic (a temporary beside the target, then a rename), so a process killed with SIGKILL
(which no handler can catch) leaves its temporary behind: a ``*.tmp`` file in a results folder, or a
``.<name>.tmp-*`` / ``.<name>.old-*`` folder beside a report. Their names carry the pid of the process
that made them (:func:`tag`); the next run removes those whose process is no longer alive
(:func:`remove_dead`), and only names that match one of our own patterns exactly. A live process's
temporaries are never touched (also when its pid is merely reused by an unrelated process: kept).
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Callable


def tag() -> str:
    """The pid part of a temporary's name."""
    return str(os.getpid())


def pid_alive(pid: int) -> bool:
    """Whether a process with this pid exists (conservative: True whenever it cannot be told).

    Parameters
    ----------
    pid : int
        A process id read from a temporary's name.

    Returns
    -------
    bool
        False only on POSIX, for a positive pid other than our own that signal 0 reports as absent.
    """
    if pid <= 0:
        return True  # never kill(0) or kill(-n): those address process groups
    if pid == os.getpid():
        return True
    if os.name != "posix":
        return True  # no signal 0 outside POSIX: never clean up
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # EPERM: it exists, it is someone else's
        return True
    return True


# Results folder: ".<artifact>.<pid>.XXXXXXXX.tmp" (Store.write; also ".report-stamp.<pid>.XXXXXXXX.tmp" of
# earlier versions).
RESULTS_TMP = re.compile(r"^\.[A-Za-z0-9_.-]+\.(?P<pid>[0-9]{1,10})\.[a-z0-9_]{8}\.tmp$")


def report_tmp_pattern(name: str) -> re.Pattern:
    """Beside a report folder ``name``: ".<name>.tmp-<pid>-XXXXXXXX" and ".<name>.old-<pid>-XXXXXXXX".

    Parameters
    ----------
    name : str
        The report folder's name (matched literally).

    Returns
    -------
    re.Pattern
        With a ``pid`` group.
    """
    return re.compile(rf"^\.{re.escape(name)}\.(?:tmp|old)-(?P<pid>[0-9]{{1,10}})-[a-z0-9_]{{8}}$")


def remove_dead(
    folder: Path, pattern: re.Pattern, *, dirs: bool, log: Callable[[str], None] = lambda m: None
) -> list[Path]:
    """Remove the entries of ``folder`` matching ``pattern`` (files, or folders when ``dirs``) whose pid is dead.

    Symbolic links are never followed nor removed. Errors (a folder we cannot list, an entry another run
    removed first) are ignored: cleaning up is a courtesy, never a reason to fail.

    Parameters
    ----------
    folder : Path
        The folder to scan (not recursively).
    pattern : re.Pattern
        Full-name pattern with a ``pid`` group (``RESULTS_TMP``, ``report_tmp_pattern(name)``).
    dirs : bool
        Remove matching folders (True) or matching regular files (False).
    log : callable
        ``log(message)`` for each entry removed.

    Returns
    -------
    list of Path
        The entries removed.
    """
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        m = pattern.match(entry.name)
        if m is None or pid_alive(int(m.group("pid"))):
            continue
        try:
            if entry.is_symlink():
                continue
            if dirs and entry.is_dir(follow_symlinks=False):
                shutil.rmtree(entry.path)
            elif not dirs and entry.is_file(follow_symlinks=False):
                os.unlink(entry.path)
            else:
                continue
        except OSError:
            continue
        removed.append(Path(entry.path))
        log(f"removed {entry.path} (left by process {m.group('pid')}, which is no longer running)")
    return removed
