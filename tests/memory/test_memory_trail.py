"""A moving obstacle's trail is forgotten once the rays behind it see free space.

Sweep scene 100184 (seed 1): a base scene whose sphere (0.25 m) rolls south across the path
while the base drives west past a box; the VL53L5CX 4x4 zones on the real-sensor skin
``tof87`` with the memory. The sphere's trail lies where the rays behind it meet nothing. With
the frames' free distances (:attr:`~springskin.control.memory.ZoneFrames.free`) the zones that
see nothing there clear it and the base reaches its goal; with frames that do not say (zones
only, as a driver without the self-mask's distances reports them) the self-masked sensors'
empty zones clear nothing, and the trail holds the base off its path until the scene ends.
Dynamic mode (the sweep's claims) and kinematic mode; no contact either way.
"""

from __future__ import annotations

import pytest

from springskin.control.memory import ZoneFrames
from springskin.sensing.system import ToFSensors
from springskin.sweep.report import SUCCESS_TOLERANCE_M
from springskin.sweep.runner import run_scene

SCENE = 100184


def _run(mode: str) -> dict:
    out = run_scene(
        SCENE,
        ["nsb-linear"],
        dynamic=mode == "dynamic",
        sensor_model="vl53l5cx-4x4",
        memory=True,
        skin="tof87",
    )
    return out["results"][0]


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_the_trail_of_a_moving_obstacle_no_longer_holds_the_robot_off_its_goal(mode):
    res = _run(mode)
    assert res["collisions"] == 0 and res["min_clearance_m"] > 0.1
    assert res["final_error_m"] < SUCCESS_TOLERANCE_M
    assert res["success"]


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_frames_that_do_not_say_how_far_they_saw_free_keep_the_trail(mode, monkeypatch):
    def zones_only(self: ToFSensors) -> ZoneFrames:
        return ZoneFrames(self.held_frame, self.held[:, 0], self.held_zones)

    monkeypatch.setattr(ToFSensors, "zone_frames", zones_only)
    res = _run(mode)
    assert res["collisions"] == 0
    assert res["final_error_m"] > 0.3  # held off the path by the remembered trail
