"""Compiled kernels for the hot paths, and the switch that turns them off.

The per-tick work of springskin (sensor Jacobians, simulated sensing, the control law) is a few
hundred floating-point operations on short arrays: as numpy expressions it costs more in call
overhead than in arithmetic. The hot paths therefore also exist as numba kernels, each fused
into one compiled loop, and the numpy expressions stay as the readable reference that the
tests compare the kernels with.

The kernels are used when numba is installed (it is a dependency) and the environment variable
``SPRINGSKIN_NO_JIT`` is unset, empty or ``0``; set ``SPRINGSKIN_NO_JIT=1`` to run the numpy
reference everywhere (slower, same numbers to rounding). Kernels are compiled on first use and
cached next to their module, so only the first run on a machine pays the compile time.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from typing import Any

__all__ = ["jit_enabled", "njit"]


def jit_enabled() -> bool:
    """True when the compiled kernels are to be used (numba present, not switched off)."""
    if os.environ.get("SPRINGSKIN_NO_JIT", "").strip() not in ("", "0"):
        return False
    return importlib.util.find_spec("numba") is not None


def njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Compile ``fn`` with numba in nopython mode, cached on disk, IEEE semantics.

    ``error_model="numpy"`` makes a division by zero give inf or NaN, as numpy does, instead of
    raising; ``fastmath`` stays off so that the kernels round as the numpy reference does.
    """
    import numba

    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
