"""The model picture and the 3D drawing helpers behind it."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from springskin.analysis.draw3d import (  # noqa: E402
    SUPPORTED_TYPES,
    draw_geoms,
    draw_model,
    draw_sensors,
    geom_colours,
    geom_mesh,
    set_equal_aspect,
)
from springskin.analysis.picture import joint_limits, joint_table, model_picture  # noqa: E402
from springskin.errors import InvalidName, SpringskinError  # noqa: E402
from springskin.robot.skin import preset  # noqa: E402

_G = mujoco.mjtGeom


def _axis():
    fig = Figure()
    return fig, fig.add_subplot(projection="3d")


def _rotation(seed: int) -> np.ndarray:
    q, _ = np.linalg.qr(np.random.default_rng(seed).normal(size=(3, 3)))
    return q * np.sign(np.linalg.det(q))


@pytest.mark.parametrize(
    ("gtype", "size"),
    [
        (_G.mjGEOM_BOX, (0.3, 0.2, 0.05)),
        (_G.mjGEOM_SPHERE, (0.07, 0.0, 0.0)),
        (_G.mjGEOM_CAPSULE, (0.04, 0.06, 0.0)),
        (_G.mjGEOM_CYLINDER, (0.05, 0.025, 0.0)),
        (_G.mjGEOM_ELLIPSOID, (0.05, 0.1, 0.2)),
        (_G.mjGEOM_PLANE, (0.5, 0.4, 0.0)),
    ],
)
def test_mesh_vertices_lie_on_the_primitive_with_outward_normals(gtype, size, geom_sdf) -> None:
    R, pos = _rotation(int(gtype)), np.array([0.3, -0.2, 0.5])
    faces, normals = geom_mesh(int(gtype), size, pos, R.ravel())
    assert faces.shape[1:] == (4, 3) and len(faces) == len(normals) > 4
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-12)
    local = (faces.reshape(-1, 3) - pos) @ R
    centre = faces.mean(axis=1)
    if gtype == _G.mjGEOM_ELLIPSOID:
        np.testing.assert_allclose(np.sum((local / size) ** 2, axis=1), 1.0, atol=1e-12)
    elif gtype == _G.mjGEOM_PLANE:
        np.testing.assert_allclose(local[:, 2], 0.0, atol=1e-12)
        assert np.abs(local[:, :2]).max(axis=0) == pytest.approx(size[:2])
    else:
        m = mujoco.MjModel.from_xml_string(
            f'<mujoco><worldbody><geom type="{_G(gtype).name[7:].lower()}" '
            f'size="{" ".join(str(s) for s in size if s)}"/></worldbody></mujoco>'
        )
        d = mujoco.MjData(m)
        d.geom_xpos[0], d.geom_xmat[0] = pos, R.ravel()
        np.testing.assert_allclose(geom_sdf(m, d, 0, faces.reshape(-1, 3)), 0.0, atol=1e-12)
    # Outward: the normal points away from the primitive's centre.
    assert np.all(np.sum((centre - pos) * normals, axis=1) >= -1e-12)


def test_unsupported_types_draw_nothing() -> None:
    for gtype in set(range(9)) - set(SUPPORTED_TYPES):
        faces, normals = geom_mesh(gtype, (0.1, 0.1, 0.1), np.zeros(3), np.eye(3))
        assert faces.shape == (0, 4, 3) and normals.shape == (0, 3)
    _, ax = _axis()
    assert draw_geoms(ax, [_G.mjGEOM_MESH], [[0.1] * 3], [[0] * 3], [np.eye(3)], [[1] * 4]) is None


def test_draw_geoms_one_collection_with_shaded_colours() -> None:
    _, ax = _axis()
    coll = draw_geoms(
        ax,
        [_G.mjGEOM_BOX, _G.mjGEOM_SPHERE],
        [[0.1, 0.1, 0.1], [0.05, 0, 0]],
        [[0, 0, 0], [1, 0, 0]],
        [np.eye(3).ravel()] * 2,
        [[1.0, 0.5, 0.0, 1.0], [0.2, 0.2, 0.2, 1.0]],
        alpha=0.5,
    )
    assert coll is not None and len(ax.collections) == 1
    fc = coll.get_facecolor()
    np.testing.assert_allclose(fc[:, 3], 0.5)
    assert fc[:, 0].max() > fc[:, 0].min(), "faces facing the light are brighter"
    assert fc[:, 0].max() <= 1.0


def test_hidden_faces_inside_another_geom_are_dropped() -> None:
    _, ax = _axis()
    big, small = [0.2, 0.2, 0.2], [0.05, 0.05, 0.05]
    alone = draw_geoms(ax, [6], [small], [[0, 0, 0]], [np.eye(3)], [[1, 1, 1, 1]])
    both = draw_geoms(ax, [6, 6], [big, small], [[0, 0, 0]] * 2, [np.eye(3)] * 2, [[1] * 4] * 2)
    n_big = len(geom_mesh(6, big, np.zeros(3), np.eye(3))[0])
    assert len(alone.get_facecolor()) > 0
    assert len(both.get_facecolor()) == n_big  # the small box is swallowed


def test_draw_model_and_sensors(model) -> None:
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    _, ax = _axis()
    assert draw_model(ax, model, data) is not None
    assert draw_model(ax, model, data, geom_ids=[0]) is not None
    pos = np.array([[0, 0, 0], [1, 0, 0.5]], float)
    points, arrows = draw_sensors(ax, pos, np.array([[1, 0, 0], [0, 0, 1]]), length=0.1)
    np.testing.assert_allclose(points._offsets3d[0], pos[:, 0])
    assert len(arrows._segments3d) == 3 * len(pos)  # a shaft and two head strokes each
    colours = np.array([[1, 0, 0, 1], [0, 0, 1, 0.3]])
    _, arrows = draw_sensors(ax, pos, np.array([[1, 0, 0], [0, 0, 1]]), colors=colours)
    np.testing.assert_allclose(arrows.get_color(), np.tile(colours, (3, 1)))


def test_material_colours_are_used_unless_the_geom_sets_its_own() -> None:
    m = mujoco.MjModel.from_xml_string(
        """<mujoco><asset><material name="blue" rgba="0 0 1 1"/></asset><worldbody>
          <geom type="sphere" size="0.1" material="blue"/>
          <geom type="sphere" size="0.1" material="blue" rgba="1 0 0 1"/>
          <geom type="sphere" size="0.1"/>
          <geom type="sphere" size="0.1" rgba="0 1 0 0"/>
        </worldbody></mujoco>"""
    )
    np.testing.assert_allclose(
        geom_colours(m), [[0, 0, 1, 1], [1, 0, 0, 1], [0.5, 0.5, 0.5, 1], [0, 1, 0, 0]]
    )
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    _, ax = _axis()
    coll = draw_model(ax, m, d)  # the invisible fourth sphere is left out
    n_sphere = len(geom_mesh(int(_G.mjGEOM_SPHERE), [0.1, 0, 0], np.zeros(3), np.eye(3))[0])
    assert len(coll.get_facecolor()) <= 3 * n_sphere


def test_set_equal_aspect_keeps_metres_equal() -> None:
    _, ax = _axis()
    pts = np.array([[-0.3, -0.2, 0.0], [0.5, 0.2, 0.4]])
    set_equal_aspect(ax, pts, margin=0.1)
    spans = np.array([np.diff(ax.get_xlim()), np.diff(ax.get_ylim()), np.diff(ax.get_zlim())])
    spans = spans.ravel()
    np.testing.assert_allclose(ax.get_box_aspect() / ax.get_box_aspect().max(), spans / spans.max())
    for lim, lo, hi in zip((ax.get_xlim(), ax.get_ylim(), ax.get_zlim()), *pts, strict=True):
        assert lim[0] < lo and lim[1] > hi


def test_joint_table() -> None:
    rows = joint_table("youbot")
    assert [r[0] for r in rows][:3] == ["base_x", "base_y", "base_yaw"]
    assert [r[1] for r in rows] == ["slide", "slide"] + ["hinge"] * 6
    limits = [(r[2], r[3]) for r in rows]
    assert limits[:3] == [(-np.inf, np.inf)] * 3
    expected = [(-169, 169), (-65, 90), (-151, 146), (-102.5, 102.5), (-165, 165)]
    np.testing.assert_allclose(limits[3:], expected, atol=1e-4)
    with pytest.raises(InvalidName):
        joint_table("r2d2")


@pytest.mark.parametrize(
    ("skin", "q"),
    [("base8", None), ("full17", [0.5, -0.3, 0.8, 0.4, 0.6, -1.2, -0.6, 0.2]), (None, None)],
)
def test_model_picture_is_written_and_not_blank(tmp_path: Path, skin, q) -> None:
    out = model_picture(
        "youbot", None if skin is None else preset(skin), q, out=tmp_path / "sub" / "m.png"
    )
    assert out == tmp_path / "sub" / "m.png" and out.stat().st_size > 10_000
    img = mpimg.imread(out)
    assert img.shape[:2] == (800, 1000)
    rgb = img[..., :3]
    assert rgb.std() > 0.05, "a blank picture"
    # The robot's colours are there: orange links and the dark base.
    orange = (rgb[..., 0] > 0.6) & (rgb[..., 1] > 0.25) & (rgb[..., 1] < 0.6) & (rgb[..., 2] < 0.2)
    dark = rgb.max(axis=-1) < 0.15
    assert orange.sum() > 2000 and dark.sum() > 10_000
    if skin is not None:  # the sensors' blue
        blue = (rgb[..., 2] > 0.6) & (rgb[..., 0] < 0.3)
        assert blue.sum() > 30


def test_model_picture_rejects_a_bad_q(tmp_path: Path) -> None:
    with pytest.raises(SpringskinError, match="8 finite"):
        model_picture("youbot", None, np.zeros(3), out=tmp_path / "x.png")
    with pytest.raises(SpringskinError, match="8 finite"):
        model_picture("youbot", None, np.full(8, np.nan), out=tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_joint_limits_are_in_si_units_with_speed_limits() -> None:
    from springskin.robot.model import DEFAULT_QDOT_MAX, robot_info

    rows = joint_limits("youbot")
    info = robot_info("youbot")
    assert [r[0] for r in rows] == list(info.joint_names)
    assert np.allclose([r[3] for r in rows][3:], info.q_max[3:])  # radians, not degrees
    assert tuple(r[4] for r in rows) == DEFAULT_QDOT_MAX["youbot"]
