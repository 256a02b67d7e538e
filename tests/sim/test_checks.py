"""Load-time checks: a broken start is refused naming the field, unless opted out."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from springskin.errors import FileErrors, InvalidFile
from springskin.sim.checks import start_problems
from springskin.sim.runner import Simulation
from springskin.sim.scenario import parse_scenario, resolve_scenario, shipped_scenarios
from springskin.sim.world import build_world

BASE: dict[str, Any] = {
    "name": "mine",
    "duration": 0.1,
    "t_s": 0.01,
    "mode": "kinematic",
    "robot": [
        {
            "skin": "base8",
            "task": "planar",
            "initial_q": [0, 0, 0, 0, 1.4, 1.0, 0.5, 0],
            "path": {"points": [[0, 0], [0.02, 0]], "speed": 0.2},
        }
    ],
    "obstacle": [{"name": "far", "type": "sphere", "size": [0.1], "pos": [3, 0, 0.1]}],
}


def scenario(**changes: Any) -> Any:
    data = copy.deepcopy(BASE)
    for key, value in changes.items():
        data[key] = value
    return parse_scenario(data, "mine.toml")


def with_obstacle(**fields: Any) -> Any:
    ob = {"name": "ball", "type": "sphere", "size": [0.15], "pos": [0.2, 0.0, 0.15]} | fields
    return scenario(obstacle=[*BASE["obstacle"], ob])


def test_an_obstacle_on_the_robot_is_refused_with_its_name() -> None:
    with pytest.raises(InvalidFile) as err:
        Simulation(with_obstacle())
    assert err.value.field == "obstacle[1] ('ball').pos"
    assert "overlaps robot 'youbot' at t = 0" in str(err.value)
    assert "allow_start_overlap" in str(err.value)


def test_an_obstacle_that_only_comes_close_is_accepted() -> None:
    Simulation(with_obstacle(pos=[0.8, 0.0, 0.15]))  # raises if refused


def test_the_overlap_opt_out_runs_the_scene() -> None:
    sim = Simulation(with_obstacle(allow_start_overlap=True))
    assert sim.run().t.shape == (10,)


def test_a_table_over_the_base_is_refused() -> None:
    table = {"name": "desk", "pos": [0.0, 0.1], "top": [0.5, 0.5], "height": 0.1}
    with pytest.raises(InvalidFile, match=r"table\[0\] \('desk'\)\.pos: overlaps"):
        Simulation(scenario(table=[table]))


def test_initial_q_outside_the_limits_names_the_joint() -> None:
    robot = copy.deepcopy(BASE["robot"][0]) | {"initial_q": [0, 0, 0, 0, 9.0, 1.0, 0.5, 0]}
    with pytest.raises(InvalidFile) as err:
        Simulation(scenario(robot=[robot]))
    assert err.value.field == "robot[0] ('youbot').initial_q[4]"
    assert "arm_joint_2" in str(err.value) and "1.571] rad" in str(err.value)
    robot["allow_outside_limits"] = True
    scn = scenario(robot=[robot])
    assert not [p for p in start_problems(scn, build_world(scn)) if "initial_q" in p[0]]


def test_every_problem_of_the_start_is_listed_at_once() -> None:
    robot = copy.deepcopy(BASE["robot"][0]) | {"initial_q": [0, 0, 0, 9.0, 9.0, 1.0, 0.5, 0]}
    ob = {"name": "ball", "type": "sphere", "size": [0.15], "pos": [0.2, 0.0, 0.15]}
    with pytest.raises(FileErrors) as err:
        Simulation(scenario(robot=[robot], obstacle=[ob]))
    fields = [f for f, _ in err.value.problems]
    assert fields[:2] == ["robot[0] ('youbot').initial_q[3]", "robot[0] ('youbot').initial_q[4]"]
    assert "obstacle[0] ('ball').pos" in fields
    assert str(err.value).count("mine.toml: ") == len(fields)


@pytest.mark.parametrize("name", sorted(shipped_scenarios()))
def test_every_shipped_scenario_passes_the_checks(name: str) -> None:
    sim = Simulation(resolve_scenario(name))  # the checks run after initial_ik
    assert start_problems(sim.scn, sim.world) == []
