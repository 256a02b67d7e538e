from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import Limits, SafetyEnvelope
from springskin.control.types import InvalidParameter

seeds = st.integers(0, 2**32 - 1)


def random_limits(rng, n, unbounded_share=0.2):
    lo = rng.uniform(-3, 0, n)
    hi = lo + rng.uniform(0.01, 4, n)
    free = rng.random(n) < unbounded_share
    lo[free], hi[free] = -np.inf, np.inf
    return Limits(rng.uniform(0.1, 3, n), lo, hi)


def check_envelope(env, qdot, q, out, limited):
    lim = env.limits
    assert out.shape == qdot.shape and np.all(np.isfinite(out))
    assert np.all(np.abs(out) <= lim.qdot_max)
    if limited and limited.startswith("zeroed"):
        np.testing.assert_array_equal(out, 0.0)
        return
    q_next = q + out * env.dt
    tol = 1e-9 * (1 + np.abs(q))
    inside = (q >= lim.q_min) & (q <= lim.q_max)
    assert np.all(q_next[inside] >= lim.q_min[inside] - tol[inside])
    assert np.all(q_next[inside] <= lim.q_max[inside] + tol[inside])
    below, above = q < lim.q_min, q > lim.q_max
    assert np.all(out[below] >= 0) and np.all(out[above] <= 0)  # only back toward the range
    assert np.all(q_next[below] <= lim.q_max[below] + tol[below])
    assert np.all(q_next[above] >= lim.q_min[above] - tol[above])
    if limited is None:
        np.testing.assert_array_equal(out, qdot)
    if limited == "velocity":  # direction kept
        scale = out @ qdot / (qdot @ qdot)
        np.testing.assert_allclose(out, scale * qdot, rtol=1e-12, atol=1e-15)
        assert 0 < scale < 1


@settings(max_examples=400, deadline=None)
@given(
    seed=seeds,
    n=st.sampled_from([1, 3, 8, 16, 17, 30]),
    speed=st.sampled_from([0.01, 1.0, 100.0]),
    dt=st.sampled_from([1e-3, 1e-2, 0.1]),
    outside=st.booleans(),
)
def test_limits_hold_for_random_commands(seed, n, speed, dt, outside):
    rng = np.random.default_rng(seed)
    lim = random_limits(rng, n)
    env = SafetyEnvelope(lim, dt)
    span = np.where(np.isfinite(lim.q_max - lim.q_min), lim.q_max - lim.q_min, 4.0)
    base = np.where(np.isfinite(lim.q_min), lim.q_min, -2.0)
    q = base + rng.uniform(-0.3 if outside else 0, 1.3 if outside else 1, n) * span
    near = rng.random(n) < 0.3
    q[near] = np.where(rng.random(near.sum()) < 0.5, lim.q_min[near], lim.q_max[near])
    q = np.where(np.isfinite(q), q, 0.0)
    qdot = rng.normal(size=n) * speed
    out, limited = env.apply(qdot, q)
    check_envelope(env, qdot, q, out, limited)
    assert limited in (None, "velocity", "position", "velocity+position")
    # the two implementations agree
    array_out, array_limited = env._apply_array(qdot, q)
    scalar_out, scalar_limited = env._apply_scalar(qdot, q)
    np.testing.assert_array_equal(array_out, scalar_out)
    assert array_limited == scalar_limited == limited


def test_reasons_and_order():
    lim = Limits(np.array([1.0, 1.0]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    env = SafetyEnvelope(lim, 0.1)
    out, why = env.apply(np.array([0.5, -0.5]), np.zeros(2))
    assert why is None and np.array_equal(out, [0.5, -0.5])
    out, why = env.apply(np.array([4.0, 1.0]), np.zeros(2))
    assert why == "velocity" and np.allclose(out, [1.0, 0.25])
    # joint 0 is 0.05 from its limit: clamp to 0.5, then no scaling needed
    out, why = env.apply(np.array([0.8, 0.1]), np.array([0.95, 0.0]))
    assert why == "position" and np.allclose(out, [0.5, 0.1])
    # position clamp first (joint 0 to 0.5), then the scale for joint 1 (3 -> 1)
    out, why = env.apply(np.array([2.0, 3.0]), np.array([0.95, 0.0]))
    assert why == "velocity+position" and np.allclose(out, [0.5 / 3, 1.0])
    # outside the range: may not go further out, may come back
    out, why = env.apply(np.array([0.3, -0.3]), np.array([1.2, -1.5]))
    assert why == "position" and np.array_equal(out, [0.0, 0.0])
    out, why = env.apply(np.array([-0.3, 0.3]), np.array([1.2, -1.5]))
    assert why is None and np.array_equal(out, [-0.3, 0.3])


@pytest.mark.parametrize("n", [3, 20])
def test_nonfinite_commands_are_zeroed(n):
    env = SafetyEnvelope(Limits.unbounded(1.0, n), 0.01)
    for bad in (np.nan, np.inf, -np.inf):
        qdot = np.full(n, 0.1)
        qdot[1] = bad
        out, why = env.apply(qdot, np.zeros(n))
        assert why == "zeroed: non-finite command" and np.array_equal(out, np.zeros(n))
        q = np.zeros(n)
        q[2] = bad
        out, why = env.apply(np.full(n, 0.1), q)
        assert why == "zeroed: non-finite joint position" and np.array_equal(out, np.zeros(n))


def test_output_is_a_new_array():
    env = SafetyEnvelope(Limits.unbounded(1.0, 3), 0.01)
    qdot = np.array([0.1, 0.2, 0.3])
    out, _ = env.apply(qdot, np.zeros(3))
    assert out is not qdot
    out[0] = 5.0
    assert qdot[0] == 0.1


def test_limits_validation():
    ok = dict(qdot_max=[1.0, 1.0], q_min=[-1.0, -np.inf], q_max=[1.0, np.inf])
    Limits(**ok)
    cases = [
        (dict(ok, qdot_max=[1.0, 0.0]), "qdot_max"),
        (dict(ok, qdot_max=[1.0, np.inf]), "qdot_max"),
        (dict(ok, qdot_max=[1.0, np.nan]), "qdot_max"),
        (dict(ok, q_min=[1.0, 0.0]), "q_min < q_max"),
        (dict(ok, q_min=[np.nan, 0.0]), "NaN"),
        (dict(ok, q_max=[1.0, 2.0, 3.0]), "equal shape"),
        (dict(ok, q_min=[[1.0, 0.0]]), "1-D"),
        (dict(ok, q_min=["a", 0.0]), "q_min"),
    ]
    for kwargs, match in cases:
        with pytest.raises(InvalidParameter, match=match):
            Limits(**kwargs)
    lim = Limits(**ok)
    with pytest.raises(ValueError):
        lim.qdot_max[0] = 3.0  # read-only
    assert lim == Limits(**ok) and hash(lim) == hash(Limits(**ok))
    assert "qdot_max=[1.0, 1.0]" in repr(lim)
    with pytest.raises(InvalidParameter, match="dt"):
        SafetyEnvelope(lim, 0.0)
    with pytest.raises(InvalidParameter, match="limits"):
        SafetyEnvelope("nope", 0.1)
    assert Limits.unbounded(2.0, 3).n == 3 and math.isinf(Limits.unbounded(2.0, 3).q_max[0])
