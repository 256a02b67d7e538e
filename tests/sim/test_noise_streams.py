"""Sensor noise: every robot of a scene draws its own stream, and a seed reproduces all of them.

Two robots stand still, each 0.5 m behind an identical ball (the same scene shifted by 3 m), so
their true readings are the same. Their springs are never compressed, so the noise cannot move
them: a run without noise gives the true readings, and noisy minus true is the noise itself.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from springskin.sim.runner import simulate
from springskin.sim.scenario import Scenario, load_scenario

NOISE_STD = 0.01

ROBOT = """
[[robot]]
name = "{name}"
skin = "base8"
skin_params = {{ rest_length = 0.3, threshold = 0.1, range = 1.0 }}
initial_q = [0, {y}, 0, 0, 1.4, 1.0, 0.5, 0]
task = "planar"
[robot.path]
points = [[0, {y}]]
[[obstacle]]
name = "ball_{name}"
type = "sphere"
size = [0.2]
pos = [1.0, {y}, 0.2]
"""


def scene(tmp_path: Path, noise_std: float, seed: int) -> Scenario:
    text = f"""
    name = "two-still-robots"
    t_s = 0.01
    duration = 1.0
    mode = "kinematic"
    seed = {seed}
    [sensor_model]
    fov_deg = 360.0
    noise_std = {noise_std}
    self_sensing = false
    """
    text = textwrap.dedent(text) + ROBOT.format(name="a", y=0) + ROBOT.format(name="b", y=3)
    p = tmp_path / f"scene-{noise_std}-{seed}.toml"
    p.write_text(text)
    return load_scenario(p)


def distances(tmp_path: Path, noise_std: float, seed: int) -> tuple[np.ndarray, ...]:
    rec = simulate(scene(tmp_path, noise_std, seed))
    for r in rec.robots:  # nothing moves: the noise never reaches the command
        np.testing.assert_array_equal(r.rec["qdot_cmd"], 0.0)
    return tuple(r.rec["distance"] for r in rec.robots)


@pytest.fixture
def true_readings(tmp_path: Path, backend: str) -> tuple[np.ndarray, ...]:
    a, b = distances(tmp_path, 0.0, 0)
    seen = np.isfinite(a)
    assert seen.sum() >= 100  # several sensors see their ball at every tick
    np.testing.assert_array_equal(np.isfinite(b), seen)
    np.testing.assert_allclose(a, b, atol=1e-12, equal_nan=True)  # the same scene, shifted
    return a, b


def test_two_robots_draw_independent_noise(tmp_path, true_readings) -> None:
    a, b = distances(tmp_path, NOISE_STD, 0)
    seen = np.isfinite(true_readings[0])
    noise_a = (a - true_readings[0])[seen]
    noise_b = (b - true_readings[1])[seen]
    for noise in (noise_a, noise_b):
        assert 0.7 * NOISE_STD < noise.std() < 1.3 * NOISE_STD
        assert abs(noise.mean()) < 0.2 * NOISE_STD
    assert not np.array_equal(noise_a, noise_b)
    # independent: uncorrelated, also with one robot a tick ahead of the other
    n = int(seen.shape[1])
    assert abs(np.corrcoef(noise_a, noise_b)[0, 1]) < 0.2
    assert abs(np.corrcoef(noise_a[n:], noise_b[:-n])[0, 1]) < 0.2


def test_the_same_seed_reproduces_every_robots_noise(tmp_path, true_readings) -> None:
    first = distances(tmp_path, NOISE_STD, 5)
    again = distances(tmp_path, NOISE_STD, 5)
    other = distances(tmp_path, NOISE_STD, 6)
    for x, y, z in zip(first, again, other, strict=True):
        np.testing.assert_array_equal(x, y)
        seen = np.isfinite(x) & np.isfinite(z)
        assert seen.any()
        assert not np.array_equal(x[seen], z[seen])
