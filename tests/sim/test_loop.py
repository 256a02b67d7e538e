"""The simulation loop's shortcuts give what the plain computations give."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.sim._kernels import scan_contacts
from springskin.sim.runner import Simulation, simulate
from springskin.sim.scenario import resolve_scenario


def _contacts(d: mujoco.MjData) -> list[tuple[int, int, float]]:
    n = d.ncon
    return sorted(
        (int(g[0]), int(g[1]), round(float(x), 12))
        for g, x in zip(d.contact.geom[:n], d.contact.dist[:n], strict=True)
    )


@pytest.mark.parametrize("name", ["case2", "case5"])
def test_kinematic_mode_collision_pass_equals_the_full_position_stage(name):
    """Kinematic mode runs mj_kinematics + mj_collision instead of mj_fwdPosition."""
    sim = Simulation(resolve_scenario(name), kinematic=True)
    m = sim.world.model
    full, short = mujoco.MjData(m), mujoco.MjData(m)
    rng = np.random.default_rng(0)
    q0 = sim.world.data.qpos.copy()
    seen = 0
    for _ in range(200):
        full.qpos[:] = short.qpos[:] = q0 + rng.normal(size=m.nq) * 0.5
        mujoco.mj_fwdPosition(m, full)
        mujoco.mj_kinematics(m, short)
        mujoco.mj_collision(m, short)
        assert _contacts(short) == _contacts(full)
        seen += full.ncon
    assert seen > 0  # the poses did bring geoms within the contact margin


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), ncon=st.integers(0, 30), robots=st.integers(1, 3))
def test_contact_scan_kernel_equals_the_array_expressions(seed, ncon, robots):
    rng = np.random.default_rng(seed)
    owner = rng.integers(-1, robots, size=12)
    geom = rng.integers(0, 12, size=(ncon, 2))
    dist = rng.uniform(-0.05, 0.2, size=ncon)
    near = np.full(robots, np.inf)
    hits = scan_contacts(geom, dist, owner, near)
    own = owner[geom]
    for r in range(robots):
        mine = ((own[:, 0] == r) & (own[:, 1] != r)) | ((own[:, 1] == r) & (own[:, 0] != r))
        assert near[r] == (dist[mine].min() if mine.any() else np.inf)
    want = np.flatnonzero((dist <= 0) & ((own[:, 0] >= 0) | (own[:, 1] >= 0)))
    np.testing.assert_array_equal(hits, want)


def test_recorded_signals_equal_with_and_without_kernels(monkeypatch):
    """The numpy reference (SPRINGSKIN_NO_JIT=1) and the kernels record the same run."""
    scn = resolve_scenario("case2")
    fast = simulate(scn, kinematic=True, duration=1.5)
    monkeypatch.setenv("SPRINGSKIN_NO_JIT", "1")
    slow = simulate(scn, kinematic=True, duration=1.5)
    assert [len(r.events) for r in fast.robots] == [len(r.events) for r in slow.robots]
    for a, b in zip(fast.robots, slow.robots, strict=True):
        assert set(a.rec) == set(b.rec)
        for key in a.rec:
            if key == "ctrl_us":
                continue
            np.testing.assert_allclose(
                a.rec[key], b.rec[key], rtol=1e-7, atol=1e-9, equal_nan=True, err_msg=key
            )
        assert a.rec["q"].shape == (1500, 8)
        assert np.isfinite(a.rec["clearance"]).any()
