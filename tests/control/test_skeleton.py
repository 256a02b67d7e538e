"""The controller skeleton: what NSB, APF and qp-damper share, checked on each of them."""

from __future__ import annotations

import numpy as np
import pytest
from control_helpers import LinearRobot, wide_limits

from springskin.control import Limits, make_controller
from springskin.control.params import Combination, ControllerParams, Gains
from springskin.control.skeleton import ControllerSkeleton
from springskin.errors import InvalidName, InvalidParameter
from springskin.peers import qp_damper_available

pytestmark = pytest.mark.usefixtures("backend")

NAMES = ["nsb-linear", "nsb-arctan", "nsb-crisp", "apf"]
if qp_damper_available():
    NAMES.append("qp-damper")
EXTRA = {
    "nsb-linear": {"eps": 0.05, "escape_gain": 0.5, "joint_weights": [1.0, 2.0, 3.0, 1.0]},
    "nsb-arctan": {"K": 30.0, "gamma_o": 1.5, "closing_gain": 0.2},
    "nsb-crisp": {"dls_damping": 0.1},
    "apf": {"eta": 0.05, "rho_0": 0.6, "joint_weights": [1.0, 1.0, 2.0, 2.0]},
    "qp-damper": {"xi": 0.3, "d_s": 0.05, "gamma_g": 3.0},
}


def build(name: str, **kw):
    return make_controller(name, n=4, limits=wide_limits(4), dt=0.01, **{**EXTRA[name], **kw})


@pytest.mark.parametrize("name", NAMES)
def test_every_controller_is_built_on_the_skeleton(name):
    ctrl = build(name)
    assert isinstance(ctrl, ControllerSkeleton)
    assert ctrl.limits.n == 4 and ctrl.dt == 0.01 and ctrl.task.name == "position"


@pytest.mark.parametrize("name", NAMES)
def test_params_rebuild_the_same_controller(name):
    ctrl = build(name)
    params = ctrl.params
    assert isinstance(params, ControllerParams)
    again = make_controller(name, n=4, limits=wide_limits(4), dt=0.01, params=params)
    assert repr(again) == repr(ctrl)
    assert again.params == params
    rng = np.random.default_rng(1)
    robot = LinearRobot.random(rng, 6, 4)
    inp = robot.tick(rng.normal(size=4) * 0.1, x_d=rng.normal(size=3), rest_length=0.8)
    np.testing.assert_array_equal(again.step(inp).qdot, ctrl.step(inp).qdot)


def test_params_are_grouped_as_the_thesis_groups_them():
    nsb = build("nsb-arctan").params
    assert nsb.gains == Gains(1.5, 2.0)
    assert nsb.combination == Combination("arctan", K=30.0)
    assert nsb.extra["closing_gain"] == 0.2 and nsb.extra["dls_damping"] == 0.04
    linear = build("nsb-linear").params
    assert linear.combination == Combination("linear", eps=0.05)
    assert linear.extra["joint_weights"] == (1.0, 2.0, 3.0, 1.0)
    apf = build("apf").params
    assert apf.gains is None and apf.combination is None
    assert apf.extra["eta"] == 0.05 and apf.extra["rho_0"] == 0.6
    if qp_damper_available():
        qp = build("qp-damper").params
        assert qp.gains == Gains(None, 3.0) and repr(qp.gains) == "Gains(gamma_g=3)"
        assert qp.combination is None and qp.extra["xi"] == 0.3


@pytest.mark.parametrize("name", NAMES)
def test_inputs_are_checked_when_the_sensor_count_changes_and_after_reset(name):
    ctrl = build(name)
    rng = np.random.default_rng(2)
    robot = LinearRobot.random(rng, 5, 4)
    inp = robot.tick(np.zeros(4), x_d=np.zeros(3))
    ctrl.step(inp)
    bad = robot.tick(np.zeros(4), x_d=np.zeros(3))
    bad.direction = bad.direction[:, :2].copy()  # the same N, a broken shape: not re-checked
    small = LinearRobot.random(rng, 3, 4).tick(np.zeros(4), x_d=np.zeros(3))
    small.direction = small.direction[:, :2].copy()
    with pytest.raises(InvalidParameter, match="TickInput.direction"):
        ctrl.step(small)  # N changed: checked
    ctrl.step(inp)
    ctrl.reset()
    with pytest.raises(InvalidParameter, match="TickInput.direction"):
        ctrl.step(bad)  # checked again after reset


@pytest.mark.parametrize("name", NAMES)
def test_construction_is_validated_alike(name):
    with pytest.raises(InvalidParameter, match="limits"):
        make_controller(name, n=3, limits=wide_limits(4), dt=0.01, **EXTRA[name])
    with pytest.raises(InvalidParameter, match="dt"):
        ControllerSkeleton(4, wide_limits(4), 0.0, task="pose", name=name)
    with pytest.raises(InvalidName, match="path task"):
        ControllerSkeleton(4, wide_limits(4), 0.01, task="joint", name=name)


@pytest.mark.parametrize("name", NAMES)
def test_a_non_finite_path_task_is_named_in_the_reason(name):
    ctrl = build(name)
    rng = np.random.default_rng(3)
    inp = LinearRobot.random(rng, 4, 4).tick(np.zeros(4), x_d=np.zeros(3))
    inp.distance[:] = np.inf
    inp.jac_g[0, 1] = np.nan
    cmd = ctrl.step(inp)
    assert np.isfinite(cmd.qdot).all()
    assert "path task" in cmd.diagnostics.limited


@pytest.mark.parametrize("name", NAMES)
def test_repr_shows_name_task_parameters_and_limits(name):
    text = repr(build(name, task="planar"))
    assert f"name={name!r}" in text and "task='planar'" in text and "dt=0.01" in text
    assert "limits=Limits(" in text
    shown = {
        "nsb-linear": "LinearCombination(eps=0.05)",
        "nsb-arctan": "gamma_o=1.5",
        "nsb-crisp": "DampedLeastSquares(damping=0.1",
        "apf": "rho_0=0.6",
        "qp-damper": "xi=0.3",
    }
    assert shown[name] in text, text


def test_unsupported_limits_type_is_refused():
    with pytest.raises(InvalidParameter, match="limits"):
        ControllerSkeleton(2, "fast", 0.01, task="position", name="x")  # type: ignore[arg-type]
    lim = Limits.unbounded(1.0, 2)
    assert ControllerSkeleton(2, lim, 0.01, task="position", name="x").n == 2
