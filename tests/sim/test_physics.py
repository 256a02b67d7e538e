"""Physics sanity in the mode users run (dynamic): no phantom contact forces, real resting
contact, and a clearance signal that equals MuJoCo's exact distance.

These guard the near-contact recipe of :mod:`springskin.sim.contacts`: with the wrong margin/gap
for the installed MuJoCo, obstacles push the robots from 0.2 m away (4.0.x with margin = gap)
or let bodies sink through them (3.x with margin = 0).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from springskin.sim.contacts import CONTACT_MARGIN, near_contact_settings, probe
from springskin.sim.runner import Simulation
from springskin.sim.scenario import parse_scenario, resolve_scenario, shipped_scenarios
from springskin.sim.world import world_spec

CONTACT_ROWS = (
    mujoco.mjtConstraint.mjCNSTR_CONTACT_FRICTIONLESS,
    mujoco.mjtConstraint.mjCNSTR_CONTACT_PYRAMIDAL,
    mujoco.mjtConstraint.mjCNSTR_CONTACT_ELLIPTIC,
)


def contact_force(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """The joint force of the contact constraints alone: J_c^T f_c (nv,)."""
    rows = np.isin(d.efc_type[: d.nefc], CONTACT_ROWS)
    if not rows.any():
        return np.zeros(m.nv)
    if mujoco.mj_isSparse(m):
        J = np.zeros((d.nefc, m.nv))
        mujoco.mju_sparse2dense(J, d.efc_J, d.efc_J_rownnz, d.efc_J_rowadr, d.efc_J_colind)
    else:
        J = d.efc_J[: d.nefc * m.nv].reshape(d.nefc, m.nv)
    return J[rows].T @ d.efc_force[: d.nefc][rows]


def test_the_recipe_reports_a_near_pair_without_a_force_on_this_mujoco() -> None:
    near = near_contact_settings()
    ncon, nefc, force = probe(near.margin, near.gap, 0.5 * CONTACT_MARGIN)
    assert (ncon, nefc, force) == (1, 0, 0.0), mujoco.__version__
    # the same pair touching does produce a force
    ncon, nefc, force = probe(near.margin, near.gap, -0.002)
    assert ncon >= 1 and nefc > 0 and force > 0.0


def test_the_recipe_matches_the_installed_mujoco_major_version() -> None:
    major = int(mujoco.__version__.split(".")[0])
    expected = "mujoco-4" if major >= 4 else "mujoco-3"
    assert near_contact_settings().semantics == expected


@pytest.mark.parametrize("case", sorted(shipped_scenarios()))
def test_nothing_that_does_not_touch_feels_a_contact_force(case: str) -> None:
    """Dynamic mode, every shipped scenario: sampled physics steps with every contact pair
    farther than 1 mm apart have zero contact force on every joint."""
    sim = Simulation(resolve_scenario(case), kinematic=False)
    m, d = sim.world.model, sim.world.data
    move = sim.world.move_obstacles
    seen = {"checked": 0, "near": 0, "calls": 0}

    def checking_move(t: float) -> None:
        seen["calls"] += 1
        if seen["calls"] % 7 == 0 and d.ncon:
            dist = d.contact.dist[: d.ncon]
            if np.all(dist > 1e-3):
                seen["checked"] += 1
                seen["near"] += int(np.any(dist < CONTACT_MARGIN))
                f = contact_force(m, d)
                assert np.abs(f).max(initial=0.0) == 0.0, (case, t, f)
                assert np.all(d.contact.exclude[: d.ncon] != 0), (case, t)
        move(t)

    sim.world.move_obstacles = checking_move
    rec = sim.run()
    # where the robot came within the reporting band, the check saw near pairs
    closest = min(np.nanmin(r.rec["clearance"], initial=np.inf) for r in rec.robots)
    if closest < 0.9 * CONTACT_MARGIN:
        assert seen["near"] > 0, (case, closest)


def drop_scene(obstacle: dict) -> dict:
    return {
        "name": "drop",
        "t_s": 0.002,
        "duration": 1.0,
        "robot": [
            {
                "skin": "base8",
                "initial_q": [0, 0, 0, 0, 1.4, 1.0, 0.5, 0],
                "controller": "nsb-linear",
                "task": "planar",
                "path": {"points": [[0, 0], [0.1, 0]], "speed": 0.1},
            }
        ],
        "obstacle": [obstacle],
    }


PRIMITIVES = {
    "sphere": ({"type": "sphere", "size": [0.2]}, 0.2),
    "box": ({"type": "box", "size": [0.3, 0.3, 0.1]}, 0.1),
    "cylinder": ({"type": "cylinder", "size": [0.25, 0.1]}, 0.1),
    "capsule": ({"type": "capsule", "size": [0.1, 0.3], "euler": [90, 0, 0]}, 0.1),
    "plane": ({"type": "plane", "size": [1.0, 1.0]}, 0.0),
}


@pytest.mark.parametrize("kind", sorted(PRIMITIVES))
def test_a_dropped_ball_comes_to_rest_touching_each_obstacle_primitive(kind: str) -> None:
    geom, top = PRIMITIVES[kind]
    centre = [5.0, 5.0, 0.5]
    scn = parse_scenario(drop_scene({"name": "target", "pos": centre, **geom}), "inline")
    spec = world_spec(scn)
    radius = 0.05
    ball = spec.worldbody.add_body(name="dropped", pos=[5.0, 5.0, centre[2] + top + 0.3])
    ball.add_freejoint()
    ball.add_geom(name="dropped", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0])
    m = spec.compile()
    d = mujoco.MjData(m)
    for _ in range(int(3.0 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    g_ball, g_obs = m.geom("dropped").id, m.geom("target").id
    gap = mujoco.mj_geomDistance(m, d, g_ball, g_obs, 1.0, np.zeros(6))
    assert abs(gap) < 2e-3, (kind, gap)
    b = m.body("dropped").id
    assert np.linalg.norm(d.cvel[b]) < 1e-2, (kind, d.cvel[b])  # at rest


def test_recorded_clearance_equals_mujocos_exact_distance() -> None:
    """One physics step per tick: the clearance recorded for tick k is the exact
    robot-obstacle distance after that tick's step, as mj_geomDistance gives it.

    The pillar is a box: MuJoCo 3.3.7's mj_geomDistance returns 0 for some cylinder-cylinder
    pairs 0.1 m apart (the youBot's wheels against a cylinder) while its contacts are right.
    """
    scn = parse_scenario(
        drop_scene(
            {"name": "pillar", "type": "box", "size": [0.15, 0.15, 0.5], "pos": [1.0, 0.05, 0.5]}
        )
        | {"duration": 6.0, "t_s": 0.005, "physics_dt": 0.005},
        "inline",
    )
    r = scn.robot[0]
    scn_robot = r.model_copy(
        update={
            "path": r.path.model_copy(update={"points": [(0.0, 0.0), (2.0, 0.0)]}),
            "skin_params": {"rest_length": 0.3, "threshold": 0.15, "range": 1.0},
        }
    )
    scn = scn.model_copy(update={"robot": [scn_robot]})
    sim = Simulation(scn, kinematic=False)
    m, d = sim.world.model, sim.world.data
    rw = sim.world.robots[0]
    obstacle = m.geom("pillar").id
    exact: list[float] = []
    acc = sim.accounting
    record = acc.tick_clearance

    def measuring_record(k: int, last: int, out: list[np.ndarray], at: int | None = None) -> None:
        # the state after tick k's step, when the loop records its clearance (the loop brings
        # the geometry to the joint positions only before the next tick's sensing)
        fromto = np.zeros(6)
        exact.append(
            min(mujoco.mj_geomDistance(m, d, int(g), obstacle, 10.0, fromto) for g in rw.geoms)
        )
        record(k, last, out, at=at)

    acc.tick_clearance = measuring_record
    rec = sim.run()
    clearance = rec.robots[0].rec["clearance"][: len(exact)]
    exact_arr = np.array(exact)
    sampled = np.isfinite(clearance)
    assert sampled.sum() > 100  # near the pillar it is recorded every tick
    assert np.nanmin(clearance) < CONTACT_MARGIN
    np.testing.assert_allclose(clearance[sampled], exact_arr[sampled], atol=1e-6)
