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
"""

from __future__ import annotations

from typing import Any

import numpy as np

from springskin.control import Command
from springskin.ros2.config import NodeConfig
from springskin.ros2.tick import ControllerTick, desired_path
from springskin.sim.runner import Recording, Simulation
from springskin.sim.scenario import Scenario

__all__ = ["NodeInTheLoop", "simulate_node_in_process"]


class NodeInTheLoop:
    """The node's tick as a controller of the simulator.

    Args:
        cfg: the node's configuration.
        t_s: the simulator's control period [s]; ``1 / cfg.rate_hz`` must be a multiple of it.
    """

    def __init__(self, cfg: NodeConfig, t_s: float) -> None:
        self.cfg = cfg
        self.tick = ControllerTick(cfg.robot, cfg.dt, base_dir=cfg.base_dir, source=cfg.source)
        self.every = max(1, int(round(cfg.dt / t_s)))
        self.t_s = t_s
        self.reset()

    def reset(self) -> None:
        """Start afresh: no path yet, a zero command held."""
        self.path: Any = None
        self.R_d = np.eye(3)
        self.held: Command | None = None
        if hasattr(self.tick.controller, "reset"):
            self.tick.controller.reset()

    def step(self, inp: Any) -> Command:
        """The held command, renewed every ``every`` ticks."""
        k = int(round(inp.t / self.t_s))
        if self.held is not None and k % self.every:
            return self.held
        if self.path is None:
            self.path, self.R_d = desired_path(self.cfg.robot.path, self.tick.frame_pose(inp.q))
        x_d, xdot_d = self.path.pose_and_twist(inp.t)
        dist = np.where(np.isfinite(inp.distance), inp.distance.astype(np.float32), inp.distance)
        cmd = self.tick.step(inp.q, dist.astype(float), inp.valid, x_d, self.R_d, xdot_d, inp.t)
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

    Without the skin's memory: the node feeds its controller each sensor's nearest zone and
    does not run the memory yet, so its reference does not either.
    """
    sim = Simulation(scn, duration=duration, kinematic=kinematic, memory=False)
    sim.runs[0].controller = NodeInTheLoop(cfg, scn.t_s)
    return sim.run()
