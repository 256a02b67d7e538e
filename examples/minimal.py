"""The shortest loop: the code of the README's "Use it on your robot", runnable as it is."""

import numpy as np

from springskin import SkinController, Target

ctl = SkinController("youbot", skin="auto:24", task="position")  # or "my_robot.urdf"
q = np.zeros(ctl.n)  # your robot's joint positions [m, rad]
for _ in range(100):  # your control loop, every ctl.dt seconds
    ctl.prepare(q)  # the kinematics at q (and where the sensors sit)
    distance = np.full(ctl.N, np.inf)  # each sensor's reading [m]; inf: nothing seen
    direction = np.tile([1.0, 0.0, 0.0], (ctl.N, 1))  # unit vectors towards the obstacle
    valid = np.ones(ctl.N, bool)  # False where a reading failed
    goal = Target(np.array([0.45, 0.1, 0.35]))  # the hand's desired position [m]
    cmd = ctl.step(distance, direction, valid, goal)
    q = q + cmd.qdot * ctl.dt  # send cmd.qdot to your robot's velocity interface
print(ctl)
print("hand at", ctl.frame_pose.pos.round(3), "joint speeds", np.abs(cmd.qdot).max().round(3))
