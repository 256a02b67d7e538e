"""A run without recording (``Simulation.blocks``, for soaks) is the recorded run, tick for tick."""

from __future__ import annotations

import numpy as np
import pytest

from springskin.errors import SpringskinError
from springskin.sim.runner import Simulation
from springskin.sim.scenario import resolve_scenario
from springskin.sim.variants import with_sensor_model


def _case1(duration: float) -> object:
    scn = with_sensor_model(resolve_scenario("case1"), "vl53l5cx-4x4")
    return scn.model_copy(update={"duration": duration, "allow_unfinished_path": True})


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_blocks_run_the_same_ticks_as_run(mode: str) -> None:
    # 9 s of case 1: the sphere is seen (zones, the memory) and passed
    scn = _case1(9.0)
    kin = mode == "kinematic"
    recorded = Simulation(scn, kinematic=kin)
    rec = recorded.run()
    streamed = Simulation(scn, kinematic=kin)
    clearance, ticks, firsts = [], 0, []
    for b in streamed.blocks(block=700):
        firsts.append(b.first)
        ticks += b.ticks
        clearance.append(b.clearance[0].copy())
        assert b.tick_ns.shape == (b.ticks,) and (b.tick_ns > 0).all()
        assert b.nonfinite == [0]
    T = len(rec.t)
    assert ticks == T and firsts == list(range(0, T, 700))
    assert streamed.runs[0].log == []  # nothing logged per tick
    np.testing.assert_array_equal(streamed.world.data.qpos, recorded.world.data.qpos)
    np.testing.assert_array_equal(np.concatenate(clearance), rec.robots[0].rec["clearance"])
    hits = sum(e.kind != "self" for e in rec.robots[0].events)
    assert b.collisions == [hits]


def test_blocks_refuse_a_bad_length() -> None:
    sim = Simulation(_case1(1.0), kinematic=True)
    with pytest.raises(SpringskinError, match="positive"):
        next(sim.blocks(block=0))
