"""Loading a scenario: every problem of a file at once, in file order, saying what to write."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from springskin.errors import FileErrors, InvalidFile, field_parts, in_file_order
from springskin.sim.loading import load_checked, scenario_problems
from springskin.sim.runner import Simulation
from springskin.sim.scenario import load_scenario, parse_scenario

#: A new user's first scenario, right: a drive past a ball, an arm that starts on its path.
GOOD = """
name = "first"
duration = 10.0
t_s = 0.01
mode = "kinematic"

[[robot]]
name = "youbot"
skin = "base8"
initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]
controller = "nsb-linear"
task = "planar"
skin_params = { rest_length = 0.5 }
[robot.path]
points = [[0, 0], [1, 0]]
speed = 0.2

[[obstacle]]
name = "ball"
type = "sphere"
size = [0.15]
pos = [2.5, 2.9, 0.15]
"""

#: The same with six mistakes of six kinds, one per line changed.
MISTAKES = [
    ("duration = 10.0", "durtion = 10.0"),
    ("t_s = 0.01", "t_s = 10  # ms"),
    ("initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]", "initial_q = [0, 0, 0]"),
    ('controller = "nsb-linear"', 'controller = "nsb-linaer"'),
    ("skin_params = { rest_length = 0.5 }", "skin_params = { restlength = 0.5 }"),
    ("pos = [2.5, 2.9, 0.15]", "pos = [2.5, 2.9]"),
]


def write(tmp_path: Path, text: str, name: str = "scn.toml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def lines_of(err: pytest.ExceptionInfo[InvalidFile], path: Path) -> list[tuple[str, str]]:
    """The (field, message) of each line of an error, checking each names the file."""
    out = []
    for line in str(err.value).splitlines():
        assert line.startswith(f"{path}: "), line
        field, _, msg = line.removeprefix(f"{path}: ").partition(": ")
        out.append((field, msg))
    return out


def test_the_good_file_loads_and_runs(tmp_path: Path) -> None:
    scn = load_checked(write(tmp_path, GOOD))
    assert scn.robot[0].skin_params == {"rest_length": 0.5}
    assert Simulation(scn).run().t.shape == (1000,)


def test_six_mistakes_of_six_kinds_come_in_one_run_in_file_order(tmp_path: Path) -> None:
    text = GOOD
    for old, new in MISTAKES:
        assert old in text
        text = text.replace(old, new, 1)
    p = write(tmp_path, text)
    with pytest.raises(FileErrors) as err:
        load_checked(p)
    found = lines_of(err, p)
    assert [f for f, _ in found] == [
        "durtion",
        "t_s",
        "robot[0] ('youbot').initial_q",
        "robot[0] ('youbot').controller",
        "robot[0] ('youbot').skin_params.restlength",
        "obstacle[0] ('ball').pos",
    ]
    msgs = [m for _, m in found]
    assert msgs[0].startswith("unknown field; did you mean 'duration'?")
    assert msgs[1].startswith("must be at most 0.1 s, got 10 (control period [s]")
    assert "10 looks like milliseconds: 0.01 s" in msgs[1]
    assert msgs[2].startswith("expected 8 joint values (base_x, base_y, base_yaw, arm_joint_1")
    assert msgs[2].endswith("got 3")
    assert msgs[3].startswith("unknown controller 'nsb-linaer'; did you mean 'nsb-linear'?")
    assert msgs[4].startswith("unknown field; did you mean 'rest_length'? valid: rest_length")
    assert msgs[5].startswith("needs [x, y, z] (3 numbers), got 2: [2.5, 2.9]")
    # the misspelt duration is not also "missing"; no sensor the user never wrote is named
    assert "missing" not in str(err.value) and "sensor[" not in str(err.value)


def test_the_command_line_prints_every_mistake(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from springskin.cli import app

    text = GOOD
    for old, new in MISTAKES:
        text = text.replace(old, new, 1)
    p = write(tmp_path, text)
    res = CliRunner().invoke(app, ["run", str(p), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    out = res.output.replace("\n", "")
    for needle in ("durtion", "t_s", "initial_q", "nsb-linaer", "restlength", "got 2: [2.5, 2.9]"):
        assert needle in out, needle
    assert "Traceback" not in res.output


def test_a_misspelt_required_field_is_the_typo_alone(tmp_path: Path) -> None:
    p = write(tmp_path, GOOD.replace("duration = 10.0", "durtion = 10.0"))
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    assert lines_of(err, p) == [
        (
            "durtion",
            "unknown field; did you mean 'duration'? valid: name, story, t_s, duration, "
            "physics_dt, seed, mode, sensor_model, robot, obstacle, table, floor_size, "
            "floor_center, compare, goal_tolerance, figures",
        )
    ]


def test_a_missing_required_field_says_what_it_is(tmp_path: Path) -> None:
    p = write(tmp_path, GOOD.replace("duration = 10.0", ""))
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    assert lines_of(err, p) == [("duration", "a required field is missing (simulated time [s])")]


@pytest.mark.parametrize(
    ("old", "new", "field", "start"),
    [
        (
            "skin_params = { rest_length = 0.5 }",
            "skin_params = { treshold = 0.2 }",
            "skin_params.treshold",
            "unknown field; did you mean 'threshold'?",
        ),
        (
            "skin_params = { rest_length = 0.5 }",
            "skin_per_link = { base_link = { rnage = 0.2 } }",
            "skin_per_link.base_link.rnage",
            "unknown field; did you mean 'range'?",
        ),
        (
            "skin_params = { rest_length = 0.5 }",
            'skin_params = { rest_length = "far" }',
            "skin_params.rest_length",
            "expected a number or true/false, got 'far' (override for every sensor",
        ),
        (
            "initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]",
            'initial_q = [0, "x", 0, 0, 1.4, 1.0, 0.5, 0]',
            "initial_q[1]",
            "expected a number, got 'x' (initial joint values",
        ),
    ],
)
def test_a_robot_field_says_what_was_expected(
    tmp_path: Path, old: str, new: str, field: str, start: str
) -> None:
    p = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    ((got, msg),) = lines_of(err, p)
    assert got == f"robot[0] ('youbot').{field}"
    assert msg.startswith(start), msg


@pytest.mark.parametrize(
    ("block", "field", "expected"),
    [
        # a unit slip is named when the scaled value fits the bounds ...
        ("t_s = 5", "t_s", "must be at most 0.1 s, got 5 (control period [s]; 5 looks like "),
        (
            "[sensor_model]\nmargin_max = 30",
            "sensor_model.margin_max",
            "must be at most 5 m, got 30 (largest latency-aware margin [m]; 30 looks like "
            "centimetres: 0.3 m)",
        ),
        # ... and only then
        (
            "[sensor_model]\nfov_deg = 720",
            "sensor_model.fov_deg",
            "must be at most 360 deg, got 720 (full opening angle",
        ),
        (
            "[sensor_model]\nfov_dge = 90",
            "sensor_model.fov_dge",
            "unknown field; did you mean 'fov_deg'?",
        ),
        ("goal_tolerance = -0.1", "goal_tolerance", "must be greater than 0 m, got -0.1"),
    ],
)
def test_a_bound_gives_the_unit_and_the_field_description(
    tmp_path: Path, block: str, field: str, expected: str
) -> None:
    text = GOOD.replace("t_s = 0.01\n", "") if block.startswith("t_s") else GOOD
    head, _, tail = text.partition("\n[[robot]]")
    p = write(tmp_path, f"{head}\n{block}\n\n[[robot]]{tail}")
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    ((got, msg),) = lines_of(err, p)
    assert got == field
    assert msg.startswith(expected), msg
    if "fov_deg" in block:
        assert "looks like" not in msg


@pytest.mark.parametrize(
    ("new", "field", "expected"),
    [
        ("pos = [2.5]", "pos", "needs [x, y, z] (3 numbers), got 1: [2.5] (centre in"),
        ("pos = [2.5, 2.9, 0.1, 1]", "pos", "needs [x, y, z] (3 numbers), got 4"),
        (
            "pos = [2.5, 2.9, 0.15]\nrgba = [1, 0, 0]",
            "rgba",
            "needs 4 numbers, got 3: [1, 0, 0] (colour",
        ),
        (
            "pos = [2.5, 2.9, 0.15]\nmotion = { waypoints = [[1, 2]], speed = 1 }",
            "motion.waypoints[0]",
            "needs [x, y, z] (3 numbers), got 2: [1, 2]",
        ),
    ],
)
def test_a_tuple_of_the_wrong_length_gives_its_form(
    tmp_path: Path, new: str, field: str, expected: str
) -> None:
    p = write(tmp_path, GOOD.replace("pos = [2.5, 2.9, 0.15]", new))
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    ((got, msg),) = lines_of(err, p)
    assert got == f"obstacle[0] ('ball').{field}"
    assert msg.startswith(expected), msg


ARM = GOOD.replace('task = "planar"', 'task = "position"\ninitial_ik = true').replace(
    "points = [[0, 0], [1, 0]]", "points = [[0.5, 0.0, 0.4], [0.6, 0.0, 0.4]]"
)


def test_an_initial_ik_that_reaches_the_path_loads(tmp_path: Path) -> None:
    load_checked(write(tmp_path, ARM))


def test_an_initial_ik_that_cannot_reach_the_path_is_refused_with_the_miss(
    tmp_path: Path,
) -> None:
    p = write(tmp_path, ARM.replace("[0.5, 0.0, 0.4], [0.6", "[1.5, 0.0, 0.4], [1.6"))
    with pytest.raises(InvalidFile) as err:
        load_checked(p)
    ((field, msg),) = lines_of(err, p)
    assert field == "robot[0] ('youbot').initial_ik"
    assert msg.startswith("the arm cannot reach path.points[0] = [1.5, 0, 0.4]: it stops ")
    miss = float(msg.split("it stops ")[1].split(" m")[0])
    assert 0.5 < miss < 1.2  # the arm reaches some 0.5 m from the base centre at x = 0
    assert msg.endswith("move the point within reach or set initial_q")
    # the file's own checks pass; the run refuses it too, instead of starting off the path
    with pytest.raises(InvalidFile, match=r"initial_ik: the arm cannot reach"):
        Simulation(load_scenario(p))


def test_model_checks_run_on_the_valid_part_of_a_wrong_file(tmp_path: Path) -> None:
    text = ARM.replace("duration = 10.0", "duration = 10.0\nseed = 1.5").replace(
        "skin_params = { rest_length = 0.5 }",
        "skin_params = { rest_length = 0.1 }\nparams = { gama_o = 1.0 }\n"
        '[[robot.sensor_switch]]\nsensor = "base_frnt"\noff_within = 0.1\nof = [0, 0, 0]',
    )
    text = text.replace("[1.5, 0.0, 0.4]", "[0.5, 0.0, 0.4]") + (
        '\n[[obstacle]]\nname = "on_it"\ntype = "sphere"\nsize = [0.2]\npos = [0, 0, 0.1]\n'
    )
    p = write(tmp_path, text)
    with pytest.raises(FileErrors) as err:
        load_checked(p)
    found = lines_of(err, p)
    assert [f for f, _ in found] == [
        "seed",
        "robot[0] ('youbot').skin_params",
        "robot[0] ('youbot').params.gama_o",
        "robot[0] ('youbot').sensor_switch[0].sensor",
        "obstacle[1] ('on_it').pos",
    ]
    msgs = dict(found)
    assert (
        "sensor 'base_front' (base_link): expected threshold <= rest_length"
        in (msgs["robot[0] ('youbot').skin_params"])
    )
    assert "(and 7 more sensor(s))" in msgs["robot[0] ('youbot').skin_params"]
    assert "did you mean 'gamma_o'?" in msgs["robot[0] ('youbot').params.gama_o"]
    assert "did you mean 'base_front'?" in msgs["robot[0] ('youbot').sensor_switch[0].sensor"]
    assert "overlaps robot 'youbot' at t = 0" in msgs["obstacle[1] ('on_it').pos"]


def test_a_robot_with_a_wrong_start_is_not_judged_at_a_start_it_was_not_given(
    tmp_path: Path,
) -> None:
    # initial_q is wrong, so the robot's start is unknown: no overlap, limit or initial_ik
    # verdict on the default pose, and its other fields are still checked
    text = GOOD.replace(
        "initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]",
        'initial_q = "home"\ncontroller = "apff"',
    ).replace('controller = "nsb-linear"\n', "")
    text += '\n[[obstacle]]\nname = "on_it"\ntype = "sphere"\nsize = [0.2]\npos = [0, 0, 0.1]\n'
    p = write(tmp_path, text)
    with pytest.raises(FileErrors) as err:
        load_checked(p)
    assert [f for f, _ in lines_of(err, p)] == [
        "robot[0] ('youbot').initial_q",
        "robot[0] ('youbot').controller",
    ]


def test_a_valid_file_with_several_model_problems_lists_them_all_when_run(
    tmp_path: Path,
) -> None:
    text = GOOD.replace(
        "skin_params = { rest_length = 0.5 }",
        "skin_params = { rest_length = 0.1 }\nparams = { gama_o = 1.0 }\n"
        "limits = { qdot_max = [1, 1] }",
    )
    scn = load_scenario(write(tmp_path, text))  # the file's own checks pass
    with pytest.raises(FileErrors) as err:
        Simulation(scn)
    assert [f for f, _ in err.value.problems] == [
        "robot[0] ('youbot').skin_params",
        "robot[0] ('youbot').params.gama_o",
        "robot[0] ('youbot').limits.qdot_max",
    ]
    assert "got 2" in err.value.problems[2][1]


def test_problems_are_sorted_as_the_file_writes_them() -> None:
    doc = {"name": "x", "robot": [{"path": {}, "skin": "a"}], "obstacle": [{"pos": 1}]}
    problems = [
        ("obstacle[0] ('b').pos", "o"),
        ("duration", "missing"),
        ("robot[0] ('y').skin", "s"),
        ("robot[0] ('y').path", "p"),
        ("(top level)", "t"),
        ("robot[0] ('y').skin", "s"),
    ]
    assert in_file_order(problems, doc) == [
        ("(top level)", "t"),
        ("robot[0] ('y').path", "p"),
        ("robot[0] ('y').skin", "s"),
        ("obstacle[0] ('b').pos", "o"),
        ("duration", "missing"),  # not in the file: after the others of its table
    ]
    assert field_parts("robot[2] ('a.b[1]').initial_q[3]") == ("robot", 2, "initial_q", 3)


def test_scenario_problems_of_a_good_document_is_empty() -> None:
    doc = {
        "name": "d",
        "duration": 2.0,
        "robot": [{"task": "planar", "path": {"points": [[0, 0], [0.1, 0]], "speed": 0.1}}],
    }
    assert scenario_problems(doc, "d.toml") == []
    assert parse_scenario(doc, "d.toml").name == "d"


def test_a_spring_override_that_breaks_a_sensor_names_the_override_that_does(
    tmp_path: Path,
) -> None:
    text = GOOD.replace(
        "skin_params = { rest_length = 0.5 }",
        "skin_params = { rest_length = 0.5 }\n"
        "skin_per_link = { base_link = { enabled = false, threshold = 0.6 } }",
    )
    with pytest.raises(InvalidFile) as err:
        Simulation(load_scenario(write(tmp_path, text)))
    assert err.value.field == "robot[0] ('youbot').skin_per_link.base_link"
    assert "got 0.6 <= 0.5 <= 1.0" in err.value.expected
    with pytest.raises(InvalidFile) as err:
        Simulation(load_scenario(write(tmp_path, text.replace("0.5 }\n", "1.5 }\n", 1))))
    assert err.value.field == "robot[0] ('youbot').skin_params"
    assert "got 0.6 <= 1.5 <= 1.0" in err.value.expected  # with both applied


def test_a_sensor_group_on_an_unknown_link_is_found_with_the_other_problems(
    tmp_path: Path,
) -> None:
    head, _, tail = GOOD.partition("\n[[robot]]")
    text = (
        f'{head}\n[sensor_model]\nkind = "ideal"\n[[sensor_model.group]]\nlinks = ["no_link"]\n'
        f'kind = "vl53l1x"\n\n[[robot]]{tail}'
    ).replace('controller = "nsb-linear"', 'controller = "nsb-linear"\nparams = { gama_o = 1 }')
    p = write(tmp_path, text)
    with pytest.raises(FileErrors) as err:
        load_checked(p)
    fields = [f for f, _ in lines_of(err, p)]
    assert fields[0].startswith("sensor_model") and fields[1:] == [
        "robot[0] ('youbot').params.gama_o"
    ]


@pytest.mark.parametrize(
    ("old", "new", "field", "expected"),
    [
        ('mode = "kinematic"', "mode = 3", "mode", "unknown value 3; valid: dynamic, kinematic"),
        ('name = "first"', 'name = ""', "name", "must not be empty (the run's name"),
        (
            'name = "youbot"',
            'name = "my robot"',
            "robot[0] ('my robot').name",
            "'my robot' does not fit (unique among robots; letters, digits, _ and -)",
        ),
        ("duration = 10.0", "duration = nan", "duration", "expected a finite number, got nan"),
        # a negative seed reached numpy's generator, which raised a bare ValueError at the run
        ("duration = 10.0", "duration = 10.0\nseed = -1", "seed", "must be at least 0, got -1"),
        ("duration = 10.0", "duration = 10.0\nseed = nan", "seed", "expected a finite number"),
    ],
)
def test_no_message_is_pydantic_s_raw_text(
    tmp_path: Path, old: str, new: str, field: str, expected: str
) -> None:
    p = write(tmp_path, GOOD.replace(old, new, 1))
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    ((got, msg),) = lines_of(err, p)
    assert got == field
    assert msg.startswith(expected), msg
    assert "Input should" not in msg and "String should" not in msg


def _models() -> list[type]:
    from pydantic import BaseModel

    from springskin.sim import scenario

    return [
        m
        for m in vars(scenario).values()
        if isinstance(m, type) and issubclass(m, BaseModel) and m.__module__ == scenario.__name__
    ]


@pytest.mark.parametrize("model", _models(), ids=lambda m: m.__name__)
def test_every_scenario_field_has_a_description_so_its_errors_can_say_what_it_is(
    model: type,
) -> None:
    bare = [f for f, info in model.model_fields.items() if not info.description]
    assert not bare, f"{model.__name__}: fields without a description: {bare}"


def test_a_sensor_group_bound_names_its_unit(tmp_path: Path) -> None:
    head, _, tail = GOOD.partition("\n[[robot]]")
    text = (
        f'{head}\n[[sensor_model.group]]\nlinks = ["base_link"]\nkind = "vl53l1x"\n'
        f"latency_s = 40\n\n[[robot]]{tail}"
    )
    p = write(tmp_path, text)
    with pytest.raises(InvalidFile) as err:
        load_scenario(p)
    ((field, msg),) = lines_of(err, p)
    assert field == "sensor_model.group[0].latency_s"
    assert msg == (
        "must be at most 10 s, got 40 (measurement to reading [s]; 40 looks like "
        "milliseconds: 0.04 s)"
    )


def test_the_controller_parameters_are_checked_whatever_the_skin(tmp_path: Path) -> None:
    text = GOOD.replace('skin = "base8"', 'skin = "base9"').replace(
        'controller = "nsb-linear"', 'controller = "nsb-linear"\nparams = { gama_o = 1 }'
    )
    p = write(tmp_path, text)
    with pytest.raises(FileErrors) as err:
        load_checked(p)
    found = lines_of(err, p)
    assert [f for f, _ in found] == [
        "robot[0] ('youbot').skin",
        "robot[0] ('youbot').params.gama_o",
    ]
    assert "did you mean 'base8'?" in found[0][1] and "did you mean 'gamma_o'?" in found[1][1]


def test_an_initial_ik_is_not_judged_from_a_start_of_the_wrong_length(tmp_path: Path) -> None:
    p = write(
        tmp_path,
        ARM.replace("initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]", "initial_q = [9, 0]").replace(
            "[0.5, 0.0, 0.4], [0.6", "[1.5, 0.0, 0.4], [1.6"
        ),
    )
    with pytest.raises(InvalidFile) as err:
        load_checked(p)
    assert [f for f, _ in lines_of(err, p)] == ["robot[0] ('youbot').initial_q"]
