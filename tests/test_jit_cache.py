"""The kernel cache is stamped with the files of every kernel a kernel calls.

numba alone keys a cached kernel on its own file; springskin's locator adds its callees' files,
so that editing a reference module (whose functions :func:`springskin._jit.njit_reference`
compiles into kernels elsewhere) recompiles the kernels that call them.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from springskin import _jit

pytestmark = pytest.mark.skipif(not _jit.jit_enabled(), reason="kernels switched off")

SRC = Path(__file__).parent.parent / "src"

#: Every module that defines kernels.
KERNEL_MODULES = (
    "springskin.robot._kernels",
    "springskin.sensing._kernels",
    "springskin.sensing._raycast",
    "springskin.sim._kernels",
    "springskin.control._kernels",
    "springskin.control._latency_kernel",
    "springskin.control._health_kernel",
)


def test_every_kernel_is_stamped_with_its_callees_as_they_are_now():
    """Each kernel's stamp, taken when it was defined, still names all its callees' files.

    A kernel that calls one defined after it would have been stamped without that callee's
    file, and an edit there would go unseen: callees must come first.
    """
    for name in KERNEL_MODULES:
        importlib.import_module(name)
    kernels = _jit.kernels()
    assert len(kernels) > 40
    for k in kernels:
        fn = k.py_func
        key = f"{fn.__module__}.{fn.__qualname__}"
        assert key in _jit.STAMPS, f"{key} was cached without springskin's locator"
        assert _jit.STAMPS[key] == _jit.dependency_stamp(fn), key
    control = importlib.import_module("springskin.control._kernels")
    files = {name for name, _ in _jit.dependency_stamp(control.step.py_func)}
    # the fused step compiles the reference modules' formulas: their files stamp its cache,
    # also those reached only through the kernels it calls (escape and safety via command)
    expected = {"combination.py", "tasks.py", "readings.py", "law.py", "dls.py", "escape.py"}
    assert expected | {"safety.py"} <= files
    assert "_kernels.py" not in files  # its own file: numba's stamp
    # the ellipsoid's Newton loop reads shapes.py's tolerances, which numba freezes into it
    sensing = importlib.import_module("springskin.sensing._kernels")
    files = {name for name, _ in _jit.dependency_stamp(sensing._ellipsoid_first_octant.py_func)}
    assert "shapes.py" in files


REF = "def bump(x):\n    return x + {inc}\n"
KERN = """
from springskin._jit import njit, njit_reference
from springskin_probe import ref

_bump = njit_reference(ref.bump)


@njit
def twice(x):
    return 2.0 * _bump(x)
"""
PROBE = """
from springskin import _jit
from springskin_probe import kern

print(kern.twice(1.0), _jit.compiled_count())
"""


def _probe(root: Path, probe: str = PROBE) -> tuple[float, int]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root), str(SRC)]))
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    ).stdout.split()
    return float(out[0]), int(out[1])


def test_editing_a_reference_module_recompiles_the_kernel_that_calls_it(tmp_path):
    """A kernel in one file calling a formula of another: the edit shows in the next process."""
    pkg = tmp_path / "springskin_probe"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "kern.py").write_text(textwrap.dedent(KERN))
    (pkg / "ref.py").write_text(REF.format(inc="1.0"))
    assert _probe(tmp_path) == (4.0, 2)  # compiled: the formula and the kernel
    assert _probe(tmp_path) == (4.0, 0)  # loaded from the cache
    (pkg / "ref.py").write_text(REF.format(inc="3.0"))
    value, compiled = _probe(tmp_path)
    assert value == 8.0  # numba's own stamp alone would load the cached kernel: 4.0
    assert compiled == 2
    assert _probe(tmp_path) == (8.0, 0)


CONSTS = "STEP = {step}\nSCALE = {scale}\n"
KERN_CONSTS = """
from springskin._jit import njit
from springskin_probe import consts
from springskin_probe.consts import STEP


@njit
def shifted(x):
    return x + STEP + consts.SCALE
"""
PROBE_CONSTS = """
from springskin import _jit
from springskin_probe import kern_consts

print(kern_consts.shifted(1.0), _jit.compiled_count())
"""


def test_editing_a_constant_a_kernel_reads_from_another_module_recompiles_it(tmp_path):
    """numba freezes a global's value into the kernel: its file stamps the cache too.

    Both ways a kernel reads another module's value, imported by name and as an attribute.
    """
    pkg = tmp_path / "springskin_probe"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "kern_consts.py").write_text(textwrap.dedent(KERN_CONSTS))
    (pkg / "consts.py").write_text(CONSTS.format(step="1.0", scale="10.0"))
    assert _probe(tmp_path, PROBE_CONSTS) == (12.0, 1)
    assert _probe(tmp_path, PROBE_CONSTS) == (12.0, 0)  # loaded from the cache
    (pkg / "consts.py").write_text(CONSTS.format(step="2.0", scale="10.0"))
    assert _probe(tmp_path, PROBE_CONSTS) == (13.0, 1)  # numba's stamp alone: 12.0, cached
    (pkg / "consts.py").write_text(CONSTS.format(step="2.0", scale="20.0"))
    assert _probe(tmp_path, PROBE_CONSTS) == (23.0, 1)
