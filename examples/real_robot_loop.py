"""A 1 kHz control loop around SkinController, as it would run on a real robot.

The robot here is a fake driver: it integrates the commanded joint velocities, publishes joint
states at its own rate (500 Hz) and proximity readings at theirs (50 Hz, like a VL53L1X), with
a few per cent of failed readings, against a ball the robot's arm must reach past. Swap
``FakeDriver`` for your robot's driver; the loop stays the same:

1. take the latest joint state q;
2. ``ctl.prepare(q)`` (the sensor poses; a real robot's sensors sit where they sit, so only the
   controlled frame's pose is used);
3. take the latest readings, mark readings older than the watchdog's timeout as failed;
4. ``ctl.step(distance, direction, valid, target, t)``, unless the watchdog stops the robot:
   no valid reading while a spring was compressed (the robot cannot know whether the obstacle
   came closer), then command zero;
5. send ``cmd.qdot``, wait for the next deadline.

It prints, each with what it means: the tick's compute time (median, p99: ``prepare`` and
``step``, the driver's time left out), the missed deadlines (ticks that took longer than the
control period), the watchdog's stops (each an event: the readings went stale or failed while
a spring was compressed, and the robot was held still until valid readings came back) and how
long the robot stood stopped, the smallest distance any sensor reported, and the hand's final
distance to its goal. Run: ``python examples/real_robot_loop.py`` (``--seconds``, ``--rate``,
``--sensor-loss-at`` to cut the sensor stream and watch the watchdog stop the robot: one stop,
lasting from the timeout after the last reading to the end).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import numpy as np

from springskin import NSB, Linear, SkinController, Springs, Target


@dataclass
class Readings:
    """One frame of the proximity sensors, as a driver delivers it."""

    distance: np.ndarray  # (N,) [m]; inf: nothing in range
    direction: np.ndarray  # (N, 3) unit vectors towards the nearest point
    valid: np.ndarray  # (N,) bool
    stamp: float  # when it was measured [s]


class FakeDriver:
    """A robot that moves as commanded, with joint states and readings at their own rates.

    Args:
        ctl: the controller (for the robot model and the sensor placements only: the driver
            has its own SkinController of the same robot and skin, for its kinematics).
        q0: initial joint positions.
        ball: centre [m] and radius [m] of the obstacle.
        joint_rate: joint-state rate [Hz]; sensor_rate: reading rate [Hz].
        dropout: probability of a failed reading.
        sensor_loss_at: time after which no readings arrive any more [s] (None: never).
    """

    def __init__(
        self,
        ctl: SkinController,
        q0: np.ndarray,
        ball: tuple[np.ndarray, float],
        *,
        joint_rate: float = 500.0,
        sensor_rate: float = 50.0,
        dropout: float = 0.03,
        sensor_loss_at: float | None = None,
        seed: int = 0,
    ) -> None:
        # the fake robot's "physics": its own model of the robot, used for the sensor poses
        self.body = SkinController(ctl.robot, skin=ctl.skin, task="position")
        self.q = np.array(q0, float)
        self.qdot = np.zeros_like(self.q)
        self.centre, self.radius = np.asarray(ball[0], float), float(ball[1])
        self.range = np.asarray(ctl.skin.range)
        self.joint_period, self.sensor_period = 1.0 / joint_rate, 1.0 / sensor_rate
        self.dropout, self.loss_at = dropout, sensor_loss_at
        self.rng = np.random.default_rng(seed)
        self.t = 0.0
        self.min_distance = np.inf
        self._q_msg = (self.q.copy(), 0.0)
        self._readings = self._measure()
        self._next_q, self._next_r = self.joint_period, self.sensor_period

    def _measure(self) -> Readings:
        sp = self.body.prepare(self.q)  # where the sensors sit at q (world frame)
        to = self.centre - sp.pos
        centre_dist = np.linalg.norm(to, axis=1)
        d = centre_dist - self.radius
        v = to / centre_dist[:, None]
        facing = np.einsum("ij,ij->i", v, sp.normal) > -0.2  # a wide field of view
        seen = facing & (d < self.range)
        valid = self.rng.random(len(d)) >= self.dropout
        distance = np.where(seen, d, np.inf)
        if seen.any():
            self.min_distance = min(self.min_distance, float(d[seen].min()))
        return Readings(np.where(valid, distance, np.nan), v, valid, self.t)

    def advance(self, dt: float) -> None:
        """Let dt seconds of the robot's life pass under the last command."""
        self.t += dt
        self.q += self.qdot * dt
        if self.t >= self._next_q:
            self._q_msg = (self.q.copy(), self.t)
            self._next_q += self.joint_period
        if self.t >= self._next_r and (self.loss_at is None or self.t < self.loss_at):
            self._readings = self._measure()
            self._next_r += self.sensor_period

    def joint_state(self) -> tuple[np.ndarray, float]:
        """The latest joint positions and their time stamp."""
        return self._q_msg

    def readings(self) -> Readings:
        """The latest proximity readings."""
        return self._readings

    def send(self, qdot: np.ndarray) -> None:
        """Command joint velocities."""
        self.qdot[:] = qdot


class Watchdog:
    """Stale readings count as failed; no valid reading with a compressed spring stops the robot.

    Args:
        timeout: readings older than this count as failed [s].

    Attributes:
        stops: how many times the robot was stopped (events: a stop lasts from the first tick
            without a valid reading while a spring was compressed to the next tick with one).
        stopped_ticks: the ticks the robot stood stopped, all stops together.
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.compressed = False  # a spring was compressed at the last valid reading
        self.stopped = False  # the robot is stopped now
        self.stops = 0
        self.stopped_ticks = 0

    def check(self, r: Readings, now: float) -> tuple[np.ndarray, np.ndarray, bool]:
        """The readings to use now, and whether the robot must stop.

        Returns:
            ``(distance, valid, stop)``: stale readings become NaN and invalid.
        """
        if now - r.stamp > self.timeout:
            valid = np.zeros_like(r.valid)
            distance = np.full_like(r.distance, np.nan)
        else:
            valid, distance = r.valid, r.distance
        stop = not valid.any() and self.compressed
        self.stops += int(stop and not self.stopped)  # a new stop begins
        self.stopped_ticks += int(stop)
        self.stopped = stop
        return distance, valid, stop

    def update(self, compressed: bool) -> None:
        """Record whether a spring was compressed on this tick's valid readings."""
        self.compressed = compressed


def main(argv: list[str] | None = None) -> dict[str, float]:
    """Run the loop; print and return its timing and safety figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--rate", type=float, default=1000.0, help="control rate [Hz]")
    ap.add_argument("--sensor-loss-at", type=float, default=None, help="[s]")
    ap.add_argument("--timeout", type=float, default=0.1, help="watchdog timeout [s]")
    ap.add_argument("--free-run", action="store_true", help="do not wait for deadlines (tests)")
    args = ap.parse_args(argv)
    dt = 1.0 / args.rate

    ctl = SkinController(
        "youbot",
        skin="full17",
        controller=NSB(combination=Linear(eps=0.05)),  # as "nsb-linear" with eps = 0.05
        springs=Springs(rest_length=0.25, threshold=0.12, range=0.5),
        task="position",
        dt=dt,
    )
    q0 = np.array([0.0, 0.0, 0.0, 0.0, 0.6, 1.2, 0.9, 0.0])
    ctl.prepare(q0)
    x0 = ctl.frame_pose.pos.copy()  # the hand at q0 [m]
    goal = x0 + np.array([0.0, 0.35, 0.0])  # move the hand sideways past the ball
    ball = (x0 + np.array([0.05, 0.18, 0.12]), 0.05)
    driver = FakeDriver(ctl, q0, ball, sensor_loss_at=args.sensor_loss_at)
    watchdog = Watchdog(args.timeout)
    zero = np.zeros(ctl.n)
    target = Target(x0.copy(), np.zeros(6))

    # Before the loop starts, as a real loop would: one tick to load every compiled kernel
    # (the first call of each takes milliseconds), then forget it.
    r = driver.readings()
    ctl.step(r.distance, r.direction, r.valid, target, 0.0)
    ctl.reset()

    ticks = int(round(args.seconds * args.rate))
    compute = np.empty(ticks)
    missed = 0
    start = time.perf_counter()
    for k in range(ticks):
        deadline = start + (k + 1) * dt
        t0 = time.perf_counter()
        t = k * dt
        q, _stamp = driver.joint_state()
        ctl.prepare(q)
        r = driver.readings()
        distance, valid, stop = watchdog.check(r, t)
        a = min(t / 2.0, 1.0)  # the planned path: 2 s along a straight line
        target.pos = (1 - a) * x0 + a * goal
        target.twist[:3] = (goal - x0) / 2.0 if a < 1 else 0.0
        cmd = ctl.step(distance, r.direction, valid, target, t)
        if valid.any():
            watchdog.update(bool(cmd.diagnostics.active.any()))
        driver.send(zero if stop else cmd.qdot)
        compute[k] = time.perf_counter() - t0
        now = time.perf_counter()
        if now > deadline:
            missed += 1
        elif not args.free_run:  # a real loop waits on its timer here
            if deadline - now > 3e-4:
                time.sleep(deadline - now - 2e-4)
            while time.perf_counter() < deadline:
                pass
        driver.advance(dt)

    wall = time.perf_counter() - start
    us = compute * 1e6
    ctl.prepare(driver.q)
    final = float(np.linalg.norm(ctl.frame_pose.pos - goal))
    out = {
        "ticks": ticks,
        "tick_median_us": float(np.median(us)),
        "tick_p99_us": float(np.percentile(us, 99)),
        "missed_deadlines": missed,
        "wall_s": wall,
        "watchdog_stops": watchdog.stops,
        "stopped_s": watchdog.stopped_ticks * dt,
        "last_reading_s": driver.readings().stamp,
        "min_distance_m": driver.min_distance,
        "final_error_m": final,
    }
    print(f"{ctl!r}")
    print(
        f"{ticks} ticks at {args.rate:g} Hz in {wall:.2f} s of wall-clock time for "
        f"{args.seconds:g} s of the robot's\n"
        f"  compute time of one tick (prepare + step): median {out['tick_median_us']:.1f} µs, "
        f"p99 {out['tick_p99_us']:.1f} µs\n"
        f"  missed deadlines (ticks that ended after their deadline, start + (k + 1) × "
        f"{dt * 1e3:g} ms): {missed}"
    )
    print(
        f"  watchdog stops (times the robot was held still: no valid reading within "
        f"{args.timeout:g} s while a spring was compressed): {watchdog.stops}, "
        f"stopped for {out['stopped_s']:.3f} s in all\n"
        f"  smallest distance any sensor reported: {driver.min_distance:.3f} m\n"
        f"  final error (the hand's distance to its goal): {final:.3f} m"
    )
    return out


if __name__ == "__main__":
    main()
