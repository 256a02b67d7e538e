"""auto_layout: N sensors on the link surfaces, outward normals, deterministic, well spread."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from springskin.errors import InvalidFile, InvalidName
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import RobotInfo
from springskin.robot.skin import Skin, auto_layout
from springskin.robot.surface import geom_area, sample_geom_surface

_N = 60
_DELTA = 1e-4  # [m] step along the normal for the outward test


@pytest.fixture(scope="module")
def posed(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    return data


@pytest.fixture(scope="module")
def layout(model: mujoco.MjModel, info: RobotInfo) -> Skin:
    return auto_layout(model, info.link_names, _N, seed=3)


def _world(model: mujoco.MjModel, skin: Skin) -> tuple[np.ndarray, np.ndarray]:
    pts = MujocoKinematics(model=model).sensor_points(model.qpos0.copy(), skin)
    return pts.pos, pts.normal


def _link_geoms(model: mujoco.MjModel, link: str) -> np.ndarray:
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
    return np.flatnonzero(model.geom_bodyid == bid)


def _min_pairwise(P: np.ndarray) -> float:
    d = np.linalg.norm(P[:, None] - P[None], axis=-1)
    return float(d[np.triu_indices(len(P), 1)].min())


def test_signed_distance_agrees_with_mujoco(model, posed, geom_sdf) -> None:
    """The test's own signed distance, cross-checked with mj_geomDistance on a probe sphere."""
    spec = mujoco.MjSpec.from_string(
        """<mujoco><worldbody>
          <geom type="box" size="0.3 0.2 0.05" pos="0.1 0 0.2" euler="0.3 0.2 0.1"/>
          <geom type="capsule" size="0.04 0.06" pos="-0.2 0.1 0" euler="1 0 0.5"/>
          <geom type="cylinder" size="0.05 0.025" pos="0 -0.3 0.1" euler="1.57 0 0"/>
          <geom type="sphere" size="0.07" pos="0.3 0.3 0.3"/>
          <body name="probe" mocap="true"><geom type="sphere" size="1e-4"/></body>
        </worldbody></mujoco>"""
    )
    m = spec.compile()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    for p in rng.uniform(-0.5, 0.5, (200, 3)):
        d.mocap_pos[0] = p
        mujoco.mj_kinematics(m, d)
        for g in range(4):
            ours = geom_sdf(m, d, g, p)[0]
            if ours > 1e-3:  # MuJoCo's penetration depth is not a signed distance inside
                theirs = mujoco.mj_geomDistance(m, d, g, 4, 10.0, None) + 1e-4
                assert ours == pytest.approx(theirs, abs=1e-6), (g, p)


def test_count_links_and_names(layout: Skin, info: RobotInfo) -> None:
    assert len(layout) == _N
    assert set(layout.links) <= set(info.link_names)
    assert len(set(layout.names)) == _N
    assert len(set(layout.links)) >= 8, "a layout over the whole robot covers most links"


def test_points_lie_on_their_links_surfaces(layout: Skin, model, posed, geom_sdf) -> None:
    P, Nn = _world(model, layout)
    for k, link in enumerate(layout.links):
        geoms = _link_geoms(model, link)
        dist = np.array([geom_sdf(model, posed, int(g), P[k])[0] for g in geoms])
        g = int(geoms[np.argmin(np.abs(dist))])
        assert np.abs(dist).min() < 1e-6, f"sensor {k} on {link}: {np.abs(dist).min():.2e} m"
        # Outward: one step along the normal leaves the geom by exactly that step.
        assert geom_sdf(model, posed, g, P[k] + _DELTA * Nn[k])[0] == pytest.approx(
            _DELTA, abs=1e-9
        )
        assert geom_sdf(model, posed, g, P[k] - _DELTA * Nn[k])[0] < 0.0


def test_normals_are_unit(layout: Skin) -> None:
    np.testing.assert_allclose(np.linalg.norm(layout.normals, axis=1), 1.0, atol=1e-12)


def test_same_seed_same_layout_other_seed_other_layout(model, info: RobotInfo) -> None:
    a = auto_layout(model, info.link_names, 25, seed=11)
    b = auto_layout(model, info.link_names, 25, seed=11)
    c = auto_layout(model, info.link_names, 25, seed=12)
    assert a.sensors == b.sensors
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.allclose(a.positions, c.positions)


def test_points_are_spread(layout: Skin, model, info: RobotInfo) -> None:
    """Farthest-point sampling beats a random pick of as many points from the same surfaces."""
    P, _ = _world(model, layout)
    spread = _min_pairwise(P)
    rng = np.random.default_rng(0)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    geoms = np.concatenate([_link_geoms(model, link) for link in info.link_names])
    areas = np.array([geom_area(int(model.geom_type[g]), model.geom_size[g]) for g in geoms])
    randoms = []
    for _ in range(20):
        counts = rng.multinomial(_N, areas / areas.sum())
        pick = []
        for g, c in zip(geoms, counts, strict=True):
            if c:
                p, _ = sample_geom_surface(int(model.geom_type[g]), model.geom_size[g], c, rng)
                R = data.geom_xmat[g].reshape(3, 3)
                pick.append(p @ R.T + data.geom_xpos[g])
        randoms.append(_min_pairwise(np.vstack(pick)))
    assert spread > 4 * np.median(randoms), (spread, np.median(randoms))
    assert spread > max(randoms)


def test_only_the_chosen_links(model) -> None:
    skin = auto_layout(model, ["arm_link_2", "arm_link_3"], 12, seed=0)
    assert set(skin.links) == {"arm_link_2", "arm_link_3"}
    assert len(skin) == 12


def test_spring_parameters_are_applied(model) -> None:
    skin = auto_layout(model, ["base_link"], 5, rest_length=0.5, threshold=0.25, range=0.8)
    np.testing.assert_allclose(skin.rest_length, 0.5)
    np.testing.assert_allclose(skin.threshold, 0.25)
    np.testing.assert_allclose(skin.range, 0.8)
    assert skin.name == "auto5"


def test_bad_requests_are_rejected(model) -> None:
    with pytest.raises(InvalidName, match="base_link"):
        auto_layout(model, ["no_such_link"], 4)
    with pytest.raises(InvalidName):
        auto_layout(model, ["world"], 4)  # the world body carries no geometry here
    with pytest.raises(InvalidFile, match="at least 1"):
        auto_layout(model, ["base_link"], 0)


@pytest.mark.parametrize(
    "springs",
    [
        {"rest_length": 0.1, "threshold": 0.2},
        {"rest_length": 0.9, "range": 0.5},
        {"threshold": float("nan")},
    ],
)
def test_impossible_springs_are_an_invalid_file(model, springs: dict) -> None:
    with pytest.raises(InvalidFile, match="auto_layout"):
        auto_layout(model, ["base_link"], 3, **springs)


def test_no_sensor_is_buried_inside_another_geom(layout: Skin, model, posed, geom_sdf) -> None:
    P, _ = _world(model, layout)
    supported = [
        g for g in range(model.ngeom) if geom_area(int(model.geom_type[g]), model.geom_size[g]) > 0
    ]
    for k, p in enumerate(P):
        depth = min(geom_sdf(model, posed, g, p)[0] for g in supported)
        assert depth > -1e-6, f"sensor {k} on {layout.links[k]} is {-depth:.3f} m deep"
