from __future__ import annotations

import numpy as np
import pytest
from control_helpers import LinearRobot, fd_jacobian, planar_chain, springs_on_backend
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import spring_task
from springskin.control.tasks import DENSE_MAX_N, _spring_indexed

seeds = st.integers(0, 2**32 - 1)


def spring_of(d, r, v, J, dense=True):
    """The springs on the backend the ``backend`` fixture chose (numpy: ``dense`` or not)."""
    return springs_on_backend(d, r, v, J, dense=dense)


@pytest.mark.usefixtures("backend")
@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 12), n=st.integers(1, 9), r=st.floats(0.1, 1.2))
def test_J_o_matches_finite_differences_linear_kinematics(seed, N, n, r):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    rest = np.full(N, r)
    _, d, v = robot.sensors(q)
    state = spring_of(d, rest, v, robot.B)
    fd = fd_jacobian(lambda qq: robot.sigma(qq, rest), q)
    np.testing.assert_allclose(state.J_o, fd, rtol=1e-5, atol=1e-7)
    assert state.sigma == robot.sigma(q, rest) or np.isclose(state.sigma, robot.sigma(q, rest))


@pytest.mark.usefixtures("backend")
@settings(max_examples=40, deadline=None)
@given(seed=seeds, n=st.integers(2, 6), s=st.floats(0.2, 1.0))
def test_J_o_matches_finite_differences_planar_chain(seed, n, s):
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.2, 0.5, n)
    q = rng.uniform(-1.0, 1.0, n)
    P, _ = planar_chain(q, lengths, s)
    p_o = P + rng.normal(size=(n, 3)) * 0.2
    rest = np.full(n, 0.4)

    def readings(qq):
        PP, JJ = planar_chain(qq, lengths, s)
        delta = p_o - PP
        d = np.linalg.norm(delta, axis=1)
        return d, delta / d[:, None], JJ

    def sigma(qq):
        d, _, _ = readings(qq)
        pen = np.minimum(d - rest, 0.0)
        return 0.5 * pen @ pen

    # the chain's own Jacobian first, then J_o built on it
    np.testing.assert_allclose(
        planar_chain(q, lengths, s)[1],
        fd_jacobian(lambda qq: planar_chain(qq, lengths, s)[0], q),
        atol=1e-7,
    )
    d, v, J = readings(q)
    state = spring_of(d, rest, v, J)
    np.testing.assert_allclose(state.J_o, fd_jacobian(sigma, q), rtol=1e-5, atol=1e-8)


def test_energy_values_and_inactive_state(backend):
    d = np.array([0.2, 0.5, 0.9, np.inf])
    r = np.full(4, 0.5)
    v = np.tile([1.0, 0.0, 0.0], (4, 1))
    J = np.tile(np.eye(3)[:, :2], (4, 1, 1))
    state = spring_of(d, r, v, J)
    np.testing.assert_allclose(state.energy, [0.5 * 0.3**2, 0.0, 0.0, 0.0])
    assert np.isclose(state.sigma, 0.045)
    np.testing.assert_array_equal(state.active, [True, True, False, False])
    assert state.count == 2 and not state.inactive
    # J_o = -(d - r) v^T J: sensor 0 pushes along -x in joint 0's direction
    np.testing.assert_allclose(state.J_o, [0.3, 0.0])

    none = spring_of(np.full(4, 2.0), r, v, J)
    assert none.inactive and none.sigma == 0.0 and not none.active.any()
    np.testing.assert_array_equal(none.J_o, np.zeros(2))
    np.testing.assert_array_equal(none.energy, np.zeros(4))


@settings(max_examples=50, deadline=None)
@given(seed=seeds, N=st.sampled_from([1, 5, 40, DENSE_MAX_N + 10, 600]), n=st.integers(1, 8))
def test_dense_and_indexed_evaluations_agree(seed, N, n):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.0, 1.0, N)
    d[rng.random(N) < 0.3] = np.inf
    r = rng.uniform(0.2, 0.6, N)
    v = rng.normal(size=(N, 3))
    J = rng.normal(size=(N, 3, n))
    dense = spring_task(d, r, v, J, dense=True)
    rd = r - d
    indexed = _spring_indexed(rd, rd >= 0, v, J)
    np.testing.assert_allclose(dense.J_o, indexed.J_o, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(dense.energy, indexed.energy, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(dense.active, indexed.active)
    assert np.isclose(dense.sigma, indexed.sigma, rtol=1e-12)
    assert dense.count == indexed.count


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_nonfinite_jacobian_of_a_compressed_sensor_is_dropped(backend):
    d = np.array([0.2, 0.3, 2.0])
    r = np.full(3, 0.5)
    v = np.tile([0.0, 1.0, 0.0], (3, 1))
    J = np.tile(np.eye(3), (3, 1, 1))
    J[1, 0, 0] = np.nan  # compressed, broken
    J[2, :, :] = np.inf  # not compressed: never read
    for dense in (True, False):
        state = spring_of(d, r, v, J, dense=dense)
        np.testing.assert_array_equal(state.dropped, [1])
        np.testing.assert_array_equal(state.active, [True, False, False])
        np.testing.assert_allclose(state.J_o, [0.0, 0.3, 0.0])
        assert np.isclose(state.sigma, 0.5 * 0.3**2)
