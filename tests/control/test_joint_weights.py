"""The path task's joint weights: the weighted least-norm CLIK, in both backends."""

from __future__ import annotations

import numpy as np
import pytest
from control_helpers import LinearRobot
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import Limits, make_controller
from springskin.control.combination import LinearCombination
from springskin.control.nsb import NSBController
from springskin.errors import SpringskinError

seeds = st.integers(0, 2**32 - 1)


def _far_tick(rng, n, N=4):
    """A tick whose springs are all idle (the command is the path task's alone)."""
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    inp = robot.tick(
        q,
        x_d=robot.c + robot.G[:3] @ q + rng.normal(size=3) * 0.05,
        rest_length=0.01,
        threshold=0.005,
    )
    return robot, inp


@pytest.mark.parametrize("jit", [False, True])
@settings(max_examples=60, deadline=None)
@given(seed=seeds, n=st.integers(4, 9))
def test_weighted_clik_is_the_weighted_least_norm_solution(jit, seed, n):
    rng = np.random.default_rng(seed)
    _, inp = _far_tick(rng, n)
    w = rng.uniform(0.1, 10.0, n)
    lim = Limits.unbounded(1e6, n)
    ctrl = make_controller(
        "nsb-linear",
        n=n,
        limits=lim,
        dt=0.01,
        task="position",
        dls_threshold=1e-9,
        dls_damping=1e-9,
        joint_weights=list(w),
        jit=jit,
    )
    cmd = ctrl.step(inp)
    assert cmd.diagnostics.sigma == 0.0
    J = inp.jac_g[:3]
    v = inp.xdot_d[:3] + ctrl.gamma_g * (inp.x_d - inp.x)
    Winv = np.diag(1.0 / w)
    expected = Winv @ J.T @ np.linalg.solve(J @ Winv @ J.T, v)
    np.testing.assert_allclose(cmd.diagnostics.qdot_g, expected, rtol=1e-6, atol=1e-9)
    # it still solves the task exactly, and among all solutions it has the least cost
    np.testing.assert_allclose(J @ cmd.diagnostics.qdot_g, v, rtol=1e-6, atol=1e-9)
    other = expected + (np.eye(n) - np.linalg.pinv(J) @ J) @ rng.normal(size=n)
    assert expected @ (w * expected) <= other @ (w * other) + 1e-9


@pytest.mark.parametrize("jit", [False, True])
@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 8), n=st.integers(2, 9), gamma_o=st.floats(0.2, 5.0))
def test_weighted_full_avoidance_is_the_weighted_least_norm_correction(jit, seed, N, n, gamma_o):
    # lambda = 1: the correction qdot - qdot_g is W^-1 J_o^T (gamma_o (0 - sigma) - J_o qdot_g)
    # / (J_o W^-1 J_o^T), written here with numpy; so sigma still decays at gamma_o exactly.
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=1.5, threshold=10.0)
    w = rng.uniform(0.1, 10.0, n)
    ctrl = make_controller(
        "nsb-linear",
        n=n,
        limits=Limits.unbounded(1e6, n),
        dt=0.01,
        gamma_o=gamma_o,
        joint_weights=list(w),
        jit=jit,
    )
    cmd = ctrl.step(inp)
    d = cmd.diagnostics
    assert d.lam == 1.0 and d.limited is None
    if d.J_o @ d.J_o < 1e-10:
        return
    winv_J_o = d.J_o / w
    expected = winv_J_o * (-gamma_o * d.sigma - d.J_o @ d.qdot_g) / (d.J_o @ winv_J_o)
    np.testing.assert_allclose(cmd.qdot - d.qdot_g, expected, rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(d.J_o @ cmd.qdot, -gamma_o * d.sigma, rtol=1e-7, atol=1e-12)


@pytest.mark.parametrize("task", ["position", "planar", "pose"])
def test_weighted_kernel_equals_reference(task):
    rng = np.random.default_rng(7)
    for _ in range(30):
        n = int(rng.integers(3, 9))
        robot = LinearRobot.random(rng, 6, n)
        q = rng.normal(size=n) * 0.1
        inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=0.8, threshold=0.5)
        w = list(rng.uniform(0.2, 20.0, n))
        lim = Limits(np.full(n, 2.0), q - 0.5, q + 0.5)
        a, b = (
            make_controller(
                "nsb-arctan", n=n, limits=lim, dt=0.01, task=task, joint_weights=w, jit=j
            )
            for j in (False, True)
        )
        ca, cb = a.step(inp), b.step(inp)
        np.testing.assert_allclose(cb.qdot, ca.qdot, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(
            cb.diagnostics.qdot_g, ca.diagnostics.qdot_g, rtol=1e-9, atol=1e-12
        )


@pytest.mark.parametrize("jit", [False, True])
def test_unit_weights_are_the_thesis_law(jit):
    rng = np.random.default_rng(11)
    robot = LinearRobot.random(rng, 6, 5)
    q = rng.normal(size=5) * 0.1
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=0.8, threshold=0.5)
    lim = Limits.unbounded(10.0, 5)
    plain = make_controller("nsb-linear", n=5, limits=lim, dt=0.01, jit=jit)
    ones = make_controller("nsb-linear", n=5, limits=lim, dt=0.01, joint_weights=[1.0] * 5, jit=jit)
    np.testing.assert_array_equal(plain.step(inp).qdot, ones.step(inp).qdot)


@pytest.mark.parametrize(
    "weights, message",
    [
        ([1.0, 2.0], "3 positive numbers"),
        ([1.0, 0.0, 1.0], "joint_weights[1]"),
        ([1.0, float("nan"), 1.0], "joint_weights[1]"),
        ("abc", "positive numbers"),
    ],
)
def test_bad_weights_are_refused_naming_the_parameter(weights, message):
    with pytest.raises(SpringskinError, match=message.replace("[", r"\[").replace("]", r"\]")):
        NSBController(
            3, Limits.unbounded(1.0, 3), 0.01, LinearCombination(0.05), joint_weights=weights
        )


def test_repr_shows_the_weights():
    c = NSBController(
        2, Limits.unbounded(1.0, 2), 0.01, LinearCombination(0.05), joint_weights=[10.0, 1.0]
    )
    assert "joint_weights=(10.0, 1.0)" in repr(c)
