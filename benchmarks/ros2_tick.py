"""The ROS 2 node's tick alone: CPU per ``SkinNode.control``, its messages handed over in process.

``examples/ros2/youbot.toml`` with 8 ``vl53l5cx-8x8`` zone-image inputs, the node built without
its timer; every 2 ms of stamps a ``JointState`` and an ``Odometry`` go to its callbacks, every
33rd tick a zone image per sensor (random returns, 30 % of the zones seeing something), and
``control`` runs; the status goes out at 50 Hz. After 200 ticks of warm-up, ``--ticks`` ticks
are timed with the thread's CPU clock (the machine's load stretches wall time, much less CPU
time). ``--memory off|on|on-noself``: the skin's memory off, on (with its self springs, the
default), on without self springs. ``--profile``: a cProfile of the timed ticks, by own time.

Run: ``python benchmarks/ros2_tick.py --memory off`` (prints the median and p99 [µs]).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import time
import tomllib
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ros2" / "youbot.toml"
Q0 = {"arm_joint_1": 0.0, "arm_joint_2": 1.4, "arm_joint_3": 1.0, "arm_joint_4": 0.5}


def main() -> None:
    """Command line: ``--memory``, ``--ticks``, ``--profile``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--memory", choices=["off", "on", "on-noself"], default="off")
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.time import Time
    from sensor_msgs.msg import JointState

    from springskin.ros2.config import parse_config
    from springskin.ros2.node import SkinNode
    from springskin.ros2.sim import zone_image

    data = tomllib.loads(EXAMPLE.read_text())
    data.update(rate_hz=500.0, diagnostics_hz=50.0)
    data["inputs"] = {"kind": "zones-image", "model": "vl53l5cx-8x8"}
    memory = {"enabled": args.memory != "off"}
    if args.memory == "on-noself":
        memory["self_springs"] = False
    data["robot"]["memory"] = memory
    rclpy.init()
    node = SkinNode(parse_config(data, str(EXAMPLE), EXAMPLE.parent), timer=False)
    names = [n for n in node.tick.joint_names if not n.startswith("base_")]
    rng = np.random.default_rng(0)

    def stamp(t: float):
        return Time(nanoseconds=int(round(t * 1e9))).to_msg()

    def feed(t: float, i: int) -> None:
        js = JointState()
        js.header.stamp = stamp(t)
        js.name = names
        js.position = [Q0.get(n, 0.0) for n in names]
        node._on_joint_state(js)
        od = Odometry()
        od.header.stamp = stamp(t)
        od.pose.pose.position.x = od.pose.pose.position.y = 0.5
        od.pose.pose.orientation.w = 1.0
        node._on_odom(od)
        if i % 33 == 0:
            for k in range(node.N):
                z = np.where(rng.random(64) < 0.3, rng.uniform(0.3, 0.9, 64), np.inf)
                node._on_image(k, zone_image(z, 8, 8, stamp(t - 0.03), ""))

    t = 10.0
    for i in range(200):
        feed(t, i)
        node.control(Time(nanoseconds=int(round(t * 1e9))))
        t += 0.002
    cpu = []
    prof = cProfile.Profile()
    if args.profile:
        prof.enable()
    for i in range(args.ticks):
        feed(t, i)
        c0 = time.thread_time_ns()
        node.control(Time(nanoseconds=int(round(t * 1e9))))
        cpu.append(time.thread_time_ns() - c0)
        t += 0.002
    prof.disable()
    us = np.asarray(cpu) * 1e-3
    print(
        f"memory {args.memory}: control CPU median {np.median(us):.0f} us, "
        f"p99 {np.percentile(us, 99):.0f} us over {args.ticks} ticks "
        f"({node.zero_ticks} zero commands; load average {os.getloadavg()[0]:.1f})"
    )
    if args.profile:
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == "__main__":
    main()
