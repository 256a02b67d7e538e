"""Every health parameter a scenario's ``[robot.health]`` names reaches the controller's checks.

The checks' thresholds are part of the safety argument (docs/reliability.md): a field the file
accepts but the controller never sees would be a silent lie, so each is set to a value other
than its default and read back from the built controller, in both simulation modes.
"""

from __future__ import annotations

import dataclasses
from importlib import resources

import pytest

from springskin.control.health import HealthParams
from springskin.errors import SpringskinError
from springskin.sim.runner import Simulation
from springskin.sim.scenario import load_scenario

FIELDS = {
    "max_age_s": 0.3,
    "stuck_motion_m": 0.07,
    "ghost_jump_m": 0.2,
    "ghost_frames": 4,
    "ghost_hold_s": 0.08,
    "empty": False,
    "empty_frames": 5,
    "empty_confirm_s": 0.2,
    "empty_speed": 0.9,
    "blind_after_s": 0.3,
}


def _write(tmp_path, health: dict) -> str:
    text = (resources.files("springskin") / "scenarios" / "case1.toml").read_text()
    lines = ["", "[robot.health]", "enabled = true"]
    for k, v in health.items():
        lines.append(f"{k} = {str(v).lower() if isinstance(v, bool) else v}")
    path = tmp_path / "health.toml"
    path.write_text(text + "\n".join(lines) + "\n")
    return str(path)


def test_the_defaults_are_the_checks_defaults():
    from springskin.sim.scenario import HealthSpec

    spec = HealthSpec(enabled=True).params()
    base = HealthParams()
    for name in FIELDS:
        assert getattr(spec, name) == getattr(base, name), name


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_each_field_reaches_the_controller(tmp_path, mode):
    scn = load_scenario(_write(tmp_path, FIELDS))
    sim = Simulation(scn, kinematic=mode == "kinematic", duration=0.05)
    sim.run()
    params = sim.runs[0].ctl.health_checks.params
    got = {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}
    for name, value in FIELDS.items():
        assert got[name] == value, name


def test_a_bad_value_names_the_field(tmp_path):
    with pytest.raises(SpringskinError, match="ghost_frames"):
        load_scenario(_write(tmp_path, {"ghost_frames": 1}))
