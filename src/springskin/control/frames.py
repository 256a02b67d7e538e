"""A sensor's frame from its outward normal, written once for every backend.

The simulated time-of-flight sensors cast their zones in this frame, and the memory places the
zones' returns with it, so both must use the same axes. The function is plain float arithmetic,
so the numpy code calls it, and :data:`sensor_basis` is its one compiled form
(:func:`springskin._jit.njit_reference`), which the ray caster's and the memory's kernels call.
"""

from __future__ import annotations

import math

from springskin._jit import njit_reference

__all__ = ["sensor_axes", "sensor_basis"]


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
