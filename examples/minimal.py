"""The shortest loop: the code of the README's "Use it on your robot", runnable as it is.

Nothing is in sight (every reading is ``inf``), so no spring is compressed and the path task
acts alone: the hand moves from where q = 0 puts it, 0.34 m from the goal, towards the goal,
and its error shrinks as e^(-γ_g t) (γ_g = 2 1/s by default, ``repr(ctl)`` shows it). After
3 s, 3000 ticks of ctl.dt = 1 ms, e^(-6) of it is left: under a millimetre, which the last line
prints. The goal is within the arm's reach; one it could not reach would leave the error at
the distance from the goal to the reach's edge.
"""

import numpy as np

from springskin import SkinController, Target

ctl = SkinController("youbot", skin="auto:24", task="position")  # or "my_robot.urdf"
q = np.zeros(ctl.n)  # your robot's joint positions [m, rad]
goal = Target(np.array([0.45, 0.1, 0.35]))  # the hand's desired position [m]
for _ in range(3000):  # your control loop, every ctl.dt seconds (here 3 s)
    ctl.prepare(q)  # the kinematics at q (and where the sensors sit)
    distance = np.full(ctl.N, np.inf)  # each sensor's reading [m]; inf: nothing seen
    direction = np.tile([1.0, 0.0, 0.0], (ctl.N, 1))  # unit vectors towards the obstacle
    valid = np.ones(ctl.N, bool)  # False where a reading failed
    cmd = ctl.step(distance, direction, valid, goal)
    q = q + cmd.qdot * ctl.dt  # send cmd.qdot to your robot's velocity interface
ctl.prepare(q)  # the hand where the last command took it
error = np.linalg.norm(ctl.frame_pose.pos - goal.pos)  # its distance to the goal [m]
print(ctl)
print(f"after 3 s the hand is {error * 1e3:.2f} mm from the goal (path task alone: e^(-γ_g t))")
