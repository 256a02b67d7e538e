r"""Surface areas and uniform surface samples of MuJoCo geoms, in the geom's frame.

Size conventions are MuJoCo's: sphere (radius), box (half-extents), capsule and cylinder
(radius, half-length along z). A mesh is sampled on its triangles, each drawn with probability
proportional to its area and a point uniform in it (:math:`p = a + \sqrt{u}\,(1 - v)(b - a) +
\sqrt{u}\,v\,(c - a)`), its normal the triangle's outward one (by the winding, turned when the
mesh's signed volume is negative).
"""

from __future__ import annotations

import numpy as np

from springskin.errors import SpringskinError

__all__ = [
    "geom_area",
    "geom_signed_distance",
    "mesh_triangles",
    "sample_geom_surface",
    "sample_triangles",
]

_SPHERE, _CAPSULE, _CYLINDER, _BOX = 2, 3, 5, 6  # mujoco.mjtGeom values


def geom_area(gtype: int, size: np.ndarray) -> float:
    """Surface area [m^2] of a primitive; 0 for unsupported types."""
    r, h = float(size[0]), float(size[1])
    if gtype == _SPHERE:
        return 4 * np.pi * r**2
    if gtype == _CAPSULE:
        return 4 * np.pi * r**2 + 2 * np.pi * r * 2 * h
    if gtype == _CYLINDER:
        return 2 * np.pi * r**2 + 2 * np.pi * r * 2 * h
    if gtype == _BOX:
        a, b, c = 2 * np.asarray(size[:3], float)
        return float(2 * (a * b + b * c + a * c))
    return 0.0


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def sample_geom_surface(
    gtype: int, size: np.ndarray, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Draw points uniformly (by area) on a primitive's surface.

    Returns:
        (points, normals): (count, 3) each, in the geom's frame; normals are outward unit vectors.
    """
    r, h = float(size[0]), float(size[1])
    if gtype == _SPHERE:
        n = _unit(rng.normal(size=(count, 3)))
        return r * n, n
    if gtype in (_CAPSULE, _CYLINDER):
        side = 2 * np.pi * r * 2 * h
        caps = 4 * np.pi * r**2 if gtype == _CAPSULE else 2 * np.pi * r**2
        on_side = rng.random(count) < side / (side + caps)
        phi = rng.uniform(0, 2 * np.pi, count)
        z = rng.uniform(-h, h, count)
        nrm = np.stack([np.cos(phi), np.sin(phi), np.zeros(count)], axis=1)
        pts = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
        k = int((~on_side).sum())
        if gtype == _CAPSULE:
            u = _unit(rng.normal(size=(k, 3)))
            sign = np.where(u[:, 2] >= 0, 1.0, -1.0)
            nrm[~on_side] = u
            pts[~on_side] = r * u + np.stack([0 * sign, 0 * sign, sign * h], axis=1)
        else:
            rho = r * np.sqrt(rng.random(k))
            ang = rng.uniform(0, 2 * np.pi, k)
            sign = np.where(rng.random(k) < 0.5, 1.0, -1.0)
            pts[~on_side] = np.stack([rho * np.cos(ang), rho * np.sin(ang), sign * h], axis=1)
            nrm[~on_side] = np.stack([0 * sign, 0 * sign, sign], axis=1)
        return pts, nrm
    if gtype == _BOX:
        half = np.asarray(size[:3], float)
        faces = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]]).repeat(2)
        face = rng.choice(6, size=count, p=faces / faces.sum())
        axis, sign = face // 2, np.where(face % 2 == 0, 1.0, -1.0)
        pts = rng.uniform(-1, 1, (count, 3)) * half
        pts[np.arange(count), axis] = sign * half[axis]
        nrm = np.zeros((count, 3))
        nrm[np.arange(count), axis] = sign
        return pts, nrm
    raise SpringskinError(f"surface sampling supports sphere, capsule, cylinder, box; got {gtype}")


def geom_signed_distance(gtype: int, size: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Signed distance [m] of points (M, 3), in the geom's frame, to a primitive's surface.

    Negative inside; exact for sphere, capsule, cylinder and box.
    """
    p = np.atleast_2d(np.asarray(p, float))
    if gtype == _SPHERE:
        return np.linalg.norm(p, axis=1) - size[0]
    if gtype == _CAPSULE:
        z = np.clip(p[:, 2], -size[1], size[1])
        return np.linalg.norm(p - np.outer(z, [0.0, 0.0, 1.0]), axis=1) - size[0]
    if gtype in (_CYLINDER, _BOX):
        if gtype == _CYLINDER:
            d = np.stack([np.linalg.norm(p[:, :2], axis=1) - size[0], np.abs(p[:, 2]) - size[1]], 1)
        else:
            d = np.abs(p) - np.asarray(size[:3], float)
        return np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)
    raise SpringskinError(f"signed distance supports sphere, capsule, cylinder, box; got {gtype}")


def mesh_triangles(model, mesh_id: int) -> np.ndarray:  # noqa: ANN001 - a mujoco.MjModel
    """(F, 3, 3) the triangles of a compiled mesh, in its geom's frame [m], wound outward."""
    va, vn = int(model.mesh_vertadr[mesh_id]), int(model.mesh_vertnum[mesh_id])
    fa, fn = int(model.mesh_faceadr[mesh_id]), int(model.mesh_facenum[mesh_id])
    vert = np.asarray(model.mesh_vert[va : va + vn], float)
    tri = vert[np.asarray(model.mesh_face[fa : fa + fn], int)]
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0
    return tri[:, ::-1] if volume < 0 else tri


def sample_triangles(
    tri: np.ndarray, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, float]:
    """Draw points uniformly (by area) on triangles (F, 3, 3).

    Returns:
        (points, normals, area): (count, 3) each, and the total area [m^2].
    """
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    twice = np.linalg.norm(cross, axis=1)
    area = 0.5 * float(twice.sum())
    if count == 0 or area <= 0:
        return np.zeros((0, 3)), np.zeros((0, 3)), area
    k = rng.choice(len(tri), size=count, p=twice / twice.sum())
    u, v = np.sqrt(rng.random(count))[:, None], rng.random(count)[:, None]
    a, b, c = tri[k, 0], tri[k, 1], tri[k, 2]
    pts = a + u * (1 - v) * (b - a) + u * v * (c - a)
    nrm = cross[k] / np.maximum(twice[k], 1e-300)[:, None]
    return pts, nrm, area
