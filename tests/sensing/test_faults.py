"""Sensor faults put into readings (springskin.sensing.faults) and their scenario schema.

Each kind rewrites what a sensor system hands over as the module says, on a stand-in system
that reads a fixed scene; the schema's mistakes come as one clear line each, naming the field.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from springskin.control.memory import ZoneFrames
from springskin.errors import InvalidFile
from springskin.sensing.faults import Fault, FaultySensors
from springskin.sensing.system import SensorReading
from springskin.sim.loading import load_checked

N, Z = 4, 3
NORMALS = np.tile([1.0, 0.0, 0.0], (N, 1))


class _Steady:
    """Time-of-flight-like sensors seeing 0.6 m, a new frame every ``period`` [s]."""

    kind, n_zones = "vl53l5cx-4x4", Z

    def __init__(self, period: float = 0.01) -> None:
        self.period = period
        self.t = 0.0

    def reset(self) -> None:
        self.t = 0.0

    def read(self, data, positions, normals, t):
        self.t = t
        st = np.floor(t / self.period + 1e-9) * self.period
        return SensorReading(
            np.full(N, 0.6 + 0.01 * st), np.tile([1.0, 0, 0], (N, 1)), np.ones(N, bool),
            np.full(N, t - st),
        )  # fmt: skip

    def zone_frames(self):
        st = np.floor(self.t / self.period + 1e-9) * self.period
        frame = np.full(N, int(round(st / self.period)), np.int64)
        return ZoneFrames(frame, np.full(N, st), np.full((N, Z), 0.6 + 0.01 * st))

    def memory_geometry(self):
        return None


def _read(fault: Fault, T: int = 400, dt: float = 0.001):
    s = FaultySensors(_Steady(), [fault], seed=4)
    out = [s.read(None, np.zeros((N, 3)), NORMALS, k * dt) for k in range(T)]
    return s, out


def _f(kind: str, **kw) -> Fault:
    return Fault(kind, np.array([1, 2]), kw.pop("start_s", 0.1), kw.pop("end_s", np.inf), **kw)


def test_stuck_repeats_its_value_with_fresh_stamps():
    s, out = _read(_f("stuck", value_m=0.95))
    for k, r in enumerate(out):
        if k >= 100:
            np.testing.assert_array_equal(r.distance[[1, 2]], 0.95)
            assert (r.age[[1, 2]] <= 1e-3).all()
        assert r.distance[0] == pytest.approx(0.6, abs=0.01)  # the others as they were
    assert (s.zone_frames().zones[[1, 2]] == 0.95).all()
    _, own = _read(_f("stuck"))  # unset: the reading it had at the start
    assert own[399].distance[1] == own[100].distance[1] != own[399].distance[0]


def test_dead_fails_every_reading():
    s, out = _read(_f("dead"))
    assert not out[200].valid[[1, 2]].any() and np.isnan(out[200].distance[[1, 2]]).all()
    assert out[200].valid[[0, 3]].all() and np.isnan(s.zone_frames().zones[[1, 2]]).all()
    assert out[50].valid.all()  # before its start


def test_ghosts_come_at_their_rate_one_frame_each():
    _, out = _read(_f("ghost", rate_hz=20.0, value_m=0.05), T=20000)
    d = np.array([r.distance[1] for r in out[100:]])
    ghost = d == 0.05
    starts = np.flatnonzero(ghost[1:] & ~ghost[:-1])
    assert 300 < len(starts) < 420  # 20/s over 19.9 s (two in a row count once: ~ 318-398)
    lengths = np.diff(np.flatnonzero(np.diff(ghost.astype(int)) != 0))[::2]
    assert (lengths % 10 == 0).all()  # whole frames (10 ticks each)
    assert (lengths == 10).mean() > 0.7  # mostly one (0.8 of them: 0.2 is the next's chance)


def test_empty_reads_nothing_on_every_zone_with_fresh_stamps():
    s, out = _read(_f("empty"))
    r = out[200]
    assert np.isinf(r.distance[[1, 2]]).all() and r.valid[[1, 2]].all()
    assert (r.age[[1, 2]] <= 1e-3).all()
    assert np.isinf(s.zone_frames().zones[[1, 2]]).all()
    assert np.isfinite(s.zone_frames().zones[[0, 3]]).all() and np.isfinite(out[50].distance).all()


def test_ghosts_of_several_frames_last_them_whole():
    _, out = _read(_f("ghost", rate_hz=5.0, value_m=0.05, frames=2), T=20000)
    d = np.array([r.distance[1] for r in out[100:]])
    ghost = d == 0.05
    edges = np.flatnonzero(np.diff(ghost.astype(int)) != 0)
    lengths = np.diff(edges)[::2] if ghost[0] == 0 else np.diff(edges)[1::2]
    assert len(lengths) > 50
    assert (lengths % 20 == 0).all()  # two frames each (10 ticks a frame), or runs of them
    assert (lengths == 20).mean() > 0.8


def test_sunlight_fails_about_its_share_of_frames_for_its_duration():
    _, out = _read(_f("sunlight", invalid=0.5, end_s=10.1, ghost=0.0), T=12000)
    fails = np.array([not r.valid[1] for r in out])
    assert 0.4 < fails[100:10100].mean() < 0.6
    assert not fails[10200:].any()


def test_clock_and_bias():
    _, out = _read(_f("clock", jump_s=0.3, drift=0.1))
    r = out[300]
    base = out[300].age[0]
    assert r.age[1] == pytest.approx(base + 0.3 + 0.1 * (0.3 - 0.1))
    _, out = _read(_f("bias", bias_m=0.2))
    assert out[300].distance[1] == pytest.approx(out[300].distance[0] + 0.2)


GOOD = """
name = "faulty"
duration = 1.0
t_s = 0.01
mode = "kinematic"

[sensor_model]
{faults}

[[robot]]
name = "youbot"
skin = "base8"
controller = "nsb-linear"
task = "planar"
[robot.path]
points = [[0, 0], [0.1, 0]]
speed = 0.2
"""


def _errors(tmp_path: Path, faults: str) -> list[str]:
    p = tmp_path / "scn.toml"
    p.write_text(textwrap.dedent(GOOD.format(faults=faults)))
    with pytest.raises(InvalidFile) as err:
        load_checked(p)
    return [line.removeprefix(f"{p}: ") for line in str(err.value).splitlines()]


@pytest.mark.parametrize(
    ("fault", "expected"),
    [
        (
            'faults = [{ kind = "stuk", sensors = ["base_front"] }]',
            "sensor_model.faults[0].kind: unknown value 'stuk'; did you mean 'stuck'? valid: "
            "stuck, dead, empty, ghost, sunlight, clock, bias",
        ),
        ('faults = [{ kind = "dead" }]', "sensor_model.faults[0]: a fault needs links or sensors"),
        (
            'faults = [{ kind = "dead", sensors = ["base_front"], value_m = 1 }]',
            "sensor_model.faults[0]: a dead fault takes no value_m (it takes no parameter)",
        ),
        (
            'faults = [{ kind = "bias", sensors = ["base_front"], start_s = -1 }]',
            "sensor_model.faults[0].start_s: must be at least 0",
        ),
        (
            'faults = [{ kind = "ghost", sensors = ["base_frnt"] }]',
            "sensor_model.faults[0].sensors: 'base_frnt' is not one of the skin's sensors; "
            "valid: base_front, base_front_left,",
        ),
    ],
)
def test_a_wrong_fault_gets_one_clear_line(tmp_path: Path, fault: str, expected: str):
    lines = _errors(tmp_path, fault)
    assert len(lines) == 1, lines
    assert lines[0].startswith(expected), lines[0]


def test_a_good_fault_loads(tmp_path: Path):
    p = tmp_path / "scn.toml"
    faults = 'faults = [{ kind = "ghost", links = ["base_link"], start_s = 0.5, rate_hz = 5 }]'
    p.write_text(textwrap.dedent(GOOD.format(faults=faults)))
    scn = load_checked(p)
    assert scn.sensor_model.faults[0].rate_hz == 5
