from __future__ import annotations

import numpy as np
import pytest

from springskin.control import chattering, total_variation
from springskin.control.types import InvalidParameter


def test_ramp_scores_low_and_bang_bang_high():
    dt = 0.001
    t = np.arange(0, 2.0, dt)
    ramp = np.stack([t / t[-1], -0.5 * t / t[-1]], axis=1)
    bang = np.stack([np.where(np.arange(t.size) % 2, 1.0, -1.0), np.zeros(t.size)], axis=1)
    low, high = chattering(ramp, dt), chattering(bang, dt)
    assert high > 10 * low
    assert np.isclose(low, 1.5 / 2.0, rtol=1e-3)  # total change 1 + 0.5 over 2 s
    assert np.isclose(high, 2.0 / dt)  # |dv| = 2 every tick


def test_units_do_not_depend_on_duration_or_shape():
    dt = 0.01
    pattern = np.sin(np.linspace(0, 2 * np.pi, 200))
    once, twice = chattering(pattern, dt), chattering(np.tile(pattern, 2), dt)
    assert np.isclose(once, twice, rtol=0.02)
    assert np.isclose(chattering(pattern, dt), chattering(pattern[:, None], dt))
    # per second: half the sampling time doubles the rate of the same per-sample steps
    assert np.isclose(chattering(pattern, dt / 2), 2 * once)


def test_total_variation_and_edge_cases():
    np.testing.assert_allclose(total_variation(np.array([[0, 0], [1, -1], [0, 1]])), [2, 3])
    np.testing.assert_array_equal(total_variation(np.zeros((1, 3))), np.zeros(3))
    assert chattering(np.zeros((1, 4)), 0.01) == 0.0
    assert chattering(np.ones((50, 4)), 0.01) == 0.0
    with pytest.raises(InvalidParameter, match="dt"):
        chattering(np.zeros((3, 2)), 0.0)
    with pytest.raises(InvalidParameter, match="qdot"):
        chattering(np.zeros((3, 2, 2)), 0.01)
