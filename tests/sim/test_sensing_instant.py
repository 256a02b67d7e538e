"""The sensors read the world at the instant of the joint positions they are placed from.

After ``mj_step`` MuJoCo's geometry is still where the step began while ``qpos`` is one step
on; sensors placed from ``qpos`` then sit up to a step's motion away from their link's
surface. A time-of-flight sensor on a base that moves away from what it faces started its
rays inside its own chassis, hit it from within, and its self-mask blanked every zone: a
retreating base went blind to what it fled from (SkinBench's ``person-approach`` in dynamic
mode). The loop therefore brings the geometry to ``qpos`` before each control tick.
"""

from __future__ import annotations

import numpy as np
import pytest

from springskin.scenes.traps import base_scene
from springskin.sim.runner import simulate
from springskin.sim.variants import with_sensor_model


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_a_base_backing_away_keeps_seeing_the_pillar_it_faces(mode):
    # the base backs away 0.3 m along -x at 0.25 m/s from a pillar 0.5 m in front of its
    # front face: the pillar stays within the skin's 1 m range
    pillar = {"name": "pillar", "type": "cylinder", "size": [0.2, 0.5], "pos": [0.99, 0.0, 0.5]}
    scn = base_scene(
        "back-away", "The base backs away from a pillar.", [pillar], -0.3, 2.0, None, mode=mode
    )
    scn = with_sensor_model(scn, "vl53l5cx-8x8")
    rec = simulate(scn, controller="nsb-linear", kinematic=mode == "kinematic")
    r = rec.robots[0].rec
    assert r["q"][-1, 0] < -0.25  # it did back away
    front = r["distance"][:, 0]  # base_front, facing +x
    read = rec.t > 0.3  # after its first frames arrived
    # every reading sees the pillar, at a sane distance
    assert np.isfinite(front[read]).all()
    assert (front[read] > 0.4).all() and (front[read] < 0.95).all()
