"""The memory's self springs: ``SkinController._self_rows`` against a straightforward reference.

The reference is the pair-by-pair loop the controller had (one ``mj_geomDistance`` and one
two-point ``point_jacobians`` per pair taken); the controller's culls in one array
expression, keeps its tables as lists and takes every row's Jacobians in one call. Both must
give the same rows bit for bit: over random joint configurations (hypothesis) and remembered
distances, in a pose whose gripper sinks into the chassis (touching pairs, the row along the
centres), with the compiled and the numpy kinematics, and over whole runs in dynamic and
kinematic mode.
"""

from __future__ import annotations

import math
from functools import cache

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from springskin.control.memory import SkinMemory
from springskin.controller import SkinController
from springskin.robot.skin import preset


def reference_self_rows(ctl, link, dist, direc, jac) -> None:
    """Each pair in table order: MuJoCo's distance, the row taken when nearer, its Jacobian."""
    m, d = ctl.kin.model, ctl.kin.data
    rows, gs, gas, reach = ctl._pairs
    ft = np.zeros(6)
    for i in range(len(rows)):
        g, gid, a, r = int(rows[i]), int(gs[i]), int(gas[i]), reach[i]
        c = d.geom_xpos[gid] - d.geom_xpos[a]
        low = math.sqrt(c @ c) - m.geom_rbound[gid] - m.geom_rbound[a]
        if not low <= min(r, dist[g]):  # the bounding spheres: no nearer than the point
            continue
        dd = mujoco.mj_geomDistance(m, d, gid, a, r, ft)
        if not dd < min(r, dist[g]):
            continue
        v = ft[3:] - ft[:3]
        nv = math.sqrt(v @ v)
        if dd <= 0 or nv < 1e-9:  # touching: along the centres
            v = -c
            nv = math.sqrt(v @ v)
        link[g] = ft[:3]
        dist[g] = max(dd, 0.0)
        direc[g] = v / nv if nv > 0 else 0.0
        two = ctl.kin.point_jacobians(
            np.array([m.geom_bodyid[gid], m.geom_bodyid[a]], np.int64), ft.reshape(2, 3).copy()
        )
        jac[g] = two[0] - two[1]


@cache
def _controller(jit: bool) -> SkinController:
    skin = preset("full17")
    N = len(skin)
    mem = SkinMemory(np.tile([0.0, 0.0, 1.0], (N, 1, 1)), np.full((N, 1), 0.05),
                     np.full((N, 1), 0.05), np.full(N, 1.0))  # fmt: skip
    ctl = SkinController("youbot", skin.with_params(rest_length=0.3, threshold=0.1), jit=jit)
    ctl.use_memory(mem, self_springs=True, jit=jit)
    return ctl


def _compare(ctl: SkinController, q: np.ndarray, dist0: np.ndarray, seed: int) -> int:
    """Both on the same q and rows; returns how many rows the self springs took."""
    ctl.prepare(q)
    G, n = len(ctl._v_ids), ctl.n
    rng = np.random.default_rng(seed)
    base = (rng.normal(size=(G, 3)), dist0.copy(), rng.normal(size=(G, 3)),
            rng.normal(size=(G, 3, n)))  # fmt: skip
    ours = [x.copy() for x in base]
    ref = [x.copy() for x in base]
    ctl._self_rows(*ours)
    reference_self_rows(ctl, *ref)
    for x, y in zip(ours, ref, strict=True):
        np.testing.assert_array_equal(x, y)
    return int((ours[1] != base[1]).sum())


def _random_q(ctl: SkinController, u: list[float]) -> np.ndarray:
    lo, hi = ctl.kin.info.q_min, ctl.kin.info.q_max
    lo = np.where(np.isfinite(lo), lo, -3.0)
    hi = np.where(np.isfinite(hi), hi, 3.0)
    return lo + np.asarray(u) * (hi - lo)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    u=st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8),
    far=st.sampled_from([np.inf, 1.0, 0.2, 0.08, 0.02]),
    seed=st.integers(0, 2**16),
    jit=st.booleans(),
)
def test_self_rows_equal_the_reference_over_random_configurations(u, far, seed, jit):
    ctl = _controller(jit)
    G = len(ctl._v_ids)
    rng = np.random.default_rng(seed)
    # remembered points: none, or some rows with a point of their own (nearer or farther)
    dist0 = np.where(rng.random(G) < 0.5, far, rng.uniform(0.0, 0.4, G))
    _compare(ctl, _random_q(ctl, u), dist0, seed)


#: An arm folded back into the robot: pairs with mj_geomDistance <= 0 (asserted below).
TOUCHING_Q = np.array([0.07, 2.7, -2.14, 2.65, -0.29, -0.44, 1.17, -0.52])


@pytest.mark.parametrize("jit", [True, False])
def test_self_rows_equal_the_reference_when_geoms_touch(jit):
    ctl = _controller(jit)
    m = ctl.robot.model
    q = TOUCHING_Q
    ctl.prepare(q)
    d = ctl.kin.data
    ft = np.zeros(6)
    _, gs, gas, _ = ctl._pairs
    touching = [
        i
        for i in range(len(gs))
        if mujoco.mj_geomDistance(m, d, int(gs[i]), int(gas[i]), 1.0, ft) <= 0
    ]
    assert touching  # the pose is what the test is about
    G = len(ctl._v_ids)
    taken = _compare(ctl, q, np.full(G, np.inf), 0)
    assert taken >= 1
    link, dist, direc = np.zeros((G, 3)), np.full(G, np.inf), np.zeros((G, 3))
    ctl._self_rows(link, dist, direc, np.zeros((G, 3, ctl.n)))
    rows = {int(ctl._pairs[0][i]) for i in touching}
    assert all(dist[g] == 0.0 for g in rows)
    assert all(abs(np.linalg.norm(direc[g]) - 1) < 1e-12 for g in rows)  # along the centres


def _with_self_springs(case: str):
    from springskin.sim.scenario import resolve_scenario
    from springskin.sim.variants import with_sensor_model

    scn = with_sensor_model(resolve_scenario(case), "vl53l5cx-4x4")
    r = scn.robot[0]
    mem = r.memory.model_copy(update={"self_springs": True})
    return scn.model_copy(update={"robot": [r.model_copy(update={"memory": mem})]})


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_run_with_self_springs_records_as_with_the_reference(mode, monkeypatch):
    """The self-collision scene (the gripper driven into the chassis) with the 4x4 zones and
    the memory's self springs: the run records the same, bit for bit, with the reference."""
    from springskin.sim.runner import simulate

    scn = _with_self_springs("self-collision")
    kin = mode == "kinematic"
    ours = simulate(scn, kinematic=kin, memory=True, duration=3.0)
    taken = []

    def ref(self, link, dist, direc, jac):
        before = dist.copy()
        reference_self_rows(self, link, dist, direc, jac)
        taken.append(int((dist != before).sum()))

    monkeypatch.setattr(SkinController, "_self_rows", ref)
    theirs = simulate(scn, kinematic=kin, memory=True, duration=3.0)
    assert sum(taken) > 0  # the self springs took rows in this run
    a, b = ours.arrays(), theirs.arrays()
    assert a.keys() == b.keys()
    for key in a:
        if a[key].dtype.kind in "fiub" and not key.endswith("ctrl_us"):  # not the step times
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
