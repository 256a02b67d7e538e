from __future__ import annotations

import math

import numpy as np
import pytest
from control_helpers import on_backend
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import (
    ArctanCombination,
    CrispCombination,
    LinearCombination,
    combination_margin,
)
from springskin.control.types import InvalidParameter

margins = st.floats(-5.0, 5.0, allow_nan=False)
ks = st.floats(0.1, 500.0)
epss = st.floats(1e-3, 1.0)


#: The properties hold on both backends: the classes, and the compiled formulas by code.
pytestmark = pytest.mark.usefixtures("backend")


def functions(K, eps):
    return [
        on_backend(c) for c in (CrispCombination(), ArctanCombination(K), LinearCombination(eps))
    ]


@settings(max_examples=300)
@given(a=margins, b=margins, K=ks, eps=epss)
def test_values_in_unit_interval_and_non_increasing(a, b, K, eps):
    lo, hi = min(a, b), max(a, b)
    for lam in functions(K, eps):
        assert 0.0 <= lam(lo) <= 1.0 and 0.0 <= lam(hi) <= 1.0
        assert lam(hi) <= lam(lo)


@settings(max_examples=200)
@given(m=margins, K=ks, eps=epss)
def test_arctan_and_linear_are_continuous(m, K, eps):
    h = 1e-9
    for lam, slope in (
        (on_backend(ArctanCombination(K)), K / math.pi),
        (on_backend(LinearCombination(eps)), 1 / (2 * eps)),
    ):
        assert abs(lam(m + h) - lam(m - h)) <= 2 * h * slope * (1 + 1e-6) + 1e-15


@given(K=ks, eps=epss)
def test_half_at_threshold_and_crisp_jump(K, eps):
    assert on_backend(ArctanCombination(K))(0.0) == 0.5
    assert on_backend(LinearCombination(eps))(0.0) == 0.5
    crisp = on_backend(CrispCombination())
    assert crisp(-1e-12) == 1.0 and crisp(0.0) == 0.0 and crisp(1e-12) == 0.0


@given(eps=epss)
def test_linear_ramp_ends(eps):
    lam = on_backend(LinearCombination(eps))
    assert lam(-eps) == 1.0 and lam(eps) == 0.0
    assert lam(-eps * 1.01) == 1.0 and lam(eps * 1.01) == 0.0
    assert math.isclose(lam(eps / 2), 0.25)


def test_nothing_seen_gives_zero_for_all_and_matches_thesis_formula():
    for lam in functions(50.0, 0.08):
        assert lam(math.inf) == 0.0
        assert lam(-math.inf) == 1.0
    # the thesis's lambda(d) with d = min d_k, equal thresholds f
    f, K, eps = 0.4, 50.0, 0.08
    crisp, arctan, linear = functions(K, eps)
    for d in np.linspace(0.0, 1.0, 101):
        assert math.isclose(arctan(d - f), math.atan(-K * (d - f)) / math.pi + 0.5)
        thesis = 1.0 if d < f - eps else (0.0 if d > f + eps else -(d - f - eps) / (2 * eps))
        assert math.isclose(linear(d - f), thesis, abs_tol=1e-12)
        assert crisp(d - f) == (1.0 if d < f else 0.0)
    for lam in functions(K, eps):
        assert lam(math.nan) == 1.0  # a NaN margin errs on the side of avoidance


def test_margin_uses_per_sensor_thresholds_and_ignores_unseen():
    d = np.array([0.5, 0.6, np.inf])
    f = np.array([0.2, 0.65, 5.0])
    assert math.isclose(combination_margin(d, f), -0.05)
    assert combination_margin(np.full(3, np.inf), f) == math.inf
    assert combination_margin(np.zeros(0), np.zeros(0)) == math.inf
    # equal thresholds: m = min d - f
    assert math.isclose(combination_margin(d, np.full(3, 0.4)), 0.5 - 0.4)


def test_parameters_validated_and_repr():
    for bad in (0.0, -1.0, math.nan, math.inf, "2", True):
        with pytest.raises(InvalidParameter, match="K"):
            ArctanCombination(bad)
        with pytest.raises(InvalidParameter, match="eps"):
            LinearCombination(bad)
    assert repr(ArctanCombination(20.0)) == "ArctanCombination(K=20.0)"
    assert repr(LinearCombination(0.05)) == "LinearCombination(eps=0.05)"
    assert repr(CrispCombination()) == "CrispCombination()"


def test_each_built_in_function_names_its_formula():
    from springskin.control.combination import ARCTAN, CRISP, LINEAR, combination_value

    cases = ((CrispCombination(), CRISP, 0.0), (ArctanCombination(20.0), ARCTAN, 20.0))
    for comb, code, param in (*cases, (LinearCombination(0.05), LINEAR, 0.05)):
        assert (comb.code, comb.param) == (code, param)
        for m in (-0.1, -0.02, 0.0, 0.03, 0.2, math.nan):
            assert combination_value(code, param, m) == comb(m)


def test_the_defaults_are_the_documented_ones():
    # eps = 0.08 m is the thesis's linear combination (case 5) and K = 50 1/m the arctan
    # steepness of docs/your-robot.md; a user relying on the defaults gets these, so changing
    # one is an API change
    assert LinearCombination().eps == 0.08
    assert ArctanCombination().K == 50.0
    assert LinearCombination()(0.04) == pytest.approx(0.25)
    assert ArctanCombination()(0.0) == 0.5
