from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import DampedLeastSquares
from springskin.control.dls import _min_eig_sym3
from springskin.control.types import InvalidParameter

seeds = st.integers(0, 2**32 - 1)


def reference(dls, J, v):
    A = J @ J.T
    smin2 = np.linalg.eigvalsh(A)[0]
    mu2 = dls.damping2(smin2)
    return J.T @ np.linalg.solve(A + mu2 * np.eye(J.shape[0]), v)


@settings(max_examples=200, deadline=None)
@given(
    seed=seeds,
    m=st.sampled_from([2, 3, 6]),
    n=st.integers(1, 9),
    rank_drop=st.booleans(),
    scale=st.sampled_from([1.0, 0.05, 1e-3]),
    threshold=st.sampled_from([0.04, 0.5, math.inf]),
)
def test_closed_forms_match_numpy(seed, m, n, rank_drop, scale, threshold):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(m, n)) * scale
    if rank_drop and m > 1:
        J[-1] = J[0] * 0.5
    v = rng.normal(size=m)
    dls = DampedLeastSquares(0.04, threshold)
    got = dls.solve(J, v)
    want = reference(dls, J, v)
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9 * (1 + np.abs(want).max()))


@settings(max_examples=300)
@given(seed=seeds, scale=st.sampled_from([1.0, 1e-4, 1e4]), degenerate=st.sampled_from([0, 1, 2]))
def test_min_eigenvalue_closed_form(seed, scale, degenerate):
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(3, 3 - degenerate if degenerate < 2 else 1)) * scale
    A = B @ B.T
    got = _min_eig_sym3(A[0, 0], A[0, 1], A[0, 2], A[1, 1], A[1, 2], A[2, 2])
    want = np.linalg.eigvalsh(A)[0]
    # the trigonometric method loses half the digits at repeated eigenvalues: ~sqrt(ulp)
    assert abs(got - want) <= 1e-7 * np.abs(A).max()
    assert _min_eig_sym3(2.0, 0.0, 0.0, 2.0, 0.0, 2.0) == 2.0


def test_damping_rule():
    dls = DampedLeastSquares(damping=0.1, threshold=0.2)
    assert dls.damping2(0.2**2) == 0.0 and dls.damping2(1.0) == 0.0
    assert math.isclose(dls.damping2(0.0), 0.01)
    assert math.isclose(dls.damping2(0.1**2), (1 - 0.25) * 0.01)
    fixed = DampedLeastSquares(damping=0.1, threshold=math.inf)
    assert math.isclose(fixed.damping2(1e6), 0.01)


def test_exact_away_from_singularities_and_bounded_at_them():
    J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.5]])
    v = np.array([0.1, -0.2, 0.3])
    np.testing.assert_allclose(DampedLeastSquares().solve(J, v), np.linalg.solve(J, v))
    J_sing = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    out = DampedLeastSquares(0.04, 0.04).solve(J_sing, np.array([1.0, -1.0, 5.0]))
    assert np.all(np.isfinite(out)) and np.linalg.norm(out) < 1e-9  # unreachable directions
    zero = DampedLeastSquares().solve(np.zeros((2, 4)), np.ones(2))
    np.testing.assert_array_equal(zero, np.zeros(4))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_nonfinite_input_gives_nonfinite_output():
    J = np.eye(3)
    for m in (2, 3, 6):
        Jm = np.eye(m, 4)
        v = np.ones(m)
        v[0] = np.nan
        assert not np.isfinite(DampedLeastSquares().solve(Jm, v)).all()
        Jm[0, 0] = np.inf
        assert not np.isfinite(DampedLeastSquares().solve(Jm, np.ones(m))).all()
    assert np.isfinite(DampedLeastSquares().solve(J, np.ones(3))).all()


def test_clik_equals_solve_of_the_target():
    rng = np.random.default_rng(0)
    for m in (2, 3, 6):
        J, xdot, e = rng.normal(size=(m, 5)), rng.normal(size=m), rng.normal(size=m)
        dls = DampedLeastSquares()
        np.testing.assert_allclose(
            dls.clik(J, xdot, e, 2.0), dls.solve(J, xdot + 2.0 * e), rtol=1e-12
        )


def test_validation_and_repr():
    for bad in (0.0, -0.1, math.nan, "x"):
        with pytest.raises(InvalidParameter, match="dls_damping"):
            DampedLeastSquares(damping=bad)
        with pytest.raises(InvalidParameter, match="dls_threshold"):
            DampedLeastSquares(threshold=bad)
    assert repr(DampedLeastSquares(0.1, 0.2)) == "DampedLeastSquares(damping=0.1, threshold=0.2)"
