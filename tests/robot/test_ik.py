"""The one arm IK: it reaches what is in reach, moves the arm only, and says what it missed."""

from __future__ import annotations

import numpy as np
import pytest

from springskin.robot.ik import (
    REACHED,
    arm_joints,
    arm_start,
    reach_gap,
    reach_with_arm,
    solve_arm_ik,
)
from springskin.robot.kinematics import MujocoKinematics

RAISED = np.array([0.0, 0.0, 0.3, 0.0, 1.3, -1.2, 0.6, 0.0])


@pytest.fixture(scope="module")
def kin() -> MujocoKinematics:
    return MujocoKinematics("youbot")


def test_the_arm_joints_are_those_after_the_base(kin: MujocoKinematics) -> None:
    assert arm_joints(kin).tolist() == [3, 4, 5, 6, 7]


def test_a_point_in_reach_is_reached_by_the_arm_alone_within_its_limits(kin) -> None:
    ee = kin.frame_pose(RAISED, kin.info.ee_site).pos
    target = ee + np.array([0.05, -0.04, 0.03])
    q, reached = reach_with_arm(kin, RAISED, target)
    assert reached
    assert np.linalg.norm(kin.frame_pose(q, kin.info.ee_site).pos - target) < 1e-6
    assert np.array_equal(q[:3], RAISED[:3])  # the base did not move
    assert np.all(q >= kin.info.q_min) and np.all(q <= kin.info.q_max)
    assert not np.allclose(q, RAISED)


def test_a_point_out_of_reach_is_missed_by_what_it_misses(kin: MujocoKinematics) -> None:
    far = np.array([3.0, 0.0, 0.3])
    q, reached = reach_with_arm(kin, RAISED, far)
    assert not reached
    q2, miss = arm_start(kin, RAISED, far, kin.info.ee_site)
    assert np.array_equal(q, q2)  # one solver under both names
    assert miss > 2.0 and miss > REACHED
    assert np.array_equal(q[:3], RAISED[:3])


def test_fewer_iterations_stop_earlier(kin: MujocoKinematics) -> None:
    far = np.array([0.9, 0.6, 0.1])
    q1 = solve_arm_ik(kin, RAISED, far, kin.info.ee_site, arm_joints(kin), iterations=1)
    q500 = solve_arm_ik(kin, RAISED, far, kin.info.ee_site, arm_joints(kin))
    d = [np.linalg.norm(kin.frame_pose(q, kin.info.ee_site).pos - far) for q in (q1, q500)]
    assert d[1] < d[0]
    # one step moves each joint by at most 0.2 rad
    assert np.abs(q1 - RAISED).max() <= 0.2 + 1e-12


def test_the_reach_gap_is_zero_in_reach_and_the_distance_out_of_it(kin) -> None:
    ee = kin.frame_pose(RAISED, kin.info.ee_site).pos
    assert reach_gap(kin, RAISED, ee + [0.05, 0.0, 0.0], kin.info.ee_site) == pytest.approx(
        0.0, abs=1e-6
    )
    # the base may move: a planar goal anywhere is in reach
    assert reach_gap(kin, RAISED, [4.0, -2.0], "base_link", planar=True) == pytest.approx(
        0.0, abs=1e-6
    )
    # above the arm's reach (about 0.7 m over the floor at most): the gap is the height left
    gap = reach_gap(kin, RAISED, [ee[0], ee[1], 3.0], kin.info.ee_site)
    assert 1.5 < gap < 3.0
