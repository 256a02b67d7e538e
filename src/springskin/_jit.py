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

numba keys each cached kernel on its own source file only, yet a compiled kernel carries the
code of every kernel it calls, and those (:func:`njit_reference` compiles reference modules'
functions) often live in other files: an edit of ``control/tasks.py`` would leave the cached
``control/_kernels.step`` running the old formula. springskin's kernels are therefore cached
through a locator (:class:`_DependencyLocator`) that adds to numba's stamp the content hashes
of every file the kernel's callees come from, found by walking the names its code uses; an
edit of any of them recompiles exactly the kernels that call into it. (A process that sets
``NUMBA_CACHE_LOCATOR_CLASSES`` replaces numba's locators and so bypasses this one.)

Compiling is never silent: the first compile in a process logs one warning on the
``springskin`` logger (each kernel then an info message), and :func:`on_compile` lets a caller
show a status line (the command line does). ``springskin warmup`` (:func:`springskin.warmup.
warmup`) compiles every kernel ahead of use and leaves a note (:func:`write_ready_note`) of the
signatures each kernel then has in the cache; :func:`kernels_ready` reads the note and the
caches' indexes, compiling nothing, so that a command can tell whether it must compile first.
"""

from __future__ import annotations

import functools
import importlib.util
import logging
import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

__all__ = [
    "COMPILE_NOTE",
    "cached_signatures",
    "compile_announced",
    "compiled_count",
    "dependency_stamp",
    "jit_enabled",
    "kernels",
    "kernels_ready",
    "njit",
    "njit_reference",
    "on_compile",
    "write_ready_note",
]

logger = logging.getLogger("springskin")

#: How long compiling every kernel takes, as `springskin warmup` measured it on an empty cache.
COMPILE_NOTE = (
    "once per machine, cached afterwards; about 50 s of CPU time, longer on busy cores; "
    "`springskin warmup` compiles all of them ahead of use"
)
#: Every kernel made by :func:`njit`, in the order of their modules' import.
_KERNELS: list[Any] = []
#: Callbacks told the qualified name of each kernel as its compilation starts.
_HOOKS: list[Callable[[str], None]] = []
#: id of each kernel -> the module that made it (importing that module makes it again).
_ORIGIN: dict[int, str] = {}
_STATE = {"listening": False, "compiled": 0, "locator": False, "announced": False}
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
            if _STATE["compiled"] == 0 and not _STATE["announced"]:
                logger.warning("springskin: compiling its numba kernels (%s)", COMPILE_NOTE)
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


def _source_files(fn: Any, seen: set[int] | None = None) -> set[str]:
    """The source files of every kernel that ``fn`` calls, directly or further down.

    Walks the global names (and ``module.attribute`` names) that ``fn``'s code and the code
    objects nested in it use; every numba dispatcher among them contributes its function's
    file and, recursively, its own callees'. ``fn``'s own file is not included unless a
    callee lives there too.
    """
    import types

    from numba.core.dispatcher import Dispatcher

    seen = set() if seen is None else seen
    if id(fn) in seen:
        return set()
    seen.add(id(fn))
    names: set[str] = set()
    stack = [fn.__code__]
    while stack:
        code = stack.pop()
        names.update(code.co_names)
        stack += [c for c in code.co_consts if isinstance(c, types.CodeType)]
    found: list[Any] = []
    for name in names:
        obj = fn.__globals__.get(name)
        if isinstance(obj, Dispatcher):
            found.append(obj)
        elif isinstance(obj, types.ModuleType):  # module.attribute: the attribute is a name too
            attrs = (getattr(obj, n, None) for n in names)
            found += [a for a in attrs if isinstance(a, Dispatcher)]
    files: set[str] = set()
    for callee in found:
        files.add(os.path.abspath(callee.py_func.__code__.co_filename))
        files |= _source_files(callee.py_func, seen)
    return files


def _file_hash(path: str) -> bytes:
    """sha256 of a file's content, read once per version of the file (its mtime and size)."""
    st = os.stat(path)
    return _content_hash(path, st.st_mtime_ns, st.st_size)


@functools.cache
def _content_hash(path: str, mtime_ns: int, size: int) -> bytes:
    import hashlib

    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).digest()


def dependency_stamp(fn: Any) -> tuple[tuple[str, bytes], ...]:
    """What :class:`_DependencyLocator` adds to a kernel's cache stamp: its callees' files.

    Args:
        fn: the kernel's Python function (``kernel.py_func``).

    Returns:
        ``(file name, sha256 of its content)`` of every file of :func:`_source_files` but
        ``fn``'s own (which numba stamps), sorted.
        The names are the files' base names, so a copy of the package elsewhere has the same
        stamp.
    """
    own = os.path.abspath(fn.__code__.co_filename)  # numba's own stamp covers it
    files = _source_files(fn) - {own}
    return tuple(sorted((os.path.basename(p), _file_hash(p)) for p in files))


#: Qualified kernel name -> the stamp :func:`dependency_stamp` gave when it was cached.
STAMPS: dict[str, tuple[tuple[str, bytes], ...]] = {}


def _install_locator() -> None:
    """Put :class:`_DependencyLocator` first among numba's cache locators (once)."""
    from numba.core import caching

    if _STATE["locator"]:
        return
    _STATE["locator"] = True

    class _DependencyLocator(caching._CacheLocator):
        """numba's own locator for a springskin kernel, its stamp extended by the callees'.

        Cache files stay where numba puts them (next to the module, or in ``NUMBA_CACHE_DIR``
        or the user's cache folder); only the freshness stamp changes.
        """

        def __init__(self, inner: Any, py_func: Any) -> None:
            self._inner = inner
            self._stamp = dependency_stamp(py_func)
            STAMPS[f"{py_func.__module__}.{py_func.__qualname__}"] = self._stamp

        def ensure_cache_path(self) -> None:
            self._inner.ensure_cache_path()

        def get_cache_path(self) -> str:
            return self._inner.get_cache_path()

        def get_source_stamp(self) -> Any:
            return (self._inner.get_source_stamp(), self._stamp)

        def get_disambiguator(self) -> str:
            return self._inner.get_disambiguator()

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            if not (getattr(py_func, "__module__", "") or "").startswith("springskin"):
                return None
            for other in caching.CacheImpl._locator_classes:
                if other is cls:
                    continue
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner, py_func)
            return None

    caching.CacheImpl._locator_classes.insert(0, _DependencyLocator)


def njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Compile ``fn`` with numba in nopython mode, cached on disk, IEEE semantics.

    ``error_model="numpy"`` makes a division by zero give inf or NaN, as numpy does, instead of
    raising; ``fastmath`` stays off so that the kernels round as the numpy reference does. The
    cache is stamped with the files of the kernels ``fn`` calls (see the module docstring), so
    every kernel it calls must be defined before it.
    """
    import numba

    _listen()
    _install_locator()
    kernel = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
    _KERNELS.append(kernel)
    _ORIGIN[id(kernel)] = _calling_module()
    return kernel


def _calling_module() -> str:
    """The module that called :func:`njit` or :func:`njit_reference` (it holds the kernel)."""
    import sys

    frame = sys._getframe(1)
    while frame is not None and frame.f_globals.get("__name__") == __name__:
        frame = frame.f_back
    return str(frame.f_globals.get("__name__", "")) if frame is not None else ""


def _key(kernel: Any) -> str:
    fn = kernel.py_func
    return f"{_ORIGIN.get(id(kernel), '')}:{fn.__module__}.{fn.__qualname__}"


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


# -- whether every kernel is compiled and cached (`springskin warmup` leaves a note) --------

#: The note :func:`write_ready_note` leaves next to the kernels' cache.
READY_NOTE = "springskin-kernels.json"


def _cache_folder() -> str:
    """Where numba caches a springskin kernel of this installation (the note goes there)."""
    from numba.core import caching

    def here() -> None:  # pragma: no cover - never called, only located
        pass

    for cls in caching.CacheImpl._locator_classes:
        if cls.__name__ == "_DependencyLocator":
            continue
        loc = cls.from_function(here, here.__code__.co_filename)
        if loc is not None:
            return str(loc.get_cache_path())
    raise RuntimeError("numba found no cache folder for springskin's kernels")


def cached_signatures(kernel: Any) -> int:
    """How many signatures of ``kernel`` numba's on-disk cache holds, fresh (0: none or stale).

    A kernel whose source (or a callee's, see :class:`_DependencyLocator`) changed since it
    was cached has a stale index and counts 0.
    """
    cache = getattr(kernel, "_cache", None)
    file = getattr(cache, "_cache_file", None)
    if file is None:
        return 0
    try:
        return len(file._load_index())
    except Exception:  # an unreadable index is one numba recompiles: not cached
        return 0


def _note_path() -> str:
    return os.path.join(_cache_folder(), READY_NOTE)


def write_ready_note() -> None:
    """Record that every kernel is compiled: the modules that make them, their signatures.

    :func:`springskin.warmup.warmup` calls this once it has run every kernel.
    """
    import json

    from springskin import __version__

    counts: dict[str, int] = {}
    for k in _KERNELS:
        counts[_key(k)] = min(counts.get(_key(k), 1 << 30), cached_signatures(k))
    modules = sorted({_ORIGIN.get(id(k), "") for k in _KERNELS} - {""})
    os.makedirs(os.path.dirname(_note_path()), exist_ok=True)
    with open(_note_path(), "w", encoding="utf-8") as f:
        json.dump({"version": __version__, "modules": modules, "kernels": counts}, f, indent=1)


def kernels_ready() -> bool:
    """True when every kernel the warmup compiled is still in the cache, fresh.

    Reads the note of :func:`write_ready_note` (none: not ready), imports the modules that
    make the kernels and checks that each kernel's cache holds at least the signatures it held
    then. Nothing is compiled or loaded here: only the caches' indexes are read.
    """
    import importlib
    import json

    from springskin import __version__

    try:
        with open(_note_path(), encoding="utf-8") as f:
            note = json.load(f)
        modules, counts = list(note["modules"]), dict(note["kernels"])
    except (OSError, ValueError, KeyError, TypeError):
        return False
    if note.get("version") != __version__ or not counts:
        return False
    try:
        for module in modules:
            importlib.import_module(module)
    except ImportError:
        return False
    have: dict[str, int] = {}
    for k in _KERNELS:
        have[_key(k)] = min(have.get(_key(k), 1 << 30), cached_signatures(k))
    return all(have.get(key, 0) >= int(n) for key, n in counts.items())


@contextmanager
def compile_announced() -> Iterator[None]:
    """Inside the block, compiling logs no warning: the caller has said so itself."""
    before = _STATE["announced"]
    _STATE["announced"] = True
    try:
        yield
    finally:
        _STATE["announced"] = before
