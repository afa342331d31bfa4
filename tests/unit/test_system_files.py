"""Validation of system files (model: lagrangian): every problem at once, one line each naming file and key.

The mechanics checks are exercised with small systems whose answer is known by hand: a pendulum-like
V = k cos(q1) has dV/dq = (-k sin q1, 0), so at upright = (a, 0) it is an equilibrium with u = 0 only at
a = 0, with the constant input u_e = -k sin(a) / B1 when B = (B1, 0), and never when B = (0, 1).
"""

from __future__ import annotations

import math

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acrobotctl.errors import ConfigError
from acrobotctl.model.lagrangian import derive, load_system_spec, validate_system

BASE = {
    "model": "lagrangian",
    "name": "toy",
    "source": "written for this test",
    "coordinates": ["q1", "q2"],
    "parameters": {"k": 2.0, "m": 1.5},
    "kinetic": "m * q1_dot**2 / 2 + (q1_dot + q2_dot)**2 / 2",
    "potential": "k * cos(q1)",
    "input": [0, 1],
    "upright": [0, 0],
    "manifold_parameter": "q2",
}


def write(tmp_path, **changes):
    data = {**BASE, **changes}
    data = {k: v for k, v in data.items() if v is not DROP}
    path = tmp_path / "toy.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


DROP = object()


def problems_of(path) -> list[str]:
    with pytest.raises(ConfigError) as info:
        load_system_spec(path)
    lines = info.value.problems
    for line in lines:
        assert line.startswith(f"{path}: "), line
        assert "\n" not in line
    return lines


def test_the_base_file_is_valid(tmp_path):
    spec = load_system_spec(write(tmp_path))
    assert spec.coordinates == ("q1", "q2")
    assert spec.parameters == {"k": 2.0, "m": 1.5}


def test_every_schema_problem_is_reported_at_once(tmp_path):
    path = write(
        tmp_path,
        extra=1,
        source=DROP,
        parameters={"k": math.inf, "m": "1.0", "sin": 1.0, "lambda": 2.0},
        input=[0, 1, 0],
        upright=[0],
        damping=[-1, 0],
        input_limit=-3,
    )
    lines = problems_of(path)
    text = "\n".join(lines)
    for expected in [
        "unknown key 'extra'",
        "missing key 'source'",
        "key 'parameters.k' = inf must be a finite number",
        "key 'parameters.m' = '1.0' must be a finite number",
        "name 'sin' clashes with a reserved name",
        "name 'lambda' must be an identifier",
        "key 'input' = [0, 1, 0] must be a list of 2 finite numbers, one per coordinate (got 3)",
        "key 'upright' = [0] must be a list of 2 finite numbers, one per coordinate (got 1)",
        "key 'damping' = [-1, 0] must be a list of 2 non-negative finite numbers",
        "key 'input_limit' = -3 must be a positive finite number",
    ]:
        assert expected in text, (expected, lines)
    assert len(lines) == 10


@pytest.mark.parametrize(
    "changes, expected",
    [
        ({"coordinates": ["q1", "q1"]}, "key 'coordinates' names 'q1' twice"),
        ({"coordinates": ["q1", "q1_dot"]}, "a coordinate is named like the other's velocity"),
        ({"coordinates": ["q1", "2x"]}, "name '2x' must be an identifier"),
        ({"coordinates": ["q1", "u"]}, "name 'u' clashes with a reserved name"),
        ({"coordinates": ["q1", "pi"]}, "name 'pi' clashes with a reserved name"),
        ({"coordinates": ["q1", "arctan2"]}, "name 'arctan2' clashes with 'arctan2' of numpy"),
        ({"coordinates": ["q1", "e"]}, "name 'e' clashes with 'e' of numpy"),
        ({"parameters": {"k": 1.0, "m": 1.0, "q1_dot": 3.0}}, "name 'q1_dot' clashes with a coordinate or velocity"),
        ({"parameters": {"k": True, "m": 1.0}}, "key 'parameters.k' = True must be a finite number"),
        ({"model": "acrobot"}, "key 'model' = 'acrobot' must be 'lagrangian'"),
        ({"manifold_parameter": "r"}, "key 'manifold_parameter' = 'r' must be one of the coordinates"),
        ({"input": [0, 0]}, "key 'input' = [0, 0]: the input must act"),
        ({"kinetic": "m * x_dot**2"}, "key 'kinetic': unknown symbol 'x_dot'"),
        ({"potential": "k * sin(q1, q2)"}, "key 'potential': function 'sin' takes exactly 1 argument (2 given)"),
        ({"potential": "k ** q1"}, "key 'potential': an exponent must be a number"),
        ({"potential": "__import__('os').system('true')"}, "key 'potential': unsupported call (attribute access"),
        ({"potential": 3}, "key 'potential': must be a string"),
        ({"name": "a/b"}, "key 'name' = 'a/b' must be 1 to 64 ASCII letters"),
        ({"source": " "}, "key 'source' must cite"),
    ],
)
def test_one_problem_names_its_key(tmp_path, changes, expected):
    lines = problems_of(write(tmp_path, **changes))
    assert any(expected in line for line in lines), lines


@pytest.mark.parametrize(
    "kinetic, upright, expected",
    [
        ("q1_dot**2/2 + q2_dot**2/2 + q1_dot**3", [0, 0], "not quadratic in the velocities"),
        ("q1_dot**2/2 + q2_dot**2/2 + q1_dot", [0, 0], "must be a quadratic form"),
        ("q1_dot**2/2 + q2_dot**2/2 + cos(q1)", [0, 0], "must be a quadratic form"),
        ("q1_dot**2/2 - q2_dot**2/2", [0, 0], "is not positive definite"),
        ("(q1_dot + q2_dot)**2/2", [0, 0], "is not positive definite"),  # singular
        ("cos(q1) * q1_dot**2/2 + q2_dot**2/2", [2, 0], "is not positive definite"),  # cos 2 < 0
    ],
)
def test_the_kinetic_energy_must_be_a_positive_definite_quadratic_form(tmp_path, kinetic, upright, expected):
    path = write(tmp_path, kinetic=kinetic, potential="0", upright=upright)
    lines = problems_of(path)
    assert any("key 'kinetic'" in line and expected in line for line in lines), lines


def test_a_mass_matrix_definite_at_upright_is_accepted_away_from_its_singularities(tmp_path):
    # cos(q1) M11 vanishes at q1 = pi/2 but is positive at upright = (0.5, 0)
    load_system_spec(write(tmp_path, kinetic="cos(q1) * q1_dot**2/2 + q2_dot**2/2", potential="0", upright=[0.5, 0]))


def test_the_potential_may_not_depend_on_velocities(tmp_path):
    lines = problems_of(write(tmp_path, potential="k * cos(q1) + q1_dot"))
    assert any("key 'potential' depends on the velocities" in line for line in lines)


def test_no_equilibrium_when_gravity_is_not_in_the_span_of_the_input(tmp_path):
    lines = problems_of(write(tmp_path, upright=[0.3, 0], input=[0, 1]))
    (line,) = lines
    assert "key 'upright' = [0.3, 0] is not an equilibrium" in line
    assert f"dV/dq = [{-2 * math.sin(0.3):.6g}, 0]" in line and "span of input = [0, 1]" in line


def test_an_equilibrium_held_by_a_constant_input_is_accepted_and_reports_it(tmp_path):
    spec = load_system_spec(write(tmp_path, upright=[0.3, 0], input=[2, 0]))
    system = derive(spec)
    # G = B u_e: -k sin(0.3) = 2 u_e
    assert float(system.upright_trim) == pytest.approx(-2.0 * math.sin(0.3) / 2, rel=1e-14)


def test_an_equilibrium_beyond_the_input_limit_is_refused(tmp_path):
    lines = problems_of(write(tmp_path, upright=[0.3, 0], input=[1, 0], input_limit=0.5))
    assert any(
        f"needs the constant input u = {-2 * math.sin(0.3):.6g}" in line and "input_limit" in line for line in lines
    )


def test_aliases_are_refused(tmp_path):
    path = tmp_path / "alias.yaml"
    text = yaml.safe_dump(BASE, sort_keys=False).replace("upright:\n- 0\n- 0", "upright: &up [0, 0]\ndamping: *up")
    assert "&up" in text
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ConfigError, match="anchor '&up' is not allowed"):
        load_system_spec(path)


def test_a_non_mapping_is_refused():
    with pytest.raises(ConfigError, match="expected a mapping"):
        validate_system([1, 2], where="w")


VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**30), 10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=30),
    st.lists(st.one_of(st.integers(-3, 3), st.floats(-3, 3), st.text(max_size=3)), max_size=4),
    st.dictionaries(st.text(max_size=6), st.floats(-3, 3), max_size=3),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(sorted(BASE) + ["damping", "input_limit", "junk"]), VALUES, max_size=4))
def test_garbage_values_give_only_config_errors(changes):
    raw = {**BASE, **changes}
    try:
        validate_system(raw, where="w")
    except ConfigError as exc:
        assert all(line.startswith("w: ") and "\n" not in line for line in exc.problems)


def test_the_manifold_parameter_must_parameterize_the_equilibria(tmp_path):
    """With B = (0, 1) and V = k cos(q1) the equilibria are q1 = 0 for any q2: a curve over q2, not over q1."""
    load_system_spec(write(tmp_path, manifold_parameter="q2"))
    lines = problems_of(write(tmp_path, manifold_parameter="q1"))
    assert any("key 'manifold_parameter' = 'q1'" in line and "use manifold_parameter: q2" in line for line in lines)


@pytest.mark.parametrize(
    "potential, upright",
    [
        ("exp(exp(exp(q2))) * cos(q1)", [0, 100]),
        ("exp(exp(q2)) * cos(q1)", [0, 10]),
        ("exp(m * 1e300) * sin(q1)", [0, 0]),
    ],
)
def test_overflowing_expressions_are_refused_quickly(tmp_path, potential, upright):
    """Numbers beyond the float range at upright are reported, not computed in arbitrary precision."""
    import time

    start = time.monotonic()
    lines = problems_of(write(tmp_path, potential=potential, upright=upright, input=[1, 0]))
    assert time.monotonic() - start < 20
    assert any("key 'potential': dV/dq is not finite at upright" in line for line in lines), lines
