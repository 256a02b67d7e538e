"""Compiled kernels for the hot paths, and the switch that turns them off.

The per-tick work of springskin (sensor Jacobians, simulated sensing, the control law) is a few
hundred floating-point operations on short arrays: as numpy expressions it costs more in call
overhead than in arithmetic. The hot paths therefore also exist as numba kernels, each fused
into one compiled loop, and the numpy expressions stay as the readable reference that the
tests compare the kernels with.

The kernels are used when numba is installed (it is a dependency) and the environment variable
``SPRINGSKIN_NO_JIT`` is unset, empty or ``0``; set ``SPRINGSKIN_NO_JIT=1`` to run the numpy
reference everywhere (slower, same numbers to rounding). Kernels are compiled on first use and
cached on disk (:func:`cache_root`), so only the first run on a machine pays the compile time.

numba keys each cached kernel on its own source file only, yet a compiled kernel carries the
code of every kernel it calls, and those (:func:`njit_reference` compiles reference modules'
functions) often live in other files: an edit of ``control/tasks.py`` would leave the cached
``control/_kernels.step`` running the old formula. Each springskin kernel is therefore cached
in a folder of its own, named by a hash of its *dependency stamp*: the content of its own file
and of every file its callees come from (found by walking the names its code uses), of every
file it takes a constant from (numba freezes a global's value, such as a tolerance or a kind
code imported from another module, into the compiled code), with the numba and Python
versions. An edit of any of those files gives the kernel a new folder, so it
is compiled afresh, and only the kernels that call into the edited file are. The folder is
set through numba's public configuration (``numba.config.CACHE_DIR``, the value of
``NUMBA_CACHE_DIR``) for the moment the kernel is made, under :func:`cache_root`:
``NUMBA_CACHE_DIR`` when set, else the user's cache folder (``$XDG_CACHE_HOME`` or
``~/.cache``, then ``springskin/kernels``). Old folders are left behind (a few MB each time
the sources change); deleting the root is always safe.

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
    "cache_root",
    "cached_signatures",
    "compile_announced",
    "compiled_count",
    "dependency_stamp",
    "jit_enabled",
    "kernels",
    "kernel_folder",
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
_STATE = {"listening": False, "compiled": 0, "announced": False}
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


@functools.cache
def _imports_of(path: str, mtime_ns: int, size: int) -> dict[str, str]:
    """Each name a source file imports from a springskin module (``from M import name``) -> M."""
    import ast

    try:
        with open(path, encoding="utf-8") as f:
            tree = ast.parse(f.read())
    except (OSError, SyntaxError, ValueError):
        return {}
    out: dict[str, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.startswith("springskin"):
                for alias in node.names:
                    out[alias.asname or alias.name] = node.module
    return out


def _module_file(name: str) -> str | None:
    """The source file of an imported springskin module, or None."""
    import sys

    path = getattr(sys.modules.get(name), "__file__", None)
    return os.path.abspath(path) if path else None


def _source_files(fn: Any, seen: set[int] | None = None) -> set[str]:
    """The source files of every kernel that ``fn`` calls, and of the values it reads.

    Walks the global names (and ``module.attribute`` names) that ``fn``'s code and the code
    objects nested in it use; every numba dispatcher among them contributes its function's
    file and, recursively, its own callees'. numba also freezes the other globals a kernel
    reads (numbers, tuples, classes) into its compiled code, so a value that ``fn``'s file
    imports from another springskin module (``from M import NAME``), or reads as an attribute
    of one (``M.NAME``), contributes that module's file. ``fn``'s own file is not included
    unless a callee lives there too.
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
    own = fn.__code__.co_filename
    imported = {}
    if os.path.isfile(own):
        st = os.stat(own)
        imported = _imports_of(own, st.st_mtime_ns, st.st_size)
    found: list[Any] = []
    files: set[str] = set()
    for name in names:
        obj = fn.__globals__.get(name)
        if isinstance(obj, Dispatcher):
            found.append(obj)
        elif isinstance(obj, types.ModuleType):  # module.attribute: the attribute is a name too
            for attr in (getattr(obj, n, None) for n in names):
                if isinstance(attr, Dispatcher):
                    found.append(attr)
                elif attr is not None and obj.__name__.startswith("springskin"):
                    path = _module_file(obj.__name__)  # a value read as M.NAME
                    if path is not None:
                        files.add(path)
        elif obj is not None and name in imported:  # a value imported by name
            path = _module_file(imported[name])
            if path is not None:
                files.add(path)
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
    """The files of a kernel's callees, with their contents' hashes (see :func:`kernel_folder`).

    Args:
        fn: the kernel's Python function (``kernel.py_func``).

    Returns:
        ``(file name, sha256 of its content)`` of every file of :func:`_source_files` but
        ``fn``'s own (which :func:`kernel_folder` hashes itself), sorted.
        The names are the files' base names, so a copy of the package elsewhere has the same
        stamp.
    """
    own = os.path.abspath(fn.__code__.co_filename)  # numba's own stamp covers it
    files = _source_files(fn) - {own}
    return tuple(sorted((os.path.basename(p), _file_hash(p)) for p in files))


#: Qualified kernel name -> the stamp :func:`dependency_stamp` gave when it was cached.
STAMPS: dict[str, tuple[tuple[str, bytes], ...]] = {}


def cache_root() -> str:
    """The folder under which every kernel's own cache folder lies.

    ``NUMBA_CACHE_DIR`` when set (numba's own variable), else ``springskin/kernels`` in the
    user's cache folder (``$XDG_CACHE_HOME``, or ``~/.cache``).
    """
    env = os.environ.get("NUMBA_CACHE_DIR", "").strip()
    if env:
        return os.path.abspath(env)
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or os.path.join(
        os.path.expanduser("~"), ".cache"
    )
    return os.path.join(base, "springskin", "kernels")


def kernel_folder(fn: Any) -> str:
    """The cache folder of the kernel made from ``fn``: :func:`cache_root` / a stamp hash.

    The hash covers ``fn``'s own file's content, :func:`dependency_stamp` (its callees'
    files), its qualified name and the numba and Python versions.
    """
    import hashlib
    import sys

    import numba

    h = hashlib.sha256()
    own = os.path.abspath(fn.__code__.co_filename)
    h.update(f"{fn.__module__}.{fn.__qualname__}".encode())
    h.update(_file_hash(own) if os.path.isfile(own) else own.encode())
    for name, digest in dependency_stamp(fn):
        h.update(name.encode())
        h.update(digest)
    h.update(f"numba {numba.__version__} python {sys.version_info[:2]}".encode())
    return os.path.join(cache_root(), h.hexdigest()[:24])


#: id of each kernel -> its cache folder.
_FOLDERS: dict[int, str] = {}


def njit(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Compile ``fn`` with numba in nopython mode, cached on disk, IEEE semantics.

    ``error_model="numpy"`` makes a division by zero give inf or NaN, as numpy does, instead of
    raising; ``fastmath`` stays off so that the kernels round as the numpy reference does. The
    cache is stamped with the files of the kernels ``fn`` calls (see the module docstring), so
    every kernel it calls must be defined before it.
    """
    import numba

    _listen()
    folder = kernel_folder(fn)
    STAMPS[f"{fn.__module__}.{fn.__qualname__}"] = dependency_stamp(fn)
    with _LOCK:  # numba reads the folder when the dispatcher's cache is made, right here
        before = numba.config.CACHE_DIR
        numba.config.CACHE_DIR = folder
        try:
            kernel = numba.njit(cache=True, nogil=True, error_model="numpy")(fn)
        finally:
            numba.config.CACHE_DIR = before
    _KERNELS.append(kernel)
    _ORIGIN[id(kernel)] = _calling_module()
    _FOLDERS[id(kernel)] = folder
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


def cached_signatures(kernel: Any) -> int:
    """How many compiled signatures of ``kernel`` its cache folder holds (0: none).

    The folder is named by the kernel's dependency stamp (:func:`kernel_folder`), so what it
    holds was compiled from today's sources; numba's own index still checks its file's time
    and size when the kernel loads. Counted from the files numba writes there (one ``.nbc``
    per signature), without opening them.
    """
    folder = _FOLDERS.get(id(kernel))
    if folder is None or not os.path.isdir(folder):
        return 0
    tag = f".{kernel.py_func.__qualname__}-"
    count = 0
    for _, _, files in os.walk(folder):
        count += sum(1 for f in files if f.endswith(".nbc") and tag in f)
    return count


def _note_path() -> str:
    return os.path.join(cache_root(), READY_NOTE)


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
