"""The node's loop without ROS 2: the reference the run over ROS 2 is checked against.

:class:`NodeInTheLoop` stands in for a robot's controller inside
:class:`springskin.sim.runner.Simulation` and does what ``springskin ros2`` does with what
``springskin ros2-sim`` would send it, in one process: every ``1 / rate_hz`` it runs
:class:`springskin.ros2.tick.ControllerTick` (directions along the sensors' axes, the path
from the first joint state on), holds the command in between, and answers tick 0 with zero
(a node timer on simulated time first fires one period after the clock starts). A run over
ROS 2 differs from it only by what the transport does: readings rounded to float32 (the type
of ``sensor_msgs/Range.range``) and, now and then, a tick's data reaching the node after its
timer fired (then it uses the previous period's, as a real robot would).

With a time-of-flight model it also does what the node does with the zone images: each
reading's direction is its zone's axis (the simulator's, in the same pose), and with the skin's
memory on (the node's default with zone inputs) every frame the model delivers is queued once
as the node decodes it (millimetres, as ``ros2-sim`` writes the image; its sample time the
stamp) and fed to the node's memory (:class:`springskin.ros2.memory.NodeMemory`) at the next
tick of the node's loop.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from springskin.control import Command
from springskin.ros2.config import NodeConfig
from springskin.ros2.memory import NodeMemory, memory_wanted
from springskin.ros2.tick import ControllerTick, desired_path
from springskin.ros2.zones import ZoneFrame, ZoneLayout
from springskin.sim.runner import Recording, Simulation
from springskin.sim.scenario import HealthSpec, Scenario

__all__ = ["NodeInTheLoop", "simulate_node_in_process"]


class NodeInTheLoop:
    """The node's tick as a controller of the simulator.

    Args:
        cfg: the node's configuration.
        t_s: the simulator's control period [s]; ``1 / cfg.rate_hz`` must be a multiple of it.
    """

    def __init__(self, cfg: NodeConfig, t_s: float, sensors: Any = None) -> None:
        self.cfg = cfg
        # the simulator's own controller runs the scenario's health checks on the readings
        # (with their ages) before this stand-in sees them: the tick's own stay off
        robot = cfg.robot.model_copy(update={"health": HealthSpec()})
        self.tick = ControllerTick(robot, cfg.dt, base_dir=cfg.base_dir, source=cfg.source)
        self.every = max(1, int(round(cfg.dt / t_s)))
        self.t_s = t_s
        #: the simulator's time-of-flight sensors (their held frames), None: ideal ones
        self.sensors = sensors if hasattr(sensors, "held_zones") else None
        self.memory: NodeMemory | None = None
        specs = [cfg.inputs.of(s) for s in self.tick.skin.names]
        if self.sensors is not None and memory_wanted(cfg.robot.memory, specs):
            self.memory = NodeMemory(
                specs, np.asarray(self.tick.skin.range, float), cfg.robot.memory
            )
            own = cfg.robot.memory.self_springs
            self.tick.use_memory(self.memory, self_springs=True if own is None else own)
            self.axes = [ZoneLayout.from_model(i.model, i.zones, i.fov_deg).axes for i in specs]
        self.reset()

    def reset(self) -> None:
        """Start afresh: no path yet, a zero command held."""
        self.path: Any = None
        self.R_d = np.eye(3)
        self.held: Command | None = None
        if hasattr(self.tick.controller, "reset"):
            self.tick.controller.reset()
        if self.memory is not None:
            self.memory.reset()
            self.seen = np.full(self.memory.n, -1, np.int64)

    def _queue_frames(self) -> None:
        """Queue the frames delivered since the last call, as the node decodes their images."""
        zs = self.sensors
        for k in np.flatnonzero(zs.held_frame != self.seen):
            self.seen[k] = zs.held_frame[k]
            z = np.asarray(zs.held_zones[k], float)
            mm = np.zeros(z.shape)  # as zone_image writes it: 0 failed, 65535 nothing seen
            seen = np.isfinite(z)
            mm[seen] = np.clip(np.rint(z[seen] * 1e3), 1, 65534)
            d = np.where(z == np.inf, np.inf, mm * 1e-3)
            valid = (mm > 0) | (z == np.inf)
            d[~valid] = np.nan
            rng = self.cfg.inputs.of(self.tick.skin.names[k]).max_range_or()
            d[d >= rng] = np.inf
            self.memory.push(int(k), ZoneFrame(float(zs.held[k, 0]), d, self.axes[k], valid))

    def step(self, inp: Any) -> Command:
        """The held command, renewed every ``every`` ticks."""
        k = int(round(inp.t / self.t_s))
        if self.memory is not None:
            self._queue_frames()
        if self.held is not None and k % self.every:
            return self.held
        if self.path is None:
            self.path, self.R_d = desired_path(self.cfg.robot.path, self.tick.frame_pose(inp.q))
        x_d, xdot_d = self.path.pose_and_twist(inp.t)
        dist = np.where(np.isfinite(inp.distance), inp.distance.astype(np.float32), inp.distance)
        mem = self.memory
        cmd = self.tick.step(
            inp.q,
            dist.astype(float),
            inp.valid,
            x_d,
            self.R_d,
            xdot_d,
            inp.t,
            world_direction=inp.direction if self.sensors is not None else None,
            memory=mem,
            rounds=mem.rounds(0.0) if mem is not None else (),
        )
        if k == 0:  # the node does not run at tick 0: forget this step, send zero
            if hasattr(self.tick.controller, "reset"):
                self.tick.controller.reset()
            cmd = Command(qdot=np.zeros_like(cmd.qdot), diagnostics=cmd.diagnostics)
        self.held = cmd
        return cmd


def simulate_node_in_process(
    scn: Scenario, cfg: NodeConfig, *, duration: float | None = None, kinematic: bool = False
) -> Recording:
    """Run the scenario with the node's loop as its (first) robot's controller.

    The simulator's own memory stays off (the node's loop is the controller and runs its own,
    as ``cfg`` says).
    """
    sim = Simulation(scn, duration=duration, kinematic=kinematic, memory=False)
    run = sim.runs[0]
    run.controller = NodeInTheLoop(cfg, scn.t_s, run.sensors)
    return sim.run()
