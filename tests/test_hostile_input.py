"""Hostile input to SkinController.step: a SpringskinError naming the argument, or a command
that is finite and within the joint speed limits, whatever the arrays hold (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from springskin import SkinController, Target
from springskin.errors import SpringskinError

N = 8
Q0 = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.5, 0.0])


@pytest.fixture(scope="module")
def ctl() -> SkinController:
    c = SkinController("youbot", skin="base8", task="position")
    c.prepare(Q0)
    return c


floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=64),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e300, -1e300, np.nan, np.inf, -np.inf]),
)


def arrays(shape):
    """Arrays of the right shape and dtype, of another shape, of another dtype, or not arrays."""
    good = hnp.arrays(np.float64, shape, elements=floats)
    other_shape = hnp.arrays(np.float64, hnp.array_shapes(max_dims=3, max_side=10), elements=floats)
    other_dtype = st.one_of(
        hnp.arrays(np.float32, shape, elements=st.floats(width=32)),
        hnp.arrays(np.int64, shape, elements=st.integers(-10, 10)),
        hnp.arrays(np.dtype("U3"), shape, elements=st.text(alphabet="ab1.-", max_size=3)),
        hnp.arrays(np.bool_, shape),
        hnp.arrays(np.complex128, shape),
    )
    junk = st.one_of(st.none(), st.text(max_size=5), st.integers(), st.lists(floats, max_size=9))
    return st.one_of(good, good, other_shape, other_dtype, junk)


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    distance=arrays((N,)),
    direction=arrays((N, 3)),
    valid=st.one_of(hnp.arrays(np.bool_, (N,)), arrays((N,))),
    target=arrays((3,)),
    twist=st.one_of(st.none(), arrays((6,))),
    R=st.one_of(st.none(), arrays((3, 3))),
)
def test_any_input_gives_a_named_error_or_a_bounded_finite_command(
    ctl, distance, direction, valid, target, twist, R
) -> None:
    try:
        cmd = ctl.step(distance, direction, valid, Target(target, twist, R))
    except SpringskinError as err:
        msg = str(err)
        assert any(name in msg for name in ("distance", "direction", "valid", "target")), msg
        return
    qdot = cmd.qdot
    assert qdot.shape == (ctl.n,)
    assert np.all(np.isfinite(qdot))
    assert np.all(np.abs(qdot) <= np.asarray(ctl.limits.qdot_max) * (1 + 1e-9))
    q_next = Q0 + qdot * ctl.dt  # and the next tick stays within the joint ranges
    lo, hi = ctl.kin.info.q_min, ctl.kin.info.q_max
    assert np.all((q_next >= lo - 1e-12) & (q_next <= hi + 1e-12))


def test_the_two_inputs_that_reached_numba_are_named(ctl) -> None:
    direction_1d = np.ones(N)
    with pytest.raises(SpringskinError, match="direction"):
        ctl.step(np.full(N, np.inf), direction_1d, np.ones(N, bool), np.array([0.4, 0, 0.4]))
    strings = np.array(["far"] * N)
    with pytest.raises(SpringskinError, match="distance"):
        ctl.step(strings, np.tile([1.0, 0, 0], (N, 1)), np.ones(N, bool), np.array([0.4, 0, 0.4]))
