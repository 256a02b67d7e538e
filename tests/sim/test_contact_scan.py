"""The contact scan on hand-made contact lists: what touches, what is near, on both backends.

``owner`` gives each geom's robot (-1: an obstacle); ``geom`` and ``dist`` are a contact list as
MuJoCo gives it. The numpy reference and the compiled kernel must give the same known answers.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.sim import contact_scan
from springskin.sim._kernels import scan_contacts as kernel

SCANS = {"numpy": contact_scan.scan_contacts, "kernel": kernel}


@pytest.fixture(params=sorted(SCANS))
def scan(request: pytest.FixtureRequest):
    return SCANS[request.param]


def run(scan, owner, contacts, robots, near=None):
    """Scan ``contacts`` [(geom1, geom2, dist), ...]; the hits and the near distances."""
    geom = np.array([c[:2] for c in contacts], np.int32).reshape(-1, 2)
    dist = np.array([c[2] for c in contacts], float)
    near = np.full(robots, np.inf) if near is None else np.array(near, float)
    hits = scan(geom, dist, np.array(owner), near)
    return hits.tolist(), near.tolist()


def test_a_contact_at_exactly_zero_distance_is_a_touch(scan) -> None:
    hits, near = run(scan, [-1, 0], [(0, 1, 0.0), (1, 0, -0.0)], robots=1)
    assert hits == [0, 1]
    assert near == [0.0]


def test_the_smallest_positive_distance_is_near_but_no_touch(scan) -> None:
    tiny = float(np.nextafter(0.0, 1.0))
    hits, near = run(scan, [-1, 0], [(0, 1, tiny)], robots=1)
    assert hits == []
    assert near == [tiny]


def test_penetration_is_a_touch(scan) -> None:
    hits, near = run(scan, [-1, 0], [(0, 1, 0.3), (1, 0, -0.02), (0, 1, 0.1)], robots=1)
    assert hits == [1]
    assert near == [-0.02]


def test_self_contacts_touch_but_are_not_near_anything(scan) -> None:
    hits, near = run(scan, [0, 0, 1], [(0, 1, -0.01), (2, 2, -0.03)], robots=2)
    assert hits == [0, 1]
    assert near == [np.inf, np.inf]


def test_a_robot_robot_contact_is_near_for_both_robots(scan) -> None:
    hits, near = run(scan, [0, 1, -1], [(0, 1, 0.04), (1, 2, 0.07)], robots=2)
    assert hits == []
    assert near == [0.04, 0.04]
    hits, near = run(scan, [0, 1], [(1, 0, 0.0)], robots=2)
    assert hits == [0]
    assert near == [0.0, 0.0]


def test_obstacle_obstacle_contacts_are_ignored(scan) -> None:
    hits, near = run(scan, [-1, -1, 0], [(0, 1, -0.1), (1, 0, 0.0)], robots=1)
    assert hits == []
    assert near == [np.inf]


def test_near_keeps_the_minimum_over_calls(scan) -> None:
    hits, near = run(scan, [-1, 0, 1], [(0, 1, 0.05), (0, 2, 0.02)], robots=2, near=[0.01, 0.5])
    assert hits == []
    assert near == [0.01, 0.02]


def test_an_empty_contact_list(scan) -> None:
    hits, near = run(scan, [-1, 0], [], robots=1, near=[0.2])
    assert hits == []
    assert near == [0.2]


def test_the_simulation_uses_the_backend_it_is_told(backend) -> None:
    want = kernel if backend == "kernel" else contact_scan.scan_contacts
    assert contact_scan.contact_scanner() is want


@settings(max_examples=150, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    ncon=st.integers(0, 25),
    robots=st.integers(1, 3),
    dists=st.lists(
        st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 0.01, -0.01, 0.15, -0.05]), min_size=25
    ),
)
def test_kernel_and_numpy_agree_at_and_around_zero(seed, ncon, robots, dists) -> None:
    rng = np.random.default_rng(seed)
    owner = rng.integers(-1, robots, size=10)
    geom = rng.integers(0, 10, size=(ncon, 2))
    dist = np.array(dists[:ncon], float)
    near_np, near_k = np.full(robots, np.inf), np.full(robots, np.inf)
    hits_np = contact_scan.scan_contacts(geom, dist, owner, near_np)
    hits_k = kernel(geom, dist, owner, near_k)
    np.testing.assert_array_equal(hits_np, hits_k)
    np.testing.assert_array_equal(near_np, near_k)
    robot = (owner[geom] >= 0).any(axis=1) if ncon else np.zeros(0, bool)
    np.testing.assert_array_equal(hits_np, np.flatnonzero((dist <= 0) & robot))
