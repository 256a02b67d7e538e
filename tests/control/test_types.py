from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from control_helpers import LinearRobot

from springskin.control import InvalidParameter, Limits, make_controller
from springskin.errors import SpringskinError

SRC = Path(__file__).resolve().parents[2] / "src"


_STEP = (
    "import sys, numpy as np; import springskin.control as c; "
    "from springskin.bench.controller import _tick; "
    "ctrl = c.make_controller('nsb-linear', n=8, limits=c.Limits.unbounded(1.0, 8), dt=0.01); "
    "ctrl.step(_tick(np.random.default_rng(0), 17, 'active')); "
)


def _run(code: str, **env: str) -> None:
    env = {"PYTHONPATH": str(SRC), "PATH": "", **env}
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_control_imports_numpy_only():
    _run(
        "import sys; import springskin.control; "
        "bad = [m for m in ('mujoco', 'scipy', 'numba') if m in sys.modules]; "
        "assert not bad, bad"
    )


def test_a_controller_step_needs_numpy_and_numba_only():
    """With the kernels on, numba comes in at the first controller (it may load scipy itself,
    when installed); MuJoCo never. With them off, numpy alone."""
    _run(_STEP + "assert 'mujoco' not in sys.modules, 'mujoco imported'")
    _run(
        _STEP + "bad = [m for m in ('mujoco', 'scipy', 'numba') if m in sys.modules]; "
        "assert not bad, bad",
        SPRINGSKIN_NO_JIT="1",
    )


def test_tick_shapes_are_checked_when_the_sensor_count_changes():
    rng = np.random.default_rng(0)
    robot = LinearRobot.random(rng, 4, 3)
    inp = robot.tick(np.zeros(3), x_d=np.zeros(3))
    assert inp.check(3) == 4
    ctrl = make_controller("nsb-linear", n=3, limits=Limits.unbounded(1.0, 3), dt=0.01)
    for field, value in (
        ("sensor_jac", np.zeros((4, 3, 2))),
        ("direction", np.zeros((4, 2))),
        ("jac_g", np.zeros((3, 3))),
        ("q", np.zeros(4)),
        ("valid", np.ones(4)),
        ("enabled", [True] * 4),
    ):
        bad = robot.tick(np.zeros(3), x_d=np.zeros(3))
        setattr(bad, field, value)
        ctrl.reset()
        with pytest.raises(InvalidParameter, match=field) as info:
            ctrl.step(bad)
        assert isinstance(info.value, SpringskinError)
    ctrl.reset()
    ctrl.step(inp)


@pytest.mark.parametrize("name", ["nsb-linear", "nsb-arctan", "apf"])
@pytest.mark.parametrize("field", ["distance", "sensor_pos", "rest_length"])
def test_a_per_sensor_array_of_the_wrong_length_is_named_itself(name, field):
    rng = np.random.default_rng(1)
    robot = LinearRobot.random(rng, 4, 3)
    bad = robot.tick(np.zeros(3), x_d=np.zeros(3))
    arr = getattr(bad, field)
    setattr(bad, field, arr[:3])
    ctrl = make_controller(name, n=3, limits=Limits.unbounded(1.0, 3), dt=0.01)
    with pytest.raises(InvalidParameter) as info:
        ctrl.step(bad)
    assert info.value.name == f"TickInput.{field}"
    assert "shape (4," in str(info.value)


@pytest.mark.parametrize("field", ["distance", "sensor_pos", "q"])
def test_lists_are_refused_naming_the_field(field):
    rng = np.random.default_rng(2)
    robot = LinearRobot.random(rng, 4, 3)
    bad = robot.tick(np.zeros(3), x_d=np.zeros(3))
    setattr(bad, field, getattr(bad, field).tolist())
    ctrl = make_controller("nsb-linear", n=3, limits=Limits.unbounded(1.0, 3), dt=0.01)
    with pytest.raises(
        InvalidParameter, match=f"TickInput.{field}: expected a numpy array, got list"
    ):
        ctrl.step(bad)


def test_limits_size_must_match():
    with pytest.raises(InvalidParameter, match="limits"):
        make_controller("apf", n=2, limits=Limits.unbounded(1.0, 3), dt=0.01)
