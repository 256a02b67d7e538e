"""The control loop: sense, control, actuate, record.

Every control period t_s, for every robot:

1. read its joint positions (what a real robot's encoders give);
2. ``SkinController.prepare(q)``: its sensor points, their Jacobians and the controlled point's
   pose from its *own* kinematics (:class:`springskin.robot.MujocoKinematics` on the robot
   model alone);
3. the sensing step (:meth:`Simulation._sense`): its proximity sensors, sitting at those points,
   read against the world's geometry (:class:`springskin.sensing.ProximitySensors`): the
   controller never sees the obstacles;
4. ``SkinController.step(...)``, and hold the command for the period.

This module is the loop; its neighbours do the other jobs: :mod:`springskin.sim.assembly` makes
each robot ready (validating skins, controllers and limits when the world is built),
:mod:`springskin.sim.accounting` counts collisions and measures clearances,
:mod:`springskin.sim.recorder` turns the per-tick log into a :class:`Recording` of plain data
(built once, at the end of the run: no live object survives in it).

Then the world advances ``t_s / physics_dt`` physics steps. In ``dynamic`` mode MuJoCo integrates
the forward dynamics with the robots' joint servos: a position servo on a reference that
integrates the commanded velocity (its lead over the measured position clamped to
:data:`REF_LEAD_MAX`, an anti-windup, and the reference kept within the joint limits) plus
velocity feedback on the command itself, and gravity compensation on the arm (gains in the
robot's MJCF). In ``kinematic`` mode the command is integrated exactly (no dynamics), and only
the geometry and the contacts are computed (``mj_kinematics`` and ``mj_collision``: the
contacts equal those of the full position stage,
tests/sim/test_loop.py). Moving obstacles advance every physics step. Contacts are
counted as collision events after every physics step. Before each control tick of ``dynamic``
mode the geometry is brought to the joint positions the tick reads (``mj_kinematics``: after
``mj_step`` it is still where the step began), so that the sensors and the world they read
are at one instant. The clearance between each robot's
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
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from springskin.errors import InvalidFile, SpringskinError, file_error
from springskin.robot.kinematics import SensorPoints
from springskin.robot.skin import Skin
from springskin.sim.accounting import CLEARANCE_EVERY, CollisionEvent, ContactAccounting
from springskin.sim.assembly import (
    JointSlices,
    RobotRun,
    make_run,
    robot_skin,
    scenario_skin,
)
from springskin.sim.checks import check_start
from springskin.sim.loading import run_problems
from springskin.sim.recorder import (
    MEMORY_EVERY,
    MEMORY_POINTS,
    REPLAY_FPS,
    Recording,
    assemble,
    memory_frames,
    record,
    replay_frames,
)
from springskin.sim.scenario import Scenario
from springskin.sim.sensors import SELF_SENSING_SKIP, make_sensors
from springskin.sim.world import RobotInWorld, build_world

if TYPE_CHECKING:
    from springskin.sim.sensors import SensorSystem

__all__ = [
    "Block",
    "CLEARANCE_EVERY",
    "CollisionEvent",
    "REF_LEAD_MAX",
    "REPLAY_FPS",
    "Recording",
    "RobotRun",
    "SELF_SENSING_SKIP",
    "Simulation",
    "robot_skin",
    "scenario_skin",
    "simulate",
]

#: Largest lead of a servo's reference over the measured joint position [m or rad].
REF_LEAD_MAX = 0.05


class Simulation:
    """A scenario made ready to run.

    Args:
        scn: the validated scenario.
        controller: override every robot's controller by this name.
        kinematic: force kinematic mode.
        duration: override the duration [s].
        memory: turn every robot's skin memory on or off; None: each robot's
            ``memory.enabled`` (on with time-of-flight sensors).

    Raises:
        InvalidFile: the scenario cannot run as written; every problem the robots' models
            reveal is listed (:func:`springskin.sim.loading.run_problems`), in the file's
            order.
    """

    def __init__(
        self,
        scn: Scenario,
        *,
        controller: str | None = None,
        kinematic: bool = False,
        duration: float | None = None,
        memory: bool | None = None,
    ) -> None:
        self.scn = scn
        self.mode = "kinematic" if kinematic else scn.mode
        self.duration = scn.duration if duration is None else float(duration)
        if self.duration <= 0:
            raise SpringskinError(f"duration must be positive, got {self.duration}")
        self.controller_override = controller
        try:
            self.world = build_world(scn)
            self.runs = [
                make_run(scn, self.world, rw, controller, memory) for rw in self.world.robots
            ]
            check_start(scn, self.world)  # refuse overlaps and initial_q outside the limits
        except InvalidFile:
            # the first problem stopped the build: list every one, in the file's order
            problems = run_problems(scn, controller)  # the error caught is among them
            if not problems:
                raise
            raise file_error(scn.source, problems) from None
        self.accounting = ContactAccounting(self.world, [run.events for run in self.runs])

    def _make_sensors(self, rw: RobotInWorld, skin: Skin) -> SensorSystem:
        """The simulated sensors of one robot (:func:`springskin.sim.sensors.make_sensors`)."""
        return make_sensors(self.scn, self.world, rw, skin)

    @property
    def ticks(self) -> int:
        """Control ticks in the run (its ``duration``, which may override the scenario's)."""
        return int(round(self.duration / self.scn.t_s))

    def run(self, progress: Callable[[int, int], None] | None = None) -> Recording:
        """Run the scenario to its end.

        Args:
            progress: called as ``progress(done_ticks, total_ticks)`` now and then.
        """
        T = self.ticks
        loop = self._begin(T, record=True)
        wall0 = time.perf_counter()
        for k in range(T):
            self._tick(loop, k)
            if progress is not None and (k % 500 == 0 or k == T - 1):
                progress(k + 1, T)
        return self._end(loop, time.perf_counter() - wall0)

    def blocks(self, ticks: int | None = None, block: int = 1000) -> Iterator[Block]:
        """Run without a recording, ``block`` ticks at a time: for runs of hours.

        Nothing grows with the run's length: per block only its ticks' durations and
        clearances are kept (reused buffers), and what the accounting counts. A long run this
        way is the same run as :meth:`run`'s, tick for tick.

        Args:
            ticks: how many ticks (default: the scenario's duration).
            block: ticks per :class:`Block` yielded.

        Yields:
            After every ``block`` ticks (and the last, shorter one), a :class:`Block`.
        """
        T = self.ticks if ticks is None else int(ticks)
        if T <= 0 or block <= 0:
            raise SpringskinError(f"blocks: ticks and block must be positive, got {T}, {block}")
        loop = self._begin(T, record=False, block=block)
        clock = time.perf_counter_ns
        tick_ns = np.zeros(block, np.int64)
        for b0 in range(0, T, block):
            n = min(block, T - b0)
            for j in range(n):
                t0 = clock()
                self._tick(loop, b0 + j)
                tick_ns[j] = clock() - t0
            yield Block(
                first=b0,
                ticks=n,
                tick_ns=tick_ns[:n],
                step_ns=[s[:n] for s in loop.step_ns],
                clearance=[c[:n] for c in loop.clearance],
                nonfinite=list(loop.nonfinite),
                collisions=[sum(e.kind != "self" for e in run.events) for run in self.runs],
                self_collisions=[sum(e.kind == "self" for e in run.events) for run in self.runs],
                qdot=[run.qdot_cmd for run in self.runs],
            )

    # -- the loop's steps ---------------------------------------------------------------------
    def _begin(self, T: int, *, record: bool, block: int = 0) -> _Loop:
        """Buffers for a run of T ticks, the robots' views into MjData, the primed kernels."""
        m, d = self.world.model, self.world.data
        every, frames = replay_frames(T, self.scn.t_s) if record else (T + 1, np.zeros(0, int))
        width = T if record else block  # the clearance buffers: the run's, or one block's
        loop = _Loop(
            T=T,
            record=record,
            every=every,
            frames=frames,
            replay_pos=np.zeros((len(frames), m.ngeom, 3), np.float32),
            replay_mat=np.zeros((len(frames), m.ngeom, 9), np.float32),
            obstacle_pos=np.zeros((T if record else 0, len(self.world.movers), 3)),
            clearance=[np.zeros(width) for _ in self.runs],
            self_clearance=[np.full(len(frames), np.inf) for _ in self.runs],
            # a recorded run logs each step's time with its tick; a run by blocks keeps a block's
            step_ns=[np.zeros(0 if record else block, np.int64) for _ in self.runs],
            nonfinite=[0 for _ in self.runs],
            mocap_ids=np.array([mv.mocap_id for mv in self.world.movers], int),
            kinematic=self.mode == "kinematic",
        )
        for run in self.runs:
            run.log = []
            run.rec = self._recording_buffers(run, len(frames))
            run.q_ref = d.qpos[run.world.qpos_adr].copy()
            run.slices = JointSlices.of(run.world)
        # views into MjData's arrays (the buffers stay put); fancy indexing would copy
        loop.views = [run.slices.views(d) for run in self.runs]
        self._prime(loop)
        return loop

    @staticmethod
    def _recording_buffers(run: RobotRun, frames: int) -> dict[str, np.ndarray]:
        """What the replay draws of one robot, per frame."""
        rec = {"sensor_pos": np.zeros((frames, len(run.skin), 3), np.float32)}
        if run.sensors.kind != "ideal":  # [sensor-model hook] zones for the replay
            ns = len(run.skin)
            rec["sensor_normal"] = np.zeros((frames, ns, 3), np.float32)
            rec["sensor_age"] = np.zeros((frames, ns), np.float32)
            rec["zone_distance"] = np.full((frames, ns, run.sensors.n_zones), np.nan, np.float32)
        if run.ctl.memory is not None:  # the remembered points, for the replay
            nm = memory_frames(frames)
            rec["memory_t"] = np.zeros(nm)
            rec["memory_pos"] = np.full((nm, MEMORY_POINTS, 3), np.nan, np.float32)
            rec["memory_radius"] = np.full((nm, MEMORY_POINTS), np.nan, np.float32)
        return rec

    def _prime(self, loop: _Loop) -> None:
        """Load the compiled kernels before the clock starts, then start afresh.

        One dry tick per robot loads them (a one-time cost of the process); the controller and
        the sensor noise then restart, so the run is what it would be without it.
        """
        for i, run in enumerate(self.runs):
            self._control_tick(run, 0, 0.0, False, 0, loop, i)
            run.log.clear()
            run.qdot_cmd = np.zeros(run.kin.n)
            run.ctl.reset()
            run.sensors.reset()
        loop.nonfinite = [0 for _ in self.runs]
        self.accounting.warm()

    def _tick(self, loop: _Loop, k: int) -> None:
        """Tick k: every robot senses and commands, then the world advances one period."""
        d = self.world.data
        t = k * self.scn.t_s
        record_frame = loop.record and k % loop.every == 0
        if not loop.kinematic:
            # mj_step leaves the geometry where the step began, its qpos one step on: the
            # sensors, placed from qpos, would sit up to a step's motion inside their own
            # link (a retreating base's rays then hit its own chassis from inside)
            mujoco.mj_kinematics(self.world.model, d)
        for i, run in enumerate(self.runs):
            self._control_tick(run, k, t, record_frame, loop.frame_i, loop, i)
        if record_frame:
            loop.replay_pos[loop.frame_i] = d.geom_xpos
            loop.replay_mat[loop.frame_i] = d.geom_xmat
            self.accounting.self_clearance(loop.frame_i, loop.self_clearance)
            loop.frame_i += 1
        if loop.record and len(loop.mocap_ids):
            loop.obstacle_pos[k] = d.mocap_pos[loop.mocap_ids]
        self._advance(loop, t)
        at = k if loop.record else k % len(loop.clearance[0]) if loop.clearance else 0
        self.accounting.tick_clearance(k, loop.T - 1, loop.clearance, at=at)

    def _advance(self, loop: _Loop, t: float) -> None:
        """The world's physics steps of one control period, the commands held."""
        m, d = self.world.model, self.world.data
        sub = self.scn.substeps
        dt = self.scn.t_s / sub
        for s in range(sub):
            ts = t + s * dt
            self.world.move_obstacles(ts)
            for run, (qpos, qvel, ctrl_pos, ctrl_vel) in zip(self.runs, loop.views, strict=True):
                qdot = run.qdot_cmd
                if loop.kinematic:
                    qpos += qdot * dt
                    qvel[:] = qdot
                    fol = run.world.followers
                    if fol is not None:  # mimic joints follow (dynamic: the constraint)
                        d.qpos[fol[0]] = fol[2] + fol[3] * d.qpos[fol[1]]
                else:
                    ref = run.q_ref + qdot * dt
                    np.minimum(ref, qpos + REF_LEAD_MAX, out=ref)
                    np.maximum(ref, qpos - REF_LEAD_MAX, out=ref)
                    np.clip(ref, run.world.q_min, run.world.q_max, out=ref)
                    run.q_ref = ref
                    ctrl_pos[:] = ref
                    ctrl_vel[:] = qdot
            if loop.kinematic:  # geometry and contacts are all that is read: no inertia, no forces
                d.time = ts + dt
                mujoco.mj_kinematics(m, d)
                mujoco.mj_collision(m, d)
            else:
                mujoco.mj_step(m, d)
            self.accounting.after_step(ts + dt)

    def _end(self, loop: _Loop, wall: float) -> Recording:
        """The run's :class:`Recording`, from the log and the buffers."""
        scn, world, m = self.scn, self.world, self.world.model
        for run, c, sc in zip(self.runs, loop.clearance, loop.self_clearance, strict=True):
            run.rec.update(assemble(run.log, len(run.skin), run.kin.n))
            run.rec["clearance"] = c
            run.rec["self_clearance"] = sc
            run.log = []
        replay = {
            "t": loop.frames * scn.t_s,
            "geom_pos": loop.replay_pos,
            "geom_mat": loop.replay_mat,
            "geom_type": m.geom_type.copy(),
            "geom_size": m.geom_size.copy(),
            "geom_rgba": m.geom_rgba.copy(),
            "geom_owner": self.accounting.owner.copy(),
        }
        return record(
            scenario=scn,
            robots=[
                run.recording(
                    self.controller_override or run.world.spec.controller, scn.goal_tolerance
                )
                for run in self.runs
            ],
            model=m,
            obstacle_names=world.obstacle_names,
            obstacle_kinds=world.obstacle_kinds,
            target_names=world.target_names,
            mover_bodies=[mv.body_id for mv in world.movers],
            t=np.arange(loop.T) * scn.t_s,
            obstacle_pos=loop.obstacle_pos,
            replay=replay,
            wall_time_s=wall,
            mode=self.mode,
        )

    def _sense(self, run: RobotRun, sp: SensorPoints, t: float) -> tuple[np.ndarray, ...]:
        """The sensing step: the simulated sensors read at the sensor poses at time t.

        Returns:
            ``(distance, direction, valid, age)``: the first three as
            :meth:`SkinController.step` takes them, readings beyond a sensor's own range cut
            to "nothing seen" (inf); ``age`` (N,) how old each held reading is [s].
        """
        # [sensor-model hook] read at time t: distance, direction, valid and the readings' age
        readings = run.sensors.read(self.world.data, sp.pos, sp.normal, t)
        dist = readings.distance
        if run.range_cut is not None:
            beyond = dist > run.range_cut
            if beyond.any():
                dist = np.where(beyond, np.inf, dist)
        return dist, readings.direction, readings.valid, readings.age

    def _control_tick(
        self, run: RobotRun, k: int, t: float, record_frame: bool, fi: int, loop: _Loop, i: int
    ) -> None:
        """Robot i's control tick k: sense at its pose, step its controller, log or count."""
        d = self.world.data
        sl = run.slices
        ctl = run.ctl
        q = d.qpos[sl.qpos].copy()
        # The simulated sensors sit where the kinematics puts them: in simulation the joint
        # positions are exact and the robot model is the world's, so this is the true pose.
        sp = ctl.prepare(q)
        fp = ctl.frame_pose
        dist, direction, valid, age = self._sense(run, sp, t)
        target = run.target
        target.pos, target.twist = run.path.pose_and_twist(t)
        enabled = None
        if run.switches:
            enabled = run.skin.enabled.copy()
            for idx, radius, point in run.switches:
                if np.linalg.norm(fp.pos - point) < radius:
                    enabled[idx] = False
        springs = None
        if run.margin is not None:  # [sensor-model hook] springs grow with closing speed x age
            springs = run.margin.apply(
                run.skin.threshold, run.skin.rest_length, direction, sp.jac, run.qdot_cmd, age,
                valid,
            )  # fmt: skip
        frames = None if ctl.memory is None else run.sensors.zone_frames()
        clock = time.perf_counter_ns
        t0 = clock()
        cmd = ctl.step(
            dist, direction, valid, target, t, enabled=enabled, springs=springs, frames=frames,
            age=age,
        )  # fmt: skip
        elapsed = clock() - t0
        run.qdot_cmd = qdot = cmd.qdot.copy()
        if not loop.record:  # a long run: the step's time and whether the command was finite
            loop.step_ns[i][k % len(loop.step_ns[i])] = elapsed
            if not np.isfinite(qdot).all():
                loop.nonfinite[i] += 1
            return
        run.log.append(
            (
                q,
                qdot,
                d.qvel[sl.dof].copy(),
                fp.pos,
                target.pos,
                dist,
                cmd.diagnostics,
                run.skin.enabled if enabled is None else enabled,
                elapsed,
            )
        )
        if record_frame:
            run.rec["sensor_pos"][fi] = sp.pos
            # [sensor-model hook] what the replay draws: normals, held zone distances, age
            rec = run.rec
            if "sensor_normal" in rec:
                rec["sensor_normal"][fi] = sp.normal
                rec["sensor_age"][fi] = age
                zones = run.sensors.zone_distances()
                if zones is not None and "zone_distance" in rec:
                    rec["zone_distance"][fi] = zones
            if "memory_pos" in rec and fi % MEMORY_EVERY == 0:
                _record_memory(rec, fi // MEMORY_EVERY, ctl.memory, t)


def _record_memory(rec: dict[str, np.ndarray], j: int, memory, t: float) -> None:
    """Memory frame j: the remembered points at time t, the most recently seen first."""
    pos, radius = memory.points(t)
    if len(pos) > MEMORY_POINTS:
        newest = np.argsort(-memory.seen_t[np.flatnonzero(memory.alive)], kind="stable")
        pos, radius = pos[newest[:MEMORY_POINTS]], radius[newest[:MEMORY_POINTS]]
    m = len(pos)
    rec["memory_t"][j] = t
    rec["memory_pos"][j, :m] = pos
    rec["memory_radius"][j, :m] = radius


@dataclass
class _Loop:
    """The state one run of the loop carries from step to step (:meth:`Simulation._begin`)."""

    T: int
    record: bool
    every: int
    frames: np.ndarray
    replay_pos: np.ndarray
    replay_mat: np.ndarray
    obstacle_pos: np.ndarray
    clearance: list[np.ndarray]
    self_clearance: list[np.ndarray]
    step_ns: list[np.ndarray]
    nonfinite: list[int]
    mocap_ids: np.ndarray
    kinematic: bool
    views: list[tuple[np.ndarray, ...]] = field(default_factory=list)
    frame_i: int = 0


@dataclass(frozen=True)
class Block:
    """Ticks ``first`` to ``first + ticks - 1`` of a run without recording.

    The arrays are views of buffers the next block overwrites: copy what you keep.

    Attributes:
        first: the block's first tick.
        ticks: its number of ticks.
        tick_ns: (ticks,) each whole tick's wall time: sensing, control and physics [ns].
        step_ns: per robot, (ticks,) each controller step's wall time [ns].
        clearance: per robot, (ticks,) its clearance [m] (NaN where not measured).
        nonfinite: per robot, the commands so far that were not finite.
        collisions: per robot, its collision events so far.
        self_collisions: per robot, its self-collision events so far.
        qdot: per robot, the last command.
    """

    first: int
    ticks: int
    tick_ns: np.ndarray
    step_ns: list[np.ndarray]
    clearance: list[np.ndarray]
    nonfinite: list[int]
    collisions: list[int]
    self_collisions: list[int]
    qdot: list[np.ndarray]


def simulate(
    scn: Scenario,
    *,
    controller: str | None = None,
    kinematic: bool = False,
    duration: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    memory: bool | None = None,
) -> Recording:
    """Build and run a scenario in one call."""
    return Simulation(
        scn, controller=controller, kinematic=kinematic, duration=duration, memory=memory
    ).run(progress)
