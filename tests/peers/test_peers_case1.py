from __future__ import annotations

import numpy as np
import pytest

from springskin.peers import qp_damper_available
from springskin.sim.runner import simulate
from springskin.sim.scenario import resolve_scenario


@pytest.mark.skipif(not qp_damper_available(), reason="qpsolvers[daqp] is not installed")
def test_case1_with_qp_damper_has_no_collision():
    rec = simulate(resolve_scenario("case1"), controller="qp-damper", kinematic=True, duration=20)
    assert rec.controller_names == ("qp-damper",)
    run = rec.robots[0]
    assert [e for e in run.events if e.kind == "obstacle"] == []
    assert np.nanmin(run.rec["clearance"]) > 0.0
    assert run.rec["lam"].max() == 1.0  # the damper did act
    qdot = run.rec["qdot_cmd"]
    assert np.isfinite(qdot).all()
    assert (np.abs(qdot) <= np.array([0.8, 0.8, 1.0, 1.5, 1.5, 1.5, 1.5, 1.5]) + 1e-12).all()
