"""Parameter sets: the shipped Table 1 values, and bad input driven through the real CLI.

Every bad file must give one `error: ...` line per problem on stderr, naming the file, the key and
the value, exit code 2, no traceback, and no artifact.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from acrobotctl.config import load_params, validate_params
from acrobotctl.errors import ConfigError

GOOD = "l1: 0.5\nl2: 1.0\nm1: 8.0\nm2: 8.0\ng: 10.0\n"


def test_shipped_sets_are_table_1(balanced, ucb):
    # Table 1 of the memo: balanced and actual values.
    assert balanced.physical() == {"l1": 0.5, "l2": 1.0, "m1": 8.0, "m2": 8.0, "g": 10.0}
    assert ucb.physical() == {"l1": 0.5, "l2": 0.75, "m1": 7.0, "m2": 8.0, "g": 9.8}
    assert balanced.name == "balanced" and ucb.name == "ucb"


def test_path_and_name_load_the_same(tmp_path, balanced):
    path = tmp_path / "mine.yaml"
    path.write_text(GOOD)
    p = load_params(str(path))
    assert p.physical() == balanced.physical()
    assert p.name == "mine"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def _run_bad(cli, results: Path, *params_args: str):
    res = cli("equilibrium", *params_args)
    assert res.exit_code == 2, (res.exit_code, res.output)
    assert "Traceback" not in res.output
    errors = [line for line in res.stderr.splitlines() if line.startswith("error: ")]
    assert errors, res.stderr
    assert not list(results.rglob("*.json")), "no artifact may be written for bad input"
    return errors


@pytest.mark.parametrize(
    "text, key, fragments",
    [
        (GOOD + "m3: 1.0\n", "m3", ["unknown key", "allowed"]),
        (GOOD.replace("g: 10.0\n", ""), "g", ["missing key"]),
        (GOOD.replace("m1: 8.0", "m1: heavy"), "m1", ["'heavy'", "must be a number"]),
        (GOOD.replace("m1: 8.0", "m1: -8.0"), "m1", ["-8.0", "positive"]),
        (GOOD.replace("m2: 8.0", "m2: 0"), "m2", ["= 0", "positive"]),
        (GOOD.replace("l2: 1.0", "l2: .inf"), "l2", ["inf", "finite"]),
        (GOOD.replace("m1: 8.0", "m1: .inf"), "m1", ["inf", "finite"]),
        (GOOD.replace("m2: 8.0", "m2: -.inf"), "m2", ["inf", "positive"]),
        (GOOD.replace("g: 10.0", "g: true"), "g", ["True", "must be a number"]),
    ],
)
def test_bad_value_through_cli(cli, results, tmp_path, text, key, fragments):
    path = _write(tmp_path, text)
    errors = _run_bad(cli, results, "--params", str(path))
    assert len(errors) == 1, errors
    assert str(path) in errors[0] and f"'{key}'" in errors[0], errors[0]
    for frag in fragments:
        assert frag in errors[0], (frag, errors[0])


def test_every_problem_is_listed(cli, results, tmp_path):
    text = "l1: -1\nl2: abc\nm1: 8.0\ng: .nan\nmass: 3\n"  # negative, wrong type, missing m2, NaN, unknown
    path = _write(tmp_path, text)
    errors = _run_bad(cli, results, "--params", str(path))
    joined = "\n".join(errors)
    for key in ("'l1'", "'l2'", "'m2'", "'g'", "'mass'"):
        assert key in joined, (key, joined)
    assert sum("missing key" in e for e in errors) == 1
    assert len([e for e in errors if str(path) in e]) >= 5


def test_yaml_syntax_error(cli, results, tmp_path):
    path = _write(tmp_path, "l1: 0.5\nl2: [1.0\nm1: 8\n")
    errors = _run_bad(cli, results, "--params", str(path))
    assert "YAML syntax error" in errors[0] and "line" in errors[0] and str(path) in errors[0]


def test_not_a_mapping(cli, results, tmp_path):
    path = _write(tmp_path, "- 1\n- 2\n")
    errors = _run_bad(cli, results, "--params", str(path))
    assert "expected a mapping" in errors[0]


def test_unknown_params_name(cli, results):
    errors = _run_bad(cli, results, "--params", "nosuchset")
    assert "unknown parameter set 'nosuchset'" in errors[0]
    assert "balanced" in errors[0] and "ucb" in errors[0]


def test_missing_file(cli, results, tmp_path):
    errors = _run_bad(cli, results, "--params", str(tmp_path / "absent.yaml"))
    assert "no such file" in errors[0] and "absent.yaml" in errors[0]


def test_safe_loader_rejects_python_tags(tmp_path):
    path = _write(tmp_path, GOOD + "description: !!python/object/apply:os.system ['echo unsafe']\n")
    with pytest.raises(ConfigError):
        load_params(str(path))


def test_validate_params_collects_all():
    with pytest.raises(ConfigError) as info:
        validate_params({"l1": 0, "l2": math.inf, "m1": "x", "m2": None}, name="t")
    assert len(info.value.problems) == 5  # l1, l2, m1, m2 wrong; g missing
