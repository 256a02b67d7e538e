"""Random non-finite readings and kinematics never reach the command."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from control_helpers import LinearRobot
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import CONTROLLER_NAMES, Limits, make_controller

# Both the compiled step and the numpy reference keep non-finite inputs out of the command.
pytestmark = pytest.mark.usefixtures("backend")

seeds = st.integers(0, 2**32 - 1)
FIELDS = ("distance", "direction", "sensor_jac", "jac_g", "x", "x_d")
bad_values = st.sampled_from([np.nan, np.inf, -np.inf])
#: springskin's own laws; the peer qp-damper keeps avoiding on a broken path task instead of
#: stopping (tests/peers/test_qp_damper.py::test_non_finite_path_task_keeps_avoidance_only)
LAWS = tuple(name for name in CONTROLLER_NAMES if name != "qp-damper")


@settings(max_examples=150, deadline=None)
@given(
    seed=seeds,
    N=st.integers(1, 20),
    n=st.integers(2, 9),
    name=st.sampled_from(LAWS),
    task=st.sampled_from(["position", "planar", "pose"]),
    fields=st.lists(st.sampled_from(FIELDS), min_size=1, max_size=4, unique=True),
    bad=bad_values,
    share=st.floats(0.01, 0.5),
    vmax=st.floats(0.01, 10.0),
)
def test_nonfinite_inputs_never_leak(seed, N, n, name, task, fields, bad, share, vmax):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    lim = Limits(np.full(n, vmax), q - rng.uniform(0, 0.5, n), q + rng.uniform(1e-3, 0.5, n))
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=0.8, threshold=0.5)
    for field in fields:
        arr = getattr(inp, field)
        mask = rng.random(arr.shape) < share
        mask.flat[rng.integers(arr.size)] = True
        arr[mask] = bad
    ctrl = make_controller(name, n=n, limits=lim, dt=0.01, task=task)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no floating-point warnings escape either
        cmd = ctrl.step(inp)
    diag = cmd.diagnostics
    assert np.all(np.isfinite(cmd.qdot))
    assert np.all(np.abs(cmd.qdot) <= lim.qdot_max)
    q_next = q + cmd.qdot * 0.01
    assert np.all(q_next >= lim.q_min - 1e-12) and np.all(q_next <= lim.q_max + 1e-12)
    assert 0.0 <= diag.lam <= 1.0
    assert np.isfinite(diag.sigma) and np.all(np.isfinite(diag.energy))
    assert not np.any(diag.active & diag.failed)
    if "distance" in fields:
        nan_d = np.isnan(inp.distance) | (inp.distance == -np.inf)
        assert np.all(diag.failed[nan_d])
    if "direction" in fields:
        bad_dir = ~np.isfinite(inp.direction).all(axis=1) & np.isfinite(inp.distance)
        assert np.all(diag.failed[bad_dir])
    if diag.limited and diag.limited.startswith("zeroed"):
        np.testing.assert_array_equal(cmd.qdot, 0.0)
    path_broken = any(f in fields for f in ("jac_g", "x", "x_d"))
    if path_broken:
        J_rows = {"position": 3, "planar": 2, "pose": 6}[task]
        e_bad = not np.all(np.isfinite(diag.task_error))
        if e_bad or not np.all(np.isfinite(inp.jac_g[:J_rows])):
            assert diag.limited is not None and diag.limited.startswith("zeroed")
    else:
        # sensor failures alone never stop the robot: the path task keeps working
        assert diag.limited is None or not diag.limited.startswith("zeroed")


@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 30), n=st.integers(2, 9), name=st.sampled_from(LAWS))
def test_flags_are_respected(seed, N, n, name):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=0.8, threshold=0.5)
    inp.valid = rng.random(N) < 0.7
    inp.enabled = rng.random(N) < 0.7
    cmd = make_controller(name, n=n, limits=Limits.unbounded(1e6, n), dt=0.01).step(inp)
    diag = cmd.diagnostics
    np.testing.assert_array_equal(diag.failed, inp.enabled & ~inp.valid)
    np.testing.assert_array_equal(diag.active, inp.enabled & inp.valid & (inp.distance <= 0.8))
    usable = inp.enabled & inp.valid
    assert diag.d_min == (inp.distance[usable].min() if usable.any() else np.inf)
    np.testing.assert_array_equal(diag.energy[~diag.active], 0.0)
    # the same readings with the ignored sensors removed give the same command
    keep = usable
    sub = robot.tick(q, x_d=inp.x_d, rest_length=0.8, threshold=0.5)
    for field in (
        "sensor_pos",
        "sensor_jac",
        "distance",
        "direction",
        "valid",
        "rest_length",
        "threshold",
        "enabled",
    ):
        setattr(sub, field, getattr(sub, field)[keep])
    ctrl = make_controller(name, n=n, limits=Limits.unbounded(1e6, n), dt=0.01)
    np.testing.assert_allclose(ctrl.step(sub).qdot, cmd.qdot, rtol=1e-12, atol=1e-12)


def test_changing_sensor_count_between_ticks():
    rng = np.random.default_rng(1)
    n = 4
    ctrl = make_controller("nsb-linear", n=n, limits=Limits.unbounded(10.0, n), dt=0.01)
    for N in (3, 3, 10, 0, 1, 10):
        robot = LinearRobot.random(rng, N, n)
        cmd = ctrl.step(robot.tick(np.zeros(n), x_d=np.ones(3)))
        assert cmd.diagnostics.energy.shape == (N,) and cmd.qdot.shape == (n,)
