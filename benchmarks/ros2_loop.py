"""The ROS 2 node's loop at 500 Hz: how late each tick starts, how long it takes, periods missed.

Two processes on a ROS_DOMAIN_ID of their own, discovery on this machine only: a feeder
publishes what the robot's drivers would (``JointState`` and ``Odometry`` every 2 ms, a
``16UC1`` zone image per sensor at 15 Hz, 8 sensors of ``vl53l5cx-8x8``), and the node
(``examples/ros2/youbot.toml`` with zone-image inputs, at ``--rate``) runs its loop on the
wall clock for ``--seconds``, in one of three ways:

* ``executor``: the node's rclpy timer in a ``SingleThreadedExecutor`` (what ``springskin
  ros2`` runs);
* ``events``: the same timer in rclpy's ``EventsExecutor``;
* ``thread``: a dedicated loop thread that sleeps to each absolute deadline (the last 0.3 ms
  spinning on the clock) and calls :meth:`SkinNode.control`, while the executor serves the
  subscriptions in the main thread (``springskin ros2 --loop thread``).

Per tick: its lateness (start minus its deadline ``t_first + k / rate``), its duration (the
whole :meth:`SkinNode.control`: kinematics, controller, publishing; in wall time and in the
loop thread's CPU time, which the machine's load does not stretch), and the share of periods
with no tick started (missed). Writes JSON (``--out``), one entry per mode and repetition,
and prints medians and p99.

The node publishes its status at ``--diagnostics-hz`` (50 Hz by default; at once on a fault)
and the command, the twist and the heartbeat every tick. The machine's load average at the
start and the end goes into the JSON: timings on a shared machine mean little without it.

The skin's memory is off unless ``--memory`` is given (the node's default with zone images is
on): the table measures the tick alone.

Run: ``python benchmarks/ros2_loop.py --seconds 8 --repeat 3 --out docs/ros2_loop.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import threading
import time
import tomllib
from pathlib import Path

import numpy as np

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "ros2" / "youbot.toml"
Q0 = [0.5, 0.5, 0.0, 0.0, 1.4, 1.0, 0.5, 0.0]


def feed(seconds: float) -> None:
    """The feeder process: joint states and odometry every 2 ms, zone images at 15 Hz."""
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import Image, JointState

    from springskin.ros2.config import load_config
    from springskin.ros2.tick import ControllerTick

    rclpy.init()
    node = rclpy.create_node("springskin_feeder")
    cfg = load_config(EXAMPLE)
    tick = ControllerTick(cfg.robot, cfg.dt, base_dir=cfg.base_dir, source=cfg.source)
    names = list(tick.skin.names)
    pub_js = node.create_publisher(JointState, "/joint_states", 10)
    pub_od = node.create_publisher(Odometry, "/odom", 10)
    pub_img = [node.create_publisher(Image, f"/skin/{s}/image", 10) for s in names]
    mm = np.full((8, 8), 65535, "<u2")
    mm[3:5, 3:5] = 1500  # something at 1.5 m, beyond the skin's 1 m range

    def state() -> None:
        now = node.get_clock().now().to_msg()
        js = JointState()
        js.header.stamp = now
        js.name = list(tick.joint_names)
        js.position = Q0
        pub_js.publish(js)
        od = Odometry()
        od.header.stamp = now
        od.pose.pose.position.x, od.pose.pose.position.y = Q0[0], Q0[1]
        od.pose.pose.orientation.w = 1.0
        pub_od.publish(od)

    def images() -> None:
        t = node.get_clock().now().nanoseconds - 72_000_000  # sampled one latency ago
        for p in pub_img:
            img = Image()
            img.header.stamp.sec, img.header.stamp.nanosec = divmod(t, 1_000_000_000)
            img.height = img.width = 8
            img.encoding, img.step, img.data = "16UC1", 16, mm.tobytes()
            p.publish(img)

    node.create_timer(0.002, state)
    node.create_timer(1 / 15, images)
    ex = SingleThreadedExecutor()
    ex.add_node(node)
    end = time.monotonic() + seconds
    try:
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
    except Exception:  # terminated by the benchmark: stop quietly
        pass
    rclpy.try_shutdown()


def measure(
    mode: str, rate: float, seconds: float, diagnostics_hz: float | None, memory: bool = False
) -> dict:
    """Run the node in ``mode`` for ``seconds`` after a 2 s warm-up; the tick statistics."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from springskin.ros2.config import parse_config
    from springskin.ros2.node import SkinNode

    data = tomllib.loads(EXAMPLE.read_text())
    data["rate_hz"] = rate
    if diagnostics_hz:
        data["diagnostics_hz"] = diagnostics_hz
    data["inputs"] = {"kind": "zones-image", "model": "vl53l5cx-8x8", "qos": "reliable"}
    data["robot"]["memory"] = {"enabled": memory}  # on by default with zone images
    cfg = parse_config(data, str(EXAMPLE), EXAMPLE.parent)
    rclpy.init()
    node = SkinNode(cfg, timer=mode != "thread")
    starts: list[int] = []
    durations: list[int] = []
    cpu: list[int] = []
    zero = [0]
    control = node.control
    clock, cpu_clock = time.perf_counter_ns, time.thread_time_ns

    def timed(now_t):
        t0, c0 = clock(), cpu_clock()
        qdot = control(now_t)
        t1, c1 = clock(), cpu_clock()
        starts.append(t0)
        durations.append(t1 - t0)
        cpu.append(c1 - c0)
        zero[0] += not qdot.any()
        return qdot

    node.control = timed
    if mode == "events":
        from rclpy.experimental import EventsExecutor

        ex = EventsExecutor()
    else:
        ex = SingleThreadedExecutor()
    ex.add_node(node)
    stop = threading.Event()
    if mode == "thread":
        from springskin.ros2.node import LoopThread

        loop = LoopThread(node, rate)
        loop.start()
    t_end = time.monotonic() + 2.0 + seconds
    warm_end = time.monotonic() + 2.0
    n_warm = None
    while time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.01)
        if n_warm is None and time.monotonic() >= warm_end:
            n_warm = len(starts)
    stop.set()
    if mode == "thread":
        loop.stop()
    node.destroy_node()
    rclpy.try_shutdown()
    s = np.asarray(starts[n_warm or 0 :], float) * 1e-9
    d = np.asarray(durations[n_warm or 0 :], float) * 1e-9
    c = np.asarray(cpu[n_warm or 0 :], float) * 1e-9
    period = 1.0 / rate
    k = np.floor((s - s[0]) / period + 1e-6)  # the period each tick started in
    late = np.maximum((s - s[0]) - k * period, 0.0)  # its start after that period's deadline
    expected = int(k[-1]) + 1
    periods_with_tick = len(np.unique(k))
    return {
        "mode": mode,
        "rate_hz": rate,
        "seconds": seconds,
        "ticks": len(s),
        "expected_ticks": expected,
        "missed_share": 1.0 - periods_with_tick / expected,
        "ticks_in_a_taken_period": len(s) - periods_with_tick,
        "lateness_us_median": float(np.median(late) * 1e6),
        "lateness_us_p99": float(np.percentile(late, 99) * 1e6),
        "tick_us_median": float(np.median(d) * 1e6),
        "tick_us_p99": float(np.percentile(d, 99) * 1e6),
        "tick_cpu_us_median": float(np.median(c) * 1e6),
        "tick_cpu_us_p99": float(np.percentile(c, 99) * 1e6),
        "zero_command_ticks": zero[0],
    }


NAMES = {
    "executor": "rclpy timer, SingleThreadedExecutor",
    "events": "rclpy timer, EventsExecutor",
    "thread": 'loop thread (`loop = "thread"`)',
}


def table(data: dict) -> str:
    """The Markdown table of docs/ros2.md from this script's JSON (medians of the runs)."""
    rows = [
        "| loop | tick median [µs] | tick p99 [µs] | tick CPU median [µs] | tick CPU p99 [µs] "
        "| start lateness p99 [µs] | periods missed |",
        "|---|---|---|---|---|---|---|",
    ]
    for mode, v in data["median_of_runs"].items():
        rows.append(
            f"| {NAMES[mode]} | {v['tick_us_median']:.0f} | {v['tick_us_p99']:.0f} "
            f"| {v['tick_cpu_us_median']:.0f} | {v['tick_cpu_us_p99']:.0f} "
            f"| {v['lateness_us_p99']:.0f} | {100 * v['missed_share']:.0f} % |"
        )
    return "\n".join(rows)


def main() -> None:
    """Command line: ``--mode``, ``--rate``, ``--seconds``, ``--repeat``, ``--out``."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mode", nargs="+", default=["executor", "events", "thread"])
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("ros2_loop.json"))
    ap.add_argument(
        "--diagnostics-hz", type=float, default=50.0, help="the node's status rate (0: every tick)"
    )
    ap.add_argument(
        "--memory", action="store_true", help="the skin's memory on (default: off, the tick alone)"
    )
    ap.add_argument("--feed", type=float, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--one", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.feed is not None:
        feed(args.feed)
        return
    if args.one is not None:
        r = measure(args.one, args.rate, args.seconds, args.diagnostics_hz, args.memory)
        print(json.dumps(r))
        return
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(random.randint(120, 200))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    me = [sys.executable, str(Path(__file__).resolve())]
    load0 = os.getloadavg()
    results = []
    for rep in range(args.repeat):
        for mode in args.mode:
            feeder = subprocess.Popen([*me, "--feed", str(args.seconds + 12)], env=env)
            try:
                time.sleep(3.0)  # the feeder is up and publishing
                run = [*me, "--one", mode, "--rate", str(args.rate)]
                run += [
                    "--seconds",
                    str(args.seconds),
                    "--diagnostics-hz",
                    str(args.diagnostics_hz),
                ]
                run += ["--memory"] if args.memory else []
                out = subprocess.run(run, env=env, capture_output=True, text=True, check=True)
                r = json.loads(out.stdout.strip().splitlines()[-1])
                r["repetition"] = rep
                results.append(r)
                print(
                    f"{mode:9s} rep {rep}: lateness median {r['lateness_us_median']:.0f} us, "
                    f"p99 {r['lateness_us_p99']:.0f} us; tick median {r['tick_us_median']:.0f}"
                    f" us, p99 {r['tick_us_p99']:.0f} us; missed {100 * r['missed_share']:.2f} %"
                    f"; zero-command ticks {r['zero_command_ticks']}",
                    flush=True,
                )
            finally:
                feeder.terminate()
                feeder.wait(10)
    summary = {}
    for mode in args.mode:
        rs = [r for r in results if r["mode"] == mode]
        summary[mode] = {
            k: float(np.median([r[k] for r in rs]))
            for k in (
                "lateness_us_p99",
                "tick_us_median",
                "tick_us_p99",
                "tick_cpu_us_median",
                "tick_cpu_us_p99",
                "missed_share",
            )
        }
    meta = {"rate_hz": args.rate, "seconds": args.seconds, "repeat": args.repeat}
    meta["diagnostics_hz"] = args.diagnostics_hz
    meta["memory"] = args.memory
    meta["load_average_at_start"] = load0
    meta["load_average_at_end"] = os.getloadavg()
    meta["cpus"] = os.cpu_count()
    args.out.write_text(
        json.dumps({"meta": meta, "runs": results, "median_of_runs": summary}, indent=2)
    )
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
