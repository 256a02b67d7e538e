from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from peers_helpers import PointScene, damped_clik, qp, random_tick, tick, unit_rows, wide

from springskin.control import (
    DampedLeastSquares,
    InvalidParameter,
    Limits,
    make_controller,
    spring_task,
)
from springskin.errors import InvalidName, SpringskinError
from springskin.peers import MIN_DAMPER_SPAN, QPDamperController, qp_damper_available

pytestmark = pytest.mark.skipif(not qp_damper_available(), reason="daqp is not installed")

seeds = st.integers(0, 2**32 - 1)
tasks = st.sampled_from(["position", "pose", "planar"])


def damper_bound(inp, index, xi=0.5, d_s=None, d_i=None, fraction=1.0):
    d = inp.distance[index]
    ds = inp.threshold[index] * fraction if d_s is None else d_s
    di = inp.rest_length[index] if d_i is None else d_i
    return xi * (d - ds) / np.maximum(di - ds, MIN_DAMPER_SPAN)


# -- the QP without obstacles is the damped CLIK -----------------------------------------------
@settings(max_examples=60, deadline=None)
@given(seed=seeds, n=st.integers(2, 9), task=tasks, mu=st.sampled_from([1e-4, 1e-3, 1e-2]))
def test_no_sensor_in_range_gives_the_damped_clik(seed, n, task, mu):
    rng = np.random.default_rng(seed)
    inp = random_tick(rng, 5, n)
    inp.distance[:] = np.inf
    ctrl = qp(n, task=task, mu=mu, gamma_g=1.5)
    cmd = ctrl.step(inp)
    want = damped_clik(inp, task, 1.5, mu)
    assert np.allclose(cmd.qdot, want, rtol=1e-6, atol=1e-8 * (1 + np.abs(want).max()))
    dls = DampedLeastSquares(damping=np.sqrt(mu), threshold=np.inf)
    e, J, xdot = ctrl.task.evaluate(inp)
    assert np.allclose(cmd.qdot, dls.clik(J, xdot, e, 1.5), rtol=1e-6, atol=1e-8)
    diag = cmd.diagnostics
    assert diag.lam == 0.0 and diag.limited is None and diag.sigma == 0.0
    assert diag.qdot_o is cmd.qdot and diag.qdot_g is cmd.qdot


def test_a_met_task_without_obstacles_gives_zero():
    rng = np.random.default_rng(1)
    inp = random_tick(rng, 4, 6)
    inp.distance[:] = np.inf
    inp.x_d[:] = inp.x
    inp.xdot_d[:] = 0.0
    assert np.abs(qp(6, task="pose").step(inp).qdot).max() < 1e-12


# -- the damper constraints ----------------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(seed=seeds, N=st.integers(1, 12), n=st.integers(2, 9), task=tasks)
def test_approach_speed_constraint_holds_at_the_solution(seed, N, n, task):
    rng = np.random.default_rng(seed)
    inp = random_tick(rng, N, n, near=0.7)
    lim = Limits.unbounded(np.full(n, 2.0))
    ctrl = qp(n, lim, task=task)
    prob = ctrl.build(inp)
    cmd = ctrl.step(inp)
    # the rows are v_k^T J_sk and the bounds xi (d_k - d_s) / (d_i - d_s), d_s = f_k
    index = np.flatnonzero(inp.distance <= inp.rest_length)
    assert np.array_equal(prob.sensors, index)
    G = np.einsum("ki,kij->kj", inp.direction[index], inp.sensor_jac[index])
    assert np.allclose(prob.G, G) and np.allclose(prob.h, damper_bound(inp, index))
    approach = G @ cmd.qdot
    h = prob.h
    if cmd.diagnostics.limited is not None and cmd.diagnostics.limited.startswith("relaxed"):
        h = np.maximum(h, 0.0)
    assert (approach <= h + 1e-7).all()
    assert (np.abs(cmd.qdot) <= 2.0).all()
    # lam says whether a damper constraint is active
    tight = np.isclose(approach, h, atol=1e-7) if index.size else np.zeros(0, bool)
    if cmd.diagnostics.lam == 1.0:
        assert tight.any()


def test_a_sensor_inside_the_stopping_distance_moves_away():
    n = 3
    J = np.zeros((1, 3, n))
    J[0, 0, 0] = 1.0  # sensor moves with joint 0 along x
    inp = tick(
        q=np.zeros(n),
        sensor_jac=J,
        distance=np.array([0.01]),
        direction=np.array([[1.0, 0.0, 0.0]]),  # obstacle in +x
        jac_g=np.eye(6, n),
        x_d=np.array([1.0, 0.0, 0.0]),  # the task pulls toward the obstacle
        rest_length=0.5,
        threshold=0.2,
    )
    cmd = qp(n, d_s=0.05, xi=0.4).step(inp)
    bound = 0.4 * (0.01 - 0.05) / (0.5 - 0.05)
    assert cmd.qdot[0] == pytest.approx(bound, abs=1e-9)  # retreats exactly at the bound
    assert cmd.diagnostics.lam == 1.0 and cmd.diagnostics.limited is None


def test_damper_defaults_and_explicit_distances():
    rng = np.random.default_rng(3)
    inp = random_tick(rng, 10, 5, near=0.8, rest=0.6, threshold=0.3)
    inp.distance[:] = np.linspace(0.05, 0.9, 10)
    prob = qp(5).build(inp)
    index = np.flatnonzero(inp.distance <= 0.6)
    assert np.allclose(prob.h, 0.5 * (inp.distance[index] - 0.3) / (0.6 - 0.3))
    prob = qp(5, d_s_fraction=0.25).build(inp)
    assert np.allclose(prob.h, damper_bound(inp, index, fraction=0.25))
    prob = qp(5, d_i=0.8, d_s=0.1, xi=0.3).build(inp)
    index = np.flatnonzero(inp.distance <= 0.8)
    assert np.array_equal(prob.sensors, index)
    assert np.allclose(prob.h, 0.3 * (inp.distance[index] - 0.1) / 0.7)
    # a rest length at or below d_s: the span is floored, the bound stays finite
    inp.rest_length[:] = 0.05
    prob = qp(5, d_s=0.1).build(inp)
    assert np.isfinite(prob.h).all()


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n=st.integers(2, 6))
def test_closed_loop_keeps_sensors_outside_the_stopping_distance(seed, n):
    rng = np.random.default_rng(seed)
    N = 4
    a = rng.normal(size=(N, 3)) * 0.3
    B = rng.normal(size=(N, 3, n)) * 0.5
    obstacles = a + unit_rows(rng, N) * rng.uniform(0.3, 0.6, (N, 1))
    G = rng.normal(size=(6, n))
    scene = PointScene(a, B, obstacles, G)
    x_d = G[:3] @ np.zeros(n) + rng.normal(size=3)  # somewhere, maybe behind an obstacle
    ctrl = qp(n, Limits.unbounded(np.full(n, 1.0)), dt=0.01, task="position", d_s=0.1, xi=0.5)
    q = np.zeros(n)
    d_min = np.inf
    for _ in range(300):
        cmd = ctrl.step(scene.tick(q, x_d, rest_length=0.5))
        assert cmd.diagnostics.limited is None or not cmd.diagnostics.limited.startswith("z")
        q = q + cmd.qdot * 0.01
        d_min = min(d_min, float(scene.readings(q)[0].min()))
    assert d_min >= 0.1 - 2e-3  # first order in t_s: the true distance is curved


# -- joint limits --------------------------------------------------------------------------------
@settings(max_examples=80, deadline=None)
@given(seed=seeds, N=st.integers(0, 8), n=st.integers(1, 9), task=tasks)
def test_velocity_and_position_limits_hold(seed, N, n, task):
    rng = np.random.default_rng(seed)
    dt = 0.01
    vmax = rng.uniform(0.1, 1.5, n)
    q_max = rng.uniform(0.2, 2.0, n)
    q_min = -rng.uniform(0.2, 2.0, n)
    q_max[rng.random(n) < 0.2] = np.inf
    lim = Limits(vmax, q_min, q_max)
    # joints at, near and beyond their limits
    q = rng.uniform(q_min.clip(-3) - 0.01, q_max.clip(None, 3) + 0.01)
    inp = random_tick(rng, N, n, near=0.5, q=q)
    inp.xdot_d[:] *= 50.0
    cmd = qp(n, lim, dt=dt, task=task).step(inp)
    qd = cmd.qdot
    assert np.isfinite(qd).all() and (np.abs(qd) <= vmax).all()
    nxt = q + qd * dt
    assert (nxt <= np.maximum(q_max, q) + 1e-12).all()
    assert (nxt >= np.minimum(q_min, q) - 1e-12).all()
    limited = cmd.diagnostics.limited
    assert limited in (None, "velocity", "position", "velocity+position") or limited.startswith(
        "relaxed"
    )


def test_limited_names_the_active_bound():
    n = 2
    inp = tick(
        q=np.array([0.0, 0.999]),
        sensor_jac=np.zeros((0, 3, n)),
        distance=np.zeros(0),
        direction=np.zeros((0, 3)),
        jac_g=np.eye(6, n),
        x_d=np.array([5.0, 0.0, 0.0]),
    )
    lim = Limits(np.array([1.0, 1.0]), np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    assert qp(n, lim, dt=0.01).step(inp).diagnostics.limited == "velocity"
    inp.x_d[:] = (0.0, 5.0, 0.0)
    cmd = qp(n, lim, dt=0.01).step(inp)
    assert cmd.diagnostics.limited == "position" and cmd.qdot[1] == pytest.approx(0.1)
    inp.x_d[:] = (5.0, 5.0, 0.0)
    assert qp(n, lim, dt=0.01).step(inp).diagnostics.limited == "velocity+position"


# -- failed readings and broken inputs -----------------------------------------------------------
@pytest.mark.usefixtures("backend")
@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 10), n=st.integers(2, 8))
def test_failed_readings_never_leak_and_count_as_absent(seed, N, n):
    rng = np.random.default_rng(seed)
    inp = random_tick(rng, N, n, near=0.8)
    kind = rng.integers(0, 5, N)  # 0 fine, 1 NaN distance, 2 NaN direction, 3 invalid, 4 bad J
    inp.distance[kind == 1] = np.nan
    inp.direction[kind == 2] = np.nan
    inp.distance[kind == 2] = 0.1  # a finite distance with a broken direction
    inp.valid[kind == 3] = False
    bad_jac = (kind == 4) & (inp.distance <= inp.rest_length)
    inp.sensor_jac[bad_jac, 1, 0] = np.inf
    lim = Limits.unbounded(np.full(n, 3.0))
    cmd = qp(n, lim).step(inp)
    assert np.isfinite(cmd.qdot).all()
    diag = cmd.diagnostics
    assert np.isfinite(diag.sigma) and np.isfinite(diag.energy).all()
    assert np.isfinite(diag.J_o).all()
    broken = (kind == 1) | (kind == 2) | (kind == 3) | bad_jac
    assert np.array_equal(diag.failed, broken)
    # the same as a tick where those sensors are disabled and harmless
    clean = random_tick(np.random.default_rng(0), N, n)
    for field in ("q", "sensor_jac", "distance", "direction", "jac_g", "x", "x_d", "xdot_d"):
        setattr(clean, field, getattr(inp, field).copy())
    clean.enabled = ~broken
    clean.valid[:] = True
    clean.distance[broken] = np.inf
    clean.direction[broken] = (1.0, 0.0, 0.0)
    clean.sensor_jac[broken] = 0.0
    want = qp(n, lim).step(clean).qdot
    assert np.allclose(cmd.qdot, want, atol=1e-9)


def test_non_finite_path_task_keeps_avoidance_only():
    n = 3
    J = np.zeros((1, 3, n))
    J[0, 0, 0] = 1.0
    inp = tick(
        q=np.zeros(n),
        sensor_jac=J,
        distance=np.array([0.01]),
        direction=np.array([[1.0, 0.0, 0.0]]),
        jac_g=np.eye(6, n),
        x_d=np.array([np.nan, 0.0, 0.0]),
    )
    cmd = qp(n, d_s=0.05).step(inp)
    assert cmd.diagnostics.limited.startswith("avoidance only: non-finite path task")
    assert cmd.qdot[0] == pytest.approx(0.5 * (0.01 - 0.05) / 0.45) and np.isfinite(cmd.qdot).all()
    inp.distance[:] = np.inf  # nothing to avoid: stand still
    cmd = qp(n).step(inp)
    assert np.array_equal(cmd.qdot, np.zeros(n))
    assert cmd.diagnostics.limited.startswith("avoidance only")
    inp.jac_g[0, 0] = np.inf
    inp.x_d[0] = 1.0
    assert np.isfinite(qp(n).step(inp).qdot).all()


def test_non_finite_joint_position_is_zeroed():
    rng = np.random.default_rng(5)
    inp = random_tick(rng, 3, 4)
    inp.q[2] = np.nan
    cmd = qp(4).step(inp)
    assert np.array_equal(cmd.qdot, np.zeros(4))
    assert cmd.diagnostics.limited == "zeroed: non-finite joint position"


def test_infeasible_retreats_are_relaxed_to_a_finite_documented_result():
    n = 3
    J = np.zeros((2, 3, n))
    J[:, 0, 0] = 1.0  # both sensors move with joint 0 along x
    inp = tick(
        q=np.zeros(n),
        sensor_jac=J,
        distance=np.array([0.01, 0.01]),  # both inside d_s ...
        direction=np.array([[1.0, 0, 0], [-1.0, 0, 0]]),  # ... of obstacles on either side
        jac_g=np.eye(6, n),
        x_d=np.array([0.3, 0.4, 0.0]),
    )
    ctrl = qp(n, Limits.unbounded(np.full(n, 1.0)), d_s=0.05)
    cmd = ctrl.step(inp)
    diag = cmd.diagnostics
    assert diag.limited.startswith("relaxed: no velocity meets every retreat bound")
    assert np.isfinite(cmd.qdot).all() and (np.abs(cmd.qdot) <= 1.0).all()
    assert cmd.qdot[0] == pytest.approx(0.0, abs=1e-9)  # approach neither obstacle
    assert cmd.qdot[1] == pytest.approx(0.4 * 2.0, rel=1e-3)  # the task goes on in y
    assert diag.lam == 1.0
    # a retreat that no joint can give (zero Jacobian row)
    inp.sensor_jac[:] = 0.0
    cmd = ctrl.step(inp)
    assert cmd.diagnostics.limited.startswith("relaxed") and np.isfinite(cmd.qdot).all()
    # a retreat the speed limits forbid
    inp.sensor_jac[:] = J
    inp.distance[:] = (0.0, np.inf)
    cmd = qp(n, Limits.unbounded(np.full(n, 0.01)), d_s=0.05, xi=5.0).step(inp)
    assert cmd.diagnostics.limited.startswith("relaxed") and np.abs(cmd.qdot).max() <= 0.01


def test_a_failing_solver_gives_zero_with_the_reason():
    rng = np.random.default_rng(2)
    inp = random_tick(rng, 4, 5, near=1.0)
    ctrl = qp(5)

    def broken(*args):
        return None, None, "daqp exit flag -4"

    ctrl._backend = broken
    cmd = ctrl.step(inp)
    assert np.array_equal(cmd.qdot, np.zeros(5))
    assert cmd.diagnostics.limited == "zeroed: QP not solved (daqp exit flag -4)"


# -- diagnostics, solvers, parameters ------------------------------------------------------------
def test_spring_diagnostics_are_those_of_the_nsb_controllers(backend):
    rng = np.random.default_rng(7)
    inp = random_tick(rng, 12, 8, near=0.6)
    diag = qp(8).step(inp).diagnostics
    nsb = make_controller("nsb-linear", n=8, limits=wide(8), dt=0.01).step(inp).diagnostics
    spring = spring_task(inp.distance, inp.rest_length, inp.direction, inp.sensor_jac)
    for got in (diag, nsb):
        assert got.sigma == pytest.approx(spring.sigma)
        assert np.allclose(got.energy, spring.energy) and np.allclose(got.J_o, spring.J_o)
        assert np.array_equal(got.active, spring.active)
    assert diag.d_min == nsb.d_min and np.array_equal(diag.task_error, nsb.task_error)


@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 12), n=st.integers(2, 8), task=tasks, broken=st.booleans())
def test_compiled_springs_change_no_command(seed, N, n, task, broken):
    """The skeleton's compiled readings and springs give the reference's command and springs."""
    rng = np.random.default_rng(seed)
    inp = random_tick(rng, N, n, near=0.8)
    if broken:
        inp.distance[rng.random(N) < 0.3] = np.nan
        inp.valid[rng.random(N) < 0.2] = False
        inp.sensor_jac[rng.random(N) < 0.2, 0, 0] = np.inf
    ref, fast = qp(n, task=task, jit=False), qp(n, task=task, jit=True)
    assert fast.jit and not ref.jit
    a, b = ref.step(inp), fast.step(inp)
    np.testing.assert_array_equal(b.qdot, a.qdot)
    assert b.diagnostics.limited == a.diagnostics.limited and b.diagnostics.lam == a.diagnostics.lam
    for f in ("active", "failed"):
        np.testing.assert_array_equal(getattr(b.diagnostics, f), getattr(a.diagnostics, f))
    for f in ("sigma", "energy", "J_o", "d_min"):
        np.testing.assert_allclose(getattr(b.diagnostics, f), getattr(a.diagnostics, f), rtol=1e-12)


def test_qpsolvers_route_gives_the_same_solution():
    pytest.importorskip("qpsolvers")
    rng = np.random.default_rng(11)
    lim = Limits.unbounded(np.full(6, 1.0))
    for _ in range(20):
        inp = random_tick(rng, 8, 6, near=0.7)
        a = qp(6, lim).step(inp)
        b = qp(6, lim, via_qpsolvers=True).step(inp)
        assert np.allclose(a.qdot, b.qdot, atol=1e-7)
        assert a.diagnostics.lam == b.diagnostics.lam
        assert a.diagnostics.limited == b.diagnostics.limited


def test_parameters_are_validated():
    lim = wide(3)
    with pytest.raises(InvalidParameter, match="d_i"):
        QPDamperController(3, lim, 0.01, d_i=0.02, d_s=0.05)
    with pytest.raises(InvalidParameter, match="d_s"):
        QPDamperController(3, lim, 0.01, d_s=-0.1)
    with pytest.raises(InvalidParameter, match="xi"):
        QPDamperController(3, lim, 0.01, xi=0.0)
    with pytest.raises(InvalidParameter, match="mu"):
        QPDamperController(3, lim, 0.01, mu=float("nan"))
    with pytest.raises(InvalidParameter, match="via_qpsolvers=True"):
        QPDamperController(3, lim, 0.01, solver="osqp")
    with pytest.raises(InvalidParameter, match="limits"):
        QPDamperController(4, lim, 0.01)
    with pytest.raises(InvalidName, match="path task"):
        QPDamperController(3, lim, 0.01, task="joint")
    with pytest.raises(SpringskinError, match="solver"):
        QPDamperController(3, lim, 0.01, solver="no-such-solver", via_qpsolvers=True)


def test_repr_shows_the_parameters():
    text = repr(QPDamperController(3, wide(3), 0.002, task="planar", d_s=0.05, xi=0.3, mu=1e-4))
    for part in (
        "QPDamperController(",
        "name='qp-damper'",
        "task='planar'",
        "d_i=None",
        "d_s=0.05",
        "d_s_fraction=1.0",
        "xi=0.3",
        "mu=0.0001",
        "solver='daqp'",
        "dt=0.002",
        "Limits(",
    ):
        assert part in text


def test_input_shapes_are_checked_when_the_sensor_count_changes():
    rng = np.random.default_rng(4)
    ctrl = qp(4)
    ctrl.step(random_tick(rng, 3, 4))
    ctrl.step(random_tick(rng, 7, 4))  # resized
    bad = random_tick(rng, 5, 4)
    bad.sensor_jac = np.zeros((5, 3, 3))
    with pytest.raises(InvalidParameter, match="sensor_jac"):
        ctrl.step(bad)
    ctrl.reset()
    assert np.isfinite(ctrl.step(random_tick(rng, 5, 4)).qdot).all()


def test_a_tick_without_sensors_is_still_checked_and_solved():
    ctrl = qp(3)
    bad = tick(
        q=np.zeros(2),
        sensor_jac=np.zeros((0, 3, 3)),
        distance=np.zeros(0),
        direction=np.zeros((0, 3)),
        jac_g=np.eye(6, 3),
    )
    with pytest.raises(InvalidParameter, match="TickInput.q"):
        ctrl.step(bad)
    bad.q = np.zeros(3)
    bad.x_d = np.array([0.1, 0.0, 0.0])
    assert ctrl.step(bad).qdot[0] > 0.0
