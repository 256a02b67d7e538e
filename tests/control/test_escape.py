"""The deadlock escape (``escape_gain``): when, which side, latched, null space, both backends."""

from __future__ import annotations

import numpy as np
import pytest
from control_helpers import LinearRobot, base_tick
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import Limits, make_controller
from springskin.control.types import InvalidParameter

NSB = ("nsb-linear", "nsb-arctan", "nsb-crisp")


def ctrl(name="nsb-linear", gain=1.0, **kw):
    return make_controller(
        name, n=3, limits=Limits.unbounded(10.0, 3), dt=0.01, task="planar", escape_gain=gain, **kw
    )


def test_head_on_the_thesis_law_stalls_and_the_escape_slides_right(backend):
    inp = base_tick([[0.35, 0.0, 0.0]], x_d=[2.0, 0.0])
    plain = ctrl(gain=0.0).step(inp)
    c = ctrl()
    assert c.jit == (backend == "kernel")
    esc = c.step(inp)
    assert plain.qdot[1] == 0.0  # symmetric: nothing but the line, the deadlock
    assert esc.qdot[1] < -0.1  # side +1: counterclockwise about the obstacle, its right
    assert c.escape_side == 1 and c.escaping
    J_o = esc.diagnostics.J_o
    # the escape is in the avoidance task's null space: sigma's rate is the thesis's
    assert J_o @ esc.diagnostics.qdot_o == pytest.approx(J_o @ plain.diagnostics.qdot_o, abs=1e-9)


def test_no_escape_when_the_path_does_not_push_into_the_springs(backend):
    behind = base_tick([[-0.35, 0.05, 0.0]], x_d=[2.0, 0.0])
    np.testing.assert_array_equal(ctrl().step(behind).qdot, ctrl(gain=0.0).step(behind).qdot)


def test_the_side_follows_the_path_lean_then_stays_latched(backend):
    c = ctrl()
    lean_left = base_tick([[0.35, 0.0, 0.0]], x_d=[2.0, 0.4])
    assert c.step(lean_left).qdot[1] > 0.0 and c.escape_side == -1
    # the path now leans right, the episode goes on: the side does not flip
    lean_right = base_tick([[0.35, 0.0, 0.0]], x_d=[2.0, -0.4])
    for _ in range(5):
        assert c.step(lean_right).qdot[1] > 0.0 and c.escape_side == -1
    c.step(base_tick([[-0.35, 0.0, 0.0]], x_d=[2.0, 0.0]))  # the path pulls away: episode ends
    assert not c.escaping
    # an ambiguous (symmetric) new episode keeps the last side ...
    head_on = base_tick([[0.35, 0.0, 0.0]], x_d=[2.0, 0.0])
    assert c.step(head_on).qdot[1] > 0.0 and c.escape_side == -1
    # ... a clear lean takes its own, and reset() goes back to +1
    c.step(base_tick([[-0.35, 0.0, 0.0]], x_d=[2.0, 0.0]))
    assert c.step(lean_right).qdot[1] < 0.0 and c.escape_side == 1
    c.reset()
    assert c.escape_side == 1 and not c.escaping


def test_escape_gain_is_validated_and_shown(backend):
    with pytest.raises(InvalidParameter, match="escape_gain"):
        ctrl(gain=-1.0)
    with pytest.raises(InvalidParameter, match="escape_gain"):
        ctrl(gain=float("nan"))
    assert "escape_gain=0.5" in repr(ctrl(gain=0.5))


@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    N=st.integers(1, 12),
    n=st.integers(2, 9),
    name=st.sampled_from(NSB),
    task=st.sampled_from(["position", "planar", "pose"]),
    weighted=st.booleans(),
    gain=st.floats(0.1, 3.0),
    closing=st.sampled_from([0.0, 0.5]),
)
def test_kernel_equals_reference_with_the_options_over_a_run(
    seed, N, n, name, task, weighted, gain, closing
):
    """Commands and the escape's state agree tick by tick while the robot moves."""
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    lim = Limits.unbounded(5.0, n)
    kw = {"escape_gain": gain, "closing_gain": closing}
    if weighted:
        kw["joint_weights"] = list(rng.uniform(0.2, 5.0, n))
    a, b = (
        make_controller(name, n=n, limits=lim, dt=0.01, task=task, jit=j, **kw)
        for j in (False, True)
    )
    x_d = rng.normal(size=3)
    xdot_d = rng.normal(size=6) * 0.2
    for i in range(8):
        inp = robot.tick(q, x_d=x_d + i * 0.01 * xdot_d[:3], rest_length=0.9, threshold=0.5)
        inp.xdot_d = xdot_d
        inp.t = 0.01 * i
        ca, cb = a.step(inp), b.step(inp)
        np.testing.assert_allclose(cb.qdot, ca.qdot, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(
            cb.diagnostics.qdot_o, ca.diagnostics.qdot_o, rtol=1e-8, atol=1e-10
        )
        np.testing.assert_allclose(b._escape, a._escape, rtol=1e-8, atol=1e-10)
        q = q + 0.01 * ca.qdot
