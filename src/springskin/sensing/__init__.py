"""Simulated proximity sensing: exact distances from sensor points to obstacle geoms.

:mod:`springskin.sensing.geometry` holds the vectorized point-to-primitive distances (numpy
only); :class:`ProximitySensors` turns them into per-sensor readings (range, field of view,
exclusion of the robot's own links, noise and dropout) from a MuJoCo model and data. Both also
run as compiled kernels (:mod:`springskin.sensing._kernels`, numba, imported only when ``jit``
is on), with the numpy code kept as the reference that the tests compare them with.
"""

from springskin.sensing.geometry import Nearest, PrimitiveDistance, point_distances
from springskin.sensing.proximity import (
    PROBE_NAME,
    ProximitySensors,
    Readings,
    SensorModel,
    add_probe,
)

__all__ = [
    "PROBE_NAME",
    "Nearest",
    "PrimitiveDistance",
    "ProximitySensors",
    "Readings",
    "SensorModel",
    "add_probe",
    "point_distances",
]
