"""python-control interop and the A, B, C, D export.

Expected values: the upright linearization is checked against ``reference_acrobot`` (an independent numpy
model, central differences); at another point of the manifold against the same model with the trim torque
u_e = -e sin(theta1 + theta2) (memo, Section 3.1: G_2 at rest), derived in the test; C at the upright point
against the synthesize stage's c0 (the output's gradient computed symbolically there).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from acrobotctl.errors import ConfigError
from tests.unit import reference_acrobot as ref_model

control = pytest.importorskip("control")


def _beta(p, x1):
    k = ref_model.coefficients(p)
    return math.atan2(k["e"] * math.sin(x1), k["d"] + k["e"] * math.cos(x1))


@pytest.mark.parametrize("name, x1", [("balanced", 0.0), ("ucb", 0.0), ("ucb", 0.7), ("balanced", -1.2)])
def test_statespace_is_the_linearization_with_trim(name, x1):
    from acrobotctl import api
    from acrobotctl.config import load_params

    p = load_params(name)
    sys = api.statespace(name, x1=x1)
    assert isinstance(sys, control.StateSpace)
    x_e = np.array([-_beta(p, x1), x1, 0.0, 0.0])
    u_e = -ref_model.coefficients(p)["e"] * math.sin(x_e[0] + x_e[1])
    assert np.max(np.abs(ref_model.xdot(p, x_e, u_e))) < 1e-9  # it is an equilibrium with that torque
    A, b = ref_model.jacobian(p, x_e, u_e)
    assert np.allclose(sys.A, A, rtol=1e-6, atol=1e-6)
    assert np.allclose(sys.B.ravel(), b, rtol=1e-9, atol=1e-12)
    assert sys.state_labels == ["theta1", "theta2", "theta1dot", "theta2dot"]
    assert sys.input_labels == ["tau"] and sys.output_labels == ["y"]
    # Section 3.1: the linearization is controllable along the manifold (away from the ends)
    assert abs(np.linalg.det(control.ctrb(sys.A, sys.B))) > 1e-6


def test_statespace_output_is_the_synthesize_c0(stage_artifact):
    from acrobotctl import api

    c0 = stage_artifact("ucb", "synthesize")["linearization"]["c0"]
    assert np.allclose(api.statespace("ucb").C.ravel(), c0, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("x1", [float("nan"), 4.0, True, "0"])
def test_statespace_refuses_a_bad_point(x1):
    from acrobotctl import api

    with pytest.raises(ConfigError):
        api.statespace("balanced", x1=x1)


@pytest.mark.parametrize("suffix", [".npz", ".mat"])
def test_export_writes_the_upright_linearization(cli, tmp_path, suffix, balanced):
    out = tmp_path / f"lin{suffix}"
    r = cli("controllability", "--params", "balanced", "--export-mat", str(out))
    assert r.exit_code == 0, r.stderr
    if suffix == ".npz":
        data = dict(np.load(out, allow_pickle=False))
    else:
        import scipy.io

        data = scipy.io.loadmat(out)
    A, b = ref_model.jacobian(balanced, np.zeros(4), 0.0)
    assert np.allclose(data["A"], A, atol=1e-6) and np.allclose(np.ravel(data["B"]), b, atol=1e-12)
    assert np.shape(data["C"]) == (1, 4) and np.allclose(data["D"], 0)
    # A second export to the same path replaces our own file.
    assert cli("controllability", "--params", "balanced", "--export-mat", str(out)).exit_code == 0


@pytest.mark.parametrize(
    "name, content, words",
    [
        ("notes.npz", b"my own notes", "did not write"),
        ("data.mat", b"MATLAB 5.0 MAT-file, but not really", "did not write"),
        ("table.csv", None, "must end in .npz or .mat"),
        ("missing/lin.npz", None, "does not exist"),
    ],
)
def test_export_never_overwrites_a_users_file(cli, tmp_path, name, content, words):
    out = tmp_path / name
    if content is not None:
        out.write_bytes(content)
    r = cli("controllability", "--params", "balanced", "--export-mat", str(out))
    assert r.exit_code == 2 and words in r.stderr and "Traceback" not in r.stderr
    if content is not None:
        assert out.read_bytes() == content
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".tmp")]


def test_export_refuses_a_users_npz_with_other_arrays(cli, tmp_path):
    out = tmp_path / "mine.npz"
    np.savez(out, A=np.eye(2))
    before = out.read_bytes()
    r = cli("controllability", "--params", "balanced", "--export-mat", str(out))
    assert r.exit_code == 2 and out.read_bytes() == before
