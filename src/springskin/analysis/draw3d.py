"""Draw MuJoCo geoms and sensor points on a matplotlib 3D axis.

Geoms are drawn from plain arrays (types, sizes, world positions and orientations, colours), so
the same code draws a live model, a recorded snapshot or a single primitive. Each primitive is
tessellated in its own frame (:func:`geom_mesh`), moved to the world and shaded with a fixed
light; all faces of one call go into a single
:class:`~mpl_toolkits.mplot3d.art3d.Poly3DCollection` so that matplotlib depth-sorts them
together. Resolutions are modest to keep a figure fast (a youBot is about 2000 faces).

Supported geom types (MuJoCo's ``mjtGeom`` values): plane (a finite patch), sphere, capsule,
ellipsoid, cylinder, box; :func:`draw_model` draws a mesh as its bounding box. Height fields
and SDFs are skipped.
"""

from __future__ import annotations

import inspect
from collections.abc import Sequence
from typing import Any

import numpy as np
from mpl_toolkits.mplot3d import Axes3D
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

__all__ = [
    "LIGHT",
    "SUPPORTED_TYPES",
    "geom_mesh",
    "draw_geoms",
    "draw_model",
    "geom_colours",
    "set_equal_aspect",
    "draw_sensors",
    "initial_view",
    "CAMERA_FOV_DEG",
]

_PLANE, _SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH = 0, 2, 3, 4, 5, 6, 7
SUPPORTED_TYPES: frozenset[int] = frozenset(
    {_PLANE, _SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX}
)

#: World direction towards the light (unit), above and in front-left of the usual views.
LIGHT = np.array([0.35, -0.55, 0.76]) / np.linalg.norm([0.35, -0.55, 0.76])
_AMBIENT = 0.38

_N_AROUND = 16  # segments around spheres, capsules, cylinders
_N_CAP = 4  # rings on a hemisphere (capsule ends); a sphere gets twice as many
_MAX_EDGE = 0.04  # [m] flat faces and long sides are split into pieces no longer than this
_MAX_SPLIT = 16  # at most this many pieces per direction
_PLANE_HALF = 1.0  # [m] half-size of the patch drawn for an infinite plane
_DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)  # MuJoCo's default geom colour
#: Whether this matplotlib hides the faces outside the axis limits when asked (3.10 and later).
_AXLIM_CLIP = "axlim_clip" in inspect.signature(Poly3DCollection.__init__).parameters


def _splits(length: float) -> int:
    return int(np.clip(np.ceil(length / _MAX_EDGE), 1, _MAX_SPLIT))


def _grid_quads(origin: np.ndarray, u: np.ndarray, v: np.ndarray, nu: int, nv: int) -> np.ndarray:
    """Quads (nu*nv, 4, 3) tiling the parallelogram origin + [0,1] u + [0,1] v."""
    s = np.linspace(0.0, 1.0, nu + 1)
    t = np.linspace(0.0, 1.0, nv + 1)
    P = origin + s[:, None, None] * u + t[None, :, None] * v  # (nu+1, nv+1, 3)
    quads = np.stack([P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]], axis=2)
    return quads.reshape(-1, 4, 3)


def _box(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    faces, normals = [], []
    for axis in range(3):
        a, b = (axis + 1) % 3, (axis + 2) % 3
        for sign in (1.0, -1.0):
            origin = np.zeros(3)
            origin[axis] = sign * half[axis]
            origin[a], origin[b] = -half[a], -half[b]
            u, v = np.zeros(3), np.zeros(3)
            u[a], v[b] = 2 * half[a], 2 * half[b]
            q = _grid_quads(origin, u, v, _splits(2 * half[a]), _splits(2 * half[b]))
            n = np.zeros(3)
            n[axis] = sign
            faces.append(q)
            normals.append(np.tile(n, (len(q), 1)))
    return np.concatenate(faces), np.concatenate(normals)


def _ring_quads(rings: np.ndarray) -> np.ndarray:
    """Quads between consecutive closed rings (m, k, 3) -> ((m-1)*k, 4, 3)."""
    nxt = np.roll(rings, -1, axis=1)
    quads = np.stack([rings[:-1], nxt[:-1], nxt[1:], rings[1:]], axis=2)
    return quads.reshape(-1, 4, 3)


def _circle(k: int) -> np.ndarray:
    phi = np.linspace(0.0, 2 * np.pi, k, endpoint=False)
    return np.stack([np.cos(phi), np.sin(phi)], axis=1)


def _sphere_points(n_lat: int, lat_lo: float, lat_hi: float) -> np.ndarray:
    """Unit-sphere rings (n_lat+1, k, 3) from latitude lat_lo to lat_hi [rad]."""
    lat = np.linspace(lat_lo, lat_hi, n_lat + 1)
    c = _circle(_N_AROUND)
    return np.concatenate(
        [
            np.cos(lat)[:, None, None] * c[None, :, :],
            np.broadcast_to(np.sin(lat)[:, None, None], (len(lat), len(c), 1)),
        ],
        axis=2,
    )


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _sphere_like(radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    quads = _ring_quads(_sphere_points(2 * _N_CAP, -np.pi / 2, np.pi / 2)) * radii
    centre = quads.mean(axis=1)
    return quads, _unit(centre / radii**2)


def _capsule(r: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    c = _circle(_N_AROUND)
    z = np.linspace(-h, h, _splits(2 * h) + 1)
    side_rings = np.concatenate(
        [
            r * np.broadcast_to(c, (len(z), *c.shape)),
            np.broadcast_to(z[:, None, None], (len(z), len(c), 1)),
        ],
        axis=2,
    )
    side = _ring_quads(side_rings)
    side_n = _unit(side.mean(axis=1) * [1.0, 1.0, 0.0])
    top = _ring_quads(_sphere_points(_N_CAP, 0.0, np.pi / 2))
    bottom = _ring_quads(_sphere_points(_N_CAP, -np.pi / 2, 0.0))
    caps_n = _unit(np.concatenate([top.mean(axis=1), bottom.mean(axis=1)]))
    caps = np.concatenate([r * top + [0.0, 0.0, h], r * bottom - [0.0, 0.0, h]])
    return np.concatenate([side, caps]), np.concatenate([side_n, caps_n])


def _cylinder(r: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    c = _circle(_N_AROUND)
    z = np.linspace(-h, h, _splits(2 * h) + 1)
    rings = np.concatenate(
        [
            r * np.broadcast_to(c, (len(z), *c.shape)),
            np.broadcast_to(z[:, None, None], (len(z), len(c), 1)),
        ],
        axis=2,
    )
    side = _ring_quads(rings)
    side_n = _unit(side.mean(axis=1) * [1.0, 1.0, 0.0])
    # Each end cap as a fan of triangles (stored as quads with a repeated centre vertex).
    faces, normals = [side], [side_n]
    for sign in (1.0, -1.0):
        rim = np.concatenate([r * c, np.full((len(c), 1), sign * h)], axis=1)
        centre = np.array([0.0, 0.0, sign * h])
        fan = np.stack(
            [
                np.broadcast_to(centre, rim.shape),
                rim,
                np.roll(rim, -1, axis=0),
                np.broadcast_to(centre, rim.shape),
            ],
            axis=1,
        )
        faces.append(fan)
        normals.append(np.tile([0.0, 0.0, sign], (len(fan), 1)))
    return np.concatenate(faces), np.concatenate(normals)


def _plane(size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    hx = float(size[0]) if size[0] > 0 else _PLANE_HALF
    hy = float(size[1]) if size[1] > 0 else _PLANE_HALF
    q = _grid_quads(
        np.array([-hx, -hy, 0.0]),
        np.array([2 * hx, 0.0, 0.0]),
        np.array([0.0, 2 * hy, 0.0]),
        _splits(2 * hx),
        _splits(2 * hy),
    )
    return q, np.tile([0.0, 0.0, 1.0], (len(q), 1))


def geom_mesh(
    gtype: int, size: Sequence[float], pos: Sequence[float], mat: Sequence[float]
) -> tuple[np.ndarray, np.ndarray]:
    """Tessellate one primitive and place it in the world.

    Sizes follow MuJoCo: sphere (radius), capsule and cylinder (radius, half-length along z),
    ellipsoid (three semi-axes), box (half-extents), plane (half-extents; 0 means infinite and
    draws a 2 m square). All vertices lie on the primitive's surface.

    Args:
        gtype: the ``mjtGeom`` value.
        size: the geom's size (3,) [m].
        pos: world position of the geom's frame (3,) [m].
        mat: world orientation, a 3x3 matrix or its 9 entries row-major (MuJoCo's xmat).

    Returns:
        (faces, normals): (F, 4, 3) quads in the world (triangles repeat a vertex) and their
        (F, 3) outward unit normals; (0, 4, 3) and (0, 3) for unsupported types.
    """
    s = np.asarray(size, float)
    if gtype == _BOX:
        faces, normals = _box(s[:3])
    elif gtype == _SPHERE:
        faces, normals = _sphere_like(np.full(3, s[0]))
    elif gtype == _ELLIPSOID:
        faces, normals = _sphere_like(s[:3])
    elif gtype == _CAPSULE:
        faces, normals = _capsule(float(s[0]), float(s[1]))
    elif gtype == _CYLINDER:
        faces, normals = _cylinder(float(s[0]), float(s[1]))
    elif gtype == _PLANE:
        faces, normals = _plane(s)
    else:
        return np.zeros((0, 4, 3)), np.zeros((0, 3))
    R = np.asarray(mat, float).reshape(3, 3)
    return faces @ R.T + np.asarray(pos, float), normals @ R.T


def _inside(gtype: int, size: np.ndarray, p: np.ndarray, tol: float = 1e-4) -> np.ndarray:
    """Mask of local points (M, 3) strictly inside a primitive (deeper than ``tol`` [m])."""
    if gtype == _BOX:
        return np.all(np.abs(p) < size[:3] - tol, axis=1)
    if gtype == _SPHERE:
        return np.linalg.norm(p, axis=1) < size[0] - tol
    if gtype == _CAPSULE:
        z = np.clip(p[:, 2], -size[1], size[1])
        return np.linalg.norm(p - np.outer(z, [0.0, 0.0, 1.0]), axis=1) < size[0] - tol
    if gtype == _CYLINDER:
        rho = np.linalg.norm(p[:, :2], axis=1)
        return (rho < size[0] - tol) & (np.abs(p[:, 2]) < size[1] - tol)
    if gtype == _ELLIPSOID:
        return np.sum((p / (size[:3] + tol)) ** 2, axis=1) < 1.0 - tol / size[:3].max()
    return np.zeros(len(p), dtype=bool)


def _shade(rgba: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """Lambert shading with ambient light: (F, 4) face colours."""
    lit = _AMBIENT + (1.0 - _AMBIENT) * np.clip(normals @ LIGHT, 0.0, 1.0)
    out = np.empty((len(normals), 4))
    out[:, :3] = np.clip(rgba[:, :3] * lit[:, None], 0.0, 1.0)
    out[:, 3] = rgba[:, 3]
    return out


def draw_geoms(
    ax: Axes3D,
    types: Sequence[int],
    sizes: np.ndarray,
    pos: np.ndarray,
    mats: np.ndarray,
    rgba: np.ndarray,
    alpha: float = 1.0,
    clip: bool = False,
) -> Poly3DCollection | None:
    """Draw primitives as shaded surfaces, all in one depth-sorted collection.

    Args:
        ax: a 3D axis.
        types: G ``mjtGeom`` values; unsupported ones are skipped.
        sizes: (G, 3) MuJoCo sizes [m].
        pos: (G, 3) world positions [m].
        mats: (G, 9) or (G, 3, 3) world orientations.
        rgba: (G, 4) colours in [0, 1].
        alpha: opacity multiplied into every colour's alpha.
        clip: hide the faces outside the axis limits (matplotlib 3.10 and later; earlier
            ones draw them all).

    Returns:
        The collection added to ``ax``, or None when nothing was drawable.
    """
    sizes = np.asarray(sizes, float).reshape(-1, 3)
    pos = np.asarray(pos, float).reshape(-1, 3)
    mats = np.asarray(mats, float).reshape(-1, 9)
    rgba = np.asarray(rgba, float).reshape(-1, 4)
    faces, colours = [], []
    for g, gtype in enumerate(types):
        f, n = geom_mesh(int(gtype), sizes[g], pos[g], mats[g])
        if len(f) == 0:
            continue
        # Faces buried whole inside another (opaque) geom can never be seen; dropping them keeps
        # the painter's sort from drawing them over visible faces nearby.
        corners = f.reshape(-1, 3)
        hidden = np.zeros(len(f), dtype=bool)
        for h, htype in enumerate(types):
            if h != g and rgba[h, 3] * alpha >= 1.0:
                R = mats[h].reshape(3, 3)
                inside = _inside(int(htype), sizes[h], (corners - pos[h]) @ R)
                hidden |= inside.reshape(-1, 4).all(axis=1)
        f, n = f[~hidden], n[~hidden]
        faces.append(f)
        colours.append(_shade(np.tile(rgba[g] * [1.0, 1.0, 1.0, alpha], (len(f), 1)), n))
    if not faces:
        return None
    face_colours = np.concatenate(colours)
    coll = Poly3DCollection(
        np.concatenate(faces),
        facecolors=face_colours,
        edgecolors=face_colours,  # hides the hairline seams between neighbouring faces
        linewidths=0.3,
        **({"axlim_clip": True} if clip and _AXLIM_CLIP else {}),
    )
    ax.add_collection3d(coll)
    return coll


def draw_model(
    ax: Axes3D,
    model: Any,
    data: Any,
    geom_ids: Sequence[int] | None = None,
    alpha: float = 1.0,
) -> Poly3DCollection | None:
    """Draw a MuJoCo model's geoms at the pose held in ``data`` (after ``mj_kinematics``).

    Args:
        ax: a 3D axis.
        model: the ``mujoco.MjModel``.
        data: its ``mujoco.MjData`` with world poses computed.
        geom_ids: which geoms; default all visible ones (colour alpha > 0).
        alpha: opacity multiplied into the geoms' colours.

    Returns:
        The collection added to ``ax``, or None when nothing was drawable.
    """
    rgba = geom_colours(model)
    if geom_ids is None:
        ids = np.flatnonzero(rgba[:, 3] > 0)
    else:
        ids = np.asarray(geom_ids, dtype=int)
    types = np.array(model.geom_type[ids], int)
    sizes = np.array(model.geom_size[ids], float)
    pos = np.array(data.geom_xpos[ids], float)
    mats = np.array(data.geom_xmat[ids], float)
    mesh = np.flatnonzero(types == _MESH)
    if len(mesh):  # a mesh is drawn as its bounding box (centre and half-extents, geom frame)
        aabb = np.asarray(model.geom_aabb[ids[mesh]], float)
        R = mats[mesh].reshape(-1, 3, 3)
        pos[mesh] += np.einsum("gij,gj->gi", R, aabb[:, :3])
        sizes[mesh] = aabb[:, 3:]
        types[mesh] = _BOX
    return draw_geoms(
        ax,
        types,
        sizes,
        pos,
        mats,
        rgba[ids],
        alpha=alpha,
    )


def geom_colours(model: Any) -> np.ndarray:
    """(ngeom, 4) display colours: a geom's material colour unless its own rgba is set.

    MuJoCo shows the material's colour for a geom that has a material and the default rgba.
    """
    rgba = np.array(model.geom_rgba, float)
    matid = np.asarray(model.geom_matid)
    use_mat = (matid >= 0) & np.all(np.isclose(rgba, _DEFAULT_RGBA), axis=1)
    rgba[use_mat] = model.mat_rgba[matid[use_mat]]
    return rgba


def set_equal_aspect(
    ax: Axes3D, points: np.ndarray, margin: float = 0.05, zoom: float = 1.0
) -> None:
    """Fit the axis to ``points`` with one metre equally long along x, y and z.

    Each axis spans the points' extent plus a margin, and the box's proportions follow those
    spans, so a flat scene stays flat instead of floating in an empty cube.

    Args:
        ax: a 3D axis.
        points: (M, 3) world points that must be visible [m].
        margin: room added on every side, as a fraction of the largest extent.
        zoom: the box's size in the axis (matplotlib's ``set_box_aspect`` zoom); below 1 leaves
            room for tick labels.
    """
    P = np.asarray(points, float).reshape(-1, 3)
    lo, hi = P.min(axis=0), P.max(axis=0)
    pad = max(float((hi - lo).max()), 1e-3) * margin
    lo, hi = lo - pad, hi + pad
    span = np.maximum(hi - lo, 1e-3)
    ax.set_xlim(lo[0], lo[0] + span[0])
    ax.set_ylim(lo[1], lo[1] + span[1])
    ax.set_zlim(lo[2], lo[2] + span[2])
    ax.set_box_aspect(tuple(span / span.max()), zoom=zoom)


def draw_sensors(
    ax: Axes3D,
    pos: np.ndarray,
    normals: np.ndarray,
    length: float = 0.05,
    colors: Any = None,
) -> tuple[Any, Any]:
    """Draw sensor points and their outward normals as arrows.

    Args:
        ax: a 3D axis.
        pos: (N, 3) sensor positions [m].
        normals: (N, 3) unit normals.
        length: arrow length [m].
        colors: one matplotlib colour, or (N, 3|4) colours; default a blue that stands out on
            the robot's orange and dark grey.

    Returns:
        (points, arrows): the scatter and quiver artists.
    """
    P = np.asarray(pos, float).reshape(-1, 3)
    Nn = np.asarray(normals, float).reshape(-1, 3) * length
    c = "#1f6fd1" if colors is None else colors
    # Per-sensor colours: quiver draws N shafts, then N left heads, then N right heads.
    per_sensor = not isinstance(c, str) and np.ndim(c) == 2
    arrow_c = np.tile(np.asarray(c, float), (3, 1)) if per_sensor else c
    points = ax.scatter(
        P[:, 0], P[:, 1], P[:, 2], s=14, c=c, depthshade=False, edgecolors="white", linewidths=0.5
    )
    arrows = ax.quiver(
        P[:, 0],
        P[:, 1],
        P[:, 2],
        Nn[:, 0],
        Nn[:, 1],
        Nn[:, 2],
        colors=arrow_c,
        linewidths=1.2,
        arrow_length_ratio=0.3,
        normalize=False,
    )
    return points, arrows


#: The 3D views' vertical field of view [deg] (the report's replay camera).
CAMERA_FOV_DEG = 50.0


def initial_view(
    points: np.ndarray,
    margin: float,
    *,
    fov_deg: float = CAMERA_FOV_DEG,
    aspect: float = 2.0,
    elevation_deg: float = 32.0,
) -> tuple[np.ndarray, np.ndarray]:
    """A camera (position, look-at point) that frames the given points from the side.

    The camera looks across the points' main horizontal direction (their first principal
    axis), so that a path runs left to right through the wide view, from ``elevation_deg``
    above the horizon, and stands back just far enough for the points plus ``margin`` to fit.

    Args:
        points: (P, 3) world points to frame [m].
        margin: extra room around them [m].
        fov_deg: the camera's vertical field of view [deg].
        aspect: the view's width over its height.
        elevation_deg: the camera's angle above the horizon [deg].
    """
    p = np.asarray(points, float).reshape(-1, 3)
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) == 0:
        p = np.zeros((1, 3))
    xy = p[:, :2] - p[:, :2].mean(axis=0)
    u = np.array([1.0, 0.0])
    if len(p) > 1 and np.ptp(xy, axis=0).max() > 1e-6:
        _, _, vt = np.linalg.svd(xy, full_matrices=False)
        u = vt[0]
    v = np.array([-u[1], u[0]])
    if v[1] > 0 or (v[1] == 0 and v[0] > 0):
        v = -v  # look from the -y side, as MuJoCo's default view does
    pu, pv = p[:, :2] @ u, p[:, :2] @ v
    half_u = (pu.max() - pu.min()) / 2 + margin
    half_v = (pv.max() - pv.min()) / 2 + margin
    half_z = (p[:, 2].max() - p[:, 2].min()) / 2 + margin / 2
    mid_uv = np.array([(pu.max() + pu.min()) / 2, (pv.max() + pv.min()) / 2])
    centre = np.array([*(mid_uv[0] * u + mid_uv[1] * v), (p[:, 2].max() + p[:, 2].min()) / 2])
    tan_v = np.tan(np.radians(fov_deg) / 2)
    el = np.radians(elevation_deg)
    dist = max(
        half_u / (tan_v * aspect) + 0.5 * half_v,
        (half_v * np.sin(el) + half_z * np.cos(el)) / tan_v + 0.5 * half_v,
        1.5,
    )
    direction = np.array([*(v * np.cos(el)), np.sin(el)])
    return centre + dist * direction, centre
