"""A robot link given as a mesh is drawn (as its bounding box), not left out of the picture."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from matplotlib.figure import Figure

import springskin.analysis.draw3d as draw3d

WEDGE = """
<mujoco>
  <asset>
    <mesh name="wedge" vertex="0 0 0  0.2 0 0  0 0.1 0  0 0 0.3"/>
  </asset>
  <worldbody>
    <body name="link" pos="1 2 0.5" euler="0 0 0.7">
      <geom name="wedge" type="mesh" mesh="wedge" rgba="0.8 0.2 0.2 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_a_mesh_link_is_drawn_as_the_box_around_its_vertices(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    m = mujoco.MjModel.from_xml_string(WEDGE)
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    drawn = {}
    real = draw3d.draw_geoms

    def spy(ax, types, sizes, pos, mats, rgba, **kw):  # noqa: ANN001, ANN003, ANN202
        drawn.update(types=np.asarray(types), sizes=sizes, pos=pos, mats=mats)
        return real(ax, types, sizes, pos, mats, rgba, **kw)

    monkeypatch.setattr(draw3d, "draw_geoms", spy)
    coll = draw3d.draw_model(Figure().add_subplot(projection="3d"), m, d)
    assert coll is not None  # before: a mesh was skipped and nothing was drawn
    assert drawn["types"].tolist() == [int(mujoco.mjtGeom.mjGEOM_BOX)]
    # the box, in the geom's frame, holds every vertex and touches the extremes on each axis
    R = np.asarray(drawn["mats"][0]).reshape(3, 3)
    verts = m.mesh_vert[: m.mesh_vertnum[0]]  # in the geom's frame
    world = d.geom_xpos[0] + verts @ d.geom_xmat[0].reshape(3, 3).T
    local = (world - drawn["pos"][0]) @ R
    half = np.asarray(drawn["sizes"][0])
    assert np.all(np.abs(local) <= half + 1e-6)
    assert np.allclose(np.abs(local).max(axis=0), half, atol=1e-6)
