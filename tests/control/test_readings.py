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


def test_the_fast_path_never_takes_a_reading_the_rules_refuse():
    # every sensor enabled and every direction finite: the fast path's own guards must still
    # refuse a driver-flagged reading, a -inf distance and a NaN one
    f = np.full(3, 0.1)
    v = np.ones((3, 3))
    on = np.ones(3, bool)
    cases = [
        (np.array([0.5, 0.2, 0.3]), np.array([True, False, True])),  # flagged by the driver
        (np.array([0.5, -np.inf, 0.3]), on),  # -inf: too close to measure is no reading
        (np.array([0.5, np.nan, 0.3]), on),
    ]
    for d, valid in cases:
        d_eff, failed, d_min, margin, clean = ReadingClassifier(3)(d, v, valid, on, f)
        np.testing.assert_array_equal(failed, [False, True, False])
        np.testing.assert_array_equal(d_eff, [0.5, np.inf, 0.3])
        assert (d_min, margin, clean) == (0.3, 0.3 - 0.1, False)
    d = np.array([0.5, 0.2, 0.3])
    d_eff, failed, d_min, margin, clean = ReadingClassifier(3)(d, v, on, on, f)
    assert clean and d_eff is d and not failed.any() and d_min == 0.2


@settings(max_examples=60, deadline=None)
@given(seed=seeds, k=st.integers(1, 6), n=st.integers(1, 9))
def test_joint_sum_is_the_sum_of_the_rows(seed, k, n):
    from springskin.control.readings import joint_sum

    rng = np.random.default_rng(seed)
    vecs = rng.normal(size=(k, 3))
    jac = rng.normal(size=(k, 3, n))
    want = sum(vecs[i] @ jac[i] for i in range(k))
    np.testing.assert_allclose(joint_sum(vecs, jac), want, rtol=1e-12, atol=1e-12)


def test_nonfinite_rows_names_exactly_the_sensors_that_break_the_sum():
    from springskin.control.readings import nonfinite_rows

    vecs = np.ones((5, 3))
    jac = np.ones((5, 3, 4))
    vecs[1, 2] = np.inf  # its vector
    jac[3, 0, 2] = np.nan  # its Jacobian
    jac[4, 1, 0] = np.inf
    vecs[4, 1] = 0.0  # 0 * inf is NaN: still broken
    got = nonfinite_rows(vecs, jac)
    assert got.dtype == np.bool_
    np.testing.assert_array_equal(got, [False, True, False, True, True])
