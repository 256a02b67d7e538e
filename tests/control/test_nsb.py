from __future__ import annotations

import numpy as np
import pytest
from control_helpers import LinearRobot, make_tick, wide_limits
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control import (
    DampedLeastSquares,
    LinearCombination,
    NSBController,
    make_controller,
    null_projector,
    orientation_error,
    row_pinv,
)

# Every behavioural property holds for the compiled step and for the numpy reference on its own.
pytestmark = pytest.mark.usefixtures("backend")

seeds = st.integers(0, 2**32 - 1)
NSB = ("nsb-linear", "nsb-arctan", "nsb-crisp")


def controller(name="nsb-linear", n=4, dt=0.01, **kw):
    return make_controller(name, n=n, limits=wide_limits(n), dt=dt, **kw)


def test_the_backend_reaches_the_controller(backend):
    for name in NSB:
        assert controller(name).jit == (backend == "kernel")


@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 10), n=st.integers(2, 9), gamma_o=st.floats(0.2, 5.0))
def test_full_avoidance_drives_sigma_at_gamma_o(seed, N, n, gamma_o):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=1.5, threshold=10.0)
    for name in ("nsb-linear", "nsb-crisp"):
        cmd = controller(name, n=n, gamma_o=gamma_o).step(inp)
        diag = cmd.diagnostics
        assert diag.lam == 1.0 and diag.limited is None
        if diag.J_o @ diag.J_o < 1e-10:
            continue
        assert diag.sigma > 0
        np.testing.assert_allclose(
            diag.J_o @ cmd.qdot, -gamma_o * diag.sigma, rtol=1e-7, atol=1e-12
        )


@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 10), n=st.integers(2, 9))
def test_path_task_acts_only_in_the_null_space_of_J_o(seed, N, n):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    ctrl = controller("nsb-linear", n=n)
    a = ctrl.step(robot.tick(q, x_d=rng.normal(size=3), rest_length=1.5, threshold=10.0))
    b = ctrl.step(
        robot.tick(
            q,
            x_d=rng.normal(size=3) * 3,
            rest_length=1.5,
            threshold=10.0,
            xdot_d=rng.normal(size=6),
        )
    )
    J_o = a.diagnostics.J_o
    if J_o @ J_o < 1e-10:
        return
    scale = 1.0 + np.abs(a.qdot).max() + np.abs(b.qdot).max()
    assert abs(J_o @ (a.qdot - b.qdot)) <= 1e-9 * scale * np.linalg.norm(J_o)
    # qdot = J_o^+ gamma_o (-sigma) + P qdot_g
    expected = row_pinv(J_o) * (-a.diagnostics.sigma) + null_projector(J_o) @ a.diagnostics.qdot_g
    np.testing.assert_allclose(a.qdot, expected, rtol=1e-9, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 10), n=st.integers(3, 9))
def test_no_avoidance_weight_gives_the_path_velocity(seed, N, n):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    xdot_d = rng.normal(size=6)
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=1.5, threshold=-10.0, xdot_d=xdot_d)
    J = robot.G[:3]
    # undamped pseudo-inverse when J is well conditioned (s_min above the DLS threshold)
    if np.linalg.svd(J, compute_uv=False)[-1] < 0.1:
        return
    expected = J.T @ np.linalg.solve(J @ J.T, xdot_d[:3] + 2.0 * (inp.x_d - inp.x))
    for name in NSB:
        cmd = controller(name, n=n).step(inp)
        assert cmd.diagnostics.lam < 1e-3
        if name != "nsb-arctan":  # arctan never reaches exactly 0
            assert cmd.diagnostics.lam == 0.0
            np.testing.assert_allclose(cmd.qdot, expected, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(cmd.diagnostics.qdot_g, expected, rtol=1e-9, atol=1e-12)


vectors = st.integers(1, 9).flatmap(
    lambda n: st.lists(st.floats(-10, 10, allow_nan=False), min_size=n, max_size=n)
)


@settings(max_examples=200, deadline=None)
@given(J=vectors, scale=st.sampled_from([1.0, 1e-3, 1e-7]))
def test_null_projector_is_an_orthogonal_projector(J, scale):
    J_o = np.array(J) * scale
    P = null_projector(J_o)
    np.testing.assert_allclose(P @ P, P, atol=1e-9)
    np.testing.assert_allclose(P, P.T, atol=0)
    if J_o @ J_o >= 1e-12:
        np.testing.assert_allclose(J_o @ P, 0.0, atol=1e-9 * max(1.0, np.abs(J_o).max()))
        np.testing.assert_allclose(J_o @ row_pinv(J_o), 1.0)
    else:
        np.testing.assert_array_equal(P, np.eye(J_o.shape[0]))
        np.testing.assert_array_equal(row_pinv(J_o), 0.0)


def test_met_path_task_without_compressed_springs_gives_zero_velocity():
    rng = np.random.default_rng(3)
    n, N = 8, 17
    x = rng.normal(size=3)
    inp = make_tick(
        q=np.zeros(n),
        sensor_jac=rng.normal(size=(N, 3, n)),
        distance=np.where(rng.random(N) < 0.5, np.inf, rng.uniform(0.6, 2.0, N)),
        direction=rng.normal(size=(N, 3)),
        x=x,
        x_d=x.copy(),
        jac_g=rng.normal(size=(6, n)),
        rest_length=0.5,
        threshold=0.4,
    )
    for name in (*NSB, "apf"):
        for task in ("position", "planar", "pose"):
            cmd = make_controller(name, n=n, limits=wide_limits(n), dt=0.001, task=task).step(inp)
            np.testing.assert_array_equal(cmd.qdot, np.zeros(n))
            assert cmd.diagnostics.sigma == 0.0 and not cmd.diagnostics.active.any()
            np.testing.assert_array_equal(cmd.diagnostics.task_error, 0.0)


def two_link(q, l1=0.5, l2=0.4):
    c1, s1 = np.cos(q[0]), np.sin(q[0])
    c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
    x = np.array([l1 * c1 + l2 * c12, l1 * s1 + l2 * s12, 0.0])
    J = np.zeros((6, 2))
    J[:2] = [[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]]
    J[5] = 1.0
    return x, J


def no_sensors(n):
    return dict(sensor_jac=np.zeros((0, 3, n)), distance=np.zeros(0), direction=np.zeros((0, 3)))


@settings(max_examples=30, deadline=None)
@given(
    q0=st.tuples(st.floats(-2, 2), st.floats(0.4, 2.4)),
    target=st.tuples(st.floats(-2, 2), st.floats(0.4, 2.4)),
)
def test_clik_error_decays_strictly_on_a_two_link_arm(q0, target):
    x_d, _ = two_link(np.array(target))
    q = np.array(q0)
    ctrl = controller("nsb-arctan", n=2, dt=0.01, task="planar")
    errors = []
    for _ in range(400):
        x, J = two_link(q)
        cmd = ctrl.step(make_tick(q=q, x=x, jac_g=J, x_d=x_d, **no_sensors(2)))
        errors.append(np.linalg.norm(cmd.diagnostics.task_error))
        q = q + cmd.qdot * 0.01
    errors = np.array(errors)
    if errors[0] < 1e-9:
        return
    assert np.all(np.diff(errors) < 0) or errors[-1] < 1e-9
    assert errors[-1] < 0.01 * errors[0] + 1e-9


@settings(max_examples=30, deadline=None)
@given(seed=seeds, n=st.integers(3, 8))
def test_clik_error_decays_at_the_gain_rate_on_linear_kinematics(seed, n):
    rng = np.random.default_rng(seed)
    G = np.vstack([rng.normal(size=(3, n)), np.zeros((3, n))])
    if np.linalg.svd(G[:3], compute_uv=False)[-1] < 0.1:
        return
    c, x_d, q = rng.normal(size=3), rng.normal(size=3), rng.normal(size=n)
    dt, gamma_g = 0.01, 2.0
    ctrl = controller("nsb-linear", n=n, dt=dt, gamma_g=gamma_g)
    e0 = np.linalg.norm(x_d - c - G[:3] @ q)
    prev = np.inf
    for k in range(300):
        inp = make_tick(q=q, x=c + G[:3] @ q, jac_g=G, x_d=x_d, **no_sensors(n))
        e = np.linalg.norm(ctrl.step(inp).diagnostics.task_error)
        assert e < prev
        assert e <= e0 * (1 - gamma_g * dt) ** k * (1 + 1e-9) + 1e-12
        prev = e
        q = q + ctrl.step(inp).qdot * dt


#: Rotation axes, not normalised, of norm > 0.1.
AXES = st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda a: np.linalg.norm(a) > 0.1)


def rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def angle_between(R, R_d):
    return np.arccos(np.clip((np.trace(R_d @ R.T) - 1) / 2, -1, 1))


@settings(max_examples=50, deadline=None)
@given(
    axis=AXES,
    angle=st.floats(0.01, 3.0),
    axis2=AXES,
    angle2=st.floats(-3.0, 3.0),
)
def test_orientation_error_is_zero_at_the_goal_and_points_toward_it(axis, angle, axis2, angle2):
    R = rotation(axis2, angle2)
    np.testing.assert_allclose(orientation_error(R, R), 0.0, atol=1e-12)
    R_d = rotation(axis, angle) @ R  # a rotation of `angle` about `axis` (world) from R
    e = orientation_error(R, R_d)
    u = np.asarray(axis) / np.linalg.norm(axis)
    np.testing.assert_allclose(e, np.sin(angle) * u, atol=1e-9)
    cross_form = 0.5 * sum(np.cross(R[:, i], R_d[:, i]) for i in range(3))
    np.testing.assert_allclose(e, cross_form, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    axis=AXES,
    angle=st.floats(0.01, 3.0),
    axis2=AXES,
    angle2=st.floats(-3.0, 3.0),
    offset=st.tuples(*[st.floats(-1, 1)] * 3),
    gamma_g=st.floats(0.5, 5.0),
)
def test_pose_step_reports_the_pose_error_and_its_clik_velocity(
    axis, angle, axis2, angle2, offset, gamma_g
):
    # A free body whose six joints are its twist (J_g = I, no damping needed): the step's
    # task error is (x_d - x, sin(angle) u) for R_d = Rot(u, angle) R, and its velocity is
    # xdot_d + gamma_g e, both written here without the controller's functions.
    R = rotation(axis2, angle2)
    R_d = rotation(axis, angle) @ R
    x_d = np.array([0.2, -0.1, 0.3])
    x = x_d - np.asarray(offset)
    xdot_d = np.array([0.05, 0.0, -0.02, 0.01, 0.03, 0.0])
    ctrl = controller("nsb-linear", n=6, task="pose", gamma_g=gamma_g)
    inp = make_tick(
        q=np.zeros(6), x=x, jac_g=np.eye(6), x_d=x_d, R=R, R_d=R_d, xdot_d=xdot_d, **no_sensors(6)
    )
    d = ctrl.step(inp).diagnostics
    u = np.asarray(axis) / np.linalg.norm(axis)
    e = np.concatenate([offset, np.sin(angle) * u])
    np.testing.assert_allclose(d.task_error, e, atol=1e-9)
    # J J^T = I: the damping rule adds nothing, so the CLIK velocity is exact
    np.testing.assert_allclose(d.qdot_g, xdot_d + gamma_g * e, atol=1e-8)


@settings(max_examples=25, deadline=None)
@given(
    axis=AXES,
    angle=st.floats(0.05, 2.5),
)
def test_pose_task_reduces_the_orientation_error(axis, angle):
    """A free body whose six 'joints' are its twist: x' = v, R' = [w]x R."""
    dt = 0.01
    ctrl = controller("nsb-linear", n=6, dt=dt, task="pose")
    R_d = np.eye(3)
    R = rotation(axis, angle)
    x = np.array([0.3, -0.2, 0.1])
    angles = []
    for _ in range(300):
        inp = make_tick(
            q=np.zeros(6), x=x, jac_g=np.eye(6), x_d=np.zeros(3), R=R, R_d=R_d, **no_sensors(6)
        )
        cmd = ctrl.step(inp)
        angles.append(angle_between(R, R_d))
        w = cmd.qdot[3:]
        if np.linalg.norm(w) > 0:
            R = rotation(w, np.linalg.norm(w) * dt) @ R
        x = x + cmd.qdot[:3] * dt
    angles = np.array(angles)
    assert np.all(np.diff(angles) < 0)
    assert angles[-1] < 0.05 * angles[0]
    assert np.linalg.norm(x) < 0.05 * np.linalg.norm([0.3, -0.2, 0.1])


def test_failed_sensor_is_reported_and_the_others_still_avoid():
    n = 3
    J = np.tile(np.eye(3), (3, 1, 1))
    v = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    base = dict(
        q=np.zeros(n), sensor_jac=J, direction=v, x=np.zeros(3), x_d=np.zeros(3), jac_g=np.eye(6, n)
    )
    ctrl = controller("nsb-linear", n=n)
    good = ctrl.step(make_tick(distance=np.array([0.2, np.inf, np.inf]), **base, threshold=1.0))
    for broken in (
        dict(distance=np.array([0.2, np.nan, np.inf])),
        dict(distance=np.array([0.2, 0.1, np.inf]), valid=np.array([True, False, True])),
    ):
        kw = {**base, **broken}
        cmd = ctrl.step(make_tick(**kw, threshold=1.0))
        diag = cmd.diagnostics
        np.testing.assert_array_equal(diag.failed, [False, True, False])
        np.testing.assert_array_equal(diag.active, [True, False, False])
        np.testing.assert_allclose(diag.J_o, good.diagnostics.J_o)
        np.testing.assert_allclose(cmd.qdot, good.qdot)
        assert diag.J_o @ cmd.qdot < 0  # still pushing sensor 0 away
        assert diag.d_min == 0.2
    # a broken direction of a sensor that sees something is a failed reading too
    v_bad = v.copy()
    v_bad[2] = [np.nan, 0, 0]
    cmd = ctrl.step(
        make_tick(
            **{**base, "direction": v_bad}, distance=np.array([0.2, np.inf, 0.9]), threshold=1.0
        )
    )
    np.testing.assert_array_equal(cmd.diagnostics.failed, [False, False, True])
    np.testing.assert_allclose(cmd.qdot, good.qdot)
    # ... but not when it sees nothing (the direction is ignored there)
    cmd = ctrl.step(
        make_tick(
            **{**base, "direction": v_bad}, distance=np.array([0.2, np.inf, np.inf]), threshold=1.0
        )
    )
    assert not cmd.diagnostics.failed.any()
    # disabled sensors are ignored entirely, never reported as failed
    cmd = ctrl.step(
        make_tick(
            **base,
            distance=np.array([0.2, np.nan, 0.1]),
            enabled=np.array([True, False, False]),
            threshold=1.0,
        )
    )
    assert not cmd.diagnostics.failed.any()
    np.testing.assert_allclose(cmd.qdot, good.qdot)


def test_per_sensor_thresholds_set_the_margin():
    n = 3
    J = np.tile(np.eye(3), (2, 1, 1))
    v = np.array([[1.0, 0, 0], [0, 1.0, 0]])
    ctrl = controller("nsb-linear", n=n, eps=0.1)
    # sensor 0: d - f = 0.5 - 0.2 = 0.3; sensor 1: 0.6 - 0.65 = -0.05 -> lambda = (0.1 + 0.05) / 0.2
    inp = make_tick(
        q=np.zeros(n),
        sensor_jac=J,
        direction=v,
        distance=np.array([0.5, 0.6]),
        x=np.zeros(3),
        x_d=np.zeros(3),
        jac_g=np.eye(6, n),
        threshold=np.array([0.2, 0.65]),
        rest_length=1.0,
    )
    assert np.isclose(ctrl.step(inp).diagnostics.lam, 0.75)
    assert ctrl.step(inp).diagnostics.d_min == 0.5


def test_controller_repr_shows_parameters():
    ctrl = NSBController(
        3,
        wide_limits(3),
        0.01,
        LinearCombination(0.05),
        gamma_o=1.5,
        dls=DampedLeastSquares(0.1, 0.2),
    )
    text = repr(ctrl)
    for part in (
        "nsb-linear",
        "gamma_o=1.5",
        "gamma_g=2.0",
        "LinearCombination(eps=0.05)",
        "damping=0.1",
        "dt=0.01",
    ):
        assert part in text
    assert "ArctanCombination(K=50.0)" in repr(
        make_controller("nsb-arctan", n=3, limits=wide_limits(3), dt=0.01)
    )


@settings(max_examples=60, deadline=None)
@given(seed=seeds, N=st.integers(1, 10), n=st.integers(2, 9), name=st.sampled_from(NSB))
def test_command_blends_the_two_behaviours(seed, N, n, name):
    rng = np.random.default_rng(seed)
    robot = LinearRobot.random(rng, N, n)
    q = rng.normal(size=n) * 0.1
    _, d, _ = robot.sensors(q)
    # put the closest sensor near its threshold so lambda is strictly inside (0, 1)
    f = d.min() + rng.uniform(-0.05, 0.05)
    inp = robot.tick(q, x_d=rng.normal(size=3), rest_length=f + 0.3, threshold=f)
    cmd = controller(name, n=n).step(inp)
    diag = cmd.diagnostics
    lam = diag.lam
    np.testing.assert_allclose(
        cmd.qdot, lam * diag.qdot_o + (1 - lam) * diag.qdot_g, rtol=1e-10, atol=1e-12
    )
    if name != "nsb-crisp":
        assert 0.0 < lam < 1.0
