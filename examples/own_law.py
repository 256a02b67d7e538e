"""A control law of one's own: a damped repulsion, run by SkinController as any controller.

A law is an object with one method, ``qdot(tick)``: it receives the tick (a
``springskin.Tick``: the joint positions, each sensor's distance, direction, Jacobian and
spring, the path behaviour's velocity) and returns the joint velocities. The distances are
already cleaned (``inf`` where nothing is seen, a reading failed or a sensor is off), and the
command is limited afterwards (joint speeds and positions; a non-finite one is zeroed), as for
the built-in controllers. This one pushes every sensor whose spring is compressed
(:math:`d_k < r_k`) straight away from its obstacle, and damps the path behaviour by the most
compressed spring's share.

A ball of 5 cm radius sits between the youBot's hand and its goal; the readings are the
distances from each sensor to the ball's surface. With the law the robot keeps away from the
ball (and stops short of the goal, which the ball blocks); with the path behaviour alone it
runs into it. The last two lines print both.
"""

import numpy as np

from springskin import SkinController, Target, Tick


class DampedRepulsion:
    """Away from every compressed spring, the path behaviour damped by the compression."""

    name = "damped-repulsion"

    def __init__(self, gain: float = 2.0) -> None:
        self.gain = gain  # [1/s]

    def qdot(self, tick: Tick) -> np.ndarray:
        """The joint velocities: the damped path plus the sensors pushed away (n,)."""
        push = np.maximum(tick.rest_length - tick.distance, 0.0)  # r_k - d_k, 0 when free
        away = -np.einsum("k,ki,kij->j", push, tick.direction, tick.sensor_jac)
        share = float(np.max(push / tick.rest_length, initial=0.0))
        return (1.0 - share) * tick.qdot_path + self.gain * away


class PathOnly:
    """The path behaviour alone, for comparison."""

    def qdot(self, tick: Tick) -> np.ndarray:
        """The path behaviour's velocity as it is."""
        return tick.qdot_path


BALL, RADIUS = np.array([0.5, 0.06, 0.2]), 0.05  # [m]
GOAL = Target(np.array([0.45, 0.1, 0.35]))


def run(law: object, seconds: float = 3.0) -> tuple[float, float, float]:
    """Closest approach to the ball [m], final distance to the goal [m], fastest joint [1]."""
    ctl = SkinController("youbot", skin="auto:24", controller=law)
    q = np.zeros(ctl.n)
    closest, fastest = np.inf, 0.0
    for _ in range(round(seconds / ctl.dt)):
        sp = ctl.prepare(q)
        off = BALL - sp.pos
        centre = np.linalg.norm(off, axis=1)
        distance = centre - RADIUS
        closest = min(closest, float(distance.min()))
        cmd = ctl.step(distance, off / centre[:, None], np.ones(ctl.N, bool), GOAL)
        fastest = max(fastest, float(np.max(np.abs(cmd.qdot) / ctl.limits.qdot_max)))
        q = q + cmd.qdot * ctl.dt
    ctl.prepare(q)
    return closest, float(np.linalg.norm(ctl.frame_pose.pos - GOAL.pos)), fastest


if __name__ == "__main__":
    for label, law in (("damped repulsion", DampedRepulsion()), ("path alone", PathOnly())):
        closest, error, _ = run(law)
        print(f"{label}: closest to the ball {closest * 100:.1f} cm, goal {error * 100:.1f} cm")
