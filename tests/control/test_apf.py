from __future__ import annotations

import numpy as np
import pytest
from control_helpers import LinearRobot, make_tick, wide_limits
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import APFController, make_controller
from springskin.control.types import InvalidParameter

seeds = st.integers(0, 2**32 - 1)
#: The law is numpy on both; the readings and springs run on the backend's kernel or numpy.
pytestmark = pytest.mark.usefixtures("backend")


def test_the_backend_reaches_the_controller(backend):
    ctrl = make_controller("apf", n=3, limits=wide_limits(3), dt=0.01)
    assert ctrl.jit == (backend == "kernel")


@settings(max_examples=80, deadline=None)
@given(seed=seeds, n=st.integers(2, 9), d=st.floats(0.01, 0.79), rho_0=st.sampled_from([None, 0.8]))
def test_repulsion_pushes_the_sensor_away(seed, n, d, rho_0):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, 1, n)
    q = np.zeros(n)
    _, _, v = robot.sensors(q)
    x = robot.c + robot.G[:3] @ q
    inp = make_tick(
        q=q,
        sensor_jac=robot.B.copy(),
        distance=np.array([d]),
        direction=v,
        x=x,
        x_d=x.copy(),
        jac_g=robot.G.copy(),
        rest_length=0.8,
    )
    extra = {"eta": 0.05} if rho_0 is None else {"eta": 0.05, "rho_0": rho_0}
    cmd = make_controller("apf", n=n, limits=wide_limits(n), dt=0.01, **extra).step(inp)
    approach = v[0] @ robot.B[0] @ cmd.qdot  # rate of change of -d (v points to the obstacle)
    if np.linalg.norm(v[0] @ robot.B[0]) < 1e-6:
        return
    assert approach < 0
    assert cmd.diagnostics.lam == 1.0
    # FIRAS magnitude with b = 1: qdot = J^T F
    F = -0.05 * (1 / d - 1 / 0.8) / d**2 * v[0]
    np.testing.assert_allclose(cmd.qdot, robot.B[0].T @ F, rtol=1e-10)
    np.testing.assert_allclose(cmd.diagnostics.qdot_o, cmd.qdot, rtol=1e-12)


def test_no_repulsion_outside_influence_and_spring_diagnostics_reported():
    rng = np.random.default_rng(5)
    n, N = 5, 6
    robot = LinearRobot.random(rng, N, n)
    q = np.zeros(n)
    inp = robot.tick(q, x_d=robot.c + 0.1, rest_length=0.5)
    inp.distance[:] = np.array([0.3, 0.6, 0.9, np.inf, 0.45, 2.0])
    ctrl = make_controller("apf", n=n, limits=wide_limits(n), dt=0.01, rho_0=0.4)
    diag = ctrl.step(inp).diagnostics
    assert diag.lam == 1.0  # sensor 0 within 0.4
    np.testing.assert_array_equal(diag.active, [True, False, False, False, True, False])
    assert np.isclose(diag.sigma, 0.5 * (0.2**2 + 0.05**2))
    inp.distance[:] = 1.0
    diag = ctrl.step(inp).diagnostics
    assert diag.lam == 0.0 and np.array_equal(diag.qdot_o, np.zeros(n))


def test_attraction_and_feedforward():
    n = 3
    J = np.vstack([np.eye(3), np.zeros((3, 3))])
    inp = make_tick(
        q=np.zeros(n),
        sensor_jac=np.zeros((0, 3, n)),
        distance=np.zeros(0),
        direction=np.zeros((0, 3)),
        x=np.zeros(3),
        x_d=np.array([0.1, 0.0, -0.2]),
        jac_g=J,
        xdot_d=np.array([0.3, 0, 0, 0, 0, 0]),
    )
    cmd = make_controller("apf", n=n, limits=wide_limits(n), dt=0.01, k_p=2.0, damping=2.0).step(
        inp
    )
    np.testing.assert_allclose(cmd.qdot, [0.3 + 0.1, 0.0, -0.2])
    cmd = make_controller("apf", n=n, limits=wide_limits(n), dt=0.01, feedforward=False).step(inp)
    np.testing.assert_allclose(cmd.qdot, [0.2 * 1, 0.0, -0.4])  # k_p defaults to gamma_g = 2


def test_force_stays_finite_at_contact():
    n = 2
    inp = make_tick(
        q=np.zeros(n),
        sensor_jac=np.tile(np.eye(3, n), (1, 1, 1)),
        distance=np.array([0.0]),
        direction=np.array([[1.0, 0, 0]]),
        x=np.zeros(3),
        x_d=np.zeros(3),
        jac_g=np.eye(6, n),
    )
    cmd = make_controller("apf", n=n, limits=wide_limits(n, 5.0), dt=0.01).step(inp)
    assert np.all(np.isfinite(cmd.qdot)) and cmd.qdot[0] < 0
    assert cmd.diagnostics.limited == "velocity"


def test_validation_and_repr():
    with pytest.raises(InvalidParameter, match="eta"):
        APFController(2, wide_limits(2), 0.01, eta=-1.0)
    with pytest.raises(InvalidParameter, match="rho_0"):
        APFController(2, wide_limits(2), 0.01, rho_0=1e-4)
    with pytest.raises(InvalidParameter, match="feedforward"):
        APFController(2, wide_limits(2), 0.01, feedforward=1)
    text = repr(APFController(2, wide_limits(2), 0.01, k_p=3.0, eta=0.2))
    for part in ("apf", "k_p=3.0", "eta=0.2", "rho_0=None", "damping=1.0", "feedforward=True"):
        assert part in text
