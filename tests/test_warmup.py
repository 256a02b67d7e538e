"""Compiling is visible (a hook and a log message) and `springskin warmup` compiles ahead."""

from __future__ import annotations

import logging

import pytest
from typer.testing import CliRunner

from springskin import _jit
from springskin.cli import app

pytestmark = pytest.mark.skipif(not _jit.jit_enabled(), reason="kernels switched off")

#: Kernels that are only ever compiled inside another kernel, or called by tests alone.
INNER_OR_TEST_ONLY = {
    "robot._kernels._point_columns",
    "control._kernels.springs",
    "control._kernels.command",
    "control._kernels.unpack_nsb",
    "control.combination.combination_value",
    "control.combination.crisp",
    "control.combination.arctan",
    "control.combination.linear",
    "control.readings.usable_reading",
    "control.tasks.compression",
    "control.tasks.spring_energy",
    "control.tasks.rotation_error_vee",
    "control.tasks.rotation_error",
    "control.tasks.row_dot3",
    "control.tasks.spring_row",
    "control.dls.path_velocity",
    "control.growth.approach_rate",
    "control.growth.observer_step",
    "control.growth.closing_speed",
    "control.growth.margin_seen",
    "control.growth.sensor_margin",
    "control.growth.pick",
    "control.law.avoidance_coefficient",
    "control.law.blend",
    "control.law.avoidance_correction",
    "control._kernels._min_eig_jacobi",
    "control._kernels._solve_lu",
    "control._kernels._dls",
    "control.dls._min_eig_sym3",
    "control.dls.damping2",
    "control.dls.solve3",
    "control.dls.solve2",
    "control.safety.limit",
    "sensing._kernels._pick",
    "sensing._kernels._ellipsoid_first_octant",
    "sensing._kernels._phi_and_step",
    "sensing._kernels._ellipsoid",
    "sensing._kernels._inside_core",
    "sensing._kernels._nearest",
    "control.escape.escape_velocity",  # inside the NSB step kernel
    "sensing._raycast._quad",  # the ray casts, inside the time-of-flight tick kernel
    "sensing._raycast._sphere_test",
    "sensing._raycast.ray_geom",
    "sensing._raycast.cast_zones",
    "sensing._raycast.cone_candidates",
    "control._memory_kernel._closing_speeds",  # inside the memory's update kernel
    "sensing._raycast.zone_reading",
    "sensing._raycast.hash_uniform",
    "control.frames.sensor_axes",
}


def test_a_compile_is_reported_to_hooks_and_the_log(caplog: pytest.LogCaptureFixture) -> None:
    import numba

    def plus_one(x):
        return x + 1.0

    plus_one.__module__ = "springskin.fake_kernels"  # a springskin kernel, compiled fresh
    plus_one.__qualname__ = "plus_one"
    kernel = numba.njit(plus_one)
    seen: list[str] = []
    with caplog.at_level(logging.INFO, logger="springskin"), _jit.on_compile(seen.append):
        assert kernel(1.0) == 2.0
    assert seen == ["fake_kernels.plus_one"]
    assert "compiling kernel fake_kernels.plus_one" in caplog.text
    kernel(2.0)  # compiled: nothing more
    assert seen == ["fake_kernels.plus_one"]


def test_warmup_compiles_every_kernel_a_run_or_a_library_call_uses() -> None:
    res = CliRunner().invoke(app, ["warmup"])
    assert res.exit_code == 0, res.output
    assert "kernels ready in" in res.output
    missing = {
        f"{k.py_func.__module__.removeprefix('springskin.')}.{k.py_func.__qualname__}"
        for k in _jit.kernels()
        if not k.signatures
    }
    assert missing <= INNER_OR_TEST_ONLY, sorted(missing - INNER_OR_TEST_ONLY)


def test_warmup_leaves_a_note_that_later_commands_trust_only_while_the_cache_holds(
    tmp_path,
) -> None:
    import json
    import os
    import subprocess
    import sys

    from springskin.warmup import kernels_ready

    res = CliRunner().invoke(app, ["warmup"])
    assert res.exit_code == 0, res.output
    assert kernels_ready()
    note = _jit._note_path()
    data = json.loads(open(note, encoding="utf-8").read())
    assert len(data["kernels"]) == len({_jit._key(k) for k in _jit.kernels()})
    # the same note beside an empty cache: the kernels are not there, so not ready
    script = (
        "import os, shutil, springskin._jit as j\n"
        "os.makedirs(os.path.dirname(j._note_path()), exist_ok=True)\n"
        f"shutil.copy({note!r}, j._note_path())\n"
        "print(j.kernels_ready())\n"
    )
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "empty-cache"))
    out = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False", out.stderr
    # a note asking for a signature more than the cache holds: not ready either
    key = next(iter(data["kernels"]))
    try:
        data["kernels"][key] += 1
        with open(note, "w", encoding="utf-8") as f:
            json.dump(data, f)
        assert not kernels_ready()
    finally:
        data["kernels"][key] -= 1
        with open(note, "w", encoding="utf-8") as f:
            json.dump(data, f)
    assert kernels_ready()
