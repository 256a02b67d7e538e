"""Point-to-primitive distances against MuJoCo's own geometry (mj_geomDistance)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from sensing_helpers import (
    TYPE_IDS,
    TYPE_NAMES,
    mujoco_point_distance,
    quaternions,
    rotation,
    sizes,
    vectors,
)

from springskin.errors import SpringskinError
from springskin.sensing import geometry
from springskin.sensing.geometry import PrimitiveDistance, point_distances

# Every test runs with the numpy reference and with the compiled kernels.
pytestmark = pytest.mark.usefixtures("both_paths")

NAME_OF = {v: k for k, v in TYPE_IDS.items()}
SETTINGS = settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.filter_too_much]
)


def query(type_name: str, size: np.ndarray, pos: np.ndarray, rot: np.ndarray, p: np.ndarray):
    res = point_distances(
        p[None], np.array([TYPE_IDS[type_name]]), size[None], pos[None], rot[None]
    )
    return res.distance[0, 0], res.point[0, 0], res.direction[0, 0]


def check_consistent(type_name, size, pos, rot, p, d, q, v):
    """Finite, unit direction, p + d v = q, and q on the surface (by both computations)."""
    assert np.all(np.isfinite([d, *q, *v]))
    assert np.linalg.norm(v) == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(p + d * v, q, atol=1e-9)
    d_q, _, _ = query(type_name, size, pos, rot, q)
    assert abs(d_q) < 1e-9
    if type_name != "ellipsoid":  # MuJoCo's convex solver is less exact than 1e-6 inside
        ref_q, _ = mujoco_point_distance(type_name, size, pos, rot, q)
        assert abs(ref_q) < 1e-6


def test_type_constants_are_mujocos() -> None:
    assert geometry.PLANE == mujoco.mjtGeom.mjGEOM_PLANE
    assert geometry.SPHERE == mujoco.mjtGeom.mjGEOM_SPHERE
    assert geometry.CAPSULE == mujoco.mjtGeom.mjGEOM_CAPSULE
    assert geometry.ELLIPSOID == mujoco.mjtGeom.mjGEOM_ELLIPSOID
    assert geometry.CYLINDER == mujoco.mjtGeom.mjGEOM_CYLINDER
    assert geometry.BOX == mujoco.mjtGeom.mjGEOM_BOX


@SETTINGS
@given(
    type_name=st.sampled_from(TYPE_NAMES),
    size=sizes(),
    quat=quaternions(),
    pos=vectors(2.0),
    offset=vectors(1.0),
)
def test_outside_matches_mujoco(type_name, size, quat, pos, offset) -> None:
    rot = rotation(quat)
    p = pos + rot @ (offset * (size.max() + 0.5))
    ref, ref_point = mujoco_point_distance(type_name, size, pos, rot, p)
    assume(ref > 1e-4)
    d, q, v = query(type_name, size, pos, rot, p)
    assert d == pytest.approx(ref, abs=1e-6)
    np.testing.assert_allclose(q, ref_point, atol=1e-5)
    # Outside, the direction points at the obstacle: v = (q - p) / d.
    np.testing.assert_allclose(v, (q - p) / d, atol=1e-9)
    check_consistent(type_name, size, pos, rot, p, d, q, v)


@SETTINGS
@given(
    type_name=st.sampled_from([t for t in TYPE_NAMES if t != "ellipsoid"]),
    size=sizes(),
    quat=quaternions(),
    pos=vectors(2.0),
    offset=vectors(1.0),
)
def test_inside_matches_mujoco(type_name, size, quat, pos, offset) -> None:
    rot = rotation(quat)
    extent = {
        "plane": np.array([3.0, 3.0, 1.0]),
        "sphere": np.full(3, size[0]),
        "capsule": np.array([size[0], size[0], size[0] + size[1]]),
        "cylinder": np.array([size[0], size[0], size[1]]),
        "box": size,
    }[type_name]
    p = pos + rot @ (offset * extent)
    ref, _ = mujoco_point_distance(type_name, size, pos, rot, p)
    assume(ref < -1e-6)
    d, q, v = query(type_name, size, pos, rot, p)
    # Minus the penetration depth, i.e. minus the distance to the surface.
    assert d == pytest.approx(ref, abs=1e-6)
    assert d < 0
    assert np.linalg.norm(q - p) == pytest.approx(-d, abs=1e-9)
    check_consistent(type_name, size, pos, rot, p, d, q, v)


def _ellipsoid_surface(axes: np.ndarray, n: int = 201) -> np.ndarray:
    # odd counts put the six axis points on the grid (an even grid misses them by 5.6 mm on a
    # 0.5 m sphere, more than the test's 5 mm)
    theta, phi = np.meshgrid(np.linspace(0, np.pi, n), np.linspace(-np.pi, np.pi, 2 * n + 1))
    return np.stack(
        [
            axes[0] * np.sin(theta) * np.cos(phi),
            axes[1] * np.sin(theta) * np.sin(phi),
            axes[2] * np.cos(theta),
        ],
        axis=-1,
    ).reshape(-1, 3)


@SETTINGS
@given(
    axes=sizes(),
    equal=st.sampled_from(["none", "01", "12", "all"]),
    offset=vectors(1.3),
    zero_axis=st.sampled_from([None, 0, 1, 2]),
)
def test_ellipsoid_is_the_global_nearest_point(axes, equal, offset, zero_axis) -> None:
    if equal == "01":
        axes[1] = axes[0]
    elif equal == "12":
        axes[2] = axes[1]
    elif equal == "all":
        axes[:] = axes[0]
    p = offset * axes
    if zero_axis is not None:
        p[zero_axis] = 0.0
    eye, zero = np.eye(3), np.zeros(3)
    d, q, v = query("ellipsoid", axes, zero, eye, p)
    check_consistent("ellipsoid", axes, zero, eye, p, d, q, v)
    assert np.sum((q / axes) ** 2) == pytest.approx(1.0, abs=1e-9)
    inside = np.sum((p / axes) ** 2) < 1
    assert (d < 0) == inside or abs(d) < 1e-12
    # No sampled surface point is nearer; the sampling is fine enough to come close.
    sampled = np.min(np.linalg.norm(_ellipsoid_surface(axes) - p, axis=1))
    assert abs(d) <= sampled + 1e-12
    assert sampled - abs(d) < 5e-3
    # Stationary: p - q is along the surface normal at q.
    if abs(d) > 1e-6:
        normal = q / axes**2
        normal /= np.linalg.norm(normal)
        np.testing.assert_allclose(np.cross(normal, (p - q) / abs(d)), 0.0, atol=1e-7)


def degenerate_local(type_name: str, size: np.ndarray, pattern: str, t: float, u: float):
    """A point whose nearest surface point is not unique, or that lies on the surface."""
    a, b, c = size
    if pattern == "centre":
        return np.zeros(3)
    if pattern == "axis":  # a capsule's segment, a cylinder's axis, a box's z axis
        return np.array([0.0, 0.0, t * (b if type_name in ("capsule", "cylinder") else c)])
    if pattern == "medial":
        if type_name == "box":  # as deep below the x face as below the y face
            m = min(a, b) * abs(t)
            return np.array([np.copysign(a - m, t), np.copysign(b - m, u), 0.0])
        if type_name == "cylinder":  # as deep inside the side as below the cap
            m = min(a, b) * abs(t)
            return np.array([a - m, 0.0, np.copysign(b - m, u)])
        return np.array([0.0, t * 1e-300, 0.0])  # next to the centre, below any resolution
    # On the surface.
    return {
        "plane": np.array([u, t, 0.0]),
        "sphere": np.array([0.0, 0.0, a]),
        "capsule": np.array([0.0, 0.0, a + b]),
        "cylinder": np.array([u * a, 0.0, b]),
        "box": np.array([u * a, t * b, c]),
        "ellipsoid": np.array([0.0, 0.0, c]),
    }[type_name]


@SETTINGS
@given(
    type_name=st.sampled_from(TYPE_NAMES),
    size=sizes(),
    quat=quaternions(),
    pos=vectors(2.0),
    pattern=st.sampled_from(["centre", "axis", "medial", "surface"]),
    t=st.floats(-1.0, 1.0, allow_nan=False),
    u=st.floats(-1.0, 1.0, allow_nan=False),
)
def test_degenerate_points_give_no_nan(type_name, size, quat, pos, pattern, t, u) -> None:
    rot = rotation(quat)
    p = pos + rot @ degenerate_local(type_name, size, pattern, t, u)
    d, q, v = query(type_name, size, pos, rot, p)
    check_consistent(type_name, size, pos, rot, p, d, q, v)
    if type_name != "ellipsoid":
        ref, _ = mujoco_point_distance(type_name, size, pos, rot, p)
        assert d == pytest.approx(ref, abs=1e-6)
    if pattern == "surface":
        assert abs(d) < 1e-9


@pytest.mark.parametrize(
    ("type_name", "size", "local", "depth"),
    [
        ("sphere", [0.3, 0, 0], [0, 0, 0], 0.3),
        ("capsule", [0.2, 0.5, 0], [0, 0, 0.1], 0.2),
        ("cylinder", [0.2, 0.5, 0], [0, 0, 0], 0.2),
        ("box", [0.3, 0.3, 0.3], [0, 0, 0], 0.3),
        ("box", [0.3, 0.2, 0.5], [0.1, 0.0, 0.0], 0.2),
        ("ellipsoid", [0.5, 0.3, 0.2], [0, 0, 0], 0.2),
        ("ellipsoid", [0.3, 0.3, 0.3], [0, 0, 0], 0.3),
    ],
)
def test_exact_centres(type_name, size, local, depth) -> None:
    rot = rotation(np.array([0.3, -0.2, 0.8, 0.1]))
    pos = np.array([0.4, -1.0, 0.7])
    p = pos + rot @ np.array(local, dtype=float)
    d, q, v = query(type_name, np.array(size, dtype=float), pos, rot, p)
    assert d == pytest.approx(-depth, abs=1e-12)
    check_consistent(type_name, np.array(size, dtype=float), pos, rot, p, d, q, v)


def _scene(seed: int, n_geoms: int):
    rng = np.random.default_rng(seed)
    types = np.array([TYPE_IDS[TYPE_NAMES[i % len(TYPE_NAMES)]] for i in range(n_geoms)])
    rng.shuffle(types)
    size = rng.uniform(0.05, 0.5, (n_geoms, 3))
    pos = rng.normal(size=(n_geoms, 3))
    rot = np.stack([rotation(rng.normal(size=4)) for _ in range(n_geoms)])
    return types, size, pos, rot


@pytest.mark.parametrize("n_points", [1, 17, 300])
def test_many_shapes_equal_one_at_a_time(n_points: int) -> None:
    types, size, pos, rot = _scene(3, 13)
    rng = np.random.default_rng(4)
    points = rng.normal(size=(n_points, 3)) * 1.5
    points[0] = pos[2]  # a centre: the degenerate path too
    res = point_distances(points, types, size, pos, rot)
    assert res.distance.shape == (n_points, 13)
    assert res.point.shape == res.direction.shape == (n_points, 13, 3)
    for g in range(13):
        one = point_distances(
            points, types[g : g + 1], size[g : g + 1], pos[g : g + 1], rot[g : g + 1]
        )
        np.testing.assert_allclose(res.distance[:, g], one.distance[:, 0], atol=1e-12)
        np.testing.assert_allclose(res.point[:, g], one.point[:, 0], atol=1e-12)
        np.testing.assert_allclose(res.direction[:, g], one.direction[:, 0], atol=1e-12)
    for p in range(0, n_points, max(1, n_points // 7)):
        for g in range(13):
            ref, _ = mujoco_point_distance(
                NAME_OF[int(types[g])],
                size[g],
                pos[g],
                rot[g],
                points[p],
            )
            tol = 1e-4 if types[g] == TYPE_IDS["ellipsoid"] and ref < 0 else 1e-6
            assert res.distance[p, g] == pytest.approx(ref, abs=tol)


def test_buffers_are_reused_and_resized() -> None:
    types, size, pos, rot = _scene(5, 6)
    shapes = PrimitiveDistance(types, size)
    a = np.random.default_rng(0).normal(size=(5, 3))
    b = np.random.default_rng(1).normal(size=(9, 3))
    first = shapes(a, pos, rot).distance.copy()
    assert shapes(b, pos, rot).distance.shape == (9, 6)
    np.testing.assert_array_equal(shapes(a, pos, rot).distance, first)
    owned = point_distances(a, types, size, pos, rot)
    shapes(b, pos, rot)
    np.testing.assert_array_equal(owned.distance, first)
    assert "PrimitiveDistance(n_geoms=6" in repr(shapes)


def test_moved_shapes_give_new_answers() -> None:
    shapes = PrimitiveDistance(np.array([TYPE_IDS["sphere"]]), np.array([[0.1, 0, 0]]))
    p = np.zeros((1, 3))
    eye = np.eye(3)[None]
    assert shapes(p, np.array([[1.0, 0, 0]]), eye).distance[0, 0] == pytest.approx(0.9)
    assert shapes(p, np.array([[2.0, 0, 0]]), eye).distance[0, 0] == pytest.approx(1.9)


@pytest.mark.parametrize(
    ("types", "size", "match"),
    [
        (np.array([[2]]), np.zeros((1, 3)), "types"),
        (np.array([2]), np.zeros((1, 2)), "sizes"),
        (np.array([7]), np.ones((1, 3)), "unsupported geom type 7"),
        (np.array([2.0]), np.ones((1, 3)), "integers"),
        (np.array([6]), np.array([[0.1, -0.1, 0.1]]), "non-negative box"),
        (np.array([2]), np.array([[np.nan, 0, 0]]), "sphere"),
        (np.array([4]), np.array([[0.1, 0.0, 0.1]]), "ellipsoid semi-axes"),
    ],
)
def test_invalid_shapes_raise(types, size, match) -> None:
    with pytest.raises(SpringskinError, match=match):
        PrimitiveDistance(types, size)


def test_invalid_query_shapes_raise() -> None:
    shapes = PrimitiveDistance(np.array([2, 6]), np.full((2, 3), 0.2))
    with pytest.raises(SpringskinError, match="points"):
        shapes(np.zeros((3, 2)), np.zeros((2, 3)), np.tile(np.eye(3), (2, 1, 1)))
    with pytest.raises(SpringskinError, match="pos, rot"):
        shapes(np.zeros((3, 3)), np.zeros((3, 3)), np.tile(np.eye(3), (2, 1, 1)))
