"""Compiled kernels for the hot paths, and the switch that turns them off.

The per-tick work of springskin (sensor Jacobians, simulated sensing, the control law) is a few
hundred floating-point operations on short arrays: as numpy expressions it costs more in call
overhead than in arithmetic. The hot paths therefore also exist as numba kernels, each fused
into one compiled loop, and the numpy expressions stay as the readable reference that the
tests compare the kernels with.

The kernels are used when numba is installed (it is a dependency) and the environment variable
``SPRINGSKIN_NO_JIT`` is unset, empty or ``0``; set ``SPRINGSKIN_NO_JIT=1`` to run the numpy
reference everywhere (slower, same numbers to rounding). Kernels are compiled on first use and
cached next to their module, so only the first run on a machine pays the compile time. numba
keys that cache on the kernel's own source file: a kernel that compiles a reference module's
function (:func:`njit_reference`) does not see an edit of that module until its own file
changes or its cache (``__pycache__/*.nbi``, ``*.nbc``) is removed; an installed release is
unaffected (every file is new), a working copy under development is not.

Compiling is never silent: the first compile in a process logs one warning on the
``springskin`` logger (each kernel then an info message), and :func:`on_compile` lets a caller
show a status line (the command line does). ``springskin warmup`` (:func:`springskin.warmup.
warmup`) compiles every kernel ahead of use.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["jit_enabled", "njit", "njit_reference", "on_compile", "kernels", "compiled_count"]

logger = logging.getLogger("springskin")

#: Every kernel made by :func:`njit`, in the order of their modules' import.
_KERNELS: list[Any] = []
#: Callbacks told the qualified name of each kernel as its compilation starts.
_HOOKS: list[Callable[[str], None]] = []
_STATE = {"listening": False, "compiled": 0}
_LOCK = threading.Lock()


def _kernel_name(data: Any) -> str | None:
    fn = getattr((data or {}).get("dispatcher"), "py_func", None)
    module = getattr(fn, "__module__", "") or ""
    if not module.startswith("springskin"):
        return None
    return f"{module.removeprefix('springskin.')}.{fn.__qualname__}"


def _listen() -> None:
    """Register, once, a numba listener that reports the compiles of springskin's kernels.

    numba fires ``numba:compile`` only for a real compilation, not when a kernel is loaded
    from its on-disk cache.
    """
    with _LOCK:
        if _STATE["listening"]:
            return
        _STATE["listening"] = True
    from numba.core import event

    class _Listener(event.Listener):
        def on_start(self, ev: Any) -> None:
            name = _kernel_name(ev.data)
            if name is None:
                return
            if _STATE["compiled"] == 0:
                logger.warning(
                    "springskin: compiling its numba kernels (once per machine, 10 to 20 s in "
                    "all; cached afterwards; `springskin warmup` does it ahead of use)"
                )
            _STATE["compiled"] += 1
            logger.info("springskin: compiling kernel %s", name)
            for hook in list(_HOOKS):
                hook(name)

        def on_end(self, ev: Any) -> None:
            pass

    event.register("numba:compile", _Listener())


@contextmanager
def on_compile(callback: Callable[[str], None]) -> Iterator[None]:
    """Call ``callback(kernel_name)`` whenever a springskin kernel starts compiling.

    Loading a kernel from the cache calls nothing. Used by the command line for its status
    line::

        with on_compile(lambda name: status.update(f"compiling {name}")):
            simulation.run()
    """
    if jit_enabled():
        _listen()
    _HOOKS.append(callback)
    try:
        yield
    finally:
        _HOOKS.remove(callback)


def kernels() -> tuple[Any, ...]:
    """Every kernel defined so far (numba dispatchers; their modules must be imported)."""
    return tuple(_KERNELS)


def compiled_count() -> int:
    """How many springskin kernels this process has compiled (not loaded from the cache)."""
    return int(_STATE["compiled"])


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

    _listen()
    kernel = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    _KERNELS.append(kernel)
    return kernel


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
