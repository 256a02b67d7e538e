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
:data:`REF_LEAD_MAX`, an anti-windup) plus velocity feedback on the command itself, and
gravity compensation on the arm (gains in the robot's MJCF). In ``kinematic`` mode the command
is integrated exactly (no dynamics). Moving obstacles advance every physics step. Contacts are
counted as collision events after every physics step. The clearance between each robot's
geometry and everything else is exact: MuJoCo reports every robot-obstacle pair within the
contact margin (:data:`springskin.sim.world.CONTACT_MARGIN`) with its distance, robot-robot
pairs within it are measured with ``mj_geomDistance`` every tick, and the minimum over the
tick is recorded; while nothing is that close, it is computed every :data:`CLEARANCE_EVERY`
ticks (NaN in between).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from springskin.control import Limits, TickInput, make_controller
from springskin.errors import InvalidFile, InvalidName, SpringskinError
from springskin.robot.kinematics import MujocoKinematics
from springskin.robot.model import DEFAULT_QDOT_MAX
from springskin.robot.skin import PRESET_NAMES, Skin, load_skin, preset
from springskin.sensing import ProximitySensors, SensorModel
from springskin.sim.scenario import RobotSpec, Scenario
from springskin.sim.trajectory import PolylineTrajectory
from springskin.sim.world import CONTACT_MARGIN as MARGIN
from springskin.sim.world import RobotInWorld, World, build_world

__all__ = ["Simulation", "RobotRun", "Recording", "CollisionEvent", "REF_LEAD_MAX", "simulate"]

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
    """One robot's run-time pieces and its recorded signals."""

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
        self._setup_geometry_pairs()

    # -- set-up ------------------------------------------------------------------------------
    def _skin(self, r: RobotSpec, i: int, links: tuple[str, ...]) -> Skin:
        if r.skin in PRESET_NAMES:
            skin = preset(r.skin, links)
        else:
            p = Path(r.skin)
            if not p.is_absolute():
                p = self.scn.base_dir / p
            if not p.exists():
                raise InvalidName("skin preset or file", r.skin, PRESET_NAMES)
            skin = load_skin(p, links)
        if r.skin_params or r.skin_per_link:
            try:
                skin = skin.with_params(per_link=r.skin_per_link, **r.skin_params)
            except SpringskinError as err:
                raise InvalidFile(self.scn.source, f"robot[{i}].skin_params", str(err)) from None
        return skin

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
        path = PolylineTrajectory(
            pts,
            speed=r.path.speed,
            durations=None if r.path.durations is None else np.asarray(r.path.durations),
            start_time=r.path.start_time,
        )
        fp = kin.frame_pose(q0, frame)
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
            raise InvalidFile(scn.source, f"robot[{i}].params", str(err)) from None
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
        return RobotRun(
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
        self._all_pairs = [pairs(rw, True) for rw in self.world.robots]
        self._touching: set[tuple[int, int]] = set()
        self._fromto = np.zeros(6)
        self._near = [np.inf] * len(self.world.robots)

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
        """Collision events and near distances from MuJoCo's contact list (vectorized).

        Every geom carries a margin and an equal gap (:data:`CONTACT_MARGIN`): MuJoCo then
        reports every pair closer than the margin with its exact distance, and only pairs that
        touch (distance <= 0) produce contact forces.
        """
        d = self.world.data
        ncon = d.ncon
        if ncon == 0:
            if self._touching:
                self._touching = set()
            return
        geom = d.contact.geom[:ncon]
        dist = d.contact.dist[:ncon]
        own = self._owner[geom]
        for r in range(len(self.runs)):
            near = ((own[:, 0] == r) & (own[:, 1] != r)) | ((own[:, 1] == r) & (own[:, 0] != r))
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
            o1, o2 = int(own[c, 0]), int(own[c, 1])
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
            n, N = run.kin.n, len(run.skin)
            run.rec = {
                "q": np.zeros((T, n)),
                "qdot_cmd": np.zeros((T, n)),
                "qdot": np.zeros((T, n)),
                "x": np.zeros((T, 3)),
                "x_d": np.zeros((T, 3)),
                "distance": np.zeros((T, N)),
                "eps": np.zeros((T, N)),
                "sigma": np.zeros(T),
                "lam": np.zeros(T),
                "d_min": np.zeros(T),
                "active": np.zeros((T, N), bool),
                "failed": np.zeros((T, N), bool),
                "enabled": np.zeros((T, N), bool),
                "limited": np.zeros(T, bool),
                "clearance": np.zeros(T),
                "ctrl_us": np.zeros(T),
                "sensor_pos": np.zeros((len(frames), N, 3), np.float32),
            }
            run.q_ref = d.qpos[run.world.qpos_adr].copy()
            run.qdot_cmd = np.zeros(n)
            if hasattr(run.controller, "reset"):
                run.controller.reset()
        frame_i = 0
        wall0 = time.perf_counter()
        for k in range(T):
            t = k * t_s
            record_frame = frame_i < len(frames) and frames[frame_i] == k
            for run in self.runs:
                self._control_tick(run, k, t, record_frame, frame_i)
            if record_frame:
                replay_pos[frame_i] = d.geom_xpos
                replay_mat[frame_i] = d.geom_xmat
                frame_i += 1
            for j, mv in enumerate(world.movers):
                obstacle_pos[k, j] = d.mocap_pos[mv.mocap_id]
            for s in range(sub):
                ts = t + s * dt
                world.move_obstacles(ts)
                for run in self.runs:
                    rw = run.world
                    qdot = run.qdot_cmd
                    if self.mode == "dynamic":
                        q = d.qpos[rw.qpos_adr]
                        run.q_ref = np.clip(
                            run.q_ref + qdot * dt,
                            q - REF_LEAD_MAX,
                            q + REF_LEAD_MAX,
                        )
                        d.ctrl[rw.act_pos] = run.q_ref
                        d.ctrl[rw.act_vel] = qdot
                    else:
                        d.qpos[rw.qpos_adr] += qdot * dt
                        d.qvel[rw.dof_adr] = qdot
                if self.mode == "dynamic":
                    mujoco.mj_step(m, d)
                else:
                    d.time = ts + dt
                    mujoco.mj_fwdPosition(m, d)
                self._check_contacts(ts + dt)
            for run in self.runs:
                i = run.world.index
                near = min(self._near[i], self._clearance_exact(self._robot_pairs[i], MARGIN))
                if np.isfinite(near):
                    run.rec["clearance"][k] = near
                elif k % CLEARANCE_EVERY == 0 or k == T - 1:
                    run.rec["clearance"][k] = self._clearance_exact(self._all_pairs[i])
                else:
                    run.rec["clearance"][k] = np.nan
                self._near[i] = np.inf
            if progress is not None and (k % 500 == 0 or k == T - 1):
                progress(k + 1, T)
        wall = time.perf_counter() - wall0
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
        rw = run.world
        q = d.qpos[rw.qpos_adr].copy()
        sp = run.kin.sensor_points(q, run.skin)
        fp = run.kin.frame_pose(q, run.frame)
        # The simulated sensors sit where the kinematics puts them: in simulation the joint
        # positions are exact and the robot model is the world's, so this is the true pose.
        readings = run.sensors.read(d, sp.pos, sp.normal)
        dist = readings.distance
        beyond = dist > run.skin.range
        if beyond.any():
            dist = np.where(beyond, np.inf, dist)
        x_d, v_d = run.path(t)
        if x_d.shape[0] == 2:
            x_d = np.array([x_d[0], x_d[1], run.z_planar])
            v_d = np.array([v_d[0], v_d[1], 0.0])
        xdot_d = np.zeros(6)
        xdot_d[:3] = v_d
        enabled = run.skin.enabled
        if run.switches:
            enabled = enabled.copy()
            for idx, radius, point in run.switches:
                if np.linalg.norm(fp.pos - point) < radius:
                    enabled[idx] = False
        inp = TickInput(
            q=q,
            sensor_pos=sp.pos,
            sensor_jac=sp.jac,
            distance=dist,
            direction=readings.direction,
            valid=readings.valid,
            rest_length=run.skin.rest_length,
            threshold=run.skin.threshold,
            enabled=enabled,
            x=fp.pos,
            R=fp.R,
            jac_g=fp.jac,
            x_d=x_d,
            R_d=run.R_d,
            xdot_d=xdot_d,
            t=t,
        )
        t0 = time.perf_counter_ns()
        cmd = run.controller.step(inp)
        elapsed = (time.perf_counter_ns() - t0) / 1e3
        run.qdot_cmd = cmd.qdot.copy()
        diag = cmd.diagnostics
        rec = run.rec
        rec["q"][k] = q
        rec["qdot_cmd"][k] = cmd.qdot
        rec["qdot"][k] = d.qvel[rw.dof_adr]
        rec["x"][k] = fp.pos
        rec["x_d"][k] = x_d
        rec["distance"][k] = np.where(np.isfinite(dist), dist, np.nan)
        rec["eps"][k] = diag.eps
        rec["sigma"][k] = diag.sigma
        rec["lam"][k] = diag.lam
        rec["d_min"][k] = diag.d_min if np.isfinite(diag.d_min) else np.nan
        rec["active"][k] = diag.active
        rec["failed"][k] = diag.failed
        rec["enabled"][k] = enabled
        rec["limited"][k] = diag.limited is not None
        rec["ctrl_us"][k] = elapsed
        if record_frame:
            rec["sensor_pos"][fi] = sp.pos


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
