r"""Zone frames: what a skin's drivers publish, turned into per-zone rays and one reading.

A multizone time-of-flight sensor reports a distance per zone; each zone looks along its own
axis. :class:`ZoneFrame` holds one frame of one sensor as plain arrays, in the sensor's frame
(z along the skin's outward normal, x and y as :func:`springskin.sensing.system.sensor_frame`
builds them): the sample time, the distances (Z,), the unit directions (Z, 3) and the validity
(Z,). Three decoders build one from a message as the drivers publish it (the messages are
read by attribute, so this module imports no ROS package):

* :func:`frame_from_image`: ``sensor_msgs/Image`` in ``16UC1``, a distance in millimetres per
  zone, row-major, zone (i, j) at row i and column j of the image; the zone axes come from a
  :class:`ZoneLayout` (the sensor model's grid, or a ``CameraInfo``). A value of 0 means "no
  valid return" by default (``zero="invalid"``: the VL53L5CX/L7CX drivers' convention for a
  zone whose target status is not valid); ``zero="no-target"`` reads it as nothing seen.
  A value at or beyond the maximum range is nothing seen.
* :func:`frame_from_cloud`: ``sensor_msgs/PointCloud2`` with float fields x, y, z (intensity
  and any other field are skipped): one zone per point, its direction the point's own, its
  distance the point's norm. A point with a non-finite coordinate is a failed zone; a point at
  or beyond the maximum range is nothing seen; a zone with no target may also be dropped:
  the zones the cloud lacks against the sensor model's count are zones that saw nothing (so a
  cloud of failed points and dropped ones still reads "nothing seen", as the model has it).
* :func:`frame_from_range`: ``sensor_msgs/Range`` as REP 117 has it, one zone along the
  sensor's axis: ``+inf`` or a range beyond ``max_range`` nothing seen, ``-inf`` closer than
  the sensor measures (read as ``min_range``), ``NaN`` a failed reading.

:func:`reduce_frame` turns a frame into the one reading the controller takes today: the
nearest valid zone, with that zone's axis as direction, exactly what the simulator's
time-of-flight model does (:class:`springskin.sensing.system.ToFSensors`): no valid zone is
a failed reading (NaN), valid zones that all see nothing are nothing seen (``inf``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from springskin.control.frames import sensor_axes
from springskin.errors import BadMessage
from springskin.sensing.system import zone_rays
from springskin.sensing.tof import tof_spec

__all__ = [
    "ZoneFrame",
    "ZoneLayout",
    "BadMessage",
    "frame_from_cloud",
    "frame_from_image",
    "frame_from_range",
    "reduce_frame",
    "sensor_frames",
    "world_directions",
    "stamp_seconds",
]

_AXIS = np.array([[0.0, 0.0, 1.0]])
_AXIS.setflags(write=False)


def stamp_seconds(stamp: Any) -> float:
    """A ``builtin_interfaces/Time`` in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


@dataclass(frozen=True, slots=True)
class ZoneFrame:
    """One frame of one sensor: a ray per zone, in the sensor's frame.

    Attributes:
        stamp: the frame's sample time, its header stamp [s].
        distance: (Z,) distances [m]; ``inf`` nothing seen, ``NaN`` failed.
        direction: (Z, 3) unit directions of the zones in the sensor frame.
        valid: (Z,) False where the zone failed.
    """

    stamp: float
    distance: np.ndarray
    direction: np.ndarray
    valid: np.ndarray

    @property
    def n_zones(self) -> int:
        """Z, the zones (or points) of the frame."""
        return int(self.distance.shape[0])

    def reading(self) -> tuple[float, np.ndarray, bool]:
        """:func:`reduce_frame` of this frame."""
        return reduce_frame(self)


def reduce_frame(frame: ZoneFrame) -> tuple[float, np.ndarray, bool]:
    """The nearest valid zone: ``(distance [m], direction (3,) in the sensor frame, valid)``.

    No zone at all (a cloud that dropped them all): ``(inf, 0, True)``; no valid zone:
    ``(NaN, 0, False)``; valid zones that all see nothing: ``(inf, 0, True)``;
    otherwise the first zone of smallest distance and its axis, as the simulator's
    time-of-flight model reduces a frame.
    """
    ok = frame.valid
    if ok.size == 0:  # a cloud whose zones all saw nothing (dropped)
        return math.inf, np.zeros(3), True
    if not ok.any():
        return math.nan, np.zeros(3), False
    d = np.where(ok, frame.distance, np.inf)
    z = int(np.argmin(d))
    best = float(d[z])
    if best == math.inf:
        return math.inf, np.zeros(3), True
    return best, frame.direction[z], True


def sensor_frames(normals: np.ndarray) -> np.ndarray:
    """(N, 3, 3) sensor frames (rows x, y, z) of N normals, as ``sensor_frame`` builds each.

    The cross products are written out (``np.cross`` costs more than the rest of a tick).
    """
    n = np.asarray(normals, float)
    z = n / np.sqrt((n * n).sum(axis=1))[:, None]
    zx, zy, zz = z[:, 0], z[:, 1], z[:, 2]
    flat = np.abs(zz) < 0.99
    # x = up x z, up = e_z where the normal is not vertical, else e_x
    x = np.empty_like(z)
    x[:, 0] = np.where(flat, -zy, 0.0)
    x[:, 1] = np.where(flat, zx, -zz)
    x[:, 2] = np.where(flat, 0.0, zy)
    x /= np.sqrt((x * x).sum(axis=1))[:, None]
    xx, xy, xz = x[:, 0], x[:, 1], x[:, 2]
    y = np.stack([zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx], axis=1)
    return np.stack([x, y, z], axis=1)


def world_directions(direction: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """(M, 3) directions given in M sensor frames, turned into the world frame.

    ``direction[m] @ sensor_frames(normals)[m]``, the frame's axes from
    :func:`springskin.control.frames.sensor_axes` on plain floats: for the few sensors of a
    tick a quarter of :func:`sensor_frames`' numpy calls' time, and the same numbers.
    """
    rows = []
    for (n0, n1, n2), (a0, a1, a2) in zip(normals.tolist(), direction.tolist(), strict=True):
        x0, x1, x2, y0, y1, y2, z0, z1, z2 = sensor_axes(n0, n1, n2)
        rows.append(
            (a0 * x0 + a1 * y0 + a2 * z0, a0 * x1 + a1 * y1 + a2 * z1, a0 * x2 + a1 * y2 + a2 * z2)
        )
    return np.array(rows, float).reshape(-1, 3)


@dataclass(frozen=True)
class ZoneLayout:
    """The zone grid of a sensor: its shape and each zone's unit axis in the sensor frame.

    Attributes:
        rows: zone rows (the image's height).
        cols: zone columns (the image's width).
        axes: (rows * cols, 3) unit axes, zone (i, j) at ``i * cols + j``.
    """

    rows: int
    cols: int
    axes: np.ndarray

    @staticmethod
    def from_model(
        kind: str, zones: tuple[int, int] | None = None, fov_deg: float | None = None
    ) -> ZoneLayout:
        """The layout of a time-of-flight model (:func:`springskin.sensing.tof.tof_spec`).

        Args:
            kind: the model's name, e.g. ``"vl53l5cx-8x8"``.
            zones: override its (rows, columns).
            fov_deg: override its field of view [deg].
        """
        spec = tof_spec(kind, zones=zones, fov_deg=fov_deg)
        _, _, axes = zone_rays(spec)
        axes.setflags(write=False)
        return ZoneLayout(spec.zones[0], spec.zones[1], axes)

    @staticmethod
    def from_camera_info(msg: Any) -> ZoneLayout:
        r"""The layout of a ``sensor_msgs/CameraInfo``.

        Zone (i, j) looks along :math:`K^{-1} (j, i, 1)^T` (pixel centres at whole
        coordinates, the optical frame as the sensor frame), normalised.

        Raises:
            BadMessage: no size, or a ``K`` that is singular, ill-conditioned or not finite
                (its zone directions would not be).
        """
        w, h = int(msg.width), int(msg.height)
        K = np.asarray(msg.k, float).reshape(3, 3)
        bad = BadMessage(
            f"CameraInfo: expected a size and a finite, well-conditioned K, got {w}x{h}"
        )
        if w < 1 or h < 1 or not np.isfinite(K).all() or abs(np.linalg.det(K)) < 1e-12:
            raise bad
        if np.linalg.cond(K) > 1e12:
            raise bad
        jj, ii = np.meshgrid(np.arange(w, dtype=float), np.arange(h, dtype=float))
        pix = np.column_stack([jj.ravel(), ii.ravel(), np.ones(w * h)])
        with np.errstate(all="ignore"):
            axes = pix @ np.linalg.inv(K).T
            norm = np.linalg.norm(axes, axis=1, keepdims=True)
            axes /= norm
        if not (np.isfinite(axes).all() and (norm > 0).all()):
            raise bad
        axes.setflags(write=False)
        return ZoneLayout(h, w, axes)

    def camera_k(self, fov_deg: float) -> list[float]:
        """The ``K`` of a ``CameraInfo`` that gives back a model's layout of ``fov_deg``."""
        half = math.tan(math.radians(fov_deg) / 2.0)
        fx, fy = self.cols / (2 * half), self.rows / (2 * half)
        return [fx, 0.0, self.cols / 2 - 0.5, 0.0, fy, self.rows / 2 - 0.5, 0.0, 0.0, 1.0]


def frame_from_image(
    msg: Any,
    layout: ZoneLayout,
    *,
    zero: Literal["invalid", "no-target"] = "invalid",
    max_range: float = math.inf,
) -> ZoneFrame:
    """A ``16UC1`` zone image (millimetres) as a zone frame.

    Args:
        msg: the ``sensor_msgs/Image``.
        layout: the zone grid (its size must be the image's).
        zero: what 0 mm means: ``"invalid"`` (a failed zone) or ``"no-target"``.
        max_range: values at or beyond it are nothing seen [m].

    Raises:
        BadMessage: another encoding, a size other than the layout's, too little data.
    """
    if msg.encoding.lower() not in ("16uc1", "mono16"):
        raise BadMessage(f"expected a 16UC1 image (distances in mm), got {msg.encoding!r}")
    h, w = int(msg.height), int(msg.width)
    if (h, w) != (layout.rows, layout.cols):
        raise BadMessage(
            f"expected {layout.rows}x{layout.cols} zones (rows x columns), got {h}x{w}"
        )
    step = int(msg.step) or 2 * w
    buf = np.frombuffer(bytes(msg.data), np.uint8)
    if step < 2 * w or buf.size < step * h:
        raise BadMessage(f"{h}x{w} 16UC1 image: {buf.size} bytes of data, step {step}")
    rows = buf[: step * h].reshape(h, step)[:, : 2 * w]
    mm = rows.copy().view(">u2" if msg.is_bigendian else "<u2").reshape(h * w)
    d = mm.astype(float) * 1e-3
    valid = np.ones(h * w, bool)
    if zero == "invalid":
        valid &= mm > 0
    else:
        d[mm == 0] = math.inf
    d[d >= max_range] = math.inf
    d[~valid] = math.nan
    return ZoneFrame(stamp_seconds(msg.header.stamp), d, layout.axes, valid)


_FLOAT_TYPES = {7: "f4", 8: "f8"}  # sensor_msgs/PointField FLOAT32, FLOAT64
#: A cloud's point nearer the sensor than this is a failed zone: its direction is lost [m].
_MIN_POINT = 1e-9


def frame_from_cloud(
    msg: Any, *, max_range: float = math.inf, n_zones: int | None = None
) -> ZoneFrame:
    """A ``PointCloud2`` (fields x, y, z; one point per zone) as a zone frame.

    Args:
        msg: the ``sensor_msgs/PointCloud2``.
        max_range: points at or beyond it are nothing seen [m].
        n_zones: the sensor's zones; the points the cloud lacks are zones that saw nothing
            (None: no zone was dropped).

    Raises:
        BadMessage: no float x, y, z fields, or less data than the points need.
    """
    fields = {f.name: f for f in msg.fields}
    missing = [c for c in "xyz" if c not in fields or fields[c].datatype not in _FLOAT_TYPES]
    if missing:
        raise BadMessage(f"PointCloud2 without float fields {', '.join(missing)}")
    n = int(msg.width) * int(msg.height)
    step = int(msg.point_step)
    endian = ">" if msg.is_bigendian else "<"
    dtype = np.dtype(
        {
            "names": ["x", "y", "z"],
            "formats": [endian + _FLOAT_TYPES[fields[c].datatype] for c in "xyz"],
            "offsets": [int(fields[c].offset) for c in "xyz"],
            "itemsize": step,
        }
    )
    raw = bytes(msg.data)
    if n and (step < dtype.itemsize or len(raw) < n * step):
        raise BadMessage(f"PointCloud2 of {n} points, step {step}: {len(raw)} bytes of data")
    if int(msg.height) > 1 and int(msg.row_step) not in (0, int(msg.width) * step):
        pts = np.concatenate(
            [
                np.frombuffer(raw, dtype, int(msg.width), r * int(msg.row_step))
                for r in range(int(msg.height))
            ]
        )
    else:
        pts = np.frombuffer(raw, dtype, n)
    with np.errstate(over="ignore", invalid="ignore"):  # a garbage point is a failed zone
        p = np.column_stack([pts["x"], pts["y"], pts["z"]]).astype(float)
        d = np.linalg.norm(p, axis=1)
    valid = np.isfinite(d) & (d > _MIN_POINT)  # no direction to a point at the origin
    direction = np.zeros((n, 3))
    direction[valid] = p[valid] / d[valid, None]
    d[d >= max_range] = math.inf
    d[~valid] = math.nan
    if n_zones is not None and n < n_zones:  # zones dropped for seeing nothing
        d = np.concatenate([d, np.full(n_zones - n, math.inf)])
        direction = np.vstack([direction, np.zeros((n_zones - n, 3))])
        valid = np.concatenate([valid, np.ones(n_zones - n, bool)])
    return ZoneFrame(stamp_seconds(msg.header.stamp), d, direction, valid)


def frame_from_range(msg: Any) -> ZoneFrame:
    """A ``sensor_msgs/Range`` (REP 117) as a one-zone frame along the sensor's axis."""
    r = float(msg.range)
    valid = True
    if math.isnan(r):
        valid = False
    elif r == -math.inf:  # too close to measure: the closest it could be
        lo = float(msg.min_range)
        r = lo if math.isfinite(lo) and lo > 0.0 else 0.0
    elif r == math.inf or (msg.max_range > 0 and r > msg.max_range):
        r = math.inf
    else:
        r = max(r, 0.0)
    return ZoneFrame(stamp_seconds(msg.header.stamp), np.array([r]), _AXIS, np.array([valid]))
