r"""Inverse kinematics (damped least squares): the arm to a point; how far a goal is out of reach.

One solver for every caller: a scenario's ``initial_ik`` start (:func:`arm_start`), the random
scenes' and SkinBench's arm poses (:func:`reach_with_arm`) and the reach gap of a run that
missed its goal (:func:`reach_gap`). Each step is
:math:`\Delta q = J^T (J J^T + 10^{-4} I)^{-1} e`, every component clipped to 0.2 rad (or m),
the result clipped to the joint limits.
"""

from __future__ import annotations

import numpy as np

from springskin.robot.kinematics import Kinematics

__all__ = ["REACHED", "arm_joints", "arm_start", "reach_gap", "reach_with_arm", "solve_arm_ik"]

#: :func:`reach_with_arm` calls a point reached when the frame stops this close to it [m].
REACHED = 1e-4
_DAMPING = 1e-4
_STEP = 0.2


def _dls(J: np.ndarray, e: np.ndarray) -> np.ndarray:
    """One damped least-squares step, each component clipped to :data:`_STEP`."""
    dq = J.T @ np.linalg.solve(J @ J.T + _DAMPING * np.eye(len(e)), e)
    return np.clip(dq, -_STEP, _STEP)


def solve_arm_ik(
    kin: Kinematics,
    q0: np.ndarray,
    target: np.ndarray,
    frame: str,
    arm: np.ndarray,
    *,
    iterations: int = 500,
) -> np.ndarray:
    """Move only the joints in ``arm`` so that ``frame`` reaches ``target`` (damped LS).

    Args:
        kin: the robot's kinematics.
        q0: (n,) the start (not changed).
        target: (3,) the point [m].
        frame: the frame that should reach it.
        arm: the indices of the joints that move.
        iterations: the most steps; it stops earlier once within 1e-6 m.

    Returns:
        (n,) the joint values.
    """
    q = np.array(q0, float)
    lo, hi = kin.info.q_min, kin.info.q_max
    for _ in range(iterations):
        fp = kin.frame_pose(q, frame)
        e = target - fp.pos
        if np.linalg.norm(e) < 1e-6:
            break
        q[arm] = np.clip(q[arm] + _dls(fp.jac[:3][:, arm], e), lo[arm], hi[arm])
    return q


def arm_joints(kin: Kinematics) -> np.ndarray:
    """The indices of the joints that are not the base's (``base_*``)."""
    return np.array([j for j, t in enumerate(kin.info.joint_names) if not t.startswith("base")])


def _miss(kin: Kinematics, q: np.ndarray, point: np.ndarray, frame: str) -> float:
    return float(np.linalg.norm(point - kin.frame_pose(q, frame).pos))


def arm_start(
    kin: Kinematics, q0: np.ndarray, point: np.ndarray, frame: str
) -> tuple[np.ndarray, float]:
    """``initial_ik``'s start: the arm (not the base) moved so ``frame`` reaches ``point``.

    Returns:
        The joint values and the distance by which ``frame`` still misses ``point`` [m].
    """
    q = solve_arm_ik(kin, q0, point, frame, arm_joints(kin))
    return q, _miss(kin, q, point, frame)


def reach_with_arm(
    kin: Kinematics, q0: np.ndarray, point: np.ndarray, *, iterations: int = 500
) -> tuple[np.ndarray, bool]:
    """The arm (not the base) moved so the end effector reaches ``point``; and if it did.

    Returns:
        The joint values and whether the end effector stops within :data:`REACHED` of it.
    """
    frame = kin.info.ee_site
    q = solve_arm_ik(kin, q0, point, frame, arm_joints(kin), iterations=iterations)
    return q, _miss(kin, q, point, frame) < REACHED


def reach_gap(
    kin: Kinematics,
    q0: np.ndarray,
    goal: np.ndarray,
    frame: str,
    *,
    planar: bool = False,
    iterations: int = 400,
) -> float:
    """How far ``goal`` lies outside the reach of ``frame``, obstacles ignored [m].

    Damped least squares over every joint from ``q0``, each step clipped to the joint limits,
    until the position error stops shrinking; the error left is the gap (0 for a goal the
    robot can reach). A local method: from a pose folded far from the goal it may stop in a
    local minimum, so the gap is an upper bound of the true one.

    Args:
        kin: the robot's kinematics.
        q0: (n,) the start, e.g. the run's final joint positions.
        goal: (3,) or (2,) for ``planar`` (x, y only) [m].
        frame: the controlled frame.
        planar: compare x and y only.
        iterations: the most steps taken.
    """
    q = np.array(q0, float)
    lo, hi = kin.info.q_min, kin.info.q_max
    rows = slice(0, 2) if planar else slice(0, 3)
    goal = np.asarray(goal, float)[: 2 if planar else 3]
    best = np.inf
    for _ in range(iterations):
        fp = kin.frame_pose(q, frame)
        e = goal - fp.pos[rows]
        err = float(np.linalg.norm(e))
        if err < 1e-6:
            return 0.0
        if err > best - 1e-9:
            break
        best = err
        q = np.clip(q + _dls(fp.jac[rows], e), lo, hi)
    return best
