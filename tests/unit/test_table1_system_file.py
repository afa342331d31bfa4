"""A system file that is the memo's Table 1 acrobot runs the acrobot pipeline (lagrangian.table1_parameters).

The recognition compares the file's Euler-Lagrange terms with acrobotctl.model.acrobot's exactly; these tests
check that it accepts systems/acrobot-ucb.yaml with the values of configs/ucb.yaml and refuses files that differ
from the Table 1 model in one place each.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from acrobotctl.config import load_params
from acrobotctl.errors import NeedsTable1Model
from acrobotctl.model.lagrangian import load_system_spec, table1_parameters

SYSTEMS = Path(__file__).resolve().parents[2] / "systems"


def test_acrobot_ucb_is_recognized_with_the_values_of_table1():
    ucb = load_params("ucb")  # configs/ucb.yaml: Table 1's UCB column
    assert table1_parameters(load_system_spec("acrobot-ucb")) == ucb.physical()


@pytest.mark.parametrize("name", ["acrobot-spong", "pendubot", "cart-pole", "reaction-wheel", "ball-and-beam"])
def test_other_systems_are_not(name):
    assert table1_parameters(load_system_spec(name)) is None
    with pytest.raises(NeedsTable1Model):
        load_params(name)


@pytest.mark.parametrize(
    "old, new",
    [
        ("m2 * l2**2 * (theta1_dot + theta2_dot)**2 / 2", "1.01 * m2 * l2**2 * (theta1_dot + theta2_dot)**2 / 2"),
        ("g * m2 * l2 * cos(theta1 + theta2)", "g * m2 * l2 * cos(theta1 - theta2)"),
        ("input: [0, 1]", "input: [1, 0]"),
        ("manifold_parameter: theta2", "manifold_parameter: theta1"),
    ],
)
def test_a_file_that_differs_in_one_place_is_not_the_acrobot(tmp_path, old, new):
    text = (SYSTEMS / "acrobot-ucb.yaml").read_text(encoding="utf-8")
    assert old in text
    path = tmp_path / "almost.yaml"
    path.write_text(text.replace(old, new), encoding="utf-8")
    assert table1_parameters(load_system_spec(path)) is None


def test_the_recognized_file_keeps_its_own_name_and_scenarios(tmp_path):
    text = (SYSTEMS / "acrobot-ucb.yaml").read_text(encoding="utf-8")
    i = text.index("scenarios:")
    path = tmp_path / "my-acrobot.yaml"
    path.write_text(text[:i], encoding="utf-8")  # without the runs of configs/ucb.yaml
    p = load_params(str(path))
    assert p.name == "my-acrobot" and p.physical() == load_params("ucb").physical()
    assert p.scenarios == {}  # the file gives none
