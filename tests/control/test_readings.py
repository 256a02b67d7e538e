from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control.readings import ReadingClassifier, classify_readings

seeds = st.integers(0, 2**32 - 1)


def test_classification_rules():
    inf, nan = np.inf, np.nan
    d = np.array([0.5, inf, nan, -inf, 0.2, 0.3, inf, 0.4])
    v = np.ones((8, 3))
    v[5] = [nan, 0, 0]  # finite distance, broken direction: failed
    v[6] = [inf, 0, 0]  # nothing seen: direction ignored
    valid = np.array([True, True, True, True, False, True, True, True])
    enabled = np.array([True, True, True, True, True, True, True, False])
    d_eff, failed = classify_readings(d, v, valid, enabled)
    np.testing.assert_array_equal(failed, [False, False, True, True, True, True, False, False])
    np.testing.assert_array_equal(d_eff, [0.5, inf, inf, inf, inf, inf, inf, inf])


@settings(max_examples=200, deadline=None)
@given(seed=seeds, N=st.integers(0, 40), dirty=st.booleans())
def test_fast_path_agrees_with_the_general_rules(seed, N, dirty):
    rng = np.random.default_rng(seed)
    d = rng.uniform(0, 2, N)
    d[rng.random(N) < 0.3] = np.inf
    v = rng.normal(size=(N, 3))
    f = rng.uniform(0, 1, N)
    valid, enabled = np.ones(N, bool), np.ones(N, bool)
    if dirty and N:
        d[rng.random(N) < 0.2] = np.nan
        v[rng.random((N, 3)) < 0.05] = np.inf
        valid = rng.random(N) < 0.8
        enabled = rng.random(N) < 0.8
    with np.errstate(invalid="ignore"):
        d_eff, failed, d_min, margin, clean = ReadingClassifier(N)(d, v, valid, enabled, f)
        want_d, want_failed = classify_readings(d, v, valid, enabled)
    np.testing.assert_array_equal(d_eff, want_d)
    np.testing.assert_array_equal(failed, want_failed)
    assert d_min == (want_d.min() if N else np.inf)
    assert margin == ((want_d - f).min() if N else np.inf)
    if not dirty:
        assert clean and d_eff is d
