r"""The 3D replay of a run: a self-contained viser page with a timeline.

The scene is built with viser's scene API and recorded by its scene serializer
(:meth:`viser.ViserServer.get_scene_serializer`), which plays the recorded messages back in
viser's own client (three.js inside, vendored in the viser package) with play/pause, a time
slider and a speed menu. The page needs no server and makes no network request. Building it
starts a viser server bound to an ephemeral loopback port for a moment (nothing connects to
it) and stops it again.

What the replay shows, per replay frame (the recording holds 30 frames/s):

- every visible geom of the world at its recorded pose: the robots' links, the obstacles
  (moving ones move), the floor as a grid;
- each sensor's spring as a translucent sphere of radius :math:`r_k` around the sensor point,
  coloured by its compression

  .. math:: c_k = \mathrm{clip}\left(\frac{r_k - d_k}{r_k}, 0, 1\right)

  from idle (:math:`d_k \ge r_k` or nothing seen) to fully compressed (:math:`d_k = 0`);
- the planned path (the desired point :math:`x_d` over the whole run) and the executed path
  (the controlled point :math:`x`), with a marker on each at the current time;
- with a time-of-flight sensor model, every zone of every sensor as a ray along the zone's
  axis out to the zone's held distance, coloured as the springs by :math:`c = \mathrm{clip}
  ((r_k - d)/r_k, 0, 1)`; zones that see nothing are short grey rays
  (:data:`ZONE_IDLE_LENGTH`), failed zones are not drawn;
- with the skin's memory, the points it remembers as a point cloud (:data:`MEMORY_RGB`), as
  recorded ten times a second (:data:`springskin.sim.recorder.MEMORY_EVERY`): each replay
  frame shows the newest memory frame not after it.
"""

from __future__ import annotations

import contextlib
import io
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from springskin.analysis.draw3d import CAMERA_FOV_DEG, initial_view
from springskin.errors import SpringskinError
from springskin.sim.recorder import Recording

__all__ = [
    "ReplayOptions",
    "MAX_FRAMES",
    "IDLE_RGB",
    "COMPRESSED_RGB",
    "PLANNED_RGB",
    "EXECUTED_RGB",
    "compression",
    "compression_rgb",
    "spring_alpha",
    "replay_frames",
    "mat_to_wxyz",
    "initial_view",
    "CAMERA_FOV_DEG",
    "capsule_mesh",
    "replay_scene_bytes",
    "replay_html",
    "zone_segments",
    "ZONE_IDLE_LENGTH",
    "MEMORY_RGB",
    "memory_clouds",
]

#: Most replay frames kept in one replay; longer runs are played at a lower frame rate.
MAX_FRAMES = 1200
#: Colour of an idle spring [0-255 RGB].
IDLE_RGB = (70, 170, 110)
#: Colour of a half-compressed spring.
HALF_RGB = (240, 200, 40)
#: Colour of a fully compressed spring.
COMPRESSED_RGB = (220, 40, 40)
#: Colour of the planned path and of its marker.
PLANNED_RGB = (40, 110, 230)
#: Colour of the executed path and of its marker.
EXECUTED_RGB = (235, 120, 20)
#: Colour of the memory's remembered points.
MEMORY_RGB = (150, 60, 200)
#: Size of a remembered point in the replay [m].
MEMORY_POINT_SIZE = 0.03

_PLANE, _SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH = 0, 2, 3, 4, 5, 6, 7
_POS_TOL = 5e-4  # [m] a pose change below this is not sent again
_ROT_TOL = 2e-3  # quaternion component change below this is not sent again
_LEVELS = 20  # compressions are quantized to this many levels (fewer updates)
_PATH_POINTS = 400  # at most this many vertices per drawn path
_MARKER_RADIUS = 0.035  # [m]
_HIDDEN_GROUP = 3  # geoms in this group and above are not drawn (as in MuJoCo's viewer)
_MAX_ALPHA = 0.3  # opacity of a fully compressed spring
#: Length of a zone ray that sees nothing [m].
ZONE_IDLE_LENGTH = 0.12
_ZONE_IDLE_RGB = (170, 170, 170)
#: Vertical field of view of the replay's camera [deg].


@dataclass(frozen=True)
class ReplayOptions:
    """How a replay is built.

    Attributes:
        max_frames: the most frames kept; longer recordings are subsampled evenly.
        spring_opacity: opacity of an idle spring sphere; it rises to 0.3 at full
            compression while the colour goes from green to red.
        show_springs: draw the spring spheres.
        show_paths: draw the planned and executed paths.
        show_zones: draw the zones of time-of-flight sensors as rays (when recorded).
        show_memory: draw the skin memory's remembered points (when recorded).
    """

    max_frames: int = MAX_FRAMES
    spring_opacity: float = 0.06
    show_springs: bool = True
    show_paths: bool = True
    show_zones: bool = True
    show_memory: bool = True

    def __post_init__(self) -> None:
        if self.max_frames < 1:
            raise SpringskinError(f"max_frames must be at least 1, got {self.max_frames}")
        if not 0.0 < self.spring_opacity <= _MAX_ALPHA:
            raise SpringskinError(
                f"spring_opacity must be in (0, {_MAX_ALPHA}], got {self.spring_opacity}"
            )


def compression(distance: np.ndarray, rest_length: np.ndarray) -> np.ndarray:
    r"""Spring compression in [0, 1] from distances and rest lengths.

    .. math:: c_k = \mathrm{clip}\left(\frac{r_k - d_k}{r_k}, 0, 1\right)

    Args:
        distance: (..., N) measured distances :math:`d_k` [m]; NaN or inf where nothing is
            seen (idle).
        rest_length: (N,) rest lengths :math:`r_k` [m].

    Returns:
        (..., N) compression, 0 for idle, 1 for an obstacle touching the sensor.
    """
    d = np.asarray(distance, float)
    r = np.asarray(rest_length, float)
    with np.errstate(invalid="ignore"):
        c = (r - d) / r
    return np.clip(np.nan_to_num(c, nan=0.0, posinf=0.0, neginf=0.0), 0.0, 1.0)


def compression_rgb(c: np.ndarray) -> np.ndarray:
    """Colours (..., 3) uint8 of compressions c in [0, 1]: green, through yellow, to red."""
    c = np.clip(np.asarray(c, float), 0.0, 1.0)[..., None]
    idle, half, full = (np.asarray(x, float) for x in (IDLE_RGB, HALF_RGB, COMPRESSED_RGB))
    lo = idle + (half - idle) * np.clip(2 * c, 0, 1)
    rgb = np.where(c < 0.5, lo, half + (full - half) * np.clip(2 * c - 1, 0, 1))
    return np.round(rgb).astype(np.uint8)


def spring_alpha(c: np.ndarray, idle: float) -> np.ndarray:
    """Opacity of a spring sphere of compression c: ``idle`` at 0, rising to 0.3 at 1."""
    c = np.clip(np.asarray(c, float), 0.0, 1.0)
    return np.round(idle + (_MAX_ALPHA - idle) * np.sqrt(c), 3)


def replay_frames(n_frames: int, max_frames: int) -> np.ndarray:
    """Indices of the replay frames kept: every one, or an even subsample of at most max_frames.

    The first and the last frame are always kept.
    """
    if n_frames <= 0:
        return np.zeros(0, int)
    if n_frames <= max_frames:
        return np.arange(n_frames)
    stride = math.ceil((n_frames - 1) / max(max_frames - 1, 1))
    idx = np.arange(0, n_frames, stride)
    if idx[-1] != n_frames - 1:
        idx = np.append(idx, n_frames - 1)
    return idx


def mat_to_wxyz(mat: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) [w, x, y, z] of rotation matrices (..., 9) row-major.

    Shepperd's method (the largest of the four squared components is taken first), with
    the sign fixed so that w >= 0.
    """
    m = np.asarray(mat, float).reshape(*np.shape(mat)[:-1], 3, 3)
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    cand = np.stack(
        [
            np.stack([1 + m00 + m11 + m22, m21 - m12, m02 - m20, m10 - m01], -1),
            np.stack([m21 - m12, 1 + m00 - m11 - m22, m01 + m10, m02 + m20], -1),
            np.stack([m02 - m20, m01 + m10, 1 - m00 + m11 - m22, m12 + m21], -1),
            np.stack([m10 - m01, m02 + m20, m12 + m21, 1 - m00 - m11 + m22], -1),
        ],
        -2,
    )  # (..., 4, 4): row i is 4 q_i q for the candidate i
    diag = np.stack([cand[..., i, i] for i in range(4)], -1)
    best = np.argmax(diag, axis=-1)
    q = np.take_along_axis(cand, best[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def capsule_mesh(radius: float, half_length: float, n: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V, 3) and triangles (F, 3) of a capsule along z (MuJoCo's convention).

    Args:
        radius: radius [m].
        half_length: half-length of the cylindrical part [m].
        n: segments around the axis; each hemisphere gets n/4 rings.
    """
    rings = max(2, n // 4)
    phi = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    lat: list[tuple[float, float]] = []  # (z, ring radius), top to bottom
    for i in range(1, rings + 1):
        a = 0.5 * np.pi * i / rings
        lat.append((half_length + radius * np.cos(a), radius * np.sin(a)))
    for i in range(rings, 0, -1):
        a = 0.5 * np.pi * i / rings
        lat.append((-half_length - radius * np.cos(a), radius * np.sin(a)))
    verts = [np.array([[0.0, 0.0, half_length + radius]])]
    for z, r in lat:
        verts.append(np.stack([r * np.cos(phi), r * np.sin(phi), np.full(n, z)], -1))
    verts.append(np.array([[0.0, 0.0, -half_length - radius]]))
    v = np.concatenate(verts)
    faces = []
    j = np.arange(n)
    k = (j + 1) % n
    faces.append(np.stack([np.zeros(n, int), 1 + j, 1 + k], -1))
    for ring in range(len(lat) - 1):
        a0, b0 = 1 + ring * n, 1 + (ring + 1) * n
        faces.append(np.stack([a0 + j, b0 + j, b0 + k], -1))
        faces.append(np.stack([a0 + j, b0 + k, a0 + k], -1))
    last = len(v) - 1
    base = 1 + (len(lat) - 1) * n
    faces.append(np.stack([np.full(n, last), base + k, base + j], -1))
    return v.astype(np.float32), np.concatenate(faces).astype(np.uint32)


def _rgb(rgba: Sequence[float]) -> tuple[int, int, int]:
    return tuple(int(round(255 * float(np.clip(c, 0, 1)))) for c in rgba[:3])  # type: ignore[return-value]


def _opacity(rgba: Sequence[float]) -> float | None:
    a = float(rgba[3])
    return None if a >= 0.999 else a


def _geom_names(model: mujoco.MjModel, n: int) -> list[str]:
    """Scene-tree-safe, unique names of the geoms (``geom<i>`` for unnamed ones)."""
    names: list[str] = []
    seen: set[str] = set()
    for g in range(n):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        name = _safe(name) or f"geom{g}"
        if name in seen:
            name = f"{name}_{g}"
        seen.add(name)
        names.append(name)
    return names


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in name)


@contextlib.contextmanager
def _quiet_server() -> Iterator[Any]:
    """A viser server on an ephemeral loopback port, its console output swallowed."""
    try:
        import viser
    except ImportError as err:  # pragma: no cover - viser is a dependency
        raise SpringskinError(
            "the 3D replay needs the 'viser' package: pip install 'viser>=1.1'"
        ) from err
    sink = io.StringIO()
    try:
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    except Exception as err:  # noqa: BLE001 - no socket, no thread: say so, write the rest
        raise SpringskinError(
            f"the 3D replay could not be built (viser did not start: {type(err).__name__}: {err})"
        ) from err
    try:
        yield server
    finally:
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            server.stop()


def _add_geom(scene: Any, name: str, gtype: int, size: np.ndarray, rgba: np.ndarray,
              model: mujoco.MjModel, g: int, wxyz: np.ndarray,
              pos: np.ndarray) -> Any | None:  # fmt: skip
    """Add one MuJoCo geom to a viser scene; None for types that are not drawn."""
    color, opacity = _rgb(rgba), _opacity(rgba)
    kw = {"color": color, "opacity": opacity, "wxyz": wxyz, "position": pos}
    if gtype == _SPHERE:
        return scene.add_icosphere(name, radius=float(size[0]), subdivisions=3, **kw)
    if gtype == _ELLIPSOID:
        return scene.add_icosphere(
            name, radius=1.0, subdivisions=3, scale=tuple(float(s) for s in size), **kw
        )
    if gtype == _BOX:
        return scene.add_box(name, dimensions=tuple(2 * float(s) for s in size), **kw)
    if gtype == _CYLINDER:
        return scene.add_cylinder(
            name, radius=float(size[0]), height=2 * float(size[1]), radial_segments=24, **kw
        )
    if gtype == _CAPSULE:
        v, f = capsule_mesh(float(size[0]), float(size[1]))
        return scene.add_mesh_simple(name, v, f, **kw)
    if gtype == _PLANE:
        hx = float(size[0]) or 5.0
        hy = float(size[1]) or 5.0
        return scene.add_box(name, dimensions=(2 * hx, 2 * hy, 0.004), **kw)
    if gtype == _MESH:
        mid = int(model.geom_dataid[g])
        if mid < 0:
            return None
        va, vn = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        fa, fn = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
        v = np.asarray(model.mesh_vert[va : va + vn], np.float32)
        f = np.asarray(model.mesh_face[fa : fa + fn], np.uint32)
        return scene.add_mesh_simple(name, v, f, flat_shading=True, **kw)
    return None


def _polyline(points: np.ndarray) -> np.ndarray:
    """Line segments (S, 2, 3) through at most _PATH_POINTS of the finite points."""
    p = np.asarray(points, float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) < 2:
        return np.zeros((0, 2, 3), np.float32)
    idx = replay_frames(len(p), _PATH_POINTS)
    p = p[idx]
    return np.stack([p[:-1], p[1:]], axis=1).astype(np.float32)


class _Follow:
    """A scene node that follows recorded positions, sent only when they moved enough."""

    def __init__(self, handle: Any, positions: np.ndarray) -> None:
        self.handle = handle
        self.positions = positions
        self.last = positions[0]

    def update(self, j: int) -> None:
        if np.linalg.norm(self.positions[j] - self.last) > _POS_TOL:
            self.handle.position = self.positions[j]
            self.last = self.positions[j]


def _build_scene(server: Any, recording: Recording, options: ReplayOptions) -> Any:
    """Add the recording's scene to the server and record its motion; return the serializer."""
    rep = recording.replay
    t_s = float(recording.scenario.t_s)
    frame_t = np.asarray(rep["t"], float)
    keep = replay_frames(len(frame_t), options.max_frames)
    if len(keep) == 0:
        raise SpringskinError("the recording holds no replay frame")
    model = recording.world.model
    gtype = np.asarray(rep["geom_type"]).astype(int)
    gsize = np.asarray(rep["geom_size"], float)
    grgba = np.asarray(rep["geom_rgba"], float)
    owner = np.asarray(rep["geom_owner"]).astype(int)
    gpos = np.asarray(rep["geom_pos"], float)[keep]
    gquat = mat_to_wxyz(np.asarray(rep["geom_mat"], float)[keep])
    n_geom = len(gtype)
    names = _geom_names(model, n_geom)
    robots = list(recording.robots)
    ticks = np.clip(np.round(frame_t[keep] / t_s).astype(int), 0, len(recording.t) - 1)

    scene = server.scene
    scene.set_up_direction("+z")
    moving = np.ones(n_geom, bool) if (owner < 0).all() else owner >= 0
    framed = gpos[:, (gtype != _PLANE) & moving].reshape(-1, 3)
    statics = gpos[0, (gtype != _PLANE) & (owner < 0)]
    rest = [np.max(r.skin.rest_length, initial=0.0) for r in robots if len(r.skin.names)]
    position, look_at = initial_view(np.concatenate([framed, statics]), margin=max([0.3, *rest]))
    cam = server.initial_camera
    cam.fov = float(np.radians(CAMERA_FOV_DEG))
    cam.look_at = tuple(float(x) for x in look_at)
    cam.position = tuple(float(x) for x in position)
    cam.up = (0.0, 0.0, 1.0)

    handles: dict[int, Any] = {}
    for g in range(n_geom):
        if grgba[g, 3] <= 0.0 or model.geom_group[g] >= _HIDDEN_GROUP:
            continue
        group = "obstacles" if owner[g] < 0 else f"robots/{_safe(robots[owner[g]].name)}"
        if gtype[g] == _PLANE and owner[g] < 0 and names[g] == "floor":
            hx = float(gsize[g, 0]) or 10.0
            hy = float(gsize[g, 1]) or 10.0
            scene.add_grid(
                "/floor",
                width=2 * hx,
                height=2 * hy,
                cell_size=0.5,
                section_size=1.0,
                cell_color=(215, 215, 215),
                section_color=(165, 165, 165),
                plane_color=_rgb(grgba[g]),
                plane_opacity=0.6,
                position=tuple(float(x) for x in gpos[0, g]),
                wxyz=tuple(float(x) for x in gquat[0, g]),
            )
            continue
        h = _add_geom(
            scene,
            f"/{group}/{names[g]}",
            int(gtype[g]),
            gsize[g],
            grgba[g],
            model,
            g,
            gquat[0, g],
            gpos[0, g],
        )
        if h is not None:
            handles[g] = h

    springs: list[tuple[_Follow, np.ndarray, np.ndarray]] = []
    markers: list[_Follow] = []
    zones: list[tuple[Any, np.ndarray, np.ndarray]] = []
    clouds: list[tuple[Any, list[np.ndarray]]] = []
    for run in robots:
        rname = _safe(run.name)
        rec = run.rec
        if options.show_memory and "memory_pos" in rec:
            pts = memory_clouds(
                np.asarray(rec["memory_t"], float),
                np.asarray(rec["memory_pos"], float),
                frame_t[keep],
            )
            h = scene.add_point_cloud(
                f"/robots/{rname}/memory",
                pts[0] if len(pts[0]) else np.zeros((1, 3), np.float32),
                colors=MEMORY_RGB,
                point_size=MEMORY_POINT_SIZE,
                point_shape="circle",
                precision="float32",
                visible=bool(len(pts[0])),
            )
            clouds.append((h, pts))
        axes = run.zone_axes  # None unless time-of-flight sensors recorded their zones
        if options.show_zones and axes is not None and "zone_distance" in rec:
            seg, col = zone_segments(
                np.asarray(rec["sensor_pos"], float)[keep],
                np.asarray(rec["sensor_normal"], float)[keep],
                np.asarray(rec["zone_distance"], float)[keep],
                np.asarray(axes, float),
                np.asarray(run.skin.rest_length, float),
            )
            h = scene.add_line_segments(
                f"/robots/{rname}/zones", seg[0], colors=col[0], thickness=0.004
            )
            zones.append((h, seg, col))
        if options.show_springs and len(run.skin.names):
            r_k = np.asarray(run.skin.rest_length, float)
            spos = np.asarray(rec["sensor_pos"], float)[keep]
            dist = np.asarray(rec["distance"], float)[ticks]
            c = np.round(compression(dist, r_k) * _LEVELS) / _LEVELS
            rgb = compression_rgb(c)
            alpha = spring_alpha(c, options.spring_opacity)
            for k, sname in enumerate(run.skin.names):
                h = scene.add_icosphere(
                    f"/robots/{rname}/springs/{_safe(sname)}",
                    radius=float(r_k[k]),
                    color=tuple(int(v) for v in rgb[0, k]),
                    opacity=float(alpha[0, k]),
                    subdivisions=2,
                    position=spos[0, k],
                    cast_shadow=False,
                    receive_shadow=False,
                )
                springs.append((_Follow(h, spos[:, k]), rgb[:, k], alpha[:, k]))
        if options.show_paths:
            for label, key, colour in (
                ("planned", "x_d", PLANNED_RGB),
                ("executed", "x", EXECUTED_RGB),
            ):
                seg = _polyline(np.asarray(rec[key], float))
                if len(seg):
                    scene.add_line_segments(
                        f"/robots/{rname}/{label}_path", seg, colors=colour, thickness=0.025
                    )
            xd = np.asarray(rec["x_d"], float)[ticks]
            x = np.asarray(rec["x"], float)[ticks]
            md = scene.add_icosphere(
                f"/robots/{rname}/planned_point",
                radius=_MARKER_RADIUS,
                color=PLANNED_RGB,
                position=np.nan_to_num(xd[0]),
                cast_shadow=False,
            )
            mx = scene.add_icosphere(
                f"/robots/{rname}/controlled_point",
                radius=_MARKER_RADIUS,
                color=EXECUTED_RGB,
                position=np.nan_to_num(x[0]),
                cast_shadow=False,
            )
            markers += [_Follow(md, np.nan_to_num(xd)), _Follow(mx, np.nan_to_num(x))]

    serializer = server.get_scene_serializer()
    last_pos = gpos[0].copy()
    last_quat = gquat[0].copy()
    for j in range(1, len(keep)):
        serializer.insert_sleep(max(float(frame_t[keep[j]] - frame_t[keep[j - 1]]), 0.0))
        dp = np.linalg.norm(gpos[j] - last_pos, axis=1) > _POS_TOL
        dq = np.max(np.abs(gquat[j] - last_quat), axis=1) > _ROT_TOL
        for g, h in handles.items():
            if dp[g]:
                h.position = gpos[j, g]
                last_pos[g] = gpos[j, g]
            if dq[g]:
                h.wxyz = gquat[j, g]
                last_quat[g] = gquat[j, g]
        for follow, rgb, alpha in springs:
            follow.update(j)
            if not np.array_equal(rgb[j], rgb[j - 1]):
                follow.handle.color = tuple(int(v) for v in rgb[j])
            if alpha[j] != alpha[j - 1]:
                follow.handle.opacity = float(alpha[j])
        for follow in markers:
            follow.update(j)
        for h, seg, col in zones:
            if not np.array_equal(seg[j], seg[j - 1]):
                h.points = seg[j]
            if not np.array_equal(col[j], col[j - 1]):
                h.colors = col[j]
        for h, pts in clouds:
            if pts[j] is pts[j - 1]:
                continue
            if len(pts[j]):
                h.points = pts[j]
            if h.visible != bool(len(pts[j])):
                h.visible = bool(len(pts[j]))
    # Hold the last frame a little so that the slider's end shows the final state.
    serializer.insert_sleep(0.5)
    return serializer


def zone_segments(
    sensor_pos: np.ndarray,
    sensor_normal: np.ndarray,
    zone_distance: np.ndarray,
    axes: np.ndarray,
    rest_length: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """The zone rays of every frame: segments and their colours.

    Args:
        sensor_pos: (F, N, 3) sensor positions [m].
        sensor_normal: (F, N, 3) sensor normals.
        zone_distance: (F, N, Z) held zone distances [m] (inf nothing seen, NaN failed).
        axes: (Z, 3) zone axes in the sensor frame (:func:`springskin.sensing.system.
            zone_rays`).
        rest_length: (N,) spring rest lengths :math:`r_k` [m] (for the colours).

    Returns:
        (F, N*Z, 2, 3) float32 segments (quantized to 5 mm, zero length for failed zones)
        and (F, N*Z, 2, 3) uint8 colours.
    """
    from springskin.sensing.system import sensor_frame

    f, n, z = zone_distance.shape
    seg = np.zeros((f, n, z, 2, 3), np.float32)
    col = np.zeros((f, n, z, 2, 3), np.uint8)
    r_k = np.asarray(rest_length, float)[None, :, None]
    d = np.asarray(zone_distance, float)
    seen = np.isfinite(d)
    idle = np.isposinf(d)
    length = np.where(seen, d, np.where(idle, ZONE_IDLE_LENGTH, 0.0))
    c = np.round(compression(np.where(seen, d, np.inf), r_k) * _LEVELS) / _LEVELS
    rgb = np.where(idle[..., None], np.array(_ZONE_IDLE_RGB), compression_rgb(c))
    for j in range(f):
        for k in range(n):
            world = axes @ sensor_frame(sensor_normal[j, k])
            p = sensor_pos[j, k]
            seg[j, k, :, 0] = p
            seg[j, k, :, 1] = p + world * length[j, k, :, None]
    seg = np.round(seg / 0.005) * 0.005
    col[:] = rgb[..., None, :].astype(np.uint8)
    return seg.reshape(f, n * z, 2, 3).astype(np.float32), col.reshape(f, n * z, 2, 3)


def memory_clouds(
    memory_t: np.ndarray, memory_pos: np.ndarray, frame_t: np.ndarray
) -> list[np.ndarray]:
    """The remembered points to show at each replay frame.

    Args:
        memory_t: (Fm,) times of the memory frames [s].
        memory_pos: (Fm, M, 3) remembered points [m], NaN past each frame's points.
        frame_t: (F,) times of the replay frames [s].

    Returns:
        F arrays (P_j, 3) float32: the points of the newest memory frame at or before each
        replay frame (none before the first); frames that show the same memory frame share
        one array.
    """
    per = [p[np.all(np.isfinite(p), axis=1)].astype(np.float32) for p in memory_pos]
    empty = np.zeros((0, 3), np.float32)
    which = np.searchsorted(memory_t, np.asarray(frame_t, float) + 1e-9, side="right") - 1
    return [per[i] if i >= 0 else empty for i in which]


def replay_scene_bytes(recording: Recording, options: ReplayOptions | None = None) -> bytes:
    """The replay as a viser recording (``.viser`` bytes, zstd-compressed)."""
    with _quiet_server() as server:
        serializer = _build_scene(server, recording, options or ReplayOptions())
        return serializer.serialize()


def replay_html(recording: Recording, options: ReplayOptions | None = None) -> str:
    """The replay as one self-contained HTML document (viser's client with the scene inside)."""
    with _quiet_server() as server:
        serializer = _build_scene(server, recording, options or ReplayOptions())
        return serializer.as_html()
