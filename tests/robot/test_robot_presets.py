"""The shipped skin presets: sizes, links, sensors on the link surfaces with outward normals."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import RobotInfo
from springskin.robot.skin import PRESET_NAMES, Skin, preset

_DELTA = 1e-4  # [m] step along the normal for the outward test
_FULL17: Skin = preset("full17")


@pytest.fixture(scope="module")
def posed(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return data


def _surface_geom(
    model, data, geom_sdf, link: str, p: np.ndarray, n: np.ndarray, tilt_deg: float = 0.0
) -> int:
    """The geom of ``link`` whose surface holds p, checked to be left outward along n.

    ``tilt_deg``: n may lean this far from the surface's normal (a skin tilted for zones).
    """
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
    geoms = np.flatnonzero(model.geom_bodyid == bid)
    dist = [abs(geom_sdf(model, data, int(g), p)[0]) for g in geoms]
    g = int(geoms[int(np.argmin(dist))])
    assert min(dist) < 1e-6, f"{link}: {p} is {min(dist):.2e} m from the nearest surface"
    out = geom_sdf(model, data, g, p + _DELTA * n)[0]
    inward = geom_sdf(model, data, g, p - _DELTA * n)[0]
    if tilt_deg == 0.0:
        assert out == pytest.approx(_DELTA, abs=1e-9), f"{link}: normal {n} is not outward"
    else:
        lean = np.cos(np.radians(tilt_deg + 2.0)) * _DELTA  # 2°: a curved surface's own lean
        assert out >= lean, f"{link}: normal {n} leans more than {tilt_deg}° off the surface's"
    assert inward < 0.0, f"{link}: normal {n} does not point out of the geom"
    return g


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_preset_sensors_sit_on_their_links_with_outward_normals(
    name: str, info: RobotInfo, mjk: MujocoKinematics, model, posed, geom_sdf
) -> None:
    skin = preset(name, info.link_names)
    pts = mjk.sensor_points(np.zeros(8), skin)
    for k, link in enumerate(skin.links):
        if link == "gripper":
            continue  # between the fingertips, at the ee site: see the full17 tests
        # tof87's sensors are tilted by up to 40° for their zones (springskin.robot.coverage)
        tilt = 40.0 if name == "tof87" else 0.0
        _surface_geom(model, posed, geom_sdf, link, pts.pos[k], pts.normal[k], tilt)
    np.testing.assert_allclose(np.linalg.norm(skin.normals, axis=1), 1.0, atol=1e-12)
    assert np.all(skin.threshold <= skin.rest_length)
    assert np.all(skin.rest_length <= skin.range)
    assert len(set(skin.names)) == len(skin)


def test_base8(info: RobotInfo, model, posed, geom_sdf, mjk: MujocoKinematics) -> None:
    skin = preset("base8", info.link_names)
    assert len(skin) == 8
    assert set(skin.links) == {"base_link"}
    pts = mjk.sensor_points(np.zeros(8), skin)
    chassis = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "base_chassis")
    for k in range(8):
        assert _surface_geom(model, posed, geom_sdf, "base_link", pts.pos[k], pts.normal[k]) == (
            chassis
        )
    # Around the perimeter: horizontal normals, 45 degrees apart, at mid-height of the chassis.
    np.testing.assert_allclose(skin.normals[:, 2], 0.0)
    np.testing.assert_allclose(skin.positions[:, 2], 0.0)
    angles = np.sort(np.degrees(np.arctan2(skin.normals[:, 1], skin.normals[:, 0])) % 360)
    np.testing.assert_allclose(np.diff(angles), 45.0, atol=1e-3)
    # Springs of case 1: r_k = 0.9 m, f = 0.40 m.
    np.testing.assert_allclose(skin.rest_length, 0.9)
    np.testing.assert_allclose(skin.threshold, 0.4)


def test_base_arm16() -> None:
    base8, skin = preset("base8"), preset("base_arm16")
    assert len(skin) == 16
    assert skin.sensors[:8] == base8.sensors
    links = skin.links[8:]
    assert links.count("arm_link_2") == 4 and links.count("arm_link_3") == 4
    # Smaller thresholds on the arm than on the base.
    assert skin.threshold[8:].max() < skin.threshold[:8].min()


def test_full17_has_one_sensor_at_the_end_effector() -> None:
    skin = preset("full17")
    assert len(skin) == 17
    assert skin.sensors[:16] == preset("base_arm16").sensors
    assert skin.links.count("gripper") == 1
    assert skin.links[16] == "gripper"


def test_full17_gripper_sensor_is_between_the_fingers(model, posed, geom_sdf) -> None:
    skin = preset("full17")
    pts = MujocoKinematics(model=model).sensor_points(np.zeros(8), skin)
    p = pts.pos[16]
    names = ("gripper_palm", "finger_left", "finger_right")
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in names]
    gaps = {g: geom_sdf(model, posed, i, p)[0] for g, i in zip(names, ids, strict=True)}
    assert all(d > 0 for d in gaps.values()), gaps  # in free space, not inside the hand
    assert gaps["finger_left"] == pytest.approx(gaps["finger_right"], abs=1e-12)
    tips = [posed.geom_xpos[i][2] - model.geom_size[i][2] for i in ids[1:]]
    fingers_top = [posed.geom_xpos[i][2] + model.geom_size[i][2] for i in ids[1:]]
    assert max(tips) < p[2] < min(fingers_top)  # within the fingers' length (q = 0: hand down)


@settings(max_examples=40, deadline=None)
@given(q=st.lists(st.floats(-1.1, 1.1), min_size=8, max_size=8).map(np.array))
def test_full17_gripper_sensor_is_at_the_ee_site(mjk: MujocoKinematics, q: np.ndarray) -> None:
    skin = _FULL17
    k = skin.links.index("gripper")
    pts = mjk.sensor_points(q, skin)
    ee = mjk.frame_pose(q, "ee")
    # Within 0.1 mm (the preset's coordinate is rounded; the arm's repeatability is 1 mm).
    np.testing.assert_allclose(pts.pos[k], ee.pos, atol=1e-4)
    # It looks along the approach direction, the ee frame's z axis.
    np.testing.assert_allclose(pts.normal[k], ee.R[:, 2], atol=1e-12)
    np.testing.assert_allclose(pts.jac[k], ee.jac[:3], atol=1e-4)
