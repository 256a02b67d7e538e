"""The compiled NSB kernels give the numpy reference's commands and diagnostics."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from control_helpers import LinearRobot
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import Limits, make_controller
from springskin.control import _kernels as kernels
from springskin.control.dls import DampedLeastSquares

seeds = st.integers(0, 2**32 - 1)
NSB = ("nsb-linear", "nsb-arctan", "nsb-crisp")
FIELDS = ("distance", "direction", "sensor_jac", "jac_g", "x", "x_d", "valid", "enabled")


def _pair(name, n, lim, task, **kw):
    return (
        make_controller(name, n=n, limits=lim, dt=0.01, task=task, jit=False, **kw),
        make_controller(name, n=n, limits=lim, dt=0.01, task=task, jit=True, **kw),
    )


def _assert_same(a, b):
    ca, cb = a.diagnostics, b.diagnostics
    np.testing.assert_allclose(b.qdot, a.qdot, rtol=1e-9, atol=1e-12)
    assert cb.limited == ca.limited
    for f in ("energy", "J_o", "qdot_o", "qdot_g", "task_error"):
        np.testing.assert_allclose(getattr(cb, f), getattr(ca, f), rtol=1e-9, atol=1e-12)
    for f in ("active", "failed"):
        np.testing.assert_array_equal(getattr(cb, f), getattr(ca, f))
    for f in ("sigma", "lam", "d_min"):
        np.testing.assert_allclose(getattr(cb, f), getattr(ca, f), rtol=1e-12, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(
    seed=seeds,
    N=st.integers(1, 40),
    n=st.integers(2, 9),
    name=st.sampled_from(NSB),
    task=st.sampled_from(["position", "planar", "pose"]),
    vmax=st.floats(0.01, 10.0),
    rest=st.floats(0.05, 1.5),
)
def test_kernel_equals_reference_on_clean_ticks(seed, N, n, name, task, vmax, rest):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    lim = Limits(np.full(n, vmax), q - rng.uniform(0, 0.5, n), q + rng.uniform(1e-3, 0.5, n))
    threshold = rng.uniform(0.1, 1.0, N)
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=rest, threshold=threshold)
    axis = rng.normal(size=3)
    inp.R_d = _rot(axis, rng.uniform(0, 3.0))
    inp.xdot_d = rng.normal(size=6) * 0.1
    a, b = _pair(name, n, lim, task)
    _assert_same(a.step(inp), b.step(inp))


def _broken_tick(seed, N, n, fields, bad, share, *, every_field):
    """Limits and a random tick of a LinearRobot with some entries of ``fields`` spoilt.

    A share of each field's entries becomes ``bad`` (False in a flag field); with
    ``every_field`` each field gets at least one.
    """
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    lim = Limits(np.full(n, 1.0), q - 0.5, q + 0.5)
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=0.8, threshold=0.5)
    for field in fields:
        arr = getattr(inp, field)
        mask = rng.random(arr.shape) < share
        if every_field:
            mask.flat[rng.integers(arr.size)] = True
        arr[mask] = False if arr.dtype == bool else bad
    return lim, inp


@settings(max_examples=200, deadline=None)
@given(
    seed=seeds,
    N=st.integers(1, 20),
    n=st.integers(2, 9),
    name=st.sampled_from(NSB),
    task=st.sampled_from(["position", "planar", "pose"]),
    fields=st.lists(st.sampled_from(FIELDS), min_size=1, max_size=4, unique=True),
    bad=st.sampled_from([np.nan, np.inf, -np.inf]),
    share=st.floats(0.01, 0.5),
)
def test_kernel_equals_reference_on_broken_ticks(seed, N, n, name, task, fields, bad, share):
    lim, inp = _broken_tick(seed, N, n, fields, bad, share, every_field=True)
    a, b = _pair(name, n, lim, task)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cb = b.step(inp)
    _assert_same(a.step(inp), cb)


def test_kernel_equals_reference_near_a_singularity():
    """Damped solutions (all three task sizes) agree where the damping rule is active."""
    rng = np.random.default_rng(3)
    n = 8
    lim = Limits.unbounded(1e6, n)
    for task in ("position", "planar", "pose"):
        for scale in (1e-1, 1e-3, 0.0):
            robot = LinearRobot.random(rng, 5, n)
            robot.G[1] = robot.G[0] + scale * rng.normal(size=n)  # two rows nearly equal
            q = rng.normal(size=n) * 0.1
            inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=0.8, threshold=0.5)
            a, b = _pair("nsb-linear", n, lim, task)
            _assert_same(a.step(inp), b.step(inp))


@settings(max_examples=200, deadline=None)
@given(seed=seeds, m=st.integers(1, 7), rank=st.integers(0, 7))
def test_jacobi_smallest_eigenvalue_matches_lapack(seed, m, rank):
    rng = np.random.default_rng(seed)
    B = rng.normal(size=(m, min(rank, m)))
    A = B @ B.T + np.diag(rng.uniform(0, 1e-6, m)) * (rng.random() < 0.5)
    low = kernels._min_eig_jacobi(A)
    assert low == pytest.approx(np.linalg.eigvalsh(A)[0], abs=1e-12 * max(1.0, np.abs(A).max()))


@settings(max_examples=200, deadline=None)
@given(seed=seeds, m=st.integers(1, 7))
def test_lu_solve_matches_numpy(seed, m):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(m, m))
    v = rng.normal(size=m)
    np.testing.assert_allclose(
        kernels._solve_lu(A, v), np.linalg.solve(A, v), rtol=1e-8, atol=1e-10
    )
    assert np.isnan(kernels._solve_lu(np.zeros((m, m)), v)).all()


@settings(max_examples=150, deadline=None)
@given(seed=seeds, m=st.sampled_from([2, 3, 6]), n=st.integers(1, 9), rank=st.integers(0, 6))
def test_dls_kernel_matches_the_solver(seed, m, n, rank):
    rng = np.random.default_rng(seed)
    J = rng.normal(size=(m, min(rank, m))) @ rng.normal(size=(min(rank, m), n))
    v = rng.normal(size=m)
    dls = DampedLeastSquares(damping=0.05, threshold=0.1)
    ref = dls.solve(J, v)
    got = kernels._dls(J, v, 0.05**2, 1.0 / 0.1**2)
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-9)


@settings(max_examples=150, deadline=None)
@given(
    seed=seeds,
    N=st.integers(1, 30),
    n=st.integers(2, 9),
    task=st.sampled_from(["position", "planar", "pose"]),
    fields=st.lists(st.sampled_from(FIELDS), max_size=3, unique=True),
    bad=st.sampled_from([np.nan, np.inf, -np.inf]),
    rho_0=st.sampled_from([None, 0.6]),
)
def test_apf_on_the_compiled_springs_equals_the_reference(seed, N, n, task, fields, bad, rho_0):
    """The skeleton's compiled readings and springs change no APF command, clean or broken."""
    lim, inp = _broken_tick(seed, N, n, fields, bad, 0.2, every_field=False)
    kw = {} if rho_0 is None else {"rho_0": rho_0}
    a, b = _pair("apf", n, lim, task, **kw)
    assert b.jit and not a.jit
    _assert_same(a.step(inp), b.step(inp))


def test_controllers_switch_between_kernel_and_reference(monkeypatch):
    lim = Limits.unbounded(1.0, 3)
    for name in ("apf", "nsb-arctan"):
        assert make_controller(name, n=3, limits=lim, dt=0.01, jit=True).jit
        assert not make_controller(name, n=3, limits=lim, dt=0.01, jit=False).jit
    assert make_controller("nsb-linear", n=3, limits=lim, dt=0.01, jit=True).jit
    assert not make_controller("nsb-linear", n=3, limits=lim, dt=0.01, jit=False).jit
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "1")
    assert not make_controller("nsb-linear", n=3, limits=lim, dt=0.01).jit
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "0")
    assert make_controller("nsb-linear", n=3, limits=lim, dt=0.01).jit
    with pytest.raises(Exception, match="jit"):
        make_controller("nsb-linear", n=3, limits=lim, dt=0.01, jit="yes")


def _rot(axis: np.ndarray, angle: float) -> np.ndarray:
    u = axis / np.linalg.norm(axis)
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


class _Wrapped:
    """A user-defined combination function: the controller then runs the numpy step."""

    name = "wrapped"

    def __init__(self, inner):
        self.inner = inner

    def __call__(self, margin):
        return self.inner(margin)


@settings(max_examples=100, deadline=None)
@given(seed=seeds, N=st.integers(1, 30), n=st.integers(2, 9), which=st.integers(0, 2))
def test_custom_combinations_run_the_reference_with_the_same_result(seed, N, n, which):
    from springskin.control import ArctanCombination, CrispCombination, LinearCombination
    from springskin.control.nsb import NSBController

    comb = (CrispCombination(), ArctanCombination(40.0), LinearCombination(0.05))[which]
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    lim = Limits(np.full(n, 1.0), q - 0.5, q + 0.5)
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=0.8, threshold=0.5)
    fused = NSBController(n, lim, 0.01, comb, jit=True)
    custom = NSBController(n, lim, 0.01, _Wrapped(comb), jit=True)
    assert fused.jit and not custom.jit
    _assert_same(custom.step(inp), fused.step(inp))


@settings(max_examples=300, deadline=None)
@given(
    margin=st.one_of(st.floats(-1.0, 1.0), st.sampled_from([np.nan, np.inf, -np.inf, 0.0])),
    K=st.floats(0.1, 500.0),
    eps=st.floats(1e-3, 0.5),
)
def test_combination_kernel_equals_the_classes(margin, K, eps):
    from springskin.control import ArctanCombination, CrispCombination, LinearCombination

    assert kernels.combination(0, 0.0, margin) == CrispCombination()(margin)
    assert kernels.combination(1, K, margin) == ArctanCombination(K)(margin)
    assert kernels.combination(2, eps, margin) == LinearCombination(eps)(margin)


def test_kernel_readings_are_the_kernels_fields_in_order():
    """The one place that builds the kernels' readings tuple follows READINGS."""
    from springskin.control.skeleton import kernel_readings

    robot = LinearRobot.random(np.random.default_rng(0), 4, 3)
    inp = robot.tick(np.zeros(3), x_d=np.ones(3), rest_length=0.8, threshold=0.5)
    got = kernel_readings(inp)
    assert len(got) == len(kernels.READINGS)
    for field, value in zip(kernels.READINGS, got, strict=True):
        assert value is getattr(inp, field), field


def _constants_of(draw_floats, ints, n, rows):
    """An NSBConstants with the given scalars (floats, then comb_code, task, weighted) and rows."""
    floats = iter(draw_floats)
    values = {}
    for f in kernels.NSB_SCALARS:
        if f == "comb_code":
            values[f] = ints[0]
        elif f == "task":
            values[f] = ints[1]
        elif f == "weighted":
            values[f] = ints[2] % 2 == 1
        else:
            values[f] = next(floats)
    for i, f in enumerate(kernels.NSB_ROWS):
        values[f] = rows[i * n : (i + 1) * n]
    return kernels.NSBConstants(**values)


def _assert_fields_equal(got, want):
    assert type(got).__name__ == "NSBConstants"
    for f in kernels.NSBConstants._fields:
        a, b = getattr(got, f), getattr(want, f)
        if f in kernels.NSB_ROWS:
            np.testing.assert_array_equal(a, b, err_msg=f)
        else:
            kinds = np.asarray(a).dtype.kind, np.asarray(b).dtype.kind  # float, int or bool
            assert a == b and kinds[0] == kinds[1], (f, a, b)


finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(
    st.integers(1, 10).flatmap(
        lambda n: st.tuples(
            st.just(n),
            st.lists(finite, min_size=9, max_size=9),
            st.tuples(st.integers(0, 2), st.sampled_from([2, 3, 6]), st.integers(0, 1)),
            st.lists(finite, min_size=4 * n, max_size=4 * n),
        )
    )
)
@settings(max_examples=60, deadline=None)
def test_packed_constants_unpack_to_every_field(case):
    """pack_nsb then the compiled unpack_nsb gives every field of NSBConstants back."""
    n, floats, ints, rows = case
    c = _constants_of(floats, ints, n, np.array(rows, dtype=np.float64))
    packed = kernels.pack_nsb(c)
    assert packed.shape == (len(kernels.NSB_SCALARS) + len(kernels.NSB_ROWS) * n,)
    assert not packed.flags.writeable
    _assert_fields_equal(kernels.unpack_nsb(packed), c)


def test_every_field_lands_in_its_own_place():
    """Distinct values in every field: a field read at another's offset would show."""
    n = 3
    k = len(kernels.NSB_SCALARS)
    c = _constants_of(
        [float(10 + i) for i in range(k)], (1, 6, 1), n, np.arange(100.0, 100.0 + 4 * n)
    )
    got = kernels.unpack_nsb(kernels.pack_nsb(c))
    _assert_fields_equal(got, c)
    # the layout is the field order: scalars at their index, then the rows of n each
    packed = kernels.pack_nsb(c)
    for i, f in enumerate(kernels.NSB_SCALARS):
        assert packed[i] == float(getattr(c, f)), f
    for i, f in enumerate(kernels.NSB_ROWS):
        np.testing.assert_array_equal(packed[k + i * n : k + (i + 1) * n], getattr(c, f))


def test_the_packed_layout_follows_the_field_list():
    """The scalars and rows split NSBConstants' fields in order, and unpack_nsb builds each field
    by name: a field added, removed or moved is packed and unpacked from the same list."""
    import inspect
    import re

    fields = kernels.NSBConstants._fields
    assert kernels.NSB_SCALARS + kernels.NSB_ROWS == fields  # rows last, as pack_nsb lays out
    assert set(kernels.NSB_ROWS) == {"path_scale", "lo_dt", "hi_dt", "inv_vmax"}
    src = inspect.getsource(kernels.unpack_nsb.py_func)
    built = re.findall(r"^\s+(\w+)=", src, flags=re.MULTILINE)
    assert sorted(built) == sorted(fields)
    for f in kernels.NSB_SCALARS:  # each position is derived from the field order
        assert getattr(kernels, "_" + f.upper()) == kernels.NSB_SCALARS.index(f), f
    for f in kernels.NSB_ROWS:
        assert getattr(kernels, "_" + f.upper()) == kernels.NSB_ROWS.index(f), f


@pytest.mark.parametrize("weights", [None, (1.0, 4.0, 1.0, 2.0, 1.0)])
def test_a_controllers_packed_constants_are_its_constants(weights):
    """The array the NSB controller hands its kernel unpacks to the constants it made."""
    from springskin.control import ArctanCombination
    from springskin.control.nsb import NSBController

    lim = Limits(np.full(5, 1.5), np.full(5, -2.0), np.linspace(1.0, 2.0, 5))
    ctrl = NSBController(
        5, lim, 0.01, ArctanCombination(3.0), joint_weights=weights, escape_gain=0.3, jit=True
    )
    if not ctrl.jit:
        pytest.skip("kernels switched off")
    got = kernels.unpack_nsb(ctrl._consts)
    _assert_fields_equal(got, ctrl._constants)
    assert got.weighted is (weights is not None)
