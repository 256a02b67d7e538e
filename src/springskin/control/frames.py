"""A sensor's frame from its outward normal, written once for every backend.

The simulated time-of-flight sensors cast their zones in this frame, and the memory places the
zones' returns with it, so both must use the same axes. The function is plain float arithmetic,
so the numpy code calls it, and :data:`sensor_basis` is its one compiled form
(:func:`springskin._jit.njit_reference`), which the ray caster's and the memory's kernels call.
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from springskin._jit import njit_reference

__all__ = ["ZoneGrid", "sensor_axes", "sensor_basis", "zone_rays"]


class ZoneGrid(Protocol):
    """What :func:`zone_rays` reads of a time-of-flight model (``ToFSpec`` has it)."""

    zones: tuple[int, int]
    fov_deg: float
    rays_per_zone: int
    circular: bool


def sensor_axes(n0: float, n1: float, n2: float) -> tuple:
    r"""Unit axes x, y, z of a sensor with outward normal n: z = n, x level when possible.

    x = up × z with up the world z, or the world x for a normal within 8° of vertical
    (:math:`|z_2| \ge 0.99`); y = z × x.

    Returns:
        ``(x0, x1, x2, y0, y1, y2, z0, z1, z2)``.
    """
    norm = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    z0, z1, z2 = n0 / norm, n1 / norm, n2 / norm
    if abs(z2) < 0.99:
        a0, a1, a2 = 0.0, 0.0, 1.0
    else:
        a0, a1, a2 = 1.0, 0.0, 0.0
    x0 = a1 * z2 - a2 * z1
    x1 = a2 * z0 - a0 * z2
    x2 = a0 * z1 - a1 * z0
    xn = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    x0, x1, x2 = x0 / xn, x1 / xn, x2 / xn
    y0 = z1 * x2 - z2 * x1
    y1 = z2 * x0 - z0 * x2
    y2 = z0 * x1 - z1 * x0
    return x0, x1, x2, y0, y1, y2, z0, z1, z2


#: :func:`sensor_axes` compiled, one dispatcher for every kernel that calls it (so one cache).
sensor_basis = njit_reference(sensor_axes)


def zone_rays(spec: ZoneGrid) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Ray directions of one sensor in its own frame (z along the normal).

    The zone grid spans ``fov_deg`` in x and y (rows along y); zone (i, j) covers the angles
    between its grid lines and casts an s x s grid of rays at the centres of its sub-cells
    (``s**2 = rays_per_zone``), on the tangent plane (equal steps of :math:`\tan\theta`).
    A circular field of view keeps the rays within its cone (at least the axis ray).

    Args:
        spec: the zone grid (a :class:`springskin.sensing.tof.ToFSpec`).

    Returns:
        (R, 3) unit ray directions, (R,) their zone, (Z, 3) unit zone axes.
    """
    rows, cols = spec.zones
    s = math.isqrt(spec.rays_per_zone)
    half = math.tan(math.radians(spec.fov_deg) / 2.0)
    rays, zone, axes = [], [], []
    for i in range(rows):
        for j in range(cols):
            z = i * cols + j
            cx = -half + (j + 0.5) * 2 * half / cols
            cy = -half + (i + 0.5) * 2 * half / rows
            axes.append((cx, cy, 1.0))
            for a in range(s):
                for b in range(s):
                    x = -half + (j + (b + 0.5) / s) * 2 * half / cols
                    y = -half + (i + (a + 0.5) / s) * 2 * half / rows
                    if spec.circular and math.hypot(x, y) > half * (1 + 1e-12):
                        continue
                    rays.append((x, y, 1.0))
                    zone.append(z)
            if spec.circular and z not in zone:
                rays.append((cx, cy, 1.0))
                zone.append(z)
    r = np.array(rays, float)
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    ax = np.array(axes, float)
    ax /= np.linalg.norm(ax, axis=1, keepdims=True)
    return r, np.array(zone, np.int64), ax
