"""Time-of-flight timing as real skins have it: unsynchronised clocks, a shared bus, the bias."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.errors import SpringskinError
from springskin.sensing.schedule import frame_schedule, max_age, max_delay
from springskin.sensing.system import ToFSensors
from springskin.sensing.tof import TOF_KINDS, tof_spec

# A wall 0.5 m ahead of sensors at the origin looking along +x.
WALL = """
<mujoco><worldbody>
  <geom name="wall" type="box" size=".01 2 2" pos=".51 0 0"/>
</worldbody></mujoco>
"""
DT = 0.001


def _arrivals(spec, n: int, seconds: float, seed: int = 4, jit: bool = True):
    """Run n sensors facing the wall; per sensor the ticks where a new reading arrived and the
    sample time of that reading, as the controller sees them (from the readings' ages)."""
    m = mujoco.MjModel.from_xml_string(WALL)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    s = ToFSensors(m, np.arange(m.ngeom), [], spec, n, reach=2.0, seed=seed, jit=jit)
    pos = np.column_stack([np.zeros(n), np.linspace(-0.5, 0.5, n), np.zeros(n)])
    normal = np.tile([1.0, 0.0, 0.0], (n, 1))
    arrive: list[list[float]] = [[] for _ in range(n)]
    sampled: list[list[float]] = [[] for _ in range(n)]
    last = np.full(n, np.nan)
    for k in range(int(round(seconds / DT))):
        t = k * DT
        r = s.read(d, pos, normal, t)
        when = t - r.age  # the sample time of the held reading
        new = np.isfinite(when) & ~(np.abs(when - last) < 1e-6)  # t - age: rounding
        for i in np.flatnonzero(new):
            arrive[i].append(t)
            sampled[i].append(when[i])
        last = np.where(np.isfinite(when), when, last)
    return s, [np.array(a) for a in arrive], [np.array(x) for x in sampled]


def _rate(times: np.ndarray) -> float:
    """Mean rate of events at ``times`` [Hz]."""
    return (times.size - 1) / (times[-1] - times[0])


def test_unsynchronised_sensors_range_at_rates_within_the_spread() -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1)
    n = 8
    _, arrive, sampled = _arrivals(spec, n, 30.0)
    rates = np.array([_rate(a) for a in arrive])
    lo, hi = spec.rate_hz * (1 - spec.clock_spread), spec.rate_hz * (1 + spec.clock_spread)
    # the arrivals are quantised by the tick (1 ms over 30 s: 3e-5 relative)
    assert np.all(rates >= lo - 0.01) and np.all(rates <= hi + 0.01), rates
    # ... and they are not synchronised: the rates differ from each other
    assert rates.max() - rates.min() > 0.2 * (hi - lo)
    # measured from the sample times, the same rates (14.9-15.1 Hz for 15 Hz)
    np.testing.assert_allclose([_rate(x) for x in sampled], rates, atol=0.01)
    assert np.all((rates > 14.85) & (rates < 15.15))


def _offsets(a: np.ndarray, b: np.ndarray, period: float) -> np.ndarray:
    """For each sample of ``a``, the time since ``b``'s latest sample, over ``period``."""
    idx = np.searchsorted(b, a, side="right") - 1
    keep = idx >= 0
    return (a[keep] - b[idx[keep]]) / period


def test_the_phases_between_sensors_wander_and_wrap() -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1)
    _, _, sampled = _arrivals(spec, 4, 40.0)
    wrapped = 0
    for i in range(1, 4):
        off = _offsets(sampled[i], sampled[0], spec.period_s)
        # the offset sweeps the whole period (it wraps) ...
        assert off.max() - off.min() > 0.9
        wrapped += int(np.sum(np.abs(np.diff(off)) > 0.5))  # each wrap: a jump by a period
    assert wrapped >= 3
    # synchronised clocks keep their offsets (the contrast: the test can fail)
    sync = tof_spec("vl53l5cx-8x8", rays_per_zone=1, clock_spread=0.0, clock_drift=0.0)
    _, _, still = _arrivals(sync, 4, 10.0)
    for i in range(1, 4):
        off = _offsets(still[i], still[0], sync.period_s)
        assert off.max() - off.min() < 2 * DT / sync.period_s


def test_five_sensors_in_8x8_mode_on_one_bus_read_at_about_10_5_hz() -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1, bus_size=5)
    _, arrive, sampled = _arrivals(spec, 10, 20.0)
    rates = np.array([_rate(a) for a in arrive])
    # 10.5-12.3 Hz is what boards reading 4-5 sensors over one bus reach; five at 19 ms reads
    assert np.all((rates > 10.2) & (rates < 10.8)), rates
    # the bus reads one result at a time: on each bus, arrivals read_s apart or more
    for bus in (range(0, 5), range(5, 10)):
        merged = np.sort(np.concatenate([arrive[i] for i in bus]))
        assert np.diff(merged).min() >= spec.read_s - DT - 1e-9
    # the frames it reads are whole frames of the sensor's sequence, in order
    for x in sampled:
        assert np.all(np.diff(x) > 0.9 * spec.period_s)
    # with the unused outputs off (3.3 ms a read) the same bus keeps the sensors' rate
    fast = tof_spec("vl53l5cx-8x8", rays_per_zone=1, bus_size=5, read_s=0.0033)
    _, arrive_fast, _ = _arrivals(fast, 5, 10.0)
    assert all(abs(_rate(a) - 15.0) < 0.15 for a in arrive_fast)


def test_the_delay_is_the_budget_and_the_read_on_a_free_bus() -> None:
    spec = tof_spec("vl53l5cx-8x8", rays_per_zone=1, clock_spread=0.0, clock_drift=0.0)
    _, arrive, sampled = _arrivals(spec, 3, 3.0)
    for a, x in zip(arrive, sampled, strict=True):
        lag = a - x
        assert np.all(lag >= spec.latency_s - 1e-9)
        assert np.all(lag <= spec.latency_s + DT + 1e-9)


@pytest.mark.parametrize("kind", TOF_KINDS)
def test_jit_and_reference_agree_with_clocks_and_a_bus(kind: str) -> None:
    m = mujoco.MjModel.from_xml_string(WALL)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    spec = tof_spec(kind, bus_size=3, clock_drift=0.01)
    pos = np.column_stack([np.zeros(5), np.linspace(-0.3, 0.3, 5), np.zeros(5)])
    normal = np.tile([1.0, 0.1, 0.0], (5, 1))
    a, b = (ToFSensors(m, np.arange(m.ngeom), [], spec, 5, seed=2, jit=j) for j in (1, 0))
    for k in range(600):
        ra, rb = a.read(d, pos, normal, k * 0.002), b.read(d, pos, normal, k * 0.002)
        np.testing.assert_array_equal(ra.valid, rb.valid)
        np.testing.assert_allclose(ra.distance, rb.distance, rtol=0, atol=1e-12)
        np.testing.assert_allclose(ra.age, rb.age, rtol=0, atol=1e-12)
    assert a.casts == b.casts > 0


def test_a_long_run_grows_the_schedule_without_changing_it() -> None:
    spec = tof_spec("vl53l5cx-4x4", rays_per_zone=1, bus_size=4)
    short, long = frame_schedule(spec, 6, 3, 10.0), frame_schedule(spec, 6, 3, 40.0)
    for k in range(6):
        c = short.count[k]
        assert long.count[k] > 3 * c
        np.testing.assert_array_equal(short.start[k, :c], long.start[k, :c])
        np.testing.assert_array_equal(short.delay[k, :c], long.delay[k, :c])
        np.testing.assert_array_equal(short.frame[k, :c], long.frame[k, :c])
    # a sensor system run past its first horizon keeps ranging at its rate
    _, arrive, _ = _arrivals(tof_spec("vl53l1x"), 2, 25.0)
    for a in arrive:
        assert a[-1] > 24.9 and _rate(a) == pytest.approx(50.0, rel=0.01)
        assert np.diff(a).max() < 1.1 / 50.0 * 1.02 + DT


@settings(max_examples=40, deadline=None)
@given(
    kind=st.sampled_from(TOF_KINDS),
    n=st.integers(1, 9),
    bus_size=st.integers(1, 6),
    read_s=st.floats(0.0, 0.03),
    spread=st.floats(0.0, 0.02),
    drift=st.floats(0.0, 0.01),
    seed=st.integers(0, 2**31),
)
def test_schedule_invariants(kind, n, bus_size, read_s, spread, drift, seed) -> None:
    spec = tof_spec(kind, bus_size=bus_size, read_s=read_s, clock_spread=spread, clock_drift=drift)
    sc = frame_schedule(spec, n, seed, 3.0)
    bound = max_delay(spec)
    reads = []
    for k in range(n):
        c = sc.count[k]
        assert c >= 1
        start, delay, frame = sc.start[k, :c], sc.delay[k, :c], sc.frame[k, :c]
        assert np.all(start <= 3.0) and start[0] >= 0.0
        assert np.all(np.diff(frame) >= 1) and np.all(np.diff(start) > 0)
        # no frame arrives before its measurement and one read are over, nor after the bound
        assert np.all(delay >= spec.budget_s * (1 - drift) / (1 + spread) + read_s - 1e-12)
        assert np.all(delay <= bound + 1e-12)
        # the mean rate lies within the spread of the nominal (and the wander)
        assert (1 - spread) / (1 + drift) - 1e-12 <= sc.rate_hz[k] / spec.rate_hz <= 1 + spread
        reads.append(start + delay)
        # the held reading's age, just before the next one arrives, stays under the bound
        if c > 1:
            assert np.all((start + delay)[1:] - start[:-1] <= max_age(spec) + 1e-12)
    for b0 in range(0, n, bus_size):
        ends = np.sort(np.concatenate(reads[b0 : b0 + bus_size]))
        assert np.all(np.diff(ends) >= read_s - 1e-12)  # one read at a time
    if bus_size == 1 and read_s < spec.budget_s * 0.5:
        # alone on a free bus no frame is lost
        for k in range(n):
            c = sc.count[k]
            np.testing.assert_array_equal(sc.frame[k, :c], np.arange(c))


def test_synchronised_clocks_are_the_schedule_without_clocks() -> None:
    spec = tof_spec("vl53l5cx-4x4", clock_spread=0.0, clock_drift=0.0)
    sc = frame_schedule(spec, 5, 11, 2.0)
    for k in range(5):
        c = sc.count[k]
        np.testing.assert_array_equal(sc.start[k, :c], sc.phase[k] + np.arange(c) * spec.period_s)
        np.testing.assert_allclose(sc.delay[k, :c], spec.latency_s, rtol=0, atol=1e-12)


def test_the_read_time_keeps_its_earlier_name_and_sets_the_latency() -> None:
    spec = tof_spec("vl53l5cx-8x8", read_s=0.0033)
    assert spec.bus_s == spec.read_s == 0.0033
    assert spec.latency_s == pytest.approx(spec.budget_s + 0.0033)
    assert tof_spec("vl53l1x", latency_s=0.03).read_s == pytest.approx(0.01)


def test_the_new_figures_are_validated() -> None:
    for bad in (
        {"bus_size": 0},
        {"bus_size": 2.5},
        {"clock_spread": 0.5},
        {"clock_drift": -0.1},
        {"target_reflectance": 0.0},
        {"bias_rel": float("nan")},
        {"read_s": -1.0},
    ):
        (name,) = bad
        with pytest.raises(SpringskinError, match=f"sensor_model.{name}: expected"):
            tof_spec("vl53l5cx-8x8", **bad)


# -- in the simulator --------------------------------------------------------------------------
TIMING = {
    "clock_spread": 0.01,
    "clock_drift": 0.005,
    "bus_size": 5,
    "read_s": 0.02,
    "bias": 0.01,
    "bias_rel": 0.05,
    "bias_dark": 0.1,
    "target_reflectance": 0.1,
}


def test_the_scenario_section_and_its_groups_set_every_new_figure(tmp_path) -> None:
    from springskin.errors import InvalidFile
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import load_scenario

    lines = "\n".join(f"{k} = {v}" for k, v in TIMING.items())
    text = (
        'name = "x"\nduration = 1.0\nmode = "kinematic"\n'
        '[sensor_model]\nkind = "vl53l5cx-8x8"\n{top}\n'
        '[[sensor_model.group]]\nlinks = ["base_link"]\nkind = "vl53l5cx-4x4"\n'
        "bus_size = 2\nread_s = 0.0033\ntarget_reflectance = 0.9\n"
        '[[robot]]\nskin = "full17"\ntask = "planar"\n'
        "[robot.path]\npoints = [[0, 0], [0.1, 0]]\nspeed = 0.3\n"
    )
    f = tmp_path / "s.toml"
    f.write_text(text.format(top=lines))
    sim = Simulation(load_scenario(f), kinematic=True)
    parts = {s.kind: s for _, s in sim.runs[0].sensors.parts}
    top, grp = parts["vl53l5cx-8x8"].spec, parts["vl53l5cx-4x4"].spec
    for k, v in TIMING.items():
        assert getattr(top, k) == v, k
    assert (grp.bus_size, grp.read_s, grp.target_reflectance) == (2, 0.0033, 0.9)
    assert grp.clock_spread == tof_spec("vl53l5cx-4x4").clock_spread  # unset: the model's
    assert np.isfinite(sim.run().robots[0].rec["q"]).all()
    for bad, needle in [
        ("bus_size = 0", "sensor_model.bus_size"),
        ("clock_spread = 0.5", "sensor_model.clock_spread"),
        ("target_reflectance = 0", "sensor_model.target_reflectance"),
        ("read_s = -0.1", "sensor_model.read_s"),
    ]:
        f.write_text(text.format(top=bad))
        with pytest.raises(InvalidFile, match=needle):
            load_scenario(f)


@pytest.mark.parametrize("case", ["case1", "case4"])
@pytest.mark.parametrize("kinematic", [False, True])
def test_ideal_sensors_ignore_the_timing_figures_bit_for_bit(case: str, kinematic: bool) -> None:
    from springskin.sensing.system import IdealSensors
    from springskin.sim.runner import Simulation
    from springskin.sim.scenario import resolve_scenario
    from springskin.sim.variants import with_sensor_model

    scn = resolve_scenario(case)
    assert scn.sensor_model.kind == "ideal"
    runs = []
    for s in (scn, with_sensor_model(scn, None, **TIMING)):
        # past the first avoidance (case 1 from 7 s, case 4 from 4.2 s)
        sim = Simulation(s, kinematic=kinematic, duration={"case1": 9.0, "case4": 6.0}[case])
        assert isinstance(sim.runs[0].sensors, IdealSensors)
        runs.append(sim.run().robots[0].rec)
    assert runs[0]["energy"].max() > 0  # the springs worked: the sensors saw something
    for key in ("q", "qdot_cmd", "distance"):
        np.testing.assert_array_equal(runs[0][key], runs[1][key])


@pytest.mark.parametrize("mode", ["dynamic", "kinematic"])
def test_case1_with_vl53l5cx_8x8_at_real_timing_completes_with_finite_values(
    tmp_path, mode: str
) -> None:
    import json

    from typer.testing import CliRunner

    from springskin.cli import app

    args = ["run", "case1", "--sensor-model", "vl53l5cx-8x8", "--out", str(tmp_path)]
    res = CliRunner().invoke(app, args + (["--kinematic"] if mode == "kinematic" else []))
    assert res.exit_code == 0, res.output
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["steps"] > 0 and m["duration_s"] > 0
    for key in ("min_clearance_m", "path_rms_error_m", "final_error_m", "max_joint_speed"):
        assert m[key] is not None and np.isfinite(m[key]), key
    rec = np.load(tmp_path / "trajectory.npz")
    for key in rec.files:
        if key.endswith(("q", "qdot_cmd")):
            assert np.isfinite(rec[key]).all(), key
