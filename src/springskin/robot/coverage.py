r"""What a skin of time-of-flight sensors sees: zone coverage of each link's threshold shell.

A link's *shell* at distance :math:`f` is the set of points at distance :math:`f` from its
collision geometry (the union of its geoms): where an obstacle is when the link's springs
reach their threshold. It is sampled uniformly by area, about one point per ``spacing``
squared (:func:`shell_points`): spheres and capsules grow by :math:`f`, a box's shell is its
faces pushed out by :math:`f` with quarter-cylinders along its edges and eighth-spheres at its
corners, a cylinder's its side pushed out, its caps and the quarter-tori between them; a mesh's
triangles are pushed out along their normals (an approximation: the rounded parts at its edges
are missing). Points within :math:`f` of another geom of the same link, inside any geom of the
robot, or below the floor (:math:`z < 0` by default) are dropped: no obstacle can be there;
given the smallest obstacle's diameter :math:`D` (``obstacle``), so are the points nearer
than :math:`D/2` to another link or to the floor, where no such obstacle can be centred.

A shell point :math:`x` is *seen* when, for some sensor :math:`k` at :math:`p_k` with frame
:math:`B_k` (rows x, y, z; z its look direction), :math:`v = B_k (x - p_k)` lies inside the
field of view (:math:`v_z > 0` and :math:`|v_x|, |v_y| \le v_z \tan(\mathrm{fov}/2)`, or
:math:`\sqrt{v_x^2 + v_y^2} \le v_z \tan(\mathrm{fov}/2)` for a cone), that is in one of its
zones, at a distance in ``[min_range, min(range, f_s,k)]``, and the straight line from the
sensor to it crosses none of the robot's geoms (``mujoco.mj_multiRay`` on the robot alone,
from 1 mm out along the look direction), and the zone it lies in is not *self-masked*: a zone
reports only its nearest return, and the simulated sensors discard a zone whose return the
robot's own geometry explains (``self_mask``, :mod:`springskin.sensing.system`), so a zone
whose own rays (:func:`springskin.sensing.system.zone_rays`, ``rays_per_zone`` per zone) hit
the robot at :math:`d_z` sees no point farther than :math:`d_z - \mathrm{mask\_tol}`
(:func:`zone_self_distance`; the zone of a point is :func:`point_zone`). A link inside a
zone thus hides that zone's whole cone beyond it, not only the part behind it; wide zones
(4x4) lose more than narrow ones (8x8). The simulation casts ``rays_per_zone`` rays per zone;
coverage counts the zones' whole cones, as the part ranges them. A sensor model is a
:class:`springskin.sensing.tof.ToFSpec` (its ``zones``, ``fov_deg``, ``circular``,
``min_range``, ``range``, ``rays_per_zone``, ``self_mask`` and ``mask_tol`` are read).

Per link the report gives the share of shell points seen and the *blind width*:

.. math::

    w_b = 2 \max_{u\ \text{unseen}} \min_{s\ \text{seen}} \lVert u - s \rVert,

the diameter of the largest ball centred on the shell that holds no seen point of that
shell (``inf`` when none is seen, 0 when all are). An obstacle that holds a ball of a larger
diameter centred on the shell holds a seen point, so some zone ranges it there. Its
resolution is the sample spacing (a few ``spacing``).

:func:`tof_layout` places and tilts N sensors to maximise the coverage: candidates are spread
over the links' surfaces (:func:`springskin.robot.skin.auto_layout`), each along its surface
normal and tilted by the given angles towards ``azimuths`` directions around it; a greedy
search adds, one at a time, the candidate that sees the most shell points not yet seen, each
link's points weighted by one over their number (so the sum of the links' shares grows
fastest), one sensor per candidate point; once nothing more can be seen it goes on for points
seen twice. The search adds one sensor at a time, so the first k sensors of a layout of N are
the layout of k. Deterministic for a seed.
"""

from __future__ import annotations

import builtins
import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np

from springskin.control.frames import sensor_axes, zone_rays
from springskin.errors import InvalidName, InvalidParameter
from springskin.robot.skin import Sensor, Skin, auto_layout
from springskin.robot.surface import (
    geom_signed_distance,
    mesh_triangles,
    sample_geom_surface,
    sample_triangles,
)

__all__ = [
    "CoverageMap",
    "ZoneModel",
    "LinkZoneCoverage",
    "offset_area",
    "point_zone",
    "sample_offset_surface",
    "shell_points",
    "seen_mask",
    "sensor_masks",
    "subset_coverage",
    "tof_layout",
    "zone_coverage",
    "zone_self_distance",
]


class ZoneModel(Protocol):
    """What the coverage reads of a time-of-flight model (a ``springskin.sensing.tof.ToFSpec``).

    The sensing layer sits beside this one, so the model is described here, not imported.
    """

    @property
    def zones(self) -> tuple[int, int]: ...  # noqa: D102
    @property
    def fov_deg(self) -> float: ...  # noqa: D102
    @property
    def circular(self) -> bool: ...  # noqa: D102
    @property
    def rays_per_zone(self) -> int: ...  # noqa: D102
    @property
    def range(self) -> float: ...  # noqa: D102
    @property
    def min_range(self) -> float: ...  # noqa: D102
    @property
    def self_mask(self) -> bool: ...  # noqa: D102
    @property
    def mask_tol(self) -> float: ...  # noqa: D102


_SPHERE, _CAPSULE, _CYLINDER, _BOX, _MESH = 2, 3, 5, 6, 7  # mujoco.mjtGeom values
#: Default sample spacing of the shells [m].
SPACING = 0.01
#: The ray starts this far out along the sensor's look direction [m] (off its own surface).
RAY_START = 1e-3


def _box_parts(half: np.ndarray, f: float) -> list[tuple[str, int, float]]:
    a = list(map(float, half))
    parts = []
    for k in range(3):
        i, j = [x for x in range(3) if x != k]
        parts.append(("face", k, 4 * a[i] * a[j]))  # each of 2 faces
    for k in range(3):
        parts.append(("edge", k, 0.5 * math.pi * f * 2 * a[k]))  # each of 4 edges along k
    parts.append(("corner", 0, 0.5 * math.pi * f * f))  # each of 8 corners
    return parts


def offset_area(gtype: int, size: np.ndarray, f: float, tri: np.ndarray | None = None) -> float:
    """Area [m^2] of the surface at distance ``f`` [m] outside a geom (its shell)."""
    r, h = float(size[0]), float(size[1])
    if gtype == _SPHERE:
        return 4 * math.pi * (r + f) ** 2
    if gtype == _CAPSULE:
        return 4 * math.pi * (r + f) ** 2 + 4 * math.pi * (r + f) * h
    if gtype == _CYLINDER:
        return (
            2 * math.pi * (r + f) * 2 * h
            + 2 * math.pi * r**2
            + 2 * (2 * math.pi * f * (0.5 * math.pi * r + f))
        )
    if gtype == _BOX:
        mult = {"face": 2, "edge": 4, "corner": 8}
        return sum(mult[p] * a for p, _, a in _box_parts(np.asarray(size[:3]), f))
    if gtype == _MESH and tri is not None:
        return sample_triangles(tri, 0, np.random.default_rng(0))[2]
    return 0.0


def sample_offset_surface(
    gtype: int,
    size: np.ndarray,
    f: float,
    count: int,
    rng: np.random.Generator,
    tri: np.ndarray | None = None,
) -> np.ndarray:
    """Draw ``count`` points uniformly (by area) at distance ``f`` outside a geom.

    Returns:
        (count, 3) points in the geom's frame [m].

    Raises:
        InvalidParameter: an unsupported geom type (plane, height field, ellipsoid).
    """
    r, h = float(size[0]), float(size[1])
    if count == 0:
        return np.zeros((0, 3))
    if gtype in (_SPHERE, _CAPSULE):
        return sample_geom_surface(gtype, np.array([r + f, h, 0.0]), count, rng)[0]
    if gtype == _CYLINDER:
        areas = np.array(
            [
                2 * math.pi * (r + f) * 2 * h,
                2 * math.pi * r**2,
                4 * math.pi * f * (0.5 * math.pi * r + f),
            ]
        )
        which = rng.choice(3, size=count, p=areas / areas.sum())
        out = np.zeros((count, 3))
        phi = rng.uniform(0, 2 * math.pi, count)
        sign = np.where(rng.random(count) < 0.5, 1.0, -1.0)
        side, cap, rim = which == 0, which == 1, which == 2
        out[side] = np.column_stack(
            [
                (r + f) * np.cos(phi[side]),
                (r + f) * np.sin(phi[side]),
                rng.uniform(-h, h, side.sum()),
            ]
        )
        rho = r * np.sqrt(rng.random(cap.sum()))
        out[cap] = np.column_stack(
            [rho * np.cos(phi[cap]), rho * np.sin(phi[cap]), sign[cap] * (h + f)]
        )
        k = int(rim.sum())
        theta = np.empty(k)
        filled = 0
        while filled < k:  # density of the polar angle: proportional to r + f sin(theta)
            t = rng.uniform(0, 0.5 * math.pi, 2 * (k - filled) + 4)
            t = t[rng.random(len(t)) * (r + f) <= r + f * np.sin(t)][: k - filled]
            theta[filled : filled + len(t)] = t
            filled += len(t)
        rad = r + f * np.sin(theta)
        out[rim] = np.column_stack(
            [rad * np.cos(phi[rim]), rad * np.sin(phi[rim]), sign[rim] * (h + f * np.cos(theta))]
        )
        return out
    if gtype == _BOX:
        half = np.asarray(size[:3], float)
        parts = _box_parts(half, f)
        mult = {"face": 2, "edge": 4, "corner": 8}
        areas = np.array([mult[p] * a for p, _, a in parts])
        which = rng.choice(len(parts), size=count, p=areas / areas.sum())
        out = np.zeros((count, 3))
        signs = np.where(rng.random((count, 3)) < 0.5, 1.0, -1.0)
        for idx, (part, k, _) in enumerate(parts):
            m = which == idx
            c = int(m.sum())
            if c == 0:
                continue
            s = signs[m]
            if part == "face":
                p = rng.uniform(-1, 1, (c, 3)) * half
                p[:, k] = s[:, k] * (half[k] + f)
            elif part == "edge":
                i, j = [x for x in range(3) if x != k]
                phi = rng.uniform(0, 0.5 * math.pi, c)
                p = np.zeros((c, 3))
                p[:, k] = rng.uniform(-half[k], half[k], c)
                p[:, i] = s[:, i] * (half[i] + f * np.cos(phi))
                p[:, j] = s[:, j] * (half[j] + f * np.sin(phi))
            else:
                u = np.abs(rng.normal(size=(c, 3)))
                u /= np.linalg.norm(u, axis=1, keepdims=True)
                p = s * (half + f * u)
            out[m] = p
        return out
    if gtype == _MESH and tri is not None:
        p, n, _ = sample_triangles(tri, count, rng)
        return p + f * n
    raise InvalidParameter("geom type", f"sphere, capsule, cylinder, box or mesh, got {gtype}")


def _geom_frame(data: mujoco.MjData, g: int) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(data.geom_xpos[g]), np.asarray(data.geom_xmat[g]).reshape(3, 3)


def _collidable(model: mujoco.MjModel, bid: int) -> list[int]:
    gs = [int(g) for g in np.flatnonzero(model.geom_bodyid == bid)]
    return [g for g in gs if model.geom_contype[g] or model.geom_conaffinity[g]] or gs


def _signed_distance(
    model: mujoco.MjModel, data: mujoco.MjData, g: int, X: np.ndarray
) -> np.ndarray:
    """Signed distance of world points to a primitive geom (+inf for a mesh: never inside)."""
    gtype = int(model.geom_type[g])
    if gtype not in (_SPHERE, _CAPSULE, _CYLINDER, _BOX):
        return np.full(len(X), np.inf)
    pos, R = _geom_frame(data, g)
    return geom_signed_distance(gtype, model.geom_size[g], (X - pos) @ R)


def shell_points(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    link: str,
    f: float,
    *,
    spacing: float = SPACING,
    rng: np.random.Generator,
    floor: float | None = 0.0,
    obstacle: float = 0.0,
) -> np.ndarray:
    """World points [m] sampled on a link's shell at distance ``f`` (robot posed in ``data``).

    About one point per ``spacing`` squared of shell area; points within ``f`` of another of
    the link's geoms, nearer than ``obstacle / 2`` to a geom of another link or to the floor
    (no ball of diameter ``obstacle`` centred there fits beside the robot), inside any geom of
    the robot or below ``floor`` are dropped.

    Raises:
        InvalidName: ``link`` is not a body of the model.
    """
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
    if bid < 0:
        raise InvalidName("link", link, [model.body(i).name for i in range(model.nbody)])
    geoms = _collidable(model, bid)
    tris = {
        g: mesh_triangles(model, int(model.geom_dataid[g]))
        for g in geoms
        if int(model.geom_type[g]) == _MESH
    }
    pts = []
    for g in geoms:
        gtype = int(model.geom_type[g])
        area = offset_area(gtype, model.geom_size[g], f, tris.get(g))
        count = int(math.ceil(area / spacing**2)) if area > 0 else 0
        if count == 0:
            continue
        local = sample_offset_surface(gtype, model.geom_size[g], f, count, rng, tris.get(g))
        pos, R = _geom_frame(data, g)
        X = local @ R.T + pos
        keep = np.ones(len(X), dtype=bool)
        for other in geoms:
            if other != g:
                keep &= _signed_distance(model, data, other, X) >= f - 1e-6
        pts.append(X[keep])
    X = np.vstack(pts) if pts else np.zeros((0, 3))
    keep = np.ones(len(X), dtype=bool)
    for g in range(model.ngeom):
        if model.geom_contype[g] or model.geom_conaffinity[g]:
            gap = 0.5 * obstacle if int(model.geom_bodyid[g]) != bid else 0.0
            keep &= _signed_distance(model, data, g, X) >= gap
    if floor is not None:
        keep &= X[:, 2] >= floor + 0.5 * obstacle
    return X[keep]


def _sensor_world(
    data: mujoco.MjData,
    model: mujoco.MjModel,
    links: Sequence[str],
    pos: np.ndarray,
    nrm: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    P, N = np.zeros((len(links), 3)), np.zeros((len(links), 3))
    for k, link in enumerate(links):
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
        if bid < 0:
            raise InvalidName("link", link, [model.body(i).name for i in range(model.nbody)])
        R = np.asarray(data.xmat[bid]).reshape(3, 3)
        P[k] = R @ pos[k] + data.xpos[bid]
        N[k] = R @ nrm[k]
    return P, N


def _zone_rays(spec: ZoneModel) -> tuple[np.ndarray, np.ndarray]:
    key = (tuple(spec.zones), float(spec.fov_deg), bool(spec.circular), int(spec.rays_per_zone))
    if key not in _ZONE_RAYS:
        rays, zone, _ = zone_rays(spec)
        _ZONE_RAYS[key] = (rays, zone)
    return _ZONE_RAYS[key]


_ZONE_RAYS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}


def point_zone(v: np.ndarray, spec: ZoneModel) -> np.ndarray:
    r"""(M,) the zone (``row * columns + column``) of points ``v`` (M, 3) in the sensor frame.

    The zone grid of :func:`springskin.sensing.system.zone_rays`: equal steps of
    :math:`\tan\theta` in x (columns) and y (rows) over the field of view; points are
    assumed inside it (edges go to the nearest zone).
    """
    rows, cols = spec.zones
    half = math.tan(math.radians(spec.fov_deg) / 2.0)
    vz = np.maximum(v[:, 2], 1e-12)
    j = np.floor((v[:, 0] / vz + half) / (2 * half) * cols).astype(np.int64)
    i = np.floor((v[:, 1] / vz + half) / (2 * half) * rows).astype(np.int64)
    return np.clip(i, 0, rows - 1) * cols + np.clip(j, 0, cols - 1)


def zone_self_distance(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    p: np.ndarray,
    B: np.ndarray,
    spec: ZoneModel,
    reach: float,
) -> np.ndarray:
    """(Z,) per zone, the distance [m] its rays have to the robot's own geoms (inf: none).

    The simulation's rays (:func:`springskin.sensing.system.zone_rays`, ``rays_per_zone`` per
    zone) from ``p`` along the rows of the sensor frame ``B``, cast against ``model`` (the
    robot alone) up to ``reach``: what the self-mask compares a zone's return with.
    """
    rays, zone = _zone_rays(spec)
    own = np.full(spec.zones[0] * spec.zones[1], np.inf)
    start = p + RAY_START * B[2]
    dirs = np.ascontiguousarray(rays @ B)
    geomid = np.zeros(len(dirs), np.int32)
    hit = np.zeros(len(dirs))
    mujoco.mj_multiRay(
        model, data, start, dirs.reshape(-1), None, 1, -1, geomid, hit, None, len(dirs),
        float(reach),
    )  # fmt: skip
    ok = (geomid >= 0) & (hit >= 0) & (hit + RAY_START <= reach)
    np.minimum.at(own, zone[ok], hit[ok] + RAY_START)
    return own


def seen_mask(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    X: np.ndarray,
    p: np.ndarray,
    n: np.ndarray,
    spec: ZoneModel,
    reach: float,
) -> np.ndarray:
    """(M,) which world points ``X`` one sensor at ``p`` looking along ``n`` sees.

    Inside a zone (the field of view), within ``[spec.min_range, min(spec.range, reach)]``,
    with the line to it clear of the robot's geoms and, with ``spec.self_mask``, nearer than
    its zone's own distance to the robot minus ``spec.mask_tol`` (see the module's docstring).
    """
    B = np.array(sensor_axes(*(float(c) for c in n))).reshape(3, 3)
    v = (X - p) @ B.T
    half = math.tan(math.radians(spec.fov_deg) / 2.0)
    dist = np.linalg.norm(v, axis=1)
    if spec.circular:
        inside = np.hypot(v[:, 0], v[:, 1]) <= half * v[:, 2]
    else:
        inside = (np.abs(v[:, 0]) <= half * v[:, 2]) & (np.abs(v[:, 1]) <= half * v[:, 2])
    inside &= (v[:, 2] > 0) & (dist >= spec.min_range) & (dist <= min(spec.range, reach))
    idx = np.flatnonzero(inside)
    out = np.zeros(len(X), dtype=bool)
    if len(idx) == 0:
        return out
    if getattr(spec, "self_mask", True):
        own = zone_self_distance(model, data, p, B, spec, min(spec.range, reach))
        z = point_zone(v[idx], spec)
        idx = idx[own[z] - float(getattr(spec, "mask_tol", 0.0)) > dist[idx]]
        if len(idx) == 0:
            return out
    start = p + RAY_START * B[2]
    d = X[idx] - start
    length = np.linalg.norm(d, axis=1)
    dirs = d / np.maximum(length, 1e-12)[:, None]
    geomid = np.zeros(len(idx), np.int32)
    hit = np.zeros(len(idx))
    mujoco.mj_multiRay(
        model, data, start, dirs.reshape(-1), None, 1, -1, geomid, hit, None, len(idx),
        float(length.max()) + 1.0,
    )  # fmt: skip
    clear = (geomid < 0) | (hit < 0) | (hit >= length - 1e-6)
    out[idx[clear]] = True
    return out


@dataclass(frozen=True)
class LinkZoneCoverage:
    """How well the zones of a skin see one link's shell.

    Attributes:
        link: the body.
        threshold: the shell's distance f [m].
        points: shell points sampled (after the drops).
        sensors: the skin's sensors on this link.
        seen: the share of the shell points that some zone sees, in [0, 1].
        blind_width: the widest blind region [m] (the module's :math:`w_b`; inf: none seen).
    """

    link: str
    threshold: float
    points: int
    sensors: int
    seen: float
    blind_width: float


@dataclass(frozen=True)
class CoverageMap:
    """The shell points behind a coverage report (for its figure and for tests).

    Attributes:
        links: per point, the index of its link in ``per_link``.
        points: (M, 3) world points [m].
        seen: (M,) whether some zone sees each.
        per_link: the report, one entry per link.
        sensor_pos: (N, 3) the sensors' world positions [m].
        sensor_normal: (N, 3) their look directions.
    """

    links: np.ndarray
    points: np.ndarray
    seen: np.ndarray
    per_link: tuple[LinkZoneCoverage, ...]
    sensor_pos: np.ndarray
    sensor_normal: np.ndarray


def blind_width(X: np.ndarray, seen: np.ndarray, chunk: int = 2048) -> float:
    """The module's :math:`w_b` of points ``X`` (M, 3) with their ``seen`` mask [m]."""
    if seen.all():
        return 0.0
    if not seen.any():
        return math.inf
    S, U = X[seen], X[~seen]
    worst = 0.0
    for i in range(0, len(U), chunk):
        d2 = ((U[i : i + chunk, None, :] - S[None, :, :]) ** 2).sum(axis=2).min(axis=1)
        worst = max(worst, float(d2.max()))
    return 2.0 * math.sqrt(worst)


def posed_data(model: mujoco.MjModel, qpos: np.ndarray | None) -> mujoco.MjData:
    """An ``MjData`` with ``qpos`` (the model's reference pose when None) and its kinematics."""
    data = mujoco.MjData(model)
    if qpos is not None:
        data.qpos[:] = np.asarray(qpos, float)
    mujoco.mj_kinematics(model, data)
    return data


def _check_shell(threshold: float | None, obstacle: float, spacing: float) -> None:
    """Shell distance >= 0, obstacle >= 0, spacing > 0 (finite), or an InvalidParameter."""
    for name, v, low in (("threshold", threshold, 0.0), ("obstacle", obstacle, 0.0)):
        if v is not None and not (math.isfinite(v) and v >= low):
            raise InvalidParameter(name, f"a finite distance >= 0 [m], got {v}")
    if not (math.isfinite(spacing) and spacing > 0):
        raise InvalidParameter("spacing", f"a finite distance > 0 [m], got {spacing}")


def _thresholds(skin: Skin | None, links: Sequence[str], threshold: float | None) -> list[float]:
    if threshold is not None:
        return [float(threshold)] * len(links)
    if skin is None or len(skin) == 0:
        raise InvalidParameter("threshold", "a shell distance f [m] for a skin without sensors")
    smallest = float(skin.threshold.min())
    out = []
    for link in links:
        mine = [float(t) for lk, t in zip(skin.links, skin.threshold, strict=True) if lk == link]
        out.append(min(mine) if mine else smallest)
    return out


def _shells(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    links: Sequence[str],
    fs: Sequence[float],
    spacing: float,
    seed: int,
    floor: float | None,
    obstacle: float,
) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    pts, owner = [], []
    for i, (link, f) in enumerate(zip(links, fs, strict=True)):
        X = shell_points(
            model, data, link, f, spacing=spacing, rng=rng, floor=floor, obstacle=obstacle
        )
        pts.append(X)
        owner.append(np.full(len(X), i))
    return np.vstack(pts), np.concatenate(owner)


def _report(
    links: Sequence[str],
    fs: Sequence[float],
    X: np.ndarray,
    owner: np.ndarray,
    seen: np.ndarray,
    skin: Skin,
) -> tuple[LinkZoneCoverage, ...]:
    out = []
    for i, (link, f) in enumerate(zip(links, fs, strict=True)):
        m = owner == i
        share = float(seen[m].mean()) if m.any() else 1.0
        out.append(
            LinkZoneCoverage(
                link=link,
                threshold=float(f),
                points=int(m.sum()),
                sensors=skin.links.count(link),
                seen=share,
                blind_width=blind_width(X[m], seen[m]) if m.any() else 0.0,
            )
        )
    return tuple(out)


def zone_coverage(
    model: mujoco.MjModel,
    skin: Skin,
    spec: ZoneModel,
    links: Sequence[str],
    *,
    qpos: np.ndarray | None = None,
    threshold: float | None = None,
    spacing: float = SPACING,
    seed: int = 0,
    floor: float | None = 0.0,
    obstacle: float = 0.0,
) -> CoverageMap:
    """Per link, the share of its threshold shell that the skin's zones see, and its blind width.

    Args:
        model: the robot's ``mujoco.MjModel`` (the robot alone: its geoms block the rays).
        skin: the sensors.
        spec: their time-of-flight model.
        links: the links whose shells are reported.
        qpos: the robot's configuration (the model's qpos); None: its reference pose.
        threshold: the shells' distance f [m]; None: per link, the smallest threshold of its
            sensors (of the whole skin for a link without sensors).
        spacing: about one shell point per ``spacing`` squared [m].
        seed: the shells' sampling seed.
        floor: shell points below this height are dropped [m]; None keeps them.
        obstacle: the smallest obstacle's diameter [m]: shell points nearer than half of it
            to another link's geometry or to the floor are dropped (no such obstacle is
            centred there).

    Raises:
        InvalidName: a link is not a body of the model.
    """
    cmap, _ = sensor_masks(
        model, skin, spec, links, qpos=qpos, threshold=threshold, spacing=spacing, seed=seed,
        floor=floor, obstacle=obstacle,
    )  # fmt: skip
    return cmap


def sensor_masks(
    model: mujoco.MjModel,
    skin: Skin,
    spec: ZoneModel,
    links: Sequence[str],
    **kw: Any,
) -> tuple[CoverageMap, np.ndarray]:
    """:func:`zone_coverage` and (N, M) which shell points each sensor sees (disabled: none).

    The masks give the coverage of any subset of the sensors without casting again
    (:func:`subset_coverage`).
    """
    _check_shell(kw.get("threshold"), kw.get("obstacle", 0.0), kw.get("spacing", SPACING))
    data = posed_data(model, kw.get("qpos"))
    fs = _thresholds(skin, links, kw.get("threshold"))
    X, owner = _shells(
        model, data, links, fs, kw.get("spacing", SPACING), kw.get("seed", 0),
        kw.get("floor", 0.0), kw.get("obstacle", 0.0),
    )  # fmt: skip
    P, N = _sensor_world(data, model, skin.links, skin.positions, skin.normals)
    masks = np.zeros((len(skin), len(X)), dtype=bool)
    for k in range(len(skin)):
        if skin.enabled[k]:
            masks[k] = seen_mask(model, data, X, P[k], N[k], spec, float(skin.range[k]))
    seen = masks.any(axis=0) if len(skin) else np.zeros(len(X), dtype=bool)
    cmap = CoverageMap(owner, X, seen, _report(links, fs, X, owner, seen, skin), P, N)
    return cmap, masks


def subset_coverage(cmap: CoverageMap, masks: np.ndarray, subset: np.ndarray) -> CoverageMap:
    """The coverage of the sensors ``subset`` (indices or a mask) from :func:`sensor_masks`."""
    seen = masks[subset].any(axis=0)
    rows = []
    for i, row in enumerate(cmap.per_link):
        m = cmap.links == i
        rows.append(
            LinkZoneCoverage(
                link=row.link,
                threshold=row.threshold,
                points=row.points,
                sensors=row.sensors,
                seen=float(seen[m].mean()) if m.any() else 1.0,
                blind_width=blind_width(cmap.points[m], seen[m]) if m.any() else 0.0,
            )
        )
    return CoverageMap(
        cmap.links, cmap.points, seen, tuple(rows), cmap.sensor_pos[subset],
        cmap.sensor_normal[subset],
    )  # fmt: skip


def _tilted(n: np.ndarray, tilts_deg: Sequence[float], azimuths: int) -> list[np.ndarray]:
    """The normal and its tilts by each angle towards ``azimuths`` directions around it."""
    B = np.array(sensor_axes(*(float(c) for c in n))).reshape(3, 3)
    out = [B[2]]
    for t in tilts_deg:
        if t == 0:
            continue
        a = math.radians(t)
        for j in range(azimuths):
            b = 2 * math.pi * j / azimuths
            out.append(math.cos(a) * B[2] + math.sin(a) * (math.cos(b) * B[0] + math.sin(b) * B[1]))
    return out


def _lazy_greedy(
    seen_by: list[np.ndarray], site: list[int], weight: np.ndarray, counts: np.ndarray, n: int
) -> list[int]:
    """Pick ``n`` options, each time the one whose points add the most weight not yet seen.

    ``seen_by[i]``: the points option ``i`` sees; ``site[i]``: its candidate point (one sensor
    per point); ``counts``: how many sensors see each point already (updated). Gains only
    shrink as points are seen (the objective is submodular), so a stale gain is an upper
    bound and only the top one is recomputed (lazy greedy). When no option adds anything,
    the search goes on for points seen twice, and so on. Ties go to the lower index.
    """
    level = 1
    used: set[int] = set()
    chosen: list[int] = []

    def gain(i: int) -> float:
        idx = seen_by[i]
        return float(weight[idx[counts[idx] < level]].sum())

    heap = [(-gain(i), i) for i in builtins.range(len(seen_by))]
    heapq.heapify(heap)
    while len(chosen) < n and heap:
        g, i = heapq.heappop(heap)
        if site[i] in used:
            continue
        fresh = gain(i)
        if heap and fresh < -heap[0][0] - 1e-15:
            heapq.heappush(heap, (-fresh, i))
            continue
        if fresh <= 0.0:
            level += 1  # everything these sensors can see is seen: look for the next level
            heap = [(-gain(j), j) for j in builtins.range(len(seen_by)) if site[j] not in used]
            heapq.heapify(heap)
            if all(-h[0] <= 0.0 for h in heap) and level > 8:
                break
            continue
        chosen.append(i)
        used.add(site[i])
        counts[seen_by[i]] += 1
    return chosen


def tof_layout(
    model: mujoco.MjModel,
    links: Sequence[str],
    n: int,
    spec: ZoneModel,
    *,
    qpos: np.ndarray | None = None,
    threshold: float = 0.15,
    rest_length: float = 0.3,
    range: float = 0.5,  # noqa: A002 - the field's name
    keep: Skin | None = None,
    seed: int = 0,
    candidates: int = 600,
    tilts_deg: Sequence[float] = (0.0, 20.0, 40.0),
    azimuths: int = 6,
    spacing: float = SPACING,
    floor: float | None = 0.0,
    obstacle: float = 0.0,
    name: str | None = None,
) -> Skin:
    """Place and tilt N time-of-flight sensors to maximise their zones' coverage.

    The greedy search of the module's docstring on the links' shells at ``threshold`` (the
    robot at ``qpos``). With ``keep`` its sensors stay (first, as they are) and N more are
    added.

    Args:
        model: the robot's ``mujoco.MjModel``.
        links: the links that carry sensors and whose shells count.
        n: sensors to place.
        spec: the sensor model.
        qpos: the configuration the coverage is measured in; None: the reference pose.
        threshold: f of the new sensors and the shells' distance [m].
        rest_length: r_k of the new sensors [m].
        range: f_s of the new sensors [m].
        keep: a skin whose sensors stay.
        seed: the candidates' and the shells' seed.
        candidates: candidate points on the surfaces.
        tilts_deg: tilt angles from the surface normal [deg] (0: along it).
        azimuths: directions of each non-zero tilt.
        spacing: the shells' sample spacing [m].
        floor: as in :func:`zone_coverage`.
        obstacle: as in :func:`zone_coverage`.
        name: the skin's name (default ``tof<total>``).

    Raises:
        InvalidParameter: fewer than one sensor.
        InvalidName: a link is not a body of the model or has no supported geometry.
    """
    if n < 1:
        raise InvalidParameter("n", f"at least 1 sensor, got {n}")
    # the springs checked as a sensor's (f <= r_k <= f_s): InvalidParameter names the field
    Sensor(
        name="t", link="t", position=(0, 0, 0), normal=(0, 0, 1), rest_length=rest_length,
        threshold=threshold, range=range,
    )  # fmt: skip
    _check_shell(threshold, obstacle, spacing)
    data = posed_data(model, qpos)
    fs = [float(threshold)] * len(links)
    X, owner = _shells(model, data, links, fs, spacing, seed, floor, obstacle)
    weight = np.zeros(len(X))
    for i in builtins.range(len(links)):
        m = owner == i
        if m.any():
            weight[m] = 1.0 / m.sum()
    counts = np.zeros(len(X), dtype=np.int64)
    if keep is not None:
        P, N = _sensor_world(data, model, keep.links, keep.positions, keep.normals)
        for k in builtins.range(len(keep)):
            if keep.enabled[k]:
                counts += seen_mask(model, data, X, P[k], N[k], spec, float(keep.range[k]))
    cand = auto_layout(model, links, candidates, seed=seed)
    Pw, Nw = _sensor_world(data, model, cand.links, cand.positions, cand.normals)
    options, seen_by = [], []
    for c in builtins.range(len(cand)):
        for look in _tilted(Nw[c], tilts_deg, azimuths):
            m = seen_mask(model, data, X, Pw[c], look, spec, range)
            if m.any():
                options.append((c, look))
                seen_by.append(np.flatnonzero(m).astype(np.int32))
    if not seen_by:
        raise InvalidName("link whose shell a sensor can see", ",".join(links), list(links))
    chosen = _lazy_greedy(seen_by, [o[0] for o in options], weight, counts, n)
    sensors = list(keep.sensors) if keep is not None else []
    for i, best in enumerate(chosen):
        c, look = options[best]
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, cand.links[c])
        R = np.asarray(data.xmat[bid]).reshape(3, 3)
        local = R.T @ look
        sensors.append(
            Sensor(
                name=f"tof_{i}",
                link=cand.links[c],
                position=tuple(float(v) for v in cand.positions[c]),  # type: ignore[arg-type]
                normal=tuple(float(v) for v in local),  # type: ignore[arg-type]
                rest_length=rest_length,
                threshold=threshold,
                range=range,
            )
        )
    return Skin(name or f"tof{len(sensors)}", tuple(sensors))
