"""The scene library makes the scenes the sweep and SkinBench made before it was one library.

The hashes were taken from the three generators as they stood apart (``sweep/scenes.py``,
``bench/families.py``), before they shared one IK and one set of primitives: a change to a
primitive that moves any drawn number shows here. Zero's sign is not a value (the sweep's
IK once left a wrist at -0.0, now at 0.0), so the hash reads -0.0 as 0.0.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from typing import Any

import numpy as np
import pytest

from springskin.bench.skinbench import scene_draw
from springskin.scenes import FAMILIES, generate_scene_data
from springskin.scenes.primitives import box, obstacle_distances, obstacle_positions, position_at

SWEEP_SEED1_FIRST_20 = "c46b9c94efb9bf5e41918d1c1e05cf8895c3525f4ec7e948d6ed36905ac8771e"
FAMILY_FIRST_3 = {
    "symmetric-pillar": "a88374f37feabc8410d204e6bcef6402b9b24cddaa2f33893a75737081201a5d",
    "clutter": "2c8c5fa7a49e7b04f895f1c51097eee9b73e4fc330dac8c8a5fec1ceff261e6e",
    "narrow-passage": "757d1d570145786396f562004956121053ceb2e1fd0d874aa55b53536f80089f",
    "head-on-mover": "1f3c1be112b802c046937b959a69896297b4cd399f7398782fc0a52772262bd6",
    "person-crossing": "4c990893fb29d43ce489df44c6274a37839da44351034e8cf37925fbcf3426a9",
    "pinch": "c657bc929cb745cb870df6dcd08f50861c22c2a3482357106b7dd1169201c57a",
    "person-approach": "20b035f6b70408cdfac64f620564d7b9306339aabbdd53bd164283c98d5da98c",
    "lowered-object": "4fff0b3f0ddfafe5d3b8ab01755eb6a899fc97a8c54943c5e3d4b695847d1567",
    "bar-across-reach": "cdd497098d6d267cd7f901bb00850a029b52fffafbe48f52d76cd39474549f45",
}


def _norm(o: Any) -> Any:
    if isinstance(o, float):
        return o + 0.0  # -0.0 and 0.0 are one value
    if isinstance(o, dict):
        return {k: _norm(v) for k, v in o.items()}
    if isinstance(o, list | tuple):
        return [_norm(v) for v in o]
    return o


def _hash(obj: Any) -> str:
    return hashlib.sha256(json.dumps(_norm(obj), sort_keys=True).encode()).hexdigest()


def test_the_hash_sees_a_changed_number_and_not_the_sign_of_zero() -> None:
    a = {"q": [0.0, -0.0, 1.5]}
    assert _hash(a) == _hash({"q": [0.0, 0.0, 1.5]})
    assert _hash(a) != _hash({"q": [0.0, 0.0, 1.5000001]})


def test_the_sweeps_scenes_are_those_it_drew_before() -> None:
    assert _hash([generate_scene_data(100000 + i) for i in range(20)]) == SWEEP_SEED1_FIRST_20


@pytest.mark.parametrize("family", sorted(FAMILY_FIRST_3))
def test_skinbenchs_scenes_are_those_it_drew_before(family: str) -> None:
    assert family in FAMILIES
    draws = [asdict(scene_draw(family, i)) for i in range(3)]
    assert _hash(draws) == FAMILY_FIRST_3[family]


def test_an_obstacle_moves_along_its_waypoints_and_stands_without_them() -> None:
    ob = {
        "type": "sphere",
        "size": [0.1],
        "pos": [0.0, 0.0, 0.5],
        "motion": {"waypoints": [[2.0, 0.0, 0.5]], "speed": 0.5, "start_time": 1.0},
    }
    track = obstacle_positions(ob, np.array([0.0, 1.0, 3.0, 10.0]))
    assert track[:, 0] == pytest.approx([0.0, 0.0, 1.0, 2.0])
    assert position_at(ob, 3.0) == pytest.approx([1.0, 0.0, 0.5])
    still = box("b", 1.0, 2.0, -1.0, 1.0, h=0.4)
    assert obstacle_positions(still, np.zeros(3)) == pytest.approx(np.tile([1.5, 0.0, 0.2], (3, 1)))
    # a point 0.3 m in front of the box's face, and one inside it
    d = obstacle_distances(np.array([[0.7, 0.0, 0.2], [1.5, 0.0, 0.1]]), still)
    assert d == pytest.approx([0.3, -0.1])
