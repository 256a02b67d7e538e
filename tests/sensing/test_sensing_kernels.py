"""The compiled sensing kernels against the numpy reference, and the switch between them."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sensing_helpers import TYPE_IDS, TYPE_NAMES, rotation

from springskin.errors import SpringskinError
from springskin.sensing import PrimitiveDistance, ProximitySensors, SensorModel, point_distances

TOL = 1e-12
SETTINGS = settings(max_examples=60, deadline=None)
# Points nearer than this to a shape's core (its surface for a box, a cylinder or a plane, its
# centre for a sphere, its segment for a capsule) are left out of the random scenes: there the
# direction amplifies a rounding of the local coordinates by 1 / distance, and 1e-16 / 1e-3 is
# still far below the tolerance.
NEAR_CORE = 1e-3


def random_shapes(rng: np.random.Generator, n_shapes: int, types: list[str] | None = None):
    """Types, sizes and random poses of ``n_shapes`` primitives of every type, in turn."""
    names = types or list(TYPE_NAMES)
    kinds = np.array([TYPE_IDS[names[i % len(names)]] for i in range(n_shapes)])
    rng.shuffle(kinds)
    size = rng.uniform(0.03, 0.6, (n_shapes, 3))
    pos = rng.uniform(-1.5, 1.5, (n_shapes, 3))
    rot = np.stack([rotation(rng.normal(size=4)) for _ in range(n_shapes)])
    return kinds, size, pos, rot


def random_points(rng, n_points, kinds, size, pos, rot, inside: float = 0.3) -> np.ndarray:
    """Points in the scene, a fraction of them inside the shapes, none next to a core."""
    points = np.empty((0, 3))
    ref = PrimitiveDistance(kinds, size, jit=False)
    radius = np.where(np.isin(kinds, [TYPE_IDS["sphere"], TYPE_IDS["capsule"]]), size[:, 0], 0.0)
    core = kinds != TYPE_IDS["ellipsoid"]
    while points.shape[0] < n_points:
        m = 2 * n_points
        cand = rng.uniform(-2.5, 2.5, (m, 3))
        which = rng.integers(0, kinds.size, m)
        near = rng.random(m) < inside
        local = rng.uniform(-1.0, 1.0, (m, 3)) * size[which]
        cand[near] = pos[which[near]] + np.einsum("kij,kj->ki", rot[which[near]], local[near])
        to_core = ref(cand, pos, rot).distance + radius
        ok = ~np.any(core & (np.abs(to_core) < NEAR_CORE), axis=1)
        points = np.vstack([points, cand[ok]])
    return points[:n_points]


def assert_nearest_equal(a, b) -> None:
    np.testing.assert_allclose(a.distance, b.distance, rtol=0, atol=TOL)
    np.testing.assert_allclose(a.point, b.point, rtol=0, atol=TOL)
    np.testing.assert_allclose(a.direction, b.direction, rtol=0, atol=TOL)


# --- geometry ---------------------------------------------------------------------------------


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    n_shapes=st.integers(1, 13),
    n_points=st.sampled_from([1, 2, 17, 65, 300]),
    only=st.sampled_from([None, *TYPE_NAMES]),
)
def test_geometry_kernel_equals_numpy(seed, n_shapes, n_points, only) -> None:
    rng = np.random.default_rng(seed)
    kinds, size, pos, rot = random_shapes(rng, n_shapes, None if only is None else [only])
    points = random_points(rng, n_points, kinds, size, pos, rot)
    ref = PrimitiveDistance(kinds, size, jit=False)(points, pos, rot)
    res = PrimitiveDistance(kinds, size, jit=True)(points, pos, rot)
    assert_nearest_equal(res, ref)


def test_geometry_kernel_n1000_every_type() -> None:
    rng = np.random.default_rng(11)
    kinds, size, pos, rot = random_shapes(rng, 12)
    points = random_points(rng, 1000, kinds, size, pos, rot)
    ref = point_distances(points, kinds, size, pos, rot, jit=False)
    res = point_distances(points, kinds, size, pos, rot, jit=True)
    assert res.distance.shape == (1000, 12)
    assert (ref.distance < 0).sum() > 100  # many points inside
    assert_nearest_equal(res, ref)


# Degenerate points (centres, axes, medial planes, surfaces) with poses whose local coordinates
# are exact in both computations, so that the same tie-breaking rule must give the same answer.
_EXACT_ROTATIONS = [
    np.eye(3),
    np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]),
    np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
    np.diag([-1.0, 1.0, -1.0]),
]


@pytest.mark.parametrize("type_name", TYPE_NAMES)
@pytest.mark.parametrize("r", range(len(_EXACT_ROTATIONS)))
@pytest.mark.parametrize("sizes", [(0.5, 0.25, 0.375), (0.25, 0.5, 0.375), (0.5, 0.375, 0.25)])
def test_geometry_kernel_degenerate_points(type_name: str, r: int, sizes) -> None:
    # Cylinders and capsules both wider than long and longer than wide; ellipsoids with their
    # axes in and out of order.
    size = np.array(sizes)
    rot = _EXACT_ROTATIONS[r]
    pos = np.array([0.25, -0.5, 1.0])
    a, b, c = size
    local = np.array(
        [
            [0, 0, 0],
            [0, 0, b / 2],
            [0, 0, -c / 2],
            [a / 2, 0, 0],
            [a - b / 2, b / 2, 0],  # box: as deep below x as below y
            [a - 0.125, 0, b - 0.125],  # cylinder: as deep inside the side as below the cap
            [0, 0, c],
            [0, 0, a + b],
            [a, 0, b],
            [a, b, c],
            [0.125, 0, 0],
            [0, 0.125, 0],
            [2.0, 0.0, 0.0],
            [0.0, -2.0, 0.0],
            [1.0, 1.0, 1.0],
        ]
    )
    points = pos + local @ rot.T
    kinds = np.array([TYPE_IDS[type_name]])
    ref = point_distances(points, kinds, size[None], pos[None], rot[None], jit=False)
    res = point_distances(points, kinds, size[None], pos[None], rot[None], jit=True)
    assert_nearest_equal(res, ref)
    assert np.all(np.isfinite(res.direction))
    np.testing.assert_allclose(np.linalg.norm(res.direction, axis=-1), 1.0, atol=1e-12)


def test_geometry_kernel_returns_fresh_arrays() -> None:
    rng = np.random.default_rng(3)
    kinds, size, pos, rot = random_shapes(rng, 6)
    shapes = PrimitiveDistance(kinds, size, jit=True)
    a = rng.normal(size=(5, 3))
    first = shapes(a, pos, rot)
    kept = first.distance.copy()
    shapes(rng.normal(size=(5, 3)), pos, rot)
    np.testing.assert_array_equal(first.distance, kept)
    # Non-contiguous and integer inputs are accepted as by the numpy code.
    wide = np.zeros((5, 6))
    wide[:, ::2] = a
    np.testing.assert_array_equal(shapes(wide[:, ::2], pos, rot).distance, kept)
    ints = np.array([[0, 1, 2], [1, 0, 0]])
    np.testing.assert_allclose(
        shapes(ints, pos, rot).distance,
        PrimitiveDistance(kinds, size, jit=False)(ints, pos, rot).distance,
        atol=TOL,
    )
    assert "jit=True" in repr(shapes)


def test_jit_default_follows_the_switch(monkeypatch) -> None:
    kinds, size = np.array([TYPE_IDS["sphere"]]), np.ones((1, 3))
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "1")
    assert not PrimitiveDistance(kinds, size).jit
    assert PrimitiveDistance(kinds, size, jit=True).jit
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "0")
    assert PrimitiveDistance(kinds, size).jit
    assert not PrimitiveDistance(kinds, size, jit=False).jit


# --- proximity sensors ------------------------------------------------------------------------


def scene_model(kinds: np.ndarray, size: np.ndarray) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A model with the given primitives on the world body (poses are set on the data)."""
    spec = mujoco.MjSpec()
    for t, s in zip(kinds, size, strict=True):
        spec.worldbody.add_geom(type=mujoco.mjtGeom(int(t)), size=s.tolist())
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def place(data: mujoco.MjData, pos: np.ndarray, rot: np.ndarray) -> None:
    data.geom_xpos[:] = pos
    data.geom_xmat[:] = rot.reshape(-1, 9)


def assert_readings_equal(a, b) -> None:
    np.testing.assert_array_equal(a.geom, b.geom)
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_allclose(a.distance, b.distance, rtol=0, atol=TOL)  # inf and NaN equal
    np.testing.assert_allclose(a.direction, b.direction, rtol=0, atol=TOL)
    np.testing.assert_allclose(a.point, b.point, rtol=0, atol=TOL)
    for r in (a, b):
        assert r.distance.dtype == np.float64 and r.direction.shape == r.point.shape
        assert r.valid.dtype == np.bool_ and r.geom.dtype == np.int64


def sensor_pair(model, seen, exclude, sm):
    return (
        ProximitySensors(model, seen, exclude, sm, jit=False),
        ProximitySensors(model, seen, exclude, sm, jit=True),
    )


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    n_shapes=st.integers(1, 12),
    n=st.sampled_from([1, 3, 17, 1000]),
    fov=st.sampled_from([30.0, 90.0, 180.0, 270.0, 360.0]),
    reach=st.sampled_from([0.05, 0.3, 1.0, 4.0]),
    exclusion=st.sampled_from(["none", "some", "all"]),
    contiguous=st.booleans(),
)
def test_read_kernel_equals_numpy(seed, n_shapes, n, fov, reach, exclusion, contiguous) -> None:
    rng = np.random.default_rng(seed)
    kinds, size, pos, rot = random_shapes(rng, n_shapes)
    model, data = scene_model(kinds, size)
    place(data, pos, rot)
    seen = np.arange(n_shapes)
    if not contiguous:
        seen = rng.permutation(n_shapes)[: max(1, n_shapes - 1)]
    positions = random_points(rng, n, kinds[seen], size[seen], pos[seen], rot[seen])
    normals = rng.normal(size=(n, 3)) * rng.uniform(0.1, 3.0, (n, 1))  # any length
    exclude = None
    if exclusion == "some":
        exclude = rng.random((n, seen.size)) < 0.3
    elif exclusion == "all":
        exclude = np.ones((n, seen.size), dtype=bool)
    ref, res = sensor_pair(model, seen, exclude, SensorModel(range=reach, fov_deg=fov))
    a, b = ref.read(data, positions, normals), res.read(data, positions, normals)
    assert_readings_equal(b, a)
    if exclusion == "all":
        assert (b.geom == -1).all()


def test_read_kernel_n1000_sees_every_case() -> None:
    rng = np.random.default_rng(5)
    kinds, size, pos, rot = random_shapes(rng, 12)
    model, data = scene_model(kinds, size)
    place(data, pos, rot)
    seen = np.arange(12)
    positions = random_points(rng, 1000, kinds, size, pos, rot, inside=0.5)
    normals = rng.normal(size=(1000, 3))
    exclude = rng.random((1000, 12)) < 0.2
    for fov in (90.0, 180.0, 360.0):
        ref, res = sensor_pair(model, seen, exclude, SensorModel(range=0.5, fov_deg=fov))
        a, b = ref.read(data, positions, normals), res.read(data, positions, normals)
        assert_readings_equal(b, a)
        assert (a.distance == 0).sum() > 50  # inside obstacles
        assert np.isinf(a.distance).sum() > 50  # nothing within range
        assert np.unique(a.geom[a.geom >= 0]).size == 12  # every shape seen by some sensor


def test_ties_go_to_the_first_geom() -> None:
    # Two equal spheres in the same place, and a third equal one elsewhere.
    kinds = np.full(3, TYPE_IDS["sphere"])
    model, data = scene_model(kinds, np.full((3, 3), 0.25))
    place(data, np.array([[1.0, 0, 0], [1.0, 0, 0], [-1.0, 0, 0]]), np.tile(np.eye(3), (3, 1, 1)))
    positions = np.array([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]])
    for order in ([0, 1, 2], [1, 0, 2], [2, 1, 0]):
        seen = np.array(order)
        ref, res = sensor_pair(model, seen, None, SensorModel(range=2.0, fov_deg=360))
        a, b = ref.read(data, positions, positions), res.read(data, positions, positions)
        assert_readings_equal(b, a)
        # The sensor at the origin is as far from all three: the first seen geom wins.
        assert b.geom[0] == order[0]
        assert b.geom[1] == b.geom[2] == next(g for g in order if g in (0, 1))
    # Exactly at the range counts as seen.
    ref, res = sensor_pair(model, np.arange(3), None, SensorModel(range=0.75, fov_deg=360))
    assert_readings_equal(
        res.read(data, positions, positions), ref.read(data, positions, positions)
    )
    assert res.read(data, positions, positions).geom[0] == 0


def test_nothing_within_range() -> None:
    rng = np.random.default_rng(8)
    kinds, size, pos, rot = random_shapes(rng, 6, ["sphere", "box", "capsule"])
    model, data = scene_model(kinds, size)
    place(data, pos + 50.0, rot)
    positions = rng.uniform(-1, 1, (17, 3))
    for sm in (SensorModel(range=1.0), SensorModel(range=1.0, noise_std=0.1, dropout=0.3)):
        ref, res = sensor_pair(model, np.arange(6), None, sm)
        for _ in range(3):
            a, b = ref.read(data, positions, positions), res.read(data, positions, positions)
            assert_readings_equal(b, a)
            assert np.isinf(b.distance[b.valid]).all()
            np.testing.assert_array_equal(b.point, positions)


@pytest.mark.parametrize("n", [1, 17, 1000])
@pytest.mark.parametrize(("noise", "dropout"), [(0.02, 0.0), (0.0, 0.25), (0.02, 0.25)])
def test_noise_and_dropout_match_the_reference(n, noise, dropout) -> None:
    rng = np.random.default_rng(n)
    kinds, size, pos, rot = random_shapes(rng, 8)
    model, data = scene_model(kinds, size)
    place(data, pos, rot)
    positions = random_points(rng, n, kinds, size, pos, rot)
    normals = rng.normal(size=(n, 3))
    sm = SensorModel(range=1.0, fov_deg=270.0, noise_std=noise, dropout=dropout, seed=42)
    ref, res = sensor_pair(model, np.arange(8), None, sm)
    for tick in range(20):
        moved = positions + 0.01 * tick
        a, b = ref.read(data, moved, normals), res.read(data, moved, normals)
        assert_readings_equal(b, a)
    # A failed read draws nothing, in both: the streams stay together.
    bad = positions.copy()
    bad[0, 1] = np.nan
    for s in (ref, res):
        with pytest.raises(SpringskinError, match="finite"):
            s.read(data, bad, normals)
    assert_readings_equal(res.read(data, positions, normals), ref.read(data, positions, normals))
    ref.reset(seed=3)
    res.reset(seed=3)
    assert_readings_equal(res.read(data, positions, normals), ref.read(data, positions, normals))


def test_read_returns_fresh_arrays_and_reads_poses_in_place() -> None:
    model, data = scene_model(np.array([TYPE_IDS["sphere"]]), np.array([[0.1, 0, 0]]))
    s = ProximitySensors(model, np.array([0]), sensor_model=SensorModel(fov_deg=360), jit=True)
    p = np.zeros((1, 3))
    place(data, np.array([[0.5, 0.0, 0.0]]), np.eye(3)[None])
    first = s.read(data, p, p + 1)
    place(data, np.array([[0.7, 0.0, 0.0]]), np.eye(3)[None])
    second = s.read(data, p, p + 1)
    assert first.distance[0] == pytest.approx(0.4)
    assert second.distance[0] == pytest.approx(0.6)
    assert first.direction is not second.direction and first.point is not second.point
    # Non-contiguous sensor arrays are read as they are.
    wide = np.zeros((1, 6))
    assert s.read(data, wide[:, ::2], (wide + 1)[:, ::2]).distance[0] == pytest.approx(0.6)


@pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")
def test_kernel_errors_match_the_reference() -> None:
    model, data = scene_model(np.array([TYPE_IDS["sphere"], TYPE_IDS["box"]]), np.full((2, 3), 0.2))
    good = np.zeros((2, 3))
    for jit in (False, True):
        narrow = ProximitySensors(
            model, np.array([0, 1]), sensor_model=SensorModel(fov_deg=90), jit=jit
        )
        with pytest.raises(SpringskinError, match="normals"):
            narrow.read(data, good, np.array([[1.0, 0, 0], [0.0, 0, 0]]))
        with pytest.raises(SpringskinError, match="normals"):  # normals are checked first
            narrow.read(data, np.full((2, 3), np.nan), np.array([[np.nan, 0, 0], [1.0, 0, 0]]))
        for fov in (90.0, 180.0, 360.0):
            s = ProximitySensors(
                model, np.array([0, 1]), sensor_model=SensorModel(fov_deg=fov), jit=jit
            )
            with pytest.raises(SpringskinError, match="finite"):
                s.read(data, np.array([[0.0, 0.0, 0.0], [np.inf, 0.0, 0.0]]), good + 1)
        assert f"jit={jit}" in repr(narrow)


def test_no_primitives_and_no_sensors() -> None:
    model, data = scene_model(np.array([TYPE_IDS["sphere"]]), np.full((1, 3), 0.2))
    for jit in (False, True):
        empty = ProximitySensors(model, np.array([], dtype=int), jit=jit)
        r = empty.read(data, np.ones((3, 3)), np.ones((3, 3)))
        assert np.isinf(r.distance).all() and (r.geom == -1).all()
        s = ProximitySensors(model, np.array([0]), sensor_model=SensorModel(fov_deg=90), jit=jit)
        r = s.read(data, np.zeros((0, 3)), np.zeros((0, 3)))
        assert r.distance.shape == (0,) and r.direction.shape == (0, 3)


def test_sensors_jit_default_follows_the_switch(monkeypatch) -> None:
    model, _ = scene_model(np.array([TYPE_IDS["sphere"]]), np.full((1, 3), 0.2))
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "1")
    s = ProximitySensors(model, np.array([0]))
    assert not s.jit and not s._prim.jit
    monkeypatch.delenv("SPRINGSKIN_NO_JIT")
    s = ProximitySensors(model, np.array([0]))
    assert s.jit and s._prim.jit


def test_data_of_another_model_raises() -> None:
    model, _ = scene_model(np.array([TYPE_IDS["sphere"]] * 3), np.full((3, 3), 0.2))
    _, small = scene_model(np.array([TYPE_IDS["sphere"]]), np.full((1, 3), 0.2))
    s = ProximitySensors(model, np.array([2]), jit=True)
    with pytest.raises(SpringskinError, match="data: expected geom poses"):
        s.read(small, np.zeros((1, 3)), np.ones((1, 3)))
