"""The linearization as a file for other tools: A, B, C, D in ``.npz`` (numpy) or ``.mat`` (MATLAB, via scipy).

The file holds ``A`` (4 x 4), ``B`` (4 x 1), ``C`` (1 x 4), ``D`` (1 x 1) in deviations from the operating
point, ``x_e`` and ``u_e`` (the point and its trim torque), ``x1``, ``states`` and ``acrobotctl`` (what wrote
it: tool version and parameter set). It is written atomically (a temporary beside it, then a rename), and an
existing file is replaced only when it is an export of ours: anything else at that path is the user's.
"""

from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from acrobotctl.errors import ConfigError
from acrobotctl.model.linearization import OperatingPointLinearization

FORMATS = (".npz", ".mat")
MARKER = "acrobotctl"  # the variable that says who wrote the file


def export_linearization(path: Path, lin: OperatingPointLinearization, *, params_name: str, version: str) -> Path:
    """Write A, B, C, D of ``lin`` to ``path`` (``.npz`` or ``.mat``, by its suffix).

    Parameters
    ----------
    path : Path
        The file to write; its folder must exist.
    lin : OperatingPointLinearization
        From :func:`acrobotctl.model.linearization.linearization_on_manifold`.
    params_name, version : str
        Recorded in the file's ``acrobotctl`` variable.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ConfigError
        An unknown suffix, a missing folder, a directory at ``path``, or a file there that is not an
        export of ours (never overwritten).
    """
    path = check_target(path)
    suffix = path.suffix.lower()
    data = {
        "A": lin.A,
        "B": lin.B,
        "C": lin.C,
        "D": lin.D,
        "x_e": lin.x_e,
        "u_e": np.array(lin.u_e),
        "x1": np.array(lin.x1),
        "states": np.array(["theta1", "theta2", "theta1dot", "theta2dot"]),
        MARKER: np.array(f"acrobotctl {version}; parameter set {params_name}; x1 = {lin.x1:g} rad"),
    }
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            if suffix == ".npz":
                np.savez(fh, **data)
            else:
                import scipy.io

                scipy.io.savemat(fh, data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def check_target(path: Path) -> Path:
    """``path`` if an export may be written there (checked before any work), else ConfigError (see above).

    Parameters
    ----------
    path : Path
        The export file the user named (``--export-mat``).

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    ConfigError
        If the name does not end in ``.npz`` or ``.mat``, it is a directory, its folder does not exist, or a
        file there was not written by acrobotctl.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ConfigError(f"--export-mat {path}: the file name must end in .npz or .mat")
    if path.is_dir():
        raise ConfigError(f"--export-mat {path}: is a directory")
    if not path.parent.is_dir():
        raise ConfigError(f"--export-mat {path}: folder {path.parent} does not exist")
    if path.exists() and not _is_ours(path, suffix):
        raise ConfigError(f"--export-mat {path}: a file that acrobotctl did not write is there; not overwritten")
    return path


def _is_ours(path: Path, suffix: str) -> bool:
    """Whether the file at ``path`` is an export of ours (has the marker variable); False if unreadable."""
    try:
        if suffix == ".npz":
            if not zipfile.is_zipfile(path):
                return False
            with np.load(path, allow_pickle=False) as z:  # never unpickle what is there
                return MARKER in z.files and str(z[MARKER]).startswith("acrobotctl ")
        import scipy.io

        found = scipy.io.loadmat(path, variable_names=[MARKER])
        return MARKER in found and str(np.asarray(found[MARKER]).ravel()[0]).startswith("acrobotctl ")
    except Exception:  # a file we cannot read as ours is the user's
        return False
