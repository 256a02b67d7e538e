"""``auto:N`` places sensors on the real surface of mesh links, by area, with outward normals."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from springskin.robot.resolve import resolve_robot
from springskin.robot.skin import COVER_RADIUS, auto_layout, skin_coverage
from springskin.robot.surface import mesh_triangles, sample_triangles

R_BALL = 0.05


def _robot(tmp_path: Path) -> Path:
    """A base and two moving links: a mesh ball (r = 5 cm) and a mesh rod (4 x 4 x 40 cm)."""
    import trimesh

    trimesh.creation.icosphere(subdivisions=4, radius=R_BALL).export(str(tmp_path / "ball.stl"))
    rod = trimesh.creation.box(extents=[0.04, 0.04, 0.4])
    rod.invert()  # wound inward, as some exporters write it: the normals must still face out
    rod.export(str(tmp_path / "rod.stl"))
    inertial = (
        '<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" '
        'iyz="0"/></inertial>'
    )
    urdf = tmp_path / "two.urdf"
    urdf.write_text(
        f"""<robot name="two">
  <link name="base"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
    {inertial}</link>
  <link name="ball"><collision><origin xyz="0 0 0.1"/>
    <geometry><mesh filename="ball.stl"/></geometry></collision>{inertial}</link>
  <link name="rod"><collision><origin xyz="0 0 0.3"/>
    <geometry><mesh filename="rod.stl"/></geometry></collision>{inertial}</link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="ball"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="1" effort="1"/></joint>
  <joint name="j2" type="revolute"><parent link="ball"/><child link="rod"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
</robot>"""
    )
    return urdf


def test_triangle_samples_are_uniform_by_area_and_on_the_triangles() -> None:
    tri = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1], [3, 0, 1], [0, 3, 1]]], float)
    p, n, area = sample_triangles(tri, 20000, np.random.default_rng(0))
    assert area == pytest.approx(0.5 + 4.5)
    on_big = np.mean(p[:, 2] == 1.0)
    assert on_big == pytest.approx(0.9, abs=0.01)  # 4.5 / 5 of the area
    big = p[p[:, 2] == 1.0]
    assert np.all(big[:, 0] + big[:, 1] <= 3 + 1e-12) and np.all(big[:, :2] >= 0)
    assert np.allclose(n, [0, 0, 1])


def test_sensors_sit_on_the_mesh_surface_facing_out(tmp_path: Path) -> None:
    rm = resolve_robot(_robot(tmp_path), acm=None)
    m = rm.model
    skin = auto_layout(m, ("ball", "rod"), 40, seed=3)
    for link, p, n in zip(skin.links, skin.positions, skin.normals, strict=True):
        p, n = np.asarray(p), np.asarray(n)
        g = int(np.flatnonzero(m.geom_bodyid == m.body(link).id)[0])
        local = p - m.geom_pos[g]  # the geoms carry no rotation here
        if link == "ball":
            # on the sphere within the faceting of the icosphere (< 0.5 mm), normal radial
            assert np.linalg.norm(local) == pytest.approx(R_BALL, abs=5e-4)
            assert n @ local / np.linalg.norm(local) > 0.97
        else:
            half = np.array([0.02, 0.02, 0.2])
            gap = np.abs(local) - half
            assert np.max(gap) == pytest.approx(0.0, abs=1e-6)  # on a face (STL: float32)
            face = np.sign(local) * (np.abs(gap) < 1e-6)  # the face the sensor sits on
            assert n @ face > 0.99  # and its outward normal


def test_sensors_are_spread_over_links_by_area_and_coverage_is_reported(tmp_path: Path) -> None:
    rm = resolve_robot(_robot(tmp_path), acm=None)
    m = rm.model
    a_ball = sum(
        sample_triangles(mesh_triangles(m, int(m.geom_dataid[g])), 0, None)[2]
        for g in np.flatnonzero(m.geom_bodyid == m.body("ball").id)
    )
    assert a_ball == pytest.approx(4 * np.pi * R_BALL**2, rel=0.01)
    skin = auto_layout(m, ("ball", "rod"), 60, seed=1)
    a_rod = 2 * (0.04 * 0.04) + 4 * (0.04 * 0.4)
    share = skin.links.count("rod") / len(skin)
    assert share == pytest.approx(a_rod / (a_rod + a_ball), abs=0.1)
    cov = {c.link: c for c in skin_coverage(m, skin, ("ball", "rod"))}
    assert cov["rod"].sensors == skin.links.count("rod")
    assert cov["rod"].area == pytest.approx(a_rod, rel=1e-6)
    assert 0 < cov["rod"].covered <= 1 and 0 < cov["ball"].covered <= 1
    # one sensor covers at most a band 2 COVER_RADIUS long of the rod's 16 cm perimeter
    one = auto_layout(m, ("rod",), 1, seed=1)
    c1 = skin_coverage(m, one, ("rod",))[0].covered
    assert 0.05 < c1 <= 2 * COVER_RADIUS * 0.16 / a_rod + 0.02
    assert cov["rod"].covered > c1  # more sensors cover more
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "rod") > 0
