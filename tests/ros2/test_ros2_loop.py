"""The loop thread: it ticks the node, and a tick that raises publishes zero and goes on."""

from __future__ import annotations

import os
import time
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("rclpy", reason="rclpy is not installed (extra 'ros2', Python 3.11)")

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "ros2" / "youbot.toml"


class _Sink:
    def __init__(self) -> None:
        self.msgs: list = []

    def publish(self, msg: object) -> None:
        self.msgs.append(msg)


def test_the_loop_thread_ticks_and_survives_a_failing_tick() -> None:
    os.environ["ROS_DOMAIN_ID"] = str(150 + (os.getpid() + 43) % 50)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy

    from springskin.ros2.config import parse_config
    from springskin.ros2.node import LoopThread, SkinNode

    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    data = tomllib.loads(EXAMPLE.read_text())
    data["loop"] = "thread"
    node = SkinNode(parse_config(data, str(EXAMPLE), EXAMPLE.parent), context=ctx, timer=False)
    node.pub_cmd, node.pub_twist, node.pub_diag, node.pub_beat = (_Sink() for _ in range(4))
    calls = []
    real = node._control

    def flaky(now_t):
        calls.append(now_t.nanoseconds)
        if len(calls) == 3:
            raise RuntimeError("a bug in a tick")
        return real(now_t)

    node._control = flaky
    loop = LoopThread(node, 200.0)
    try:
        loop.start()
        t_end = time.monotonic() + 20.0  # a bound for a loaded machine, not a timing claim
        while len(calls) < 8 and time.monotonic() < t_end:
            time.sleep(0.01)
    finally:
        loop.stop()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert len(calls) >= 8 and loop.errors == 1
    assert calls == sorted(calls)  # on the node's clock, in order
    failed = [m for m in node.pub_diag.msgs if "tick failed" in m.status[0].message]
    assert len(failed) == 1
    assert all(v == 0.0 for m in node.pub_cmd.msgs for v in m.data)  # no joint state: zero
