"""Scenario files: valid ones load, malformed ones are rejected naming the field."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from springskin.errors import InvalidFile, InvalidName, SpringskinError
from springskin.sim.scenario import load_scenario, resolve_scenario, shipped_scenarios

GOOD = """
name = "t"
duration = 1.0
[[robot]]
skin = "base8"
task = "planar"
[robot.path]
points = [[0, 0], [1, 1]]
speed = 0.2
[[obstacle]]
name = "ball"
type = "sphere"
size = [0.1]
pos = [1, 0, 0.1]
"""


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "scn.toml"
    p.write_text(textwrap.dedent(text))
    return p


def test_good_scenario_loads(tmp_path: Path) -> None:
    scn = load_scenario(write(tmp_path, GOOD))
    assert scn.name == "t"
    assert scn.steps == 1000
    assert scn.robot[0].task == "planar"
    assert scn.source.endswith("scn.toml")


# (replacement of a line of GOOD or an appended block, the field the message must name)
MALFORMED = [
    ("duration = 1.0", "duration = -1.0", "duration"),
    ("duration = 1.0", "duration = nan", "duration"),
    ('task = "planar"', 'task = "teleport"', "robot[0].task"),
    ("points = [[0, 0], [1, 1]]", "points = [[0, 0, 0], [1, 1, 1]]", "robot[0]"),
    ("speed = 0.2", "", "robot[0].path"),
    ("speed = 0.2", "speed = 0.2\ndurations = [3.0]", "robot[0].path"),
    ('type = "sphere"', 'type = "torus"', "obstacle[0].type"),
    ("size = [0.1]", "size = [0.1, 0.2]", "obstacle[0]"),
    ("size = [0.1]", "size = [-0.1]", "obstacle[0]"),
    ("pos = [1, 0, 0.1]", "pos = [1, 0]", "obstacle[0].pos"),
    ('name = "ball"', 'name = "ball"\ncolour = "red"', "obstacle[0].colour"),
    ("duration = 1.0", "duration = 1.0\nt_s = 0.01\nphysics_dt = 0.003", "(top level)"),
    ("duration = 1.0", "duration = 1.0\nt_s = 0.001\nphysics_dt = 0.002", "(top level)"),
    ('skin = "base8"', 'skin = "base8"\ninitial_q = [0, 0, "x"]', "robot[0].initial_q"),
    ('name = "t"', 'name = ""', "name"),
]


@pytest.mark.parametrize(("old", "new", "field"), MALFORMED)
def test_malformed_scenario_names_the_field(tmp_path: Path, old: str, new: str, field: str) -> None:
    assert old in GOOD
    p = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    msg = str(err.value)
    assert str(p) in msg
    assert f": {field}" in msg, msg


def test_broken_toml_syntax(tmp_path: Path) -> None:
    p = write(tmp_path, GOOD + "\n[[robot\n")
    with pytest.raises(InvalidFile, match="TOML"):
        load_scenario(p)


def test_missing_file_and_unknown_name() -> None:
    with pytest.raises(InvalidFile, match="no such file"):
        resolve_scenario("does/not/exist.toml")
    with pytest.raises(InvalidName) as err:
        resolve_scenario("case99")
    assert "case1" in str(err.value)


def test_shipped_scenarios_all_load() -> None:
    shipped = shipped_scenarios()
    assert "case1" in shipped
    for name, path in shipped.items():
        scn = load_scenario(path)
        assert scn.name == name
        assert scn.story


def test_unknown_controller_and_skin_list_valid_ones(tmp_path: Path) -> None:
    from springskin.sim.runner import Simulation

    scn = load_scenario(write(tmp_path, GOOD.replace('skin = "base8"', 'controller = "magic"')))
    with pytest.raises(InvalidName) as err:
        Simulation(scn)
    assert "nsb-linear" in str(err.value) and "apf" in str(err.value)
    scn = load_scenario(write(tmp_path, GOOD.replace('skin = "base8"', 'skin = "fur"')))
    with pytest.raises(InvalidName) as err:
        Simulation(scn)
    assert "base8" in str(err.value) and "full17" in str(err.value)


def test_wrong_initial_q_length(tmp_path: Path) -> None:
    from springskin.sim.runner import Simulation

    scn = load_scenario(write(tmp_path, GOOD.replace('skin = "base8"', "initial_q = [0, 0]")))
    with pytest.raises(SpringskinError, match=r"robot\[0\].*initial_q"):
        Simulation(scn)
