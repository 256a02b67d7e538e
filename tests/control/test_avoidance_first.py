"""Over the speed limits the path's share of the command gives way before the springs' push.

Sweep scene 100052 (a sphere crossing at 0.39 m/s, tof87, 4x4 zones, the memory on) touched the
base because the envelope scaled the whole command, the push with it, to fit a path velocity
of 3 m/s: the avoidance task's decay sigma_dot = -gamma_o sigma lost more than half.
"""

from __future__ import annotations

import numpy as np
import pytest
from control_helpers import base_tick

from springskin.analysis.metrics import run_metrics
from springskin.control import Limits, make_controller
from springskin.control.law import avoidance_first
from springskin.scenes.random_scenes import generate_scene
from springskin.sim.assembly import with_memory, with_skin
from springskin.sim.runner import Simulation
from springskin.sim.variants import with_sensor_model

VMAX = 0.8


def _step(x_d):
    lim = Limits(
        qdot_max=np.array([VMAX, VMAX, 1.0]),
        q_min=np.full(3, -np.inf),
        q_max=np.full(3, np.inf),
    )
    ctl = make_controller("nsb-linear", n=3, limits=lim, dt=0.01, task="planar")
    return ctl.step(base_tick([[0.25, 0.0, 0.0]], x_d=x_d))  # a spring compressed along x


def test_a_saturated_command_keeps_the_avoidance_decay(backend):
    cmd = _step([0.0, 5.0])  # the path pulls sideways at gamma_g * 5 m: far over 0.8 m/s
    dg = cmd.diagnostics
    assert dg.lam == 1.0 and dg.limited == "velocity"
    assert np.all(np.abs(cmd.qdot) <= np.array([VMAX, VMAX, 1.0]) + 1e-12)
    # the push survives whole: J_o qdot = -gamma_o sigma (scaled as a whole it would be ~1/10)
    assert float(dg.J_o @ cmd.qdot) == pytest.approx(-1.0 * dg.sigma, rel=1e-9)
    assert cmd.qdot[1] == pytest.approx(VMAX, rel=1e-9)  # the path takes what is left


def test_a_command_within_the_limits_is_unchanged(backend):
    cmd = _step([0.0, 0.05])
    dg = cmd.diagnostics
    np.testing.assert_allclose(cmd.qdot, dg.qdot_o, rtol=1e-12, atol=1e-15)


def test_a_push_over_the_limits_is_left_alone_for_the_envelope():
    J_o = [1.0, 0.0]
    qdot = [-2.0 + 0.0, 3.0]  # a = -2 on joint 0 (sigma 2, gamma_o 1, |J_o|^2 1), b = (0, 3)
    assert avoidance_first(1.0, J_o, [1.0, 1.0], False, 1.0, 2.0, 1.0, [1.0, 1.0], qdot)
    assert qdot == [-2.0, 0.0]  # the push alone; the envelope then scales it to the limit
    same = [0.5, 0.5]
    assert not avoidance_first(0.0, J_o, [1.0, 1.0], False, 1.0, 2.0, 1.0, [1.0, 1.0], same)
    assert same == [0.5, 0.5]


@pytest.mark.parametrize("kinematic", [False, True], ids=["dynamic", "kinematic"])
def test_sweep_scene_100052_with_4x4_zones_does_not_collide(kinematic):
    scn = generate_scene(100052, dynamic=True)
    scn = with_memory(with_skin(with_sensor_model(scn, "vl53l5cx-4x4"), "tof87"), True)
    m = run_metrics(Simulation(scn, kinematic=kinematic).run())
    assert m["collisions"] == 0  # before: 4 contacts (dynamic), 2 (kinematic), mover2 on the base
    assert m["min_clearance_m"] > 0.015
    assert m["final_error_m"] < m["goal_tolerance_m"]
