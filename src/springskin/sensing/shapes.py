"""Shape codes and numerical constants shared by the distance geometry and its kernels.

:mod:`springskin.sensing.geometry` (the numpy reference) and :mod:`springskin.sensing._kernels`
(the compiled version) both import these; neither imports the other's internals.
"""

from __future__ import annotations

__all__ = [
    "BOX",
    "CAPSULE",
    "CYLINDER",
    "ELLIPSOID",
    "ELL_MAX_ITER",
    "ELL_SNAP",
    "ELL_TOL",
    "ON_SURFACE",
    "PLANE",
    "SPHERE",
]

# MuJoCo's mjtGeom values (checked against the mujoco package by the tests).
PLANE = 0
SPHERE = 2
CAPSULE = 3
ELLIPSOID = 4
CYLINDER = 5
BOX = 6

# Ellipsoid root search: coordinates below this fraction of the largest semi-axis count as zero
# (moves the answer by at most that much), relative step that ends the iteration, iteration cap.
ELL_SNAP = 1e-10
ELL_TOL = 1e-14
ELL_MAX_ITER = 200
#: A point nearer than this to a core counts as on it (squares of smaller numbers underflow).
ON_SURFACE = 1e-140
