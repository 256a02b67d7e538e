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

__all__ = ["jit_enabled", "njit", "njit_reference"]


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


def njit_reference(fn: Callable[..., Any], **calls: Callable[..., Any]) -> Callable[..., Any]:
    """Compile a reference function written in plain float arithmetic, unchanged, as a kernel.

    The numpy reference modules keep some of their scalar closed forms as plain Python
    functions; the kernels compile those very functions instead of carrying a copy. A function
    that calls other such functions gets their compiled versions through ``calls`` (global
    name -> kernel), since compiled code cannot call Python functions.

    Args:
        fn: the plain function (math and arithmetic only).
        **calls: the compiled versions of the functions it calls, by their global names.
    """
    import types

    namespace = dict(fn.__globals__)
    namespace.update(calls)
    clone = types.FunctionType(fn.__code__, namespace, fn.__name__, fn.__defaults__)
    clone.__qualname__ = fn.__qualname__
    clone.__module__ = fn.__module__
    return njit(clone)
