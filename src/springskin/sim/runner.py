"""The control loop: sense, control, actuate, record.

Every control period t_s, for every robot:

1. read its joint positions (what a real robot's encoders give);
2. compute its sensor points, their Jacobians and the controlled point's pose with its *own*
   kinematics (:class:`springskin.robot.MujocoKinematics` on the robot model alone);
3. simulate its proximity sensors, sitting at those points, against the world's geometry
   (:class:`springskin.sensing.ProximitySensors`): the controller never sees the obstacles;
4. step its controller and hold the command for the period.

Then the world advances ``t_s / physics_dt`` physics steps. In ``dynamic`` mode MuJoCo integrates
the forward dynamics with the robots' joint servos: a position servo on a reference that
integrates the commanded velocity (its lead over the measured position clamped to
:data:`REF_LEAD_MAX`, an anti-windup, and the reference kept within the joint limits) plus
velocity feedback on the command itself, and gravity compensation on the arm (gains in the
robot's MJCF). In ``kinematic`` mode the command is integrated exactly (no dynamics), and only
the geometry and the contacts are computed (``mj_kinematics`` and ``mj_collision``: the
contacts equal those of the full position stage,
tests/sim/test_loop.py). Moving obstacles advance every physics step. Contacts are
counted as collision events after every physics step. The clearance between each robot's
geometry and everything else is exact: MuJoCo reports every robot-obstacle pair within the
contact band (:data:`springskin.sim.contacts.CONTACT_MARGIN`) with its distance, robot-robot
pairs within it are measured with ``mj_geomDistance`` every tick, and the minimum over the
tick is recorded; while nothing is that close, it is computed every :data:`CLEARANCE_EVERY`
ticks (NaN in between).

Before the clock of a run starts, one untimed tick per robot loads the compiled kernels
(:mod:`springskin._jit`); the controller and the sensor noise are then reset, so the run is
exactly what it would be without it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from springskin._jit import jit_enabled
from springskin.control import Limits, TickInput, make_controller
from springskin.errors import InvalidFile, InvalidName, SpringskinError
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import DEFAULT_QDOT_MAX
from springskin.robot.skin import PRESET_NAMES, Skin, load_skin, preset
from springskin.sensing import ProximitySensors, SensorModel
from springskin.sim.checks import check_start, param_error
from springskin.sim.contacts import CONTACT_MARGIN as MARGIN
from springskin.sim.scenario import RobotSpec, Scenario
from springskin.sim.trajectory import PolylineTrajectory
from springskin.sim.world import RobotInWorld, World, build_world

__all__ = [
    "Simulation",
    "RobotRun",
    "Recording",
    "CollisionEvent",
    "REF_LEAD_MAX",
    "robot_skin",
    "scenario_skin",
    "simulate",
]

#: Largest lead of a servo's reference over the measured joint position [m or rad].
REF_LEAD_MAX = 0.05
#: Replay frames per second recorded for the 3D replay.
REPLAY_FPS = 30.0
#: Ticks between exact clearance computations while nothing is within the contact margin.
CLEARANCE_EVERY = 50
#: Chain distance (in jointed links) up to which a sensor does not see its own robot's links.
SELF_SENSING_SKIP = 2


@dataclass
class CollisionEvent:
    """The start of a contact between two geoms.

    Attributes:
        t: time [s].
        robot: the robot involved (the first one for robot-robot contacts).
        kind: "obstacle", "robot" (another robot) or "self".
        geom1: the robot's geom; geom2: the other one.
    """

    t: float
    robot: str
    kind: str
    geom1: str
    geom2: str


@dataclass
class RobotRun:
    """One robot's run-time pieces and its recorded signals.

    ``range_cut`` holds the per-sensor ranges when they differ (the simulated sensors see up to
    the largest; farther readings are cut to "nothing seen"), None when all are equal. ``log``
    collects one tuple per tick during a run (references to that tick's fresh arrays); the run
    turns it into the arrays of ``rec`` at its end. ``slices`` locates the robot's joints in
    the world's MjData during a run.
    """

    world: RobotInWorld
    skin: Skin
    kin: MujocoKinematics
    controller: object
    path: PolylineTrajectory
    frame: str
    sensors: ProximitySensors
    switches: list[tuple[int, float, np.ndarray]]
    R_d: np.ndarray
    z_planar: float
    rec: dict[str, np.ndarray] = field(default_factory=dict)
    events: list[CollisionEvent] = field(default_factory=list)
    q_ref: np.ndarray = field(default_factory=lambda: np.zeros(0))
    qdot_cmd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    range_cut: np.ndarray | None = None
    log: list[tuple] = field(default_factory=list)
    slices: _Slices | None = None

    @property
    def name(self) -> str:
        """The robot's name."""
        return self.world.spec.name


@dataclass
class Recording:
    """Everything a run recorded.

    Attributes:
        scenario: the scenario.
        controller_names: the controller of each robot.
        t: (T,) tick times [s].
        robots: per-robot runs with their signals in ``rec``.
        obstacle_pos: (T, M, 3) positions of the moving obstacles.
        replay: geometry frames for the 3D replay (see :meth:`Simulation.replay_arrays`).
        wall_time_s: wall-clock time of the loop [s].
        world: the simulated world.
        mode: "dynamic" or "kinematic", as run.
    """

    scenario: Scenario
    controller_names: list[str]
    t: np.ndarray
    robots: list[RobotRun]
    obstacle_pos: np.ndarray
    replay: dict[str, np.ndarray]
    wall_time_s: float
    world: World
    mode: str = "dynamic"

    def arrays(self) -> dict[str, np.ndarray]:
        """All signals as named arrays (``<robot>/<signal>``), for ``trajectory.npz``."""
        out: dict[str, np.ndarray] = {"t": self.t, "obstacle_pos": self.obstacle_pos}
        for r in self.robots:
            for k, v in r.rec.items():
                out[f"{r.name}/{k}"] = v
            out[f"{r.name}/sensor_names"] = np.array(r.skin.names)
            out[f"{r.name}/rest_length"] = np.asarray(r.skin.rest_length)
            out[f"{r.name}/threshold"] = np.asarray(r.skin.threshold)
            out[f"{r.name}/range"] = np.asarray(r.skin.range, float)
        for k, v in self.replay.items():
            out[f"replay/{k}"] = v
        return out

    def save(self, path: Path) -> None:
        """Write ``trajectory.npz``."""
        np.savez_compressed(path, **self.arrays())


def _solve_arm_ik(
    kin: MujocoKinematics, q0: np.ndarray, target: np.ndarray, frame: str, arm: np.ndarray
) -> np.ndarray:
    """Move only the joints in ``arm`` so that ``frame`` reaches ``target`` (damped LS)."""
    q = q0.copy()
    lo, hi = kin.info.q_min, kin.info.q_max
    for _ in range(500):
        fp = kin.frame_pose(q, frame)
        e = target - fp.pos
        if np.linalg.norm(e) < 1e-6:
            break
        J = fp.jac[:3][:, arm]
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), e)
        q[arm] = np.clip(q[arm] + np.clip(dq, -0.2, 0.2), lo[arm], hi[arm])
    return q


def scenario_skin(scn: Scenario, i: int, links: tuple[str, ...]) -> Skin:
    """The skin of the scenario's robot ``i`` (see :func:`robot_skin`)."""
    return robot_skin(scn.robot[i], links, base_dir=scn.base_dir, source=scn.source, i=i)


def robot_skin(
    r: RobotSpec, links: tuple[str, ...], *, base_dir: Path, source: str, i: int = 0
) -> Skin:
    """A robot's skin: a preset or a file (relative to ``base_dir``), with its overrides.

    Raises:
        InvalidName: neither a preset nor an existing file.
        InvalidFile: the skin parameters do not apply (names ``source`` and the field).
    """
    if r.skin in PRESET_NAMES:
        skin = preset(r.skin, links)
    else:
        p = Path(r.skin)
        if not p.is_absolute():
            p = base_dir / p
        if not p.exists():
            raise InvalidName("skin preset or file", r.skin, PRESET_NAMES)
        skin = load_skin(p, links)
    if r.skin_params or r.skin_per_link:
        try:
            skin = skin.with_params(per_link=r.skin_per_link, **r.skin_params)
        except SpringskinError as err:
            raise InvalidFile(source, f"robot[{i}].skin_params", str(err)) from None
    return skin


class Simulation:
    """A scenario made ready to run.

    Args:
        scn: the validated scenario.
        controller: override every robot's controller by this name.
        kinematic: force kinematic mode.
        duration: override the duration [s].
    """

    def __init__(
        self,
        scn: Scenario,
        *,
        controller: str | None = None,
        kinematic: bool = False,
        duration: float | None = None,
    ) -> None:
        from springskin.peers import register_peers

        register_peers()  # qp-damper becomes a controller name
        self.scn = scn
        self.mode = "kinematic" if kinematic else scn.mode
        self.duration = scn.duration if duration is None else float(duration)
        if self.duration <= 0:
            raise SpringskinError(f"duration must be positive, got {self.duration}")
        self.world = build_world(scn)
        self.controller_override = controller
        self.runs = [self._make_run(rw) for rw in self.world.robots]
        check_start(scn, self.world)  # refuse overlaps and initial_q outside the limits
        self._setup_geometry_pairs()

    # -- set-up ------------------------------------------------------------------------------
    def _skin(self, r: RobotSpec, i: int, links: tuple[str, ...]) -> Skin:
        return scenario_skin(self.scn, i, links)

    def _make_run(self, rw: RobotInWorld) -> RobotRun:
        r, i, scn = rw.spec, rw.index, self.scn
        kin = MujocoKinematics(r.model)
        info = kin.info
        skin = self._skin(r, i, info.link_names)
        q0 = self.world.data.qpos[rw.qpos_adr].copy()
        frame = info.base_site if r.task == "planar" else info.ee_site
        pts = np.asarray(r.path.points, float)
        if r.initial_ik and r.task != "planar":
            arm = np.array([j for j, t in enumerate(info.joint_names) if not t.startswith("base")])
            q0 = _solve_arm_ik(kin, q0, pts[0], frame, arm)
            self.world.data.qpos[rw.qpos_adr] = q0
            self.world.data.ctrl[rw.act_pos] = q0
            mujoco.mj_forward(self.world.model, self.world.data)
        fp = kin.frame_pose(q0, frame)
        if pts.shape[1] == 2:  # a planar path runs at the controlled point's initial height
            pts = np.column_stack([pts, np.full(len(pts), fp.pos[2])])
        path = PolylineTrajectory(
            pts,
            speed=r.path.speed,
            durations=None if r.path.durations is None else np.asarray(r.path.durations),
            start_time=r.path.start_time,
        )
        if r.path.euler_deg is not None:
            quat = np.zeros(4)
            mujoco.mju_euler2Quat(quat, np.deg2rad(np.asarray(r.path.euler_deg)), "xyz")
            R_d = np.zeros(9)
            mujoco.mju_quat2Mat(R_d, quat)
            R_d = R_d.reshape(3, 3)
        else:
            R_d = fp.R.copy()
        qdot_max = (
            np.asarray(r.limits.qdot_max, float)
            if r.limits.qdot_max is not None
            else np.asarray(DEFAULT_QDOT_MAX[r.model], float)
        )
        if qdot_max.shape != (info.n,):
            raise InvalidFile(
                scn.source, f"robot[{i}].limits.qdot_max", f"expected {info.n} values"
            )
        name = self.controller_override or r.controller
        try:
            ctrl = make_controller(
                name,
                n=info.n,
                limits=Limits(qdot_max=qdot_max, q_min=info.q_min, q_max=info.q_max),
                dt=scn.t_s,
                task=r.task,
                **r.params,
            )
        except InvalidName:
            raise
        except SpringskinError as err:
            raise param_error(scn.source, f"robot[{i}] ({r.name!r}).params", err) from None
        sensors = self._make_sensors(rw, skin)
        switches = []
        for j, sw in enumerate(r.sensor_switch):
            if sw.sensor not in skin.names:
                raise InvalidFile(
                    scn.source,
                    f"robot[{i}].sensor_switch[{j}].sensor",
                    f"unknown sensor {sw.sensor!r}; valid: {', '.join(skin.names)}",
                )
            switches.append((skin.names.index(sw.sensor), sw.off_within, np.asarray(sw.of)))
        rng = np.asarray(skin.range, float)
        return RobotRun(
            range_cut=None if np.all(rng == rng.max()) else rng,
            world=rw,
            skin=skin,
            kin=kin,
            controller=ctrl,
            path=path,
            frame=frame,
            sensors=sensors,
            switches=switches,
            R_d=R_d,
            z_planar=float(fp.pos[2]),
        )

    def _make_sensors(self, rw: RobotInWorld, skin: Skin) -> ProximitySensors:
        m = self.world.model
        own = set(int(g) for g in rw.geoms)
        others = [int(g) for o in self.world.robots if o is not rw for g in o.geoms]
        seen = list(self.world.obstacle_geoms) + others
        if self.scn.sensor_model.self_sensing:
            seen += sorted(own)
        seen_arr = np.array(seen, int)
        bodies = np.array([rw.bodies[link] for link in skin.links], int)

        def rigid(b: int) -> int:
            while m.body_jntnum[b] == 0 and m.body_parentid[b] != 0:
                b = int(m.body_parentid[b])
            return b

        def chain(b: int) -> list[int]:
            out = []
            while b > 0:
                if m.body_jntnum[b] > 0:
                    out.append(b)
                b = int(m.body_parentid[b])
            return out

        exclude = np.zeros((len(skin), len(seen_arr)), bool)
        for k, b in enumerate(bodies):
            rb = rigid(int(b))
            up = chain(rb)
            for j, g in enumerate(seen_arr):
                if int(g) not in own:
                    continue
                rg = rw.rigid_of_geom[int(g)]
                up_g = chain(rg)
                if rg in up:
                    dist = up.index(rg)
                elif rb in up_g:
                    dist = up_g.index(rb)
                else:
                    dist = SELF_SENSING_SKIP + 1
                exclude[k, j] = dist <= SELF_SENSING_SKIP
        sm = self.scn.sensor_model
        model = SensorModel(
            range=float(np.max(skin.range)),
            fov_deg=sm.fov_deg,
            noise_std=sm.noise_std,
            dropout=sm.dropout,
            seed=self.scn.seed * 1009 + rw.index,
        )
        return ProximitySensors(m, seen_arr, exclude=exclude, sensor_model=model)

    def _setup_geometry_pairs(self) -> None:
        """Index pairs for collision accounting and clearance."""
        m = self.world.model
        owner = np.full(m.ngeom, -1, int)
        for rw in self.world.robots:
            owner[rw.geoms] = rw.index
        self._owner = owner
        rb = m.geom_rbound
        plane = int(mujoco.mjtGeom.mjGEOM_PLANE)

        def pairs(rw: RobotInWorld, with_obstacles: bool) -> tuple[np.ndarray, ...]:
            others = [int(g) for o in self.world.robots if o is not rw for g in o.geoms]
            targets = np.array(
                (list(self.world.obstacle_geoms) if with_obstacles else []) + others, int
            )
            a = np.repeat(rw.geoms, len(targets))
            b = np.tile(targets, len(rw.geoms))
            return a, b, rb[a] + rb[b], m.geom_type[b] == plane

        # robot-robot pairs (checked every tick when close), and all pairs (sparse fallback)
        self._robot_pairs = [pairs(rw, False) for rw in self.world.robots]
        self._self_pairs = [_self_pairs(m, rw.geoms) for rw in self.world.robots]
        self._all_pairs = [pairs(rw, True) for rw in self.world.robots]
        self._touching: set[tuple[int, int]] = set()
        self._fromto = np.zeros(6)
        self._near = np.full(len(self.world.robots), np.inf)
        if jit_enabled():
            from springskin.sim._kernels import scan_contacts

            self._scan = scan_contacts
        else:
            self._scan = None

    # -- per tick ----------------------------------------------------------------------------
    def _clearance_exact(self, pairs: tuple[np.ndarray, ...], within: float = np.inf) -> float:
        """Exact minimum distance over geom pairs [m] (inf if none is closer than ``within``).

        Pairs are visited in the order of a bounding-sphere lower bound and the search stops
        once no pair can be closer.
        """
        m, d = self.world.model, self.world.data
        a, b, rsum, plane = pairs
        if len(a) == 0:
            return np.inf
        centre = np.linalg.norm(d.geom_xpos[a] - d.geom_xpos[b], axis=1)
        lower = np.where(plane, -np.inf, centre - rsum)
        best = within
        for j in np.argsort(lower):
            if lower[j] >= best:
                break
            dist = mujoco.mj_geomDistance(m, d, int(a[j]), int(b[j]), 10.0, self._fromto)
            best = min(best, dist)
        return float(best) if best < within else np.inf

    def _check_contacts(self, t: float) -> None:
        """Collision events and near distances from MuJoCo's contact list.

        Obstacle geoms carry the margin and gap of :func:`springskin.sim.contacts.
        near_contact_settings`: MuJoCo then reports every robot-obstacle pair closer than
        :data:`CONTACT_MARGIN` with its exact distance, and only pairs that touch
        (distance <= 0) produce contact forces.
        """
        d = self.world.data
        ncon = d.ncon
        if ncon == 0:
            if self._touching:
                self._touching = set()
            return
        contact = d.contact
        geom = contact.geom[:ncon]
        dist = contact.dist[:ncon]
        owner = self._owner
        if self._scan is not None:
            hits = self._scan(geom, dist, owner, self._near)
        else:
            own = owner[geom]
            for r in range(len(self.runs)):
                mine = own == r
                near = mine[:, 0] ^ mine[:, 1]
                if near.any():
                    self._near[r] = min(self._near[r], float(dist[near].min()))
            hits = np.flatnonzero((dist <= 0) & ((own[:, 0] >= 0) | (own[:, 1] >= 0)))
        if len(hits) == 0:
            if self._touching:
                self._touching = set()
            return
        now: set[tuple[int, int]] = set()
        for c in hits:
            g1, g2 = int(geom[c, 0]), int(geom[c, 1])
            o1, o2 = int(owner[g1]), int(owner[g2])
            if o1 < 0:
                g1, g2, o1, o2 = g2, g1, o2, o1
            pair = (g1, g2)
            now.add(pair)
            if pair in self._touching:
                continue
            kind = "obstacle" if o2 < 0 else ("self" if o1 == o2 else "robot")
            ev = CollisionEvent(
                t, self.runs[o1].name, kind, self.world.geom_name(g1), self.world.geom_name(g2)
            )
            self.runs[o1].events.append(ev)
            if kind == "robot":
                self.runs[o2].events.append(
                    CollisionEvent(t, self.runs[o2].name, kind, ev.geom2, ev.geom1)
                )
        self._touching = now

    def run(self, progress: Callable[[int, int], None] | None = None) -> Recording:
        """Run the scenario to its end.

        Args:
            progress: called as ``progress(done_ticks, total_ticks)`` now and then.
        """
        scn, world = self.scn, self.world
        m, d = world.model, world.data
        t_s, sub = scn.t_s, scn.substeps
        dt = t_s / sub
        T = int(round(self.duration / t_s))
        every = max(1, int(round(1.0 / (REPLAY_FPS * t_s))))
        frames = np.arange(0, T, every)
        replay_pos = np.zeros((len(frames), m.ngeom, 3), np.float32)
        replay_mat = np.zeros((len(frames), m.ngeom, 9), np.float32)
        t_arr = np.arange(T) * t_s
        obstacle_pos = np.zeros((T, len(world.movers), 3))
        for run in self.runs:
            run.log = []
            run.rec = {"sensor_pos": np.zeros((len(frames), len(run.skin), 3), np.float32)}
            run.q_ref = d.qpos[run.world.qpos_adr].copy()
        kinematic = self.mode == "kinematic"
        clearance = [np.zeros(T) for _ in self.runs]
        self_clearance = [np.full(len(frames), np.inf) for _ in self.runs]
        for run in self.runs:
            run.slices = _Slices.of(run.world)
        # views into MjData's arrays (the buffers stay put); fancy indexing would copy
        views = [sl.views(d) for sl in (run.slices for run in self.runs)]
        for run in self.runs:
            # One dry tick loads the compiled kernels (a one-time cost of the process) before
            # the clock starts; then the controller and the sensor noise start afresh.
            self._control_tick(run, 0, 0.0, False, 0)
            run.log.clear()
            run.qdot_cmd = np.zeros(run.kin.n)
            if hasattr(run.controller, "reset"):
                run.controller.reset()
            run.sensors.reset()
        if self._scan is not None:
            self._scan(d.contact.geom[:0], d.contact.dist[:0], self._owner, self._near)
        movers = len(world.movers) > 0
        mocap_ids = np.array([mv.mocap_id for mv in world.movers], int)
        frame_i = 0
        wall0 = time.perf_counter()
        for k in range(T):
            t = k * t_s
            record_frame = k % every == 0
            for run in self.runs:
                self._control_tick(run, k, t, record_frame, frame_i)
            if record_frame:
                replay_pos[frame_i] = d.geom_xpos
                replay_mat[frame_i] = d.geom_xmat
                for i, sp in enumerate(self._self_pairs):
                    self_clearance[i][frame_i] = self._clearance_exact(sp)
                frame_i += 1
            if movers:
                obstacle_pos[k] = d.mocap_pos[mocap_ids]
            for s in range(sub):
                ts = t + s * dt
                world.move_obstacles(ts)
                for run, (qpos, qvel, ctrl_pos, ctrl_vel) in zip(self.runs, views, strict=True):
                    qdot = run.qdot_cmd
                    if kinematic:
                        qpos += qdot * dt
                        qvel[:] = qdot
                    else:
                        ref = run.q_ref + qdot * dt
                        np.minimum(ref, qpos + REF_LEAD_MAX, out=ref)
                        np.maximum(ref, qpos - REF_LEAD_MAX, out=ref)
                        np.clip(ref, run.world.q_min, run.world.q_max, out=ref)
                        run.q_ref = ref
                        ctrl_pos[:] = ref
                        ctrl_vel[:] = qdot
                if kinematic:  # geometry and contacts are all that is read: no inertia, no forces
                    d.time = ts + dt
                    mujoco.mj_kinematics(m, d)
                    mujoco.mj_collision(m, d)
                else:
                    mujoco.mj_step(m, d)
                if d.ncon:
                    self._check_contacts(ts + dt)
                elif self._touching:
                    self._touching = set()
            for i in range(len(self.runs)):
                near = self._near[i]
                if len(self._robot_pairs[i][0]):
                    near = min(near, self._clearance_exact(self._robot_pairs[i], MARGIN))
                if near < np.inf:
                    clearance[i][k] = near
                elif k % CLEARANCE_EVERY == 0 or k == T - 1:
                    clearance[i][k] = self._clearance_exact(self._all_pairs[i])
                else:
                    clearance[i][k] = np.nan
                self._near[i] = np.inf
            if progress is not None and (k % 500 == 0 or k == T - 1):
                progress(k + 1, T)
        wall = time.perf_counter() - wall0
        for run, c, sc in zip(self.runs, clearance, self_clearance, strict=True):
            run.rec.update(_assemble(run.log, len(run.skin), run.kin.n))
            run.rec["clearance"] = c
            run.rec["self_clearance"] = sc
            run.log = []
        replay = {
            "t": frames * t_s,
            "geom_pos": replay_pos,
            "geom_mat": replay_mat,
            "geom_type": m.geom_type.copy(),
            "geom_size": m.geom_size.copy(),
            "geom_rgba": m.geom_rgba.copy(),
            "geom_owner": self._owner.copy(),
        }
        return Recording(
            scenario=scn,
            controller_names=[
                self.controller_override or r.world.spec.controller for r in self.runs
            ],
            t=t_arr,
            robots=self.runs,
            obstacle_pos=obstacle_pos,
            replay=replay,
            wall_time_s=wall,
            world=world,
            mode=self.mode,
        )

    def _control_tick(self, run: RobotRun, k: int, t: float, record_frame: bool, fi: int) -> None:
        d = self.world.data
        sl = run.slices
        q = d.qpos[sl.qpos].copy()
        sp, fp = run.kin.tick(q, run.skin, run.frame)
        # The simulated sensors sit where the kinematics puts them: in simulation the joint
        # positions are exact and the robot model is the world's, so this is the true pose.
        readings = run.sensors.read(d, sp.pos, sp.normal)
        dist = readings.distance
        if run.range_cut is not None:
            beyond = dist > run.range_cut
            if beyond.any():
                dist = np.where(beyond, np.inf, dist)
        x_d, xdot_d = run.path.pose_and_twist(t)
        enabled = run.skin.enabled
        if run.switches:
            enabled = enabled.copy()
            for idx, radius, point in run.switches:
                if np.linalg.norm(fp.pos - point) < radius:
                    enabled[idx] = False
        inp = TickInput(
            q,
            sp.pos,
            sp.jac,
            dist,
            readings.direction,
            readings.valid,
            run.skin.rest_length,
            run.skin.threshold,
            enabled,
            fp.pos,
            fp.R,
            fp.jac,
            x_d,
            run.R_d,
            xdot_d,
            t,
        )
        clock = time.perf_counter_ns
        t0 = clock()
        cmd = run.controller.step(inp)
        elapsed = clock() - t0
        run.qdot_cmd = qdot = cmd.qdot.copy()
        run.log.append(
            (q, qdot, d.qvel[sl.dof].copy(), fp.pos, x_d, dist, cmd.diagnostics, enabled, elapsed)
        )
        if record_frame:
            run.rec["sensor_pos"][fi] = sp.pos


def _self_pairs(m: mujoco.MjModel, geoms: np.ndarray) -> tuple[np.ndarray, ...]:
    """A robot's own geom pairs that MuJoCo would collide: what a self-collision can be.

    Pairs on one rigid body, on a parent and its child (MuJoCo's parent filter) or excluded by
    the model are left out, as are pairs whose contype and conaffinity bits never meet.
    """
    weld = m.body_weldid
    excluded = {int(sig) for sig in m.exclude_signature}
    a, b = [], []
    for i, g1 in enumerate(geoms):
        for g2 in geoms[i + 1 :]:
            w1, w2 = int(weld[m.geom_bodyid[g1]]), int(weld[m.geom_bodyid[g2]])
            if w1 == w2 or weld[m.body_parentid[w1]] == w2 or weld[m.body_parentid[w2]] == w1:
                continue
            if ((min(w1, w2) << 16) + max(w1, w2)) in excluded:
                continue
            bits = (m.geom_contype[g1] & m.geom_conaffinity[g2]) | (
                m.geom_contype[g2] & m.geom_conaffinity[g1]
            )
            if bits:
                a.append(int(g1))
                b.append(int(g2))
    a_arr, b_arr = np.array(a, int), np.array(b, int)
    rsum = m.geom_rbound[a_arr] + m.geom_rbound[b_arr]
    return a_arr, b_arr, rsum, np.zeros(len(a_arr), bool)


@dataclass(frozen=True)
class _Slices:
    """Where a robot's joints sit in MjData: slices when evenly spaced (views), else indices."""

    qpos: slice | np.ndarray
    dof: slice | np.ndarray
    act_pos: slice | np.ndarray
    act_vel: slice | np.ndarray

    @staticmethod
    def _one(idx: np.ndarray) -> slice | np.ndarray:
        idx = np.asarray(idx, int)
        if len(idx) == 1:
            return slice(int(idx[0]), int(idx[0]) + 1)
        if len(idx) > 1:
            step = int(idx[1] - idx[0])
            if step > 0 and np.array_equal(idx, idx[0] + step * np.arange(len(idx))):
                return slice(int(idx[0]), int(idx[-1]) + 1, step)
        return idx

    def views(self, d: mujoco.MjData) -> tuple[np.ndarray, ...]:
        """Writable views of the robot's qpos, qvel and servo controls in ``d``.

        Raises:
            SpringskinError: the robot's joints or actuators are not evenly spaced in MjData
                (the world builder attaches each robot as one block, so they are).
        """
        parts = ((d.qpos, self.qpos), (d.qvel, self.dof), (d.ctrl, self.act_pos))
        parts += ((d.ctrl, self.act_vel),)
        if not all(isinstance(idx, slice) for _, idx in parts):
            raise SpringskinError("robot joints and actuators must be evenly spaced in MjData")
        return tuple(arr[idx] for arr, idx in parts)

    @classmethod
    def of(cls, rw: RobotInWorld) -> _Slices:
        one = cls._one
        return cls(one(rw.qpos_adr), one(rw.dof_adr), one(rw.act_pos), one(rw.act_vel))


def _assemble(log: list[tuple], N: int, n: int) -> dict[str, np.ndarray]:
    """Turn the per-tick log of a run into the recorded signals (one array each)."""
    T = len(log)
    if T == 0:
        empty = {"q": (0, n), "qdot_cmd": (0, n), "qdot": (0, n), "x": (0, 3), "x_d": (0, 3)}
        out = {key: np.zeros(shape) for key, shape in empty.items()}
        for key in ("distance", "eps"):
            out[key] = np.zeros((0, N))
        for key in ("active", "failed", "enabled"):
            out[key] = np.zeros((0, N), bool)
        for key in ("sigma", "lam", "d_min", "ctrl_us"):
            out[key] = np.zeros(0)
        out["limited"] = np.zeros(0, bool)
        return out
    q, qdot_cmd, qdot, x, x_d, dist, diags, enabled, elapsed = zip(*log, strict=True)
    distance = np.array(dist, float).reshape(T, N)
    distance[~np.isfinite(distance)] = np.nan
    d_min = np.array([g.d_min for g in diags], float)
    d_min[~np.isfinite(d_min)] = np.nan
    return {
        "q": np.array(q, float),
        "qdot_cmd": np.array(qdot_cmd, float),
        "qdot": np.array(qdot, float),
        "x": np.array(x, float),
        "x_d": np.array(x_d, float),
        "distance": distance,
        "eps": np.array([g.eps for g in diags], float).reshape(T, N),
        "sigma": np.array([g.sigma for g in diags], float),
        "lam": np.array([g.lam for g in diags], float),
        "d_min": d_min,
        "active": np.array([g.active for g in diags], bool).reshape(T, N),
        "failed": np.array([g.failed for g in diags], bool).reshape(T, N),
        "enabled": np.array(enabled, bool).reshape(T, N),
        "limited": np.array([g.limited is not None for g in diags], bool),
        "ctrl_us": np.array(elapsed, float) / 1e3,
    }


def simulate(
    scn: Scenario,
    *,
    controller: str | None = None,
    kinematic: bool = False,
    duration: float | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Recording:
    """Build and run a scenario in one call."""
    return Simulation(scn, controller=controller, kinematic=kinematic, duration=duration).run(
        progress
    )
