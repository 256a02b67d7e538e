r"""Virtual sensors on a robot's whole geometry: the closest remembered point to each geom.

The skin's springs act only where a sensor sits. With a memory of what the sensors have seen
(:mod:`springskin.control.memory`), every collision geom of the robot, sensorised or not, gets
one *virtual sensor*: the closest pair between the geom's surface and the remembered points,

.. math::

    (p_o^g, p^\star) = \arg\min_{p_i} \min_{x \in \partial g} \lVert p_i - x\rVert - \rho_i,
    \qquad d_g = \max(\lVert p^\star - p_o^g\rVert - \rho^\star, 0), \qquad
    v_g = \frac{p^\star - p_o^g}{\lVert p^\star - p_o^g\rVert}

(:math:`\rho_i` the point's radius). The spring of the virtual sensor pushes the point
:math:`p_o^g`, fixed to the geom's body, along :math:`-v_g`; its row of the NSB law is
:math:`u\, v_g^\top J(p_o^g)` with the translational Jacobian of that body point, exactly as a
skin sensor's. A point inside the geom gives :math:`d_g = 0` and :math:`v_g` the outward
surface normal at the nearest surface point (moving along :math:`-v_g` frees it).

Distances are MuJoCo's primitives in closed form (:class:`~.geometry.PrimitiveDistance`:
sphere, capsule, cylinder, box exactly, ellipsoid by a safeguarded root search); a mesh geom
is replaced by its bounding box (``geom_aabb``), which contains it: the distances are then
lower bounds (conservative). Broad phase: a geom skips a point farther than its ``reach``
(its spring's rest length: a spring beyond it is relaxed) plus its bounding radius from its
centre, before the exact query.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from springskin.errors import SpringskinError
from springskin.sensing.geometry import BOX, PrimitiveDistance

__all__ = ["BodyGeoms"]

_MESH = int(mujoco.mjtGeom.mjGEOM_MESH)


class BodyGeoms:
    """A robot's collision geoms as virtual sensors on remembered points.

    Args:
        model: the robot's compiled model (the robot alone, as its kinematics uses it).
        geoms: (G,) ids of its collision geoms.
        reach: (G,) or one number: points farther than this from a geom are ignored by it [m]
            (its virtual spring's rest length).
        jit: the compiled distance kernel; None: when :func:`springskin._jit.jit_enabled`.

    Raises:
        SpringskinError: a plane or height field among the geoms.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        geoms: np.ndarray,
        reach: float | np.ndarray,
        *,
        jit: bool | None = None,
    ) -> None:
        ids = np.asarray(geoms, np.int64)
        types = model.geom_type[ids].astype(np.int64)
        sizes = np.array(model.geom_size[ids], float)
        center = np.zeros((len(ids), 3))
        for g, gid in enumerate(ids):
            if types[g] == _MESH:  # the bounding box, which contains the mesh
                types[g] = BOX
                center[g] = model.geom_aabb[gid, :3]
                sizes[g] = model.geom_aabb[gid, 3:]
            elif types[g] not in (2, 3, 4, 5, 6):
                name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(gid))
                raise SpringskinError(
                    f"geom {int(gid)} ({name!r}) of type {int(types[g])}: the memory's springs "
                    "take spheres, capsules, ellipsoids, cylinders, boxes and meshes"
                )
        self.ids = ids
        self.body = model.geom_bodyid[ids].astype(np.int64)
        self.center = center
        self.has_center = bool(np.any(center != 0.0))
        self.rbound = np.array(model.geom_rbound[ids], float) + np.linalg.norm(center, axis=1)
        self.reach = np.ascontiguousarray(np.broadcast_to(np.asarray(reach, float), (len(ids),)))
        self.shapes = PrimitiveDistance(types, sizes, jit=jit)
        self.n = len(ids)
        self._query = self._nearest_numpy
        if self.shapes.jit:
            from springskin.sensing import _body_kernel

            self._kernel = _body_kernel.closest_pairs
            self._kernel_memory = _body_kernel.closest_pairs_memory
            self._query = self._nearest_kernel

    def __repr__(self) -> str:
        return f"BodyGeoms(G={self.n}, reach<={self.reach.max(initial=0):g}, {self.shapes!r})"

    def nearest(
        self, points: np.ndarray, radius: np.ndarray, geom_pos: np.ndarray, geom_rot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The closest pair of every geom with the points.

        Args:
            points: (M, 3) remembered points [m].
            radius: (M,) their radii [m].
            geom_pos: (G, 3) the geoms' world positions [m] (``geom_xpos``).
            geom_rot: (G, 3, 3) their rotations (``geom_xmat`` reshaped).

        Returns:
            ``(link_point, distance, direction)``: (G, 3) the point on each geom's surface
            [m], (G,) :math:`d_g` [m] (inf where no point is within reach) and (G, 3)
            :math:`v_g` (zeros where none).
        """
        pos = geom_pos
        if self.has_center:
            pos = geom_pos + np.einsum("gij,gj->gi", geom_rot, self.center)
        return self._query(points, radius, pos, geom_rot)

    def nearest_memory(
        self, memory: Any, t: float, geom_xpos: np.ndarray, geom_xmat: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`nearest` on the points of a :class:`~springskin.control.memory.SkinMemory`.

        The same answer as ``nearest(*memory.points(t), geom_xpos[ids], geom_xmat[ids])``;
        with the kernel on, read straight from the memory's and MjData's arrays (no copies).

        Args:
            memory: the memory.
            t: time [s] (the points' age).
            geom_xpos: (ngeom, 3) every geom's world position (MjData ``geom_xpos``).
            geom_xmat: (ngeom, 9) every geom's rotation (MjData ``geom_xmat``).
        """
        ids = self.ids
        if not self.shapes.jit or self.has_center:
            rot = geom_xmat[ids].reshape(-1, 3, 3)
            return self.nearest(*memory.points(t), geom_xpos[ids], rot)
        G = self.n
        link, dist, direc = np.empty((G, 3)), np.empty(G), np.empty((G, 3))
        par, ints = self.shapes.kernel_tables
        self._kernel_memory(
            memory.pos, memory.seen_t, memory.radius, memory.alive, memory.rate,
            memory.grow, float(t),
            geom_xpos, geom_xmat, ids, self.rbound, self.reach, par, ints, link, dist, direc,
        )  # fmt: skip
        return link, dist, direc

    def _nearest_kernel(self, points, radius, pos, rot):
        """:meth:`nearest` in one compiled loop (the broad phase per pair)."""
        G = self.n
        link, dist, direc = np.empty((G, 3)), np.empty(G), np.empty((G, 3))
        par, ints = self.shapes.kernel_tables
        self._kernel(
            np.ascontiguousarray(points, dtype=float),
            np.ascontiguousarray(radius, dtype=float),
            np.ascontiguousarray(pos, dtype=float),
            np.ascontiguousarray(rot, dtype=float).reshape(-1, 9),
            self.rbound,
            self.reach,
            par,
            ints,
            link,
            dist,
            direc,
        )
        return link, dist, direc

    def _nearest_numpy(self, points, radius, pos, geom_rot):
        """:meth:`nearest` in numpy: broad phase per point, then the exact query (reference)."""
        G = self.n
        link = np.array(pos, float)
        dist = np.full(G, np.inf)
        direc = np.zeros((G, 3))
        if points.shape[0] == 0 or G == 0:
            return link, dist, direc
        # broad phase: centre distance minus the bounding radius and the point's radius
        gap = np.sqrt(((points[:, None, :] - pos[None, :, :]) ** 2).sum(axis=2))
        gap -= self.rbound[None, :] + radius[:, None]
        keep = np.flatnonzero((gap <= self.reach[None, :]).any(axis=1))
        if keep.size == 0:
            return link, dist, direc
        pts, rad = points[keep], radius[keep]
        res = self.shapes(np.ascontiguousarray(pts), pos, geom_rot)
        eff = res.distance - rad[:, None]  # (P, G)
        best = np.argmin(eff, axis=0)  # (G,)
        cols = np.arange(G)
        d = eff[best, cols]
        near = d <= self.reach
        link[near] = res.point[best[near], cols[near]]
        dist[near] = np.maximum(d[near], 0.0)
        direc[near] = -res.direction[best[near], cols[near]]
        return link, dist, direc
