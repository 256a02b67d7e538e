"""Whole-body springs from remembered points: closest pairs, Jacobians, the controller's rows.

The closest pairs are checked against MuJoCo's own ``mj_geomDistance`` (a tiny sphere geom at
the remembered point), the Jacobians against finite differences, and the controller with a
memory that holds nothing against the controller without one, bit for bit.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from springskin.control.memory import MemoryParams, SkinMemory, ZoneFrames
from springskin.controller import SkinController, Target, _self_pairs, geom_springs
from springskin.errors import InvalidParameter
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import load_model
from springskin.robot.skin import preset
from springskin.sensing.body import BodyGeoms

JITS = pytest.mark.parametrize("jit", [False, True], ids=["numpy", "kernel"])

#: One body with every primitive the shipped robots use (and an ellipsoid), rotated, plus a
#: tiny free sphere (mocap) standing for a remembered point.
SHAPES_XML = """
<mujoco>
  <worldbody>
    <body name="link" pos="0.1 -0.2 0.3" euler="20 -35 50">
      <geom name="box" type="box" size="0.1 0.05 0.03" pos="0.3 0 0" euler="10 0 30"/>
      <geom name="capsule" type="capsule" size="0.04 0.1" pos="-0.3 0 0" euler="0 40 0"/>
      <geom name="cylinder" type="cylinder" size="0.05 0.08" pos="0 0.3 0" euler="70 0 0"/>
      <geom name="sphere" type="sphere" size="0.06" pos="0 -0.3 0"/>
      <geom name="ellipsoid" type="ellipsoid" size="0.08 0.05 0.03" pos="0 0 0.3"/>
    </body>
    <body name="probe" mocap="true" pos="1 1 1">
      <geom name="probe" type="sphere" size="1e-4" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
"""
PROBE_R = 1e-4


@JITS
def test_closest_pairs_match_mujoco_geom_distance(jit):
    m = mujoco.MjModel.from_xml_string(SHAPES_XML)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    geoms = np.arange(5)
    probe = 5
    body = BodyGeoms(m, geoms, reach=10.0, jit=jit)
    rng = np.random.default_rng(3)
    fromto = np.zeros(6)
    pos, rot = d.geom_xpos[geoms], d.geom_xmat[geoms].reshape(-1, 3, 3)
    for _ in range(40):
        p = d.xpos[1] + rng.uniform(-0.6, 0.6, 3)
        link, dist, direc = body.nearest(p[None], np.zeros(1), pos, rot)
        d.mocap_pos[0] = p
        mujoco.mj_forward(m, d)
        for g in geoms:
            ref = mujoco.mj_geomDistance(m, d, int(g), probe, 10.0, fromto)
            if ref + PROBE_R <= 0:  # inside: MuJoCo's depth is not the distance to the surface
                assert dist[g] == 0.0
                continue
            tol = 2e-4 if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_ELLIPSOID else 1e-6
            assert abs(dist[g] - (ref + PROBE_R)) < tol, m.geom(int(g)).name
            np.testing.assert_allclose(link[g], fromto[:3], atol=tol)
            np.testing.assert_allclose(link[g] + dist[g] * direc[g], p, atol=tol)


@JITS
def test_the_closest_point_wins_and_far_points_are_ignored(jit):
    m = mujoco.MjModel.from_xml_string(SHAPES_XML)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    body = BodyGeoms(m, [3], reach=0.2, jit=jit)  # the sphere geom only
    c, r = d.geom_xpos[3], 0.06
    pts = np.array([c + [0.3, 0, 0], c + [0, 0.15, 0], c + [0, 0, 1.0]])
    rad = np.array([0.0, 0.02, 0.0])
    link, dist, direc = body.nearest(pts, rad, d.geom_xpos[[3]], d.geom_xmat[[3]].reshape(-1, 3, 3))
    np.testing.assert_allclose(dist, [0.15 - r - 0.02], atol=1e-12)  # radius subtracted
    np.testing.assert_allclose(direc[0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(link[0], c + [0, r, 0], atol=1e-12)
    far = body.nearest(pts[2:], np.zeros(1), d.geom_xpos[[3]], d.geom_xmat[[3]].reshape(-1, 3, 3))
    assert far[1][0] == np.inf and not far[2].any()


@pytest.mark.parametrize("jit", [False, True], ids=["numpy", "kernel"])
def test_point_jacobians_match_finite_differences(jit):
    kin = MujocoKinematics("youbot", jit=jit)
    m = kin.model
    rng = np.random.default_rng(7)
    bodies = np.array([m.geom_bodyid[g] for g in kin.collision_geoms()])
    local = rng.uniform(-0.05, 0.05, (len(bodies), 3))

    def world(q: np.ndarray) -> np.ndarray:
        kin.sensor_points(q, preset("full17"))  # one FK
        R = kin.data.xmat[bodies].reshape(-1, 3, 3)
        return kin.data.xpos[bodies] + np.einsum("kij,kj->ki", R, local)

    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, kin.n)
        p = world(q)
        J = kin.point_jacobians(bodies, p)
        h = 1e-6
        fd = np.zeros_like(J)
        for j in range(kin.n):
            dq = np.zeros(kin.n)
            dq[j] = h
            fd[:, :, j] = (world(q + dq) - world(q - dq)) / (2 * h)
        np.testing.assert_allclose(J, fd, atol=1e-7)


def test_the_fd_check_catches_a_wrong_body():
    """The same check fails when the Jacobian is taken for the wrong body."""
    kin = MujocoKinematics("youbot", jit=False)
    q = np.full(kin.n, 0.3)
    kin.sensor_points(q, preset("full17"))
    gid = mujoco.mj_name2id(kin.model, mujoco.mjtObj.mjOBJ_GEOM, "arm_link_5")
    b = kin.model.geom_bodyid[gid]
    p = kin.data.geom_xpos[[gid]] + 0.05  # off the last joint's axis
    right = kin.point_jacobians(np.array([b]), p)
    wrong = kin.point_jacobians(np.array([kin.model.body_parentid[b]]), p)
    assert np.abs(right - wrong).max() > 1e-3


def test_virtual_springs_come_from_the_skin():
    m = load_model("youbot")
    kin = MujocoKinematics("youbot")
    skin = preset("full17")
    geoms = kin.collision_geoms()
    thr, rest, source = geom_springs(m, skin, geoms)
    name = {m.geom(int(g)).name: i for i, g in enumerate(geoms)}
    k = {n: i for i, n in enumerate(skin.names)}
    base, l3, grip = k["base_front"], k["link3_top"], k["ee_tip"]
    # own sensors, welded parts, nearest sensorised body; ties to the smaller springs
    for geom, sensor in [
        ("base_chassis", base), ("wheel_fl", base), ("arm_link_3", l3), ("arm_link_4", l3),
        ("gripper_palm", grip), ("arm_link_5", grip),
    ]:  # fmt: skip
        g = name[geom]
        assert (thr[g], rest[g]) == (skin.threshold[sensor], skin.rest_length[sensor]), geom
        assert source[g, sensor]


def _random_tick(ctl: SkinController, rng: np.random.Generator):
    N = ctl.N
    dist = rng.uniform(0.05, 1.5, N)
    dist[rng.random(N) < 0.3] = np.inf
    direc = rng.normal(size=(N, 3))
    direc /= np.linalg.norm(direc, axis=1, keepdims=True)
    return dist, direc, np.ones(N, bool)


@pytest.mark.parametrize("controller", ["nsb-linear", "nsb-arctan", "apf"])
def test_an_empty_memory_changes_no_command_bit_for_bit(controller):
    """With nothing remembered, the virtual rows are inf: the law is the thesis's exactly."""
    rng = np.random.default_rng(11)
    plain = SkinController("youbot", "full17", controller)
    N = plain.N
    mem = SkinMemory(
        np.tile([0.0, 0.0, 1.0], (N, 1, 1)), np.full((N, 1), 0.1), np.full((N, 1), 0.1),
        np.ones(N),
    )  # fmt: skip
    withm = SkinController("youbot", "full17", controller)
    withm.use_memory(mem, self_springs=False)  # no own geoms either: nothing to spring from
    for k in range(40):
        q = rng.uniform(-0.8, 0.8, plain.n)
        dist, direc, valid = _random_tick(plain, rng)
        target = Target(rng.uniform(-0.5, 0.5, 3))
        a = plain.prepare(q)
        withm.prepare(q)
        c1 = plain.step(dist, direc, valid, target, k * 1e-3)
        c2 = withm.step(dist, direc, valid, target, k * 1e-3, frames=None)
        np.testing.assert_array_equal(c1.qdot, c2.qdot)
        assert c1.diagnostics.lam == c2.diagnostics.lam
        np.testing.assert_array_equal(c1.diagnostics.energy, c2.diagnostics.energy)
        assert a.pos.shape == (N, 3)


def test_a_remembered_point_pushes_the_link_it_is_near():
    """One point beside the chassis: its virtual spring pushes the base away from it."""
    skin = preset("full17")
    N = len(skin)
    axes = np.tile([0.0, 0.0, 1.0], (N, 1, 1))
    mem = SkinMemory(axes, np.full((N, 1), 0.05), np.full((N, 1), 0.05), np.full(N, 1.0))
    ctl = SkinController("youbot", skin, "nsb-linear", memory=mem, task="planar")
    q = np.zeros(ctl.n)
    sp = ctl.prepare(q)
    k = skin.names.index("base_left")  # looks along +y from (0, 0.19)
    fr = ZoneFrames(np.full(N, -1, np.int64), np.zeros(N), np.full((N, 1), np.nan))
    fr.frame[k], fr.zones[k, 0] = 0, 0.2
    cmd = ctl.step(np.full(N, np.inf), np.zeros((N, 3)), np.ones(N, bool), np.zeros(3), 0.0,
                   frames=fr)  # fmt: skip
    link, dist, _ = ctl.virtual
    g = [ctl.robot.model.geom(int(i)).name for i in ctl._v_ids].index("base_chassis")
    np.testing.assert_allclose(link[g], [link[g][0], 0.19, link[g][2]], atol=1e-9)
    assert abs(dist[g] - 0.2) < 1e-9
    assert cmd.diagnostics.lam > 0
    assert cmd.qdot[1] < 0  # base_y away from the point at +y
    assert sp.pos.shape == (N, 3)


def test_bad_memory_arguments_are_refused():
    mem = SkinMemory(np.tile([0.0, 0.0, 1.0], (3, 1, 1)), np.ones((3, 1)), np.ones((3, 1)),
                     np.ones(3), MemoryParams())  # fmt: skip
    with pytest.raises(InvalidParameter, match="memory"):
        SkinController("youbot", "full17", memory=mem)
    ctl = SkinController("youbot", "full17")
    with pytest.raises(InvalidParameter, match="memory"):
        ctl.use_memory("yes")


@JITS
def test_the_memory_query_is_the_points_query(jit):
    """nearest_memory reads the memory's arrays (kernel) and answers as nearest(points)."""
    m = mujoco.MjModel.from_xml_string(SHAPES_XML)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    body = BodyGeoms(m, np.arange(5), reach=np.full(5, 0.3), jit=jit)
    rng = np.random.default_rng(5)
    N = 4
    mem = SkinMemory(
        np.tile([0.0, 0.0, 1.0], (N, 1, 1)), np.full((N, 1), 0.05), np.full((N, 1), 0.2),
        np.full(N, 1.0), MemoryParams(spread=True, obstacle_speed=0.3, inflate_max=0.05),
    )  # fmt: skip
    for k in range(30):
        fr = ZoneFrames(
            np.full(N, k, np.int64), np.full(N, k * 0.01), rng.uniform(0.1, 0.8, (N, 1))
        )
        mem.update(
            k * 0.01, d.xpos[1] + rng.uniform(-0.5, 0.5, (N, 3)), rng.normal(size=(N, 3)), fr
        )
    t = 0.35
    pos, rot = d.geom_xpos[:5], d.geom_xmat[:5].reshape(-1, 3, 3)
    a = body.nearest_memory(mem, t, d.geom_xpos, d.geom_xmat)
    b = body.nearest(*mem.points(t), pos, rot)
    assert np.isfinite(a[1]).sum() >= 2
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x, y, atol=1e-12)


def test_self_springs_give_the_distance_to_the_robots_own_distant_geoms():
    """Gripper folded over the chassis: the palm's row is its distance to the nearest distant
    own geom (as mj_geomDistance), and v^T (J_g - J_a) is its derivative (finite differences)."""
    skin = preset("full17")
    N = len(skin)
    mem = SkinMemory(np.tile([0.0, 0.0, 1.0], (N, 1, 1)), np.full((N, 1), 0.05),
                     np.full((N, 1), 0.05), np.full(N, 1.0))  # fmt: skip
    ctl = SkinController("youbot", skin.with_params(rest_length=0.3, threshold=0.1))
    ctl.use_memory(mem, self_springs=True)
    m = ctl.robot.model
    ids = ctl._v_ids
    g = [m.geom(int(i)).name for i in ids].index("gripper_palm")
    partners = [a for r, a in _self_pairs(m, ids) if r == g]
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "base_chassis") in partners
    zeros = (np.full(N, np.inf), np.zeros((N, 3)), np.ones(N, bool), np.zeros(3))

    def nearest(q):
        ctl.prepare(q)
        data = ctl.kin.data
        ft = np.zeros(6)
        best = min(partners, key=lambda a: mujoco.mj_geomDistance(m, data, ids[g], a, 1.0, ft))
        return mujoco.mj_geomDistance(m, data, ids[g], best, 1.0, ft), best, ft

    q = np.array([0.0, 0.0, 0.0, 1.0, 0.85, -0.56, 0.3, 0.0])  # palm 10 cm from the robot
    ref, a, ft = nearest(q)
    ctl.prepare(q)
    ctl.step(*zeros, 0.0)
    link, dist, direc = ctl.virtual
    assert 0.05 < dist[g] < 0.3 and abs(dist[g] - ref) < 1e-9
    np.testing.assert_allclose(link[g], ft[:3], atol=1e-9)
    two = ctl.kin.point_jacobians(np.array([m.geom_bodyid[ids[g]], m.geom_bodyid[a]]),
                                  ft.reshape(2, 3).copy())  # fmt: skip
    grad = -(direc[g] @ (two[0] - two[1]))  # the spring shortens along +v
    h = 1e-6
    for j in range(ctl.n):
        dq = np.zeros(ctl.n)
        dq[j] = h
        fd = (nearest(q + dq)[0] - nearest(q - dq)[0]) / (2 * h)
        assert abs(grad[j] - fd) < 1e-5, j
