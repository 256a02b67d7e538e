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
points = [[0, 0], [0.1, 0.1]]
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
    ("points = [[0, 0], [0.1, 0.1]]", "points = [[0, 0, 0], [1, 1, 1]]", "robot[0]"),
    ("speed = 0.2", "", "robot[0].path"),
    ("speed = 0.2", "speed = 0.2\ndurations = [3.0]", "robot[0].path"),
    ('type = "sphere"', 'type = "torus"', "obstacle[0] ('ball').type"),
    ("size = [0.1]", "size = [0.1, 0.2]", "obstacle[0] ('ball')"),
    ("size = [0.1]", "size = [-0.1]", "obstacle[0] ('ball')"),
    ("pos = [1, 0, 0.1]", "pos = [1, 0]", "obstacle[0] ('ball').pos"),
    ('name = "ball"', 'name = "ball"\ncolour = "red"', "obstacle[0] ('ball').colour"),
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


def test_unknown_controller_and_skin_are_refused_at_load_with_a_suggestion(
    tmp_path: Path,
) -> None:
    text = GOOD.replace('skin = "base8"', 'skin = "base9"\ncontroller = "nsb-linaer"')
    with pytest.raises(InvalidFile) as err:
        load_scenario(write(tmp_path, text + '[compare]\ncontrollers = ["apff"]\n'))
    msg = str(err.value)
    lines = msg.splitlines()
    assert len(lines) == 3 and all(line.startswith(str(tmp_path)) for line in lines)
    assert "robot[0] ('youbot').controller: unknown controller 'nsb-linaer'; did you mean " in msg
    assert "'nsb-linear'? valid: apf, nsb-arctan" in msg
    assert (
        "robot[0] ('youbot').skin: unknown skin preset or file 'base9'; did you mean 'base8'" in msg
    )
    assert "compare.controllers[0]: unknown controller 'apff'; did you mean 'apf'?" in msg


def test_every_error_of_a_file_is_shown_with_suggestions(tmp_path: Path) -> None:
    text = GOOD.replace("duration = 1.0", "duraton = 1.0").replace(
        'type = "sphere"', 'type = "sphear"\nsise = [0.1]'
    )
    with pytest.raises(InvalidFile) as err:
        load_scenario(write(tmp_path, text))
    lines = str(err.value).splitlines()
    assert [line.split(": ")[1] for line in lines] == [
        "duraton",
        "obstacle[0] ('ball').type",
        "obstacle[0] ('ball').sise",
    ]  # in the file's order; the misspelt duration is not also reported missing
    assert "duraton: unknown field; did you mean 'duration'? valid: name, story" in lines[0]
    assert "unknown value 'sphear'; did you mean 'sphere'?" in lines[1]
    assert "unknown field; did you mean 'size'?" in lines[2]


def test_a_bad_path_point_is_named_by_its_index(tmp_path: Path) -> None:
    text = GOOD.replace("points = [[0, 0], [0.1, 0.1]]", "points = [[0, 0], [1, 1], [2, 2, 0]]")
    with pytest.raises(InvalidFile, match=r"robot\[0\]\.path: points\[2\] = \[2\.0, 2\.0, 0\.0\]"):
        load_scenario(write(tmp_path, text))


@pytest.mark.parametrize("kinematic", [False, True], ids=["dynamic", "kinematic"])
@pytest.mark.parametrize("controller", ["nsb-linear", "apf", "qp-damper"])
def test_jit_in_a_files_params_says_where_it_goes_now(tmp_path: Path, controller, kinematic):
    from springskin.sim.runner import Simulation

    own = f'skin = "base8"\ncontroller = "{controller}"\nparams = {{ jit = 1 }}'
    text = GOOD.replace('skin = "base8"', own)
    path = write(tmp_path, text)
    with pytest.raises(InvalidFile) as err:
        Simulation(load_scenario(path), kinematic=kinematic)
    assert err.value.field == "robot[0] ('youbot').params.jit"
    msg = str(err.value)
    assert msg.startswith(str(path)) and "not a controller parameter" in msg
    assert "SkinController(..., jit=...)" in msg and "SPRINGSKIN_NO_JIT=1" in msg
    # the shipped files never set it (they all load, tests/sim/test_case_studies.py)
    for name in shipped_scenarios():
        assert all("jit" not in r.params for r in resolve_scenario(name).robot), name


def test_a_misspelt_controller_parameter_suggests_the_right_one(tmp_path: Path) -> None:
    from springskin.sim.runner import Simulation

    text = GOOD.replace('skin = "base8"', 'skin = "base8"\nparams = { gama_o = 1.0, K = 2.0 }')
    with pytest.raises(InvalidFile) as err:
        Simulation(load_scenario(write(tmp_path, text)))
    assert err.value.field == "robot[0] ('youbot').params.gama_o"
    msg = str(err.value)
    assert "did you mean 'gamma_o'?" in msg
    for key in ("gamma_o", "gamma_g", "K", "eps", "dls_damping"):
        assert key in msg.split("valid: ")[1]


def test_wrong_initial_q_length(tmp_path: Path) -> None:
    from springskin.sim.runner import Simulation

    scn = load_scenario(write(tmp_path, GOOD.replace('skin = "base8"', "initial_q = [0, 0]")))
    with pytest.raises(SpringskinError, match=r"robot\[0\].*initial_q"):
        Simulation(scn)
