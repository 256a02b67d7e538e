"""Piecewise-linear trajectories: positions, velocities and the padded twist."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.sim.trajectory import PolylineTrajectory


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    P=st.integers(1, 6),
    D=st.integers(2, 3),
    loop=st.booleans(),
    start=st.floats(0.0, 2.0),
    t=st.floats(-1.0, 30.0),
)
def test_positions_velocities_and_twists_agree(seed, P, D, loop, start, t):
    rng = np.random.default_rng(seed)
    path = PolylineTrajectory(rng.normal(size=(P, D)), speed=0.4, start_time=start, loop=loop)
    x, v = path(t)
    x2, tw = path.pose_and_twist(t)
    np.testing.assert_array_equal(x2, x)
    np.testing.assert_array_equal(tw[:D], v)
    assert tw.shape == (6,) and not tw[D:].any()
    # continuity: a step of 1 ms moves the point by about speed * 1 ms at most
    x3, _ = path(t + 1e-3)
    assert np.linalg.norm(x3 - x) <= 0.4e-3 + 1e-9
    # fresh arrays: changing them does not change the path
    x[:] = 99.0
    tw[:] = 99.0
    np.testing.assert_array_equal(path.pose_and_twist(t)[0], x2)
    assert np.abs(path.pose_and_twist(t)[1]).max() < 99.0


def test_segment_speeds_and_ends():
    path = PolylineTrajectory(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]]), speed=0.5)
    assert path.end_time == 6.0
    np.testing.assert_allclose(path(1.0)[0], [0.5, 0.0])
    np.testing.assert_allclose(path(4.0)[1], [0.0, 0.5])
    np.testing.assert_allclose(path(10.0)[0], [1.0, 2.0])
    np.testing.assert_array_equal(path(10.0)[1], [0.0, 0.0])
