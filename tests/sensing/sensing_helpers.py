"""Helpers for the sensing tests: MuJoCo reference distances and random poses."""

from __future__ import annotations

import mujoco
import numpy as np
from hypothesis import strategies as st

TYPE_NAMES = ("plane", "sphere", "capsule", "ellipsoid", "cylinder", "box")
TYPE_IDS = {name: int(getattr(mujoco.mjtGeom, f"mjGEOM_{name.upper()}")) for name in TYPE_NAMES}
PROBE_R = 1e-9

_PAIR_XML = """
<mujoco>
  <option><flag contact="enable"/></option>
  <worldbody>
    <geom name="shape" type="{type}" size="{size}"/>
    <geom name="probe" type="sphere" size="{probe}"/>
  </worldbody>
</mujoco>
"""


def rotation(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a (not necessarily unit) quaternion."""
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q)
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, q)
    return mat.reshape(3, 3)


def mujoco_point_distance(
    type_name: str, size: np.ndarray, pos: np.ndarray, rot: np.ndarray, point: np.ndarray
) -> tuple[float, np.ndarray]:
    """Signed distance from a point to a shape, and the nearest point, by mj_geomDistance.

    A sphere of radius PROBE_R sits at the point; its radius is added back.
    """
    xml = _PAIR_XML.format(type=type_name, size=" ".join(f"{v:.17g}" for v in size), probe=PROBE_R)
    model = mujoco.MjModel.from_xml_string(xml)
    model.opt.ccd_tolerance = 1e-12
    model.opt.ccd_iterations = 500
    data = mujoco.MjData(model)
    data.geom_xpos[0] = pos
    data.geom_xmat[0] = rot.ravel()
    data.geom_xpos[1] = point
    data.geom_xmat[1] = np.eye(3).ravel()
    fromto = np.zeros(6)
    dist = mujoco.mj_geomDistance(model, data, 0, 1, 100.0, fromto)
    return dist + PROBE_R, fromto[:3].copy()


def quaternions() -> st.SearchStrategy[np.ndarray]:
    comp = st.floats(-1.0, 1.0, allow_nan=False)
    return (
        st.tuples(comp, comp, comp, comp)
        .filter(lambda q: sum(c * c for c in q) > 1e-2)
        .map(lambda q: np.array(q))
    )


def vectors(bound: float) -> st.SearchStrategy[np.ndarray]:
    comp = st.floats(-bound, bound, allow_nan=False)
    return st.tuples(comp, comp, comp).map(lambda v: np.array(v))


def sizes() -> st.SearchStrategy[np.ndarray]:
    comp = st.floats(0.02, 0.6, allow_nan=False)
    return st.tuples(comp, comp, comp).map(lambda v: np.array(v))
