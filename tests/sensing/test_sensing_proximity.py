"""ProximitySensors: range, exclusion, field of view, noise, dropout, the mesh path."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.errors import SpringskinError
from springskin.sensing import (
    PROBE_NAME,
    ProximitySensors,
    Readings,
    SensorModel,
    add_probe,
)

# Every test runs with the numpy reference and with the compiled kernels.
pytestmark = pytest.mark.usefixtures("both_paths")

SCENE = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 .1"/>
    <geom name="ball" type="sphere" size=".1" pos="1 0 1"/>
    <geom name="crate" type="box" size=".2 .2 .2" pos="-1 0 1"/>
    <geom name="post" type="cylinder" size=".1 .5" pos="0 1 .5"/>
    <geom name="bar" type="capsule" size=".05 .3" pos="0 -1 1" euler="0 90 0"/>
    <geom name="egg" type="ellipsoid" size=".1 .2 .3" pos="0 0 3"/>
    <body name="mover" mocap="true" pos="5 5 5">
      <geom name="moving" type="sphere" size=".1"/>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def scene():
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def gid(model, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


def ids(model, *names: str) -> np.ndarray:
    return np.array([gid(model, n) for n in names])


def one(positions, normals=None):
    positions = np.atleast_2d(np.asarray(positions, dtype=float))
    if normals is None:
        normals = np.tile([0.0, 0.0, 1.0], (positions.shape[0], 1))
    return positions, np.atleast_2d(np.asarray(normals, dtype=float))


def test_nothing_within_range_is_inf_and_valid(scene) -> None:
    model, data = scene
    sensors = ProximitySensors(model, ids(model, "ball"), sensor_model=SensorModel(range=0.5))
    r = sensors.read(data, *one([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]))
    assert isinstance(r, Readings)
    assert r.distance[0] == np.inf
    assert r.valid[0]
    assert r.geom[0] == -1
    assert not r.seen[0]
    np.testing.assert_array_equal(r.direction[0], 0.0)
    np.testing.assert_array_equal(r.point[0], [0.0, 0.0, 1.0])


def test_sees_the_nearest_geom(scene) -> None:
    model, data = scene
    seen = ids(model, "ball", "crate", "post", "bar")
    sensors = ProximitySensors(model, seen, sensor_model=SensorModel(range=2.0, fov_deg=360))
    p = np.array([0.5, 0.0, 1.0])
    r = sensors.read(data, *one(p))
    assert r.geom[0] == gid(model, "ball")
    assert r.distance[0] == pytest.approx(0.4)
    np.testing.assert_allclose(r.direction[0], [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(r.point[0], [0.9, 0.0, 1.0], atol=1e-12)
    # Exactly at the range still counts as seen.
    at_range = ProximitySensors(model, seen, sensor_model=SensorModel(range=0.4, fov_deg=360))
    assert at_range.read(data, *one(p)).geom[0] == gid(model, "ball")


def test_exclusion_mask(scene) -> None:
    model, data = scene
    seen = ids(model, "ball", "crate")
    p = np.array([[0.5, 0.0, 1.0], [0.5, 0.0, 1.0], [0.5, 0.0, 1.0]])
    exclude = np.array([[False, False], [True, False], [True, True]])
    sensors = ProximitySensors(model, seen, exclude, SensorModel(range=3.0, fov_deg=360))
    r = sensors.read(data, *one(p))
    assert r.geom.tolist() == [gid(model, "ball"), gid(model, "crate"), -1]
    assert r.distance[0] == pytest.approx(0.4)
    assert r.distance[1] == pytest.approx(1.3)
    assert r.distance[2] == np.inf
    assert r.valid.all()


def test_field_of_view(scene) -> None:
    model, data = scene
    seen = ids(model, "ball")
    p = [0.5, 0.0, 1.0]  # the ball is along +x

    def geom_seen(fov: float, normal) -> int:
        s = ProximitySensors(model, seen, sensor_model=SensorModel(range=2.0, fov_deg=fov))
        return int(s.read(data, *one(p, normal)).geom[0])

    ball = gid(model, "ball")
    assert geom_seen(180, [1.0, 0.0, 0.0]) == ball
    assert geom_seen(180, [-1.0, 0.0, 0.0]) == -1  # behind the sensor
    assert geom_seen(360, [-1.0, 0.0, 0.0]) == ball
    # 20 degrees off the normal: inside a 60 degree cone, outside a 30 degree one.
    a = np.radians(20)
    off = [np.cos(a), np.sin(a), 0.0]
    assert geom_seen(60, off) == ball
    assert geom_seen(30, off) == -1
    # Normals need not be unit vectors.
    assert geom_seen(60, [5 * c for c in off]) == ball
    # 100 degrees off: seen only by a cone wider than 200 degrees.
    b = np.radians(100)
    behind = [np.cos(b), np.sin(b), 0.0]
    assert geom_seen(190, behind) == -1
    assert geom_seen(210, behind) == ball


def test_obstacle_behind_is_ignored_for_one_in_front(scene) -> None:
    model, data = scene
    seen = ids(model, "ball", "crate")
    s = ProximitySensors(model, seen, sensor_model=SensorModel(range=3.0))
    # The ball is nearer but behind; the crate is in front.
    r = s.read(data, *one([0.5, 0.0, 1.0], [-1.0, 0.0, 0.0]))
    assert r.geom[0] == gid(model, "crate")
    assert r.distance[0] == pytest.approx(1.3)


def test_inside_an_obstacle_reads_zero(scene) -> None:
    model, data = scene
    s = ProximitySensors(model, ids(model, "crate"), sensor_model=SensorModel(range=1.0))
    # Inside the crate, 0.05 below its +x face; normal facing away from that face.
    r = s.read(data, *one([-0.85, 0.0, 1.0], [-1.0, 0.0, 0.0]))
    assert r.geom[0] == gid(model, "crate")
    assert r.distance[0] == 0.0
    # Into the obstacle: the way out is -v = +x.
    np.testing.assert_allclose(r.direction[0], [-1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(r.point[0], [-0.8, 0.0, 1.0], atol=1e-12)
    # Inside, the obstacle is seen whatever the field of view (here v is behind the sensor).
    r = s.read(data, *one([-0.85, 0.0, 1.0], [1.0, 0.0, 0.0]))
    assert r.geom[0] == gid(model, "crate")
    assert r.distance[0] == 0.0


def test_plane_wall(scene) -> None:
    model, data = scene
    s = ProximitySensors(model, ids(model, "floor"), sensor_model=SensorModel(range=1.0))
    r = s.read(data, *one([[0.3, 0.2, 0.25], [0.0, 0.0, 2.0]], [[0, 0, -1.0], [0, 0, -1.0]]))
    assert r.geom[0] == gid(model, "floor")
    assert r.distance[0] == pytest.approx(0.25)
    np.testing.assert_allclose(r.direction[0], [0.0, 0.0, -1.0], atol=1e-12)
    assert r.distance[1] == np.inf


def test_moving_obstacle_is_tracked() -> None:
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    s = ProximitySensors(
        model, ids(model, "moving"), sensor_model=SensorModel(range=2.0, fov_deg=360)
    )
    p = one([0.0, 0.0, 1.0])
    for x in (0.5, 1.0, 1.5):
        data.mocap_pos[0] = [x, 0.0, 1.0]
        mujoco.mj_kinematics(model, data)
        assert s.read(data, *p).distance[0] == pytest.approx(x - 0.1)


def _noisy(scene, seed: int, noise: float = 0.01, dropout: float = 0.2) -> ProximitySensors:
    model, _ = scene
    return ProximitySensors(
        model,
        ids(model, "ball", "crate", "post"),
        sensor_model=SensorModel(
            range=1.5, fov_deg=360, noise_std=noise, dropout=dropout, seed=seed
        ),
    )


def _positions(n: int = 12) -> np.ndarray:
    rng = np.random.default_rng(7)
    return np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n), np.ones(n)])


def _run(sensors: ProximitySensors, data, ticks: int) -> np.ndarray:
    p, n = one(_positions())
    return np.array([sensors.read(data, p, n).distance for _ in range(ticks)])


def test_noise_and_dropout_are_reproducible(scene) -> None:
    _, data = scene
    a = _run(_noisy(scene, 1), data, 50)
    b = _run(_noisy(scene, 1), data, 50)
    c = _run(_noisy(scene, 2), data, 50)
    np.testing.assert_array_equal(a, b)  # NaN compare equal here
    assert not np.array_equal(a, c, equal_nan=True)
    sensors = _noisy(scene, 1)
    first = _run(sensors, data, 50)
    sensors.reset()
    np.testing.assert_array_equal(_run(sensors, data, 50), first)
    sensors.reset(seed=2)
    np.testing.assert_array_equal(_run(sensors, data, 50), c)


def test_noise_statistics_and_clipping(scene) -> None:
    model, data = scene
    exact = _run(_noisy(scene, 0, noise=0.0, dropout=0.0), data, 1)[0]
    noisy = _run(_noisy(scene, 3, noise=0.01, dropout=0.0), data, 2000)
    seen = np.isfinite(exact)
    assert seen.sum() >= 5
    err = noisy[:, seen] - exact[seen]
    assert abs(err.mean()) < 1e-3
    assert err.std() == pytest.approx(0.01, rel=0.05)
    np.testing.assert_array_equal(noisy[:, ~seen], np.inf)
    # A sensor touching an obstacle never reads below 0; one near the range never above it.
    s = ProximitySensors(
        model, ids(model, "ball"), sensor_model=SensorModel(range=0.3, noise_std=0.05)
    )
    touching = s.read(
        data, *one(np.tile([0.9, 0.0, 1.0], (500, 1)), np.tile([1.0, 0, 0], (500, 1)))
    )
    assert touching.distance.min() == 0.0
    near_range = s.read(
        data, *one(np.tile([0.61, 0.0, 1.0], (500, 1)), np.tile([1.0, 0, 0], (500, 1)))
    )
    assert near_range.distance.max() == pytest.approx(0.3)
    assert (near_range.distance < 0.3).any()


def test_dropout_rate(scene) -> None:
    _, data = scene
    sensors = _noisy(scene, 5, noise=0.0, dropout=0.2)
    p, n = one(_positions())
    failed = 0
    total = 0
    for _ in range(1000):
        r = sensors.read(data, p, n)
        bad = ~r.valid
        failed += bad.sum()
        total += bad.size
        assert np.isnan(r.distance[bad]).all()
        assert not np.isnan(r.distance[~bad]).any()
        np.testing.assert_array_equal(r.direction[bad], 0.0)
        np.testing.assert_array_equal(r.point[bad], p[bad])
        assert (r.geom[bad] == -1).all()
    # Binomial: 12000 draws at p = 0.2 have a standard deviation of ~0.0037.
    assert failed / total == pytest.approx(0.2, abs=0.015)
    never = _noisy(scene, 5, noise=0.0, dropout=0.0)
    always = _noisy(scene, 5, noise=0.0, dropout=1.0)
    assert never.read(data, p, n).valid.all()
    assert not always.read(data, p, n).valid.any()


def test_noncontiguous_ids_match_contiguous(scene) -> None:
    model, data = scene
    names = ("ball", "bar", "post", "crate", "egg", "floor")
    scrambled = ProximitySensors(model, ids(model, *names), sensor_model=SensorModel(range=3))
    ordered = ProximitySensors(
        model,
        np.arange(gid(model, "floor"), gid(model, "egg") + 1),
        sensor_model=SensorModel(range=3),
    )
    p = _positions(30)
    normals = np.random.default_rng(0).normal(size=(30, 3))
    a = scrambled.read(data, p, normals)
    b = ordered.read(data, p, normals)
    np.testing.assert_allclose(a.distance, b.distance)
    np.testing.assert_array_equal(a.geom, b.geom)


@settings(max_examples=60, deadline=None)
@given(
    positions=st.lists(
        st.tuples(*[st.floats(-2.0, 2.0, allow_nan=False)] * 3), min_size=1, max_size=20
    ),
    normal_seed=st.integers(0, 2**16),
    fov=st.sampled_from([30.0, 90.0, 180.0, 270.0, 360.0]),
    rng_range=st.floats(0.05, 4.0),
)
def test_readings_are_well_formed(scene, positions, normal_seed, fov, rng_range) -> None:
    model, data = scene
    seen = np.array([g for g in range(model.ngeom)])
    s = ProximitySensors(model, seen, sensor_model=SensorModel(range=rng_range, fov_deg=fov))
    p = np.array(positions)
    normals = np.random.default_rng(normal_seed).normal(size=p.shape)
    r = s.read(data, p, normals)
    assert r.valid.all()
    assert not np.isnan(r.distance).any()
    assert np.isfinite(r.direction).all() and np.isfinite(r.point).all()
    seen_k = r.geom >= 0
    np.testing.assert_array_equal(seen_k, np.isfinite(r.distance))
    assert (r.distance[seen_k] >= 0).all() and (r.distance[seen_k] <= rng_range).all()
    np.testing.assert_allclose(np.linalg.norm(r.direction[seen_k], axis=1), 1.0)
    np.testing.assert_array_equal(r.direction[~seen_k], 0.0)
    np.testing.assert_array_equal(r.point[~seen_k], p[~seen_k])
    outside = seen_k & (r.distance > 0)
    np.testing.assert_allclose(
        p[outside] + r.distance[outside, None] * r.direction[outside], r.point[outside], atol=1e-9
    )


def _mesh_scene(with_probe: bool = True) -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    corners = [[x, y, z] for x in (-0.2, 0.2) for y in (-0.2, 0.2) for z in (-0.2, 0.2)]
    spec.add_mesh(name="cube", uservert=np.ravel(corners).tolist())
    spec.worldbody.add_geom(
        name="mesh", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="cube", pos=[1, 0, 0.5]
    )
    spec.worldbody.add_geom(
        name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.2, 0.2, 0.2], pos=[-1, 0, 0.5]
    )
    if with_probe:
        add_probe(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_mesh_matches_the_equal_box() -> None:
    model, data = _mesh_scene()
    seen = ids(model, "mesh", "box")
    s = ProximitySensors(model, seen, sensor_model=SensorModel(range=2.0, fov_deg=360))
    rng = np.random.default_rng(2)
    local = rng.uniform(-0.6, 0.6, (40, 3))
    local = local[np.abs(local).max(axis=1) > 0.25]  # outside the cube
    mesh_side = s.read(data, local + [1, 0, 0.5], np.tile([0, 0, 1.0], (len(local), 1)))
    box_side = s.read(data, local + [-1, 0, 0.5], np.tile([0, 0, 1.0], (len(local), 1)))
    assert (mesh_side.geom == gid(model, "mesh")).all()
    assert (box_side.geom == gid(model, "box")).all()
    np.testing.assert_allclose(mesh_side.distance, box_side.distance, atol=1e-6)
    np.testing.assert_allclose(mesh_side.direction, box_side.direction, atol=1e-5)
    np.testing.assert_allclose(mesh_side.point - [1, 0, 0], box_side.point + [1, 0, 0], atol=1e-6)
    # Inside the mesh: reads 0, direction into it (the way out is -v, through the +x face).
    inside = s.read(data, *one([1.15, 0.05, 0.5], [1, 0, 0]))
    assert inside.distance[0] == 0.0
    np.testing.assert_allclose(inside.direction[0], [-1.0, 0.0, 0.0], atol=1e-5)
    # Exclusion and the cone apply to meshes too.
    excl = ProximitySensors(
        model, seen, np.array([[True, False]]), SensorModel(range=1.0, fov_deg=360)
    )
    assert excl.read(data, *one([0.6, 0, 0.5])).geom[0] == -1
    cone = ProximitySensors(model, seen, sensor_model=SensorModel(range=1.0))
    assert cone.read(data, *one([0.6, 0, 0.5], [-1, 0, 0])).geom[0] == -1
    assert cone.read(data, *one([0.6, 0, 0.5], [1, 0, 0])).geom[0] == gid(model, "mesh")


def test_mesh_without_probe_raises() -> None:
    model, _ = _mesh_scene(with_probe=False)
    with pytest.raises(SpringskinError, match=PROBE_NAME):
        ProximitySensors(model, ids(model, "mesh"))


def test_probe_is_not_an_obstacle() -> None:
    model, _ = _mesh_scene()
    with pytest.raises(SpringskinError, match="probe"):
        ProximitySensors(model, ids(model, "box", PROBE_NAME))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"range": 0.0}, "range"),
        ({"range": -1.0}, "range"),
        ({"range": float("inf")}, "range"),
        ({"fov_deg": 0.0}, "fov_deg"),
        ({"fov_deg": 361.0}, "fov_deg"),
        ({"noise_std": -0.1}, "noise_std"),
        ({"dropout": -0.1}, "dropout"),
        ({"dropout": 1.5}, "dropout"),
    ],
)
def test_invalid_sensor_model(kwargs, match) -> None:
    with pytest.raises(SpringskinError, match=match):
        SensorModel(**kwargs)


def test_invalid_construction(scene) -> None:
    model, _ = scene
    with pytest.raises(SpringskinError, match="ids must be in"):
        ProximitySensors(model, np.array([0, model.ngeom]))
    with pytest.raises(SpringskinError, match="unique"):
        ProximitySensors(model, np.array([1, 1]))
    with pytest.raises(SpringskinError, match="1-D"):
        ProximitySensors(model, np.array([[1, 2]]))
    with pytest.raises(SpringskinError, match="exclude"):
        ProximitySensors(model, np.array([1, 2]), np.zeros((3, 3), dtype=bool))
    with pytest.raises(SpringskinError, match="exclude"):
        ProximitySensors(model, np.array([1, 2]), np.zeros((3, 2)))
    with pytest.raises(SpringskinError, match="SensorModel"):
        ProximitySensors(model, np.array([1]), sensor_model={"range": 1.0})


def test_invalid_read(scene) -> None:
    model, data = scene
    s = ProximitySensors(model, np.array([1, 2]), np.zeros((2, 2), dtype=bool))
    good = np.zeros((2, 3))
    with pytest.raises(SpringskinError, match="shapes"):
        s.read(data, np.zeros((2, 2)), good)
    with pytest.raises(SpringskinError, match="shapes"):
        s.read(data, good, np.zeros((3, 3)))
    with pytest.raises(SpringskinError, match="2 sensors"):
        s.read(data, np.zeros((3, 3)), np.ones((3, 3)))
    with pytest.raises(SpringskinError, match="finite"):
        s.read(data, np.array([[0.0, np.nan, 0.0], [0.0, 0.0, 0.0]]), np.ones((2, 3)))
    narrow = ProximitySensors(model, np.array([1, 2]), sensor_model=SensorModel(fov_deg=90))
    with pytest.raises(SpringskinError, match="normals"):
        narrow.read(data, good, np.zeros((2, 3)))
    assert "ProximitySensors(n_geoms=2" in repr(s)
