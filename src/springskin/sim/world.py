"""World assembly with :class:`mujoco.MjSpec`: robots, obstacles, floor and lights.

Every robot is the shipped model attached at the world origin under the prefix
``"<robot name>/"``; its base joints then hold its world pose, so the controller's own
kinematics (on the robot model alone) and the world agree without any transform. Static
obstacles are world geoms, moving ones are mocap bodies that the simulation moves every physics
step. The floor is visual only: the robots ride on their base joints and nothing rests on it
physically (tables are static obstacles).

Contacts: every robot and obstacle geom collides with every other (MuJoCo's default bits); the
simulation counts them as collision events (see :mod:`springskin.sim.runner`). An obstacle of
kind ``"target"`` (the ball to pick in case 5) is the exception: it is drawn, but the sensors do
not see it and touching it is no collision, since reaching it is the task.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from springskin.errors import InvalidFile
from springskin.robot.resolve import RobotFileWarning, RobotModel
from springskin.sensing.proximity import PROBE_NAME, add_probe
from springskin.sim.contacts import CONTACT_MARGIN, near_contact_settings
from springskin.sim.robots import resolve_scenario_robots, servo_spec
from springskin.sim.scenario import ObstacleSpec, RobotSpec, Scenario, TableSpec
from springskin.sim.trajectory import PolylineTrajectory

__all__ = [
    "World",
    "RobotInWorld",
    "Mover",
    "build_world",
    "world_spec",
    "GEOM_TYPES",
    "CONTACT_MARGIN",
]


GEOM_TYPES = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "plane": mujoco.mjtGeom.mjGEOM_PLANE,
}


@dataclass
class RobotInWorld:
    """Where one robot lives inside the world model.

    Attributes:
        index: position in the scenario's robot list.
        spec: the robot's scenario entry.
        prefix: name prefix of its elements in the world.
        qpos_adr: (n,) indices of its joints in ``data.qpos``.
        dof_adr: (n,) indices in ``data.qvel``.
        act_pos: (n,) position-servo actuator ids; act_vel: (n,) velocity-servo ids.
        geoms: world geom ids of its collision geometry.
        bodies: local body name -> world body id.
        rigid_of_geom: world geom id -> world id of the jointed body it moves with.
        q_min, q_max: joint limits (n,).
        robot: the resolved robot (model, joint data, default frames, speed limits).
        followers: its mimic joints, ``(qpos index, leader's qpos index, c_0, c_1)`` arrays
            with q_f = c_0 + c_1 q_l; None when it has none.
    """

    index: int
    spec: RobotSpec
    prefix: str
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    act_pos: np.ndarray
    act_vel: np.ndarray
    geoms: np.ndarray
    bodies: dict[str, int]
    rigid_of_geom: dict[int, int]
    q_min: np.ndarray
    q_max: np.ndarray
    robot: RobotModel | None = None
    followers: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None


@dataclass
class Mover:
    """A moving obstacle: a mocap body following a trajectory."""

    mocap_id: int
    body_id: int
    trajectory: PolylineTrajectory


@dataclass
class World:
    """A compiled world with the indices the simulation needs."""

    model: mujoco.MjModel
    data: mujoco.MjData
    robots: list[RobotInWorld]
    obstacle_geoms: np.ndarray
    obstacle_names: dict[int, str]
    obstacle_kinds: dict[int, str]
    movers: list[Mover] = field(default_factory=list)
    target_names: dict[int, str] = field(default_factory=dict)

    def move_obstacles(self, t: float) -> None:
        """Place every moving obstacle where its trajectory is at time t."""
        for mv in self.movers:
            pos, _ = mv.trajectory(t)
            self.data.mocap_pos[mv.mocap_id] = pos

    def geom_name(self, g: int) -> str:
        """A readable name of a world geom: its own name, else its link's.

        An unnamed geom (a URDF's are all unnamed) is named by its body without the robot's
        prefix, with its index among the body's geoms when the body has several
        (``forearm_link``, ``base_link[1]``).
        """
        m = self.model
        nm = m.geom(int(g)).name
        if nm:
            return nm
        b = int(m.geom_bodyid[g])
        body = m.body(b).name.split("/", 1)[-1] if b else "world"
        if not body:
            return f"geom{int(g)}"
        if m.body_geomnum[b] > 1:
            return f"{body}[{int(g) - int(m.body_geomadr[b])}]"
        return body


def _quat(euler_deg: tuple[float, float, float]) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_euler2Quat(q, np.deg2rad(np.asarray(euler_deg, float)), "xyz")
    return q


def _size3(o: ObstacleSpec) -> list[float]:
    s = list(o.size)
    if o.type == "plane":
        return [s[0], s[1], 0.05]
    return s + [0.0] * (3 - len(s))


def _add_obstacle(spec: mujoco.MjSpec, o: ObstacleSpec) -> None:
    # a target (the object to grasp) is drawn but neither sensed nor collided with
    bits = 0 if o.kind == "target" else 1
    geom = {
        "name": o.name,
        "type": GEOM_TYPES[o.type],
        "size": _size3(o),
        "rgba": list(o.rgba),
        "contype": bits,
        "conaffinity": bits,
    }
    if o.motion is None:
        spec.worldbody.add_geom(pos=list(o.pos), quat=list(_quat(o.euler)), **geom)
        return
    body = spec.worldbody.add_body(
        name=o.name, mocap=True, pos=list(o.pos), quat=list(_quat(o.euler))
    )
    body.add_geom(**geom)


def _add_table(spec: mujoco.MjSpec, t: TableSpec) -> None:
    body = spec.worldbody.add_body(
        name=t.name, pos=[t.pos[0], t.pos[1], 0.0], quat=list(_quat((0, 0, t.yaw_deg)))
    )
    hx, hy = t.top[0] / 2, t.top[1] / 2
    body.add_geom(
        name=f"{t.name}_top",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, t.thickness / 2],
        pos=[0, 0, t.height - t.thickness / 2],
        rgba=list(t.rgba),
    )
    leg_h = (t.height - t.thickness) / 2
    inset = 2 * t.leg_radius
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        body.add_geom(
            name=f"{t.name}_leg{i}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[t.leg_radius, leg_h, 0],
            pos=[sx * (hx - inset), sy * (hy - inset), leg_h],
            rgba=list(t.rgba),
        )


def world_spec(scn: Scenario, robots: list[RobotModel] | None = None) -> mujoco.MjSpec:
    """The uncompiled world of a scenario: robots, obstacles, tables, floor and light.

    Obstacle geoms carry the near-contact margin and gap of
    :func:`springskin.sim.contacts.near_contact_settings`. :func:`build_world` compiles it;
    tests add bodies to it (a dropped ball) before compiling.

    Args:
        scn: the scenario.
        robots: its robots, resolved (:func:`springskin.sim.robots.resolve_scenario_robots`);
            resolved here when None.

    Raises:
        InvalidFile: a robot's model or frame is wrong.
    """
    if robots is None:
        robots = resolve_scenario_robots(scn)
    spec = mujoco.MjSpec()
    spec.modelname = scn.name
    # the robot model's own options, so attaching raises no conflict; then the scenario's
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.worldbody.add_light(pos=[0, 0, 4], dir=[0, 0, -1], diffuse=[0.8, 0.8, 0.8])
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[scn.floor_size[0], scn.floor_size[1], 0.05],
        pos=[scn.floor_center[0], scn.floor_center[1], 0.0],
        rgba=[0.85, 0.85, 0.82, 1],
        contype=0,
        conaffinity=0,
    )
    for r, rm in zip(scn.robot, robots, strict=True):
        frame = spec.worldbody.add_frame()
        spec.attach(servo_spec(rm), prefix=f"{r.name}/", frame=frame)
    spec.option.timestep = scn.physics_dt or scn.t_s
    has_mesh = any(g.type == mujoco.mjtGeom.mjGEOM_MESH for g in spec.geoms)
    if has_mesh:  # the simulated sensors measure meshes with a probe geom
        add_probe(spec)
    for o in scn.obstacle:
        _add_obstacle(spec, o)
    for t in scn.table:
        _add_table(spec, t)
    robot_prefixes = tuple(f"{r.name}/" for r in scn.robot)
    near = near_contact_settings(CONTACT_MARGIN)
    for g in spec.geoms:
        # A pair's margin and gap are the larger of its geoms': obstacles carry them, so
        # robot-obstacle pairs are reported within CONTACT_MARGIN (inactive: no force unless
        # they touch) while a robot's own link pairs are not (they would be many, every step).
        # The recipe depends on the MuJoCo version (springskin.sim.contacts).
        if g.name != "floor" and not g.name.startswith(robot_prefixes):
            g.margin = near.margin
            g.gap = near.gap
    return spec


def build_world(scn: Scenario, robots: list[RobotModel] | None = None) -> World:
    """Assemble and compile the MuJoCo world of a scenario.

    Args:
        scn: the scenario.
        robots: its robots, resolved (:func:`springskin.sim.robots.resolve_scenario_robots`);
            resolved here when None.

    Raises:
        InvalidFile: a robot's model or frame is wrong, or an initial configuration has the
            wrong length.
    """
    if robots is None:
        robots = resolve_scenario_robots(scn)
    model = world_spec(scn, robots).compile()
    data = mujoco.MjData(model)

    placed: list[RobotInWorld] = []
    robot_geoms: set[int] = set()
    for i, (r, rm) in enumerate(zip(scn.robot, robots, strict=True)):
        info = rm.info
        pre = f"{r.name}/"
        jids = [model.joint(pre + j).id for j in info.joint_names]
        adr = model.jnt_qposadr[jids]
        if len(adr) > 1 and np.any(np.diff(adr) != 1) and rm.joints and rm.joints.mimic:
            between = [
                f
                for f in rm.joints.mimic
                if adr[0] < model.jnt_qposadr[model.joint(pre + f).id] < adr[-1]
            ]
            raise InvalidFile(
                scn.source,
                f"robot[{i}] ({r.name!r}).joints",
                f"the mimic joints {', '.join(between)} sit between driven joints in the "
                "model's joint order, and the simulator drives one block of joints: lock them "
                "(leave their leader out of joints, or give it in locked)",
            )
        acts_p = [model.actuator(pre + j + "_pos").id for j in info.joint_names]
        acts_v = [model.actuator(pre + j + "_vel").id for j in info.joint_names]
        bodies = {
            model.body(b).name[len(pre) :]: b
            for b in range(model.nbody)
            if model.body(b).name.startswith(pre)
        }
        geoms = np.array(
            [g for g in range(model.ngeom) if model.geom_bodyid[g] in bodies.values()], int
        )
        rigid = {}
        for g in geoms:
            b = int(model.geom_bodyid[g])
            while model.body_jntnum[b] == 0 and model.body_parentid[b] != 0:
                b = int(model.body_parentid[b])
            rigid[int(g)] = b
        robot_geoms.update(int(g) for g in geoms)
        rw = RobotInWorld(
            index=i,
            spec=r,
            prefix=pre,
            qpos_adr=model.jnt_qposadr[jids].copy(),
            dof_adr=model.jnt_dofadr[jids].copy(),
            act_pos=np.array(acts_p),
            act_vel=np.array(acts_v),
            geoms=geoms,
            bodies=bodies,
            rigid_of_geom=rigid,
            q_min=info.q_min,
            q_max=info.q_max,
            robot=rm,
        )
        q0 = np.zeros(info.n) if r.initial_q is None else np.asarray(r.initial_q, float)
        if q0.shape != (info.n,):
            raise InvalidFile(
                scn.source,
                f"robot[{i}] ({r.name!r}).initial_q",
                f"expected {info.n} joint values, got {q0.size}",
            )
        data.qpos[rw.qpos_adr] = q0
        data.ctrl[rw.act_pos] = q0
        if rm.joints is not None and rm.joints.mimic:
            fol = [
                (
                    model.jnt_qposadr[model.joint(pre + f).id],
                    model.jnt_qposadr[model.joint(pre + lead).id],
                    c0,
                    c1,
                )
                for f, (lead, c0, c1) in rm.joints.mimic.items()
            ]
            fa, la, c0s, c1s = (np.array(col) for col in zip(*fol, strict=True))
            rw.followers = (fa.astype(int), la.astype(int), c0s.astype(float), c1s.astype(float))
            data.qpos[rw.followers[0]] = rw.followers[2] + rw.followers[3] * data.qpos[la]
        placed.append(rw)

    floor = model.geom("floor").id
    probe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, PROBE_NAME)
    targets = {model.geom(o.name).id for o in scn.obstacle if o.kind == "target"}
    obstacle_geoms = np.array(
        [
            g
            for g in range(model.ngeom)
            if g not in robot_geoms and g not in (floor, probe) and g not in targets
        ],
        int,
    )
    kinds = {o.name: o.kind for o in scn.obstacle} | {t.name: "furniture" for t in scn.table}
    names, kind_of = {}, {}
    for g in obstacle_geoms:
        nm = model.geom(int(g)).name
        names[int(g)] = nm
        base = nm.rsplit("_", 1)[0] if nm not in kinds else nm
        kind_of[int(g)] = kinds.get(nm, kinds.get(base, "obstacle"))
    movers = []
    for o in scn.obstacle:
        if o.motion is None:
            continue
        b = model.body(o.name)
        pts = np.vstack([np.asarray(o.pos, float), np.asarray(o.motion.waypoints, float)])
        traj = PolylineTrajectory(
            pts, speed=o.motion.speed, start_time=o.motion.start_time, loop=o.motion.loop
        )
        movers.append(Mover(int(model.body_mocapid[b.id]), b.id, traj))
    world = World(
        model,
        data,
        placed,
        obstacle_geoms,
        names,
        kind_of,
        movers,
        {g: model.geom(g).name for g in targets},
    )
    world.move_obstacles(0.0)
    mujoco.mj_forward(model, data)
    _warn_contacts_at_start(world)
    return world


def _warn_contacts_at_start(world: World) -> None:
    """Report the robots' contacts at t = 0 (self or with obstacles) when the world is built."""
    d = world.data
    owner = {int(g): rw.spec.name for rw in world.robots for g in rw.geoms}
    pairs = []
    for c in range(d.ncon):
        g1, g2 = int(d.contact.geom[c, 0]), int(d.contact.geom[c, 1])
        if d.contact.dist[c] > 0 or (g1 not in owner and g2 not in owner):
            continue
        pair = f"{world.geom_name(g1)}-{world.geom_name(g2)}"
        if pair not in pairs:
            pairs.append(pair)
    if pairs:
        warnings.warn(
            "in contact at t = 0 (each counts as a collision when the run starts): "
            + ", ".join(pairs)
            + "; an allowed pair of one robot goes in its FILE.acm.toml "
            "(springskin robot check FILE --write)",
            RobotFileWarning,
            stacklevel=3,
        )
