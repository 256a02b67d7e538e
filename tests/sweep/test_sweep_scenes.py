"""Random scenes: one seed, one scene; every scene valid, the robot starting free."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from springskin.errors import SpringskinError
from springskin.robot.kinematics import MujocoKinematics
from springskin.scenes.primitives import obstacle_distances, robot_hull
from springskin.scenes.random_scenes import (
    DROPOUT,
    NOISE_STD,
    T_S,
    generate_scene,
    generate_scene_data,
)
from springskin.sim.scenario import parse_scenario
from springskin.sweep.scenes import SCENE_STRIDE, scene_info, scene_seed, scene_toml

SEEDS = range(200)


@pytest.fixture(scope="module")
def data() -> dict[int, dict]:
    return {s: generate_scene_data(s) for s in SEEDS}


def test_scene_seed_rule() -> None:
    assert scene_seed(0, 0) == 0
    assert scene_seed(3, 17) == 3 * SCENE_STRIDE + 17
    with pytest.raises(SpringskinError, match=">= 0"):
        scene_seed(-1, 0)
    with pytest.raises(SpringskinError, match="at most"):
        scene_seed(1, SCENE_STRIDE)
    with pytest.raises(SpringskinError, match=">= 0"):
        generate_scene_data(-5)


def test_same_seed_same_scene(data: dict[int, dict]) -> None:
    for s in (0, 7, 123):
        assert generate_scene_data(s) == data[s]
    assert data[1] != data[2]


def test_every_scene_validates(data: dict[int, dict]) -> None:
    for s, d in data.items():
        scn = parse_scenario(d, f"seed {s}")
        assert scn.seed == s
        assert scn.t_s == T_S and scn.mode == "kinematic"
        assert 6.0 <= scn.duration <= 8.5
        assert scn.sensor_model.fov_deg == 360.0 and not scn.sensor_model.self_sensing
        assert 1 <= len(scn.obstacle) <= 4
        assert {o.type for o in scn.obstacle} <= {"sphere", "box", "cylinder", "capsule"}


def test_mix_of_kinds_noise_and_motion(data: dict[int, dict]) -> None:
    infos = [scene_info(s, parse_scenario(d, "x")) for s, d in data.items()]
    kinds = [i["kind"] for i in infos]
    noisy = [i for i in infos if i["noisy"]]
    assert 70 <= kinds.count("base") <= 130
    assert 70 <= len(noisy) <= 130
    assert all(i["noise_std_m"] == NOISE_STD and i["dropout"] == DROPOUT for i in noisy)
    assert all(i["noise_std_m"] == 0 and i["dropout"] == 0 for i in infos if not i["noisy"])
    for kind in ("base", "arm"):
        mine = [i for i in infos if i["kind"] == kind]
        assert any(i["moving_obstacles"] for i in mine)
        assert any(i["moving_obstacles"] < i["obstacles"] for i in mine)
    feasible = sum(i["feasible"] for i in infos)
    assert 0.7 * len(infos) <= feasible < len(infos)  # mostly feasible, some not


def test_obstacles_start_clear_of_the_robot(data: dict[int, dict]) -> None:
    kin = MujocoKinematics("youbot")
    hull = robot_hull()
    for d in data.values():
        q0 = np.asarray(d["robot"][0]["initial_q"])
        pts = kin.sensor_points(q0, hull).pos
        for ob in d["obstacle"]:
            gap = obstacle_distances(pts, ob) - hull.radii
            assert gap.min() > 0.1, (d["seed"], ob["name"])


def test_hull_covers_the_chassis() -> None:
    hull = robot_hull()
    base = np.array(hull.links) == "base_chassis"
    assert not base.any()  # spheres belong to links, not geoms
    on_base = np.array(hull.links) == "base_link"
    corners = np.array(
        [[sx * 0.29, sy * 0.19, sz * 0.05] for sx in (1, -1) for sy in (1, -1) for sz in (1, -1)]
    )
    d = np.linalg.norm(corners[:, None] - hull.positions[on_base][None], axis=2)
    assert (d <= hull.radii[on_base][None] + 1e-9).any(axis=1).all()


def test_arm_scenes_start_on_their_path(data: dict[int, dict]) -> None:
    kin = MujocoKinematics("youbot")
    arm = [d for d in data.values() if d["robot"][0]["task"] == "position"][:20]
    assert arm
    for d in arm:
        r = d["robot"][0]
        ee = kin.frame_pose(np.asarray(r["initial_q"]), kin.info.ee_site).pos
        assert np.linalg.norm(ee - np.asarray(r["path"]["points"][0])) < 1e-3


def test_toml_round_trip(data: dict[int, dict]) -> None:
    for s in (0, 1, 2, 3):
        text = scene_toml(data[s])
        assert tomllib.loads(text) == data[s]
    from_toml = parse_scenario(tomllib.loads(scene_toml(data[5])), "x")
    assert from_toml.model_dump() == generate_scene(5).model_dump()


def test_dynamic_scenes_differ_only_in_their_physics() -> None:
    kin, dyn = generate_scene_data(11), generate_scene_data(11, dynamic=True)
    assert dyn["mode"] == "dynamic" and dyn["physics_dt"] == 0.002
    for key in ("robot", "obstacle", "duration", "sensor_model"):
        assert kin[key] == dyn[key]
