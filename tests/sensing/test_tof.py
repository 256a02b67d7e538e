"""Time-of-flight sensors: ray casting against MuJoCo, zones, time, self-mask, margin."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from springskin.control.latency import LatencyMargin, latency_margin
from springskin.errors import SpringskinError
from springskin.sensing import _raycast as rc
from springskin.sensing.system import (
    ToFSensors,
    _hash_uniform,
    sensor_frame,
    zone_rays,
)
from springskin.sensing.tof import TOF_KINDS, tof_spec
from springskin.sim.variants import with_sensor_model

SHAPES = """
<mujoco><worldbody>
  <geom type="plane" size="2 3 .1" pos="0 0 -0.5" euler="10 5 0"/>
  <geom type="plane" size="0 0 .1" pos="0 0 -2"/>
  <geom type="sphere" size=".3" pos="1 0 0"/>
  <geom type="capsule" size=".2 .4" pos="0 1 0" euler="30 40 10"/>
  <geom type="ellipsoid" size=".2 .3 .5" pos="-1 0 0.2" euler="20 0 50"/>
  <geom type="cylinder" size=".25 .3" pos="0 -1 0" euler="70 10 0"/>
  <geom type="box" size=".2 .3 .4" pos="1 1 1" euler="10 20 30"/>
</worldbody></mujoco>
"""

# A sensor at the origin looking along +x; a wall 0.5 m ahead, a "robot" box beside it.
WALL = """
<mujoco><worldbody>
  <geom name="wall" type="box" size=".01 1 1" pos=".51 0 0"/>
  <body name="robot">
    <geom name="own" type="box" size=".05 .05 .05" pos=".2 0 0"/>
  </body>
  <geom name="near" type="sphere" size=".05" pos="-5 0 0"/>
</worldbody></mujoco>
"""


@pytest.fixture(scope="module")
def shapes():
    m = mujoco.MjModel.from_xml_string(SHAPES)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d


def _rays(m, d, count, seed=0):
    rng = np.random.default_rng(seed)
    for i in range(count):
        g = int(rng.integers(m.ngeom))
        p = d.geom_xpos[g] + rng.normal(size=3) * 0.8
        u = d.geom_xpos[g] + rng.normal(size=3) * 0.3 - p
        if i % 3 == 0:
            u = rng.normal(size=3)
        yield g, p, u


def test_ray_geom_matches_mujoco_number_for_number(shapes) -> None:
    m, d = shapes
    hits = 0
    for g, p, u in _rays(m, d, 6000):
        ref = mujoco.mju_rayGeom(
            d.geom_xpos[g], d.geom_xmat[g], m.geom_size[g], p, u, int(m.geom_type[g])
        )
        got = rc.ray_geom(*p, *u, d.geom_xpos, d.geom_xmat, g, int(m.geom_type[g]), *m.geom_size[g])
        assert got == pytest.approx(ref, rel=1e-12, abs=1e-12)
        hits += ref >= 0
    assert 1000 < hits < 5000  # both hits and misses were tested


def test_nearest_over_geoms_matches_mj_ray(shapes) -> None:
    m, d = shapes
    kinds = m.geom_type.astype(int)
    for _, p, u in _rays(m, d, 1500, seed=1):
        gid = np.zeros(1, np.int32)
        ref = mujoco.mj_ray(m, d, p, u, None, 1, -1, gid)
        xs = [
            rc.ray_geom(*p, *u, d.geom_xpos, d.geom_xmat, g, kinds[g], *m.geom_size[g])
            for g in range(m.ngeom)
        ]
        xs = [x for x in xs if x >= 0]
        got = min(xs) if xs else -1.0
        assert got == pytest.approx(ref, rel=1e-12, abs=1e-12)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10_000), half_angle=st.floats(0.05, 1.4))
def test_cast_zones_culls_only_geoms_its_cone_cannot_hit(shapes, seed, half_angle) -> None:
    """The per-sensor cone culling keeps every hit: each ray's nearest is mj_ray's."""
    m, d = shapes
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1.5, 1.5, 3)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    # rays in the cone of the half-angle about the sensor's z axis (its frame's third column)
    cos_t = rng.uniform(math.cos(half_angle), 1.0, 40)
    phi = rng.uniform(0, 2 * math.pi, 40)
    sin_t = np.sqrt(1 - cos_t**2)
    rays = np.column_stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t])
    ids = np.arange(m.ngeom, dtype=np.int64)
    kinds = m.geom_type.astype(np.int64)
    sizes = np.ascontiguousarray(m.geom_size, float)
    rbound = np.ascontiguousarray(m.geom_rbound, float)
    is_self = np.zeros(m.ngeom, np.bool_)
    reach = 2.5
    other, own = np.empty(40), np.empty(40)
    cand = np.empty(m.ngeom, np.int64)
    rc.cast_zones(
        p, n, rays, np.arange(40), d.geom_xpos, d.geom_xmat, ids, kinds, sizes, rbound, is_self,
        reach, 0.0, other, own, cand,
    )  # fmt: skip
    basis = sensor_frame(n)
    gid = np.zeros(1, np.int32)
    for r in range(40):
        u = rays[r] @ basis
        x = mujoco.mj_ray(m, d, p, u, None, 1, -1, gid)
        want = x if 0 <= x < reach else np.inf
        assert other[r] == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_hash_uniform_is_the_same_in_python_and_compiled() -> None:
    for args in [(0, 0, 0, 0), (7, 3, 12345, 17), (2**31, 16, 2**40, 191)]:
        u = rc.hash_uniform(*args)
        assert u == _hash_uniform(*args)
        assert 0.0 < u <= 1.0
    draws = np.array([_hash_uniform(1, 2, f, 0) for f in range(4000)])
    assert abs(draws.mean() - 0.5) < 0.02 and abs(draws.std() - math.sqrt(1 / 12)) < 0.02


@pytest.mark.parametrize("kind", TOF_KINDS)
def test_zone_rays_cover_the_field_of_view(kind: str) -> None:
    spec = tof_spec(kind)
    rays, zone, axes = zone_rays(spec)
    assert axes.shape == (spec.n_zones, 3)
    assert set(zone.tolist()) == set(range(spec.n_zones))
    np.testing.assert_allclose(np.linalg.norm(rays, axis=1), 1.0)
    half = math.radians(spec.fov_deg) / 2
    # every ray inside the square (or cone) of the field of view
    assert np.all(np.abs(rays[:, 0] / rays[:, 2]) <= math.tan(half) + 1e-12)
    assert np.all(np.abs(rays[:, 1] / rays[:, 2]) <= math.tan(half) + 1e-12)


def _wall(**over):
    m = mujoco.MjModel.from_xml_string(WALL)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    own = [m.geom("own").id]
    return m, d, own


def _sensor(m, own, kind="vl53l5cx-4x4", jit=True, geoms=None, **over):
    spec = tof_spec(kind, **over)
    ids = np.arange(m.ngeom) if geoms is None else np.asarray(geoms)
    return ToFSensors(m, ids, own, spec, 1, reach=2.0, seed=3, jit=jit)


#: A sensor that reads the true distance: no noise, no dropout, no bias.
EXACT = {"noise": 0.0, "noise_rel": 0.0, "dropout": 0.0, "bias_rel": 0.0, "bias_dark": 0.0}
POS = np.array([[0.0, 0.0, 0.3]])  # above the own box: its rays miss it
NORMAL = np.array([[1.0, 0.0, 0.0]])


def _settle(s, d, pos=POS, normal=NORMAL, t_end=0.3, dt=0.001):
    r = None
    for k in range(int(round(t_end / dt))):
        r = s.read(d, pos, normal, k * dt)
    return r


@pytest.mark.parametrize("kind", TOF_KINDS)
def test_a_wall_ahead_reads_its_distance_along_the_nearest_zone(kind: str) -> None:
    m, d, own = _wall()
    s = _sensor(m, own, kind, **EXACT)
    r = _settle(s, d)
    rays, _, axes = zone_rays(s.spec)
    best_cos = rays[:, 2].max()
    assert r.valid[0]
    # the wall's face is at x = 0.5: the ray nearest the axis hits it at 0.5 / cos
    assert r.distance[0] == pytest.approx(0.5 / best_cos, abs=1e-6)  # rays start 1 µm out
    world_axes = axes @ sensor_frame(NORMAL[0])
    assert np.linalg.norm(world_axes - r.direction[0], axis=1).min() < 1e-12
    assert r.direction[0] @ NORMAL[0] >= math.cos(math.radians(s.spec.fov_deg))
    np.testing.assert_allclose(np.linalg.norm(r.direction[0]), 1.0)


def test_jit_and_reference_give_the_same_readings() -> None:
    m, d, own = _wall()
    rng = np.random.default_rng(5)
    pos = np.column_stack([rng.uniform(-0.1, 0.1, 4), rng.uniform(-0.3, 0.3, 4), np.zeros(4)])
    normal = np.array([[1, 0, 0], [1, 0.3, 0], [1, -0.2, 0.4], [0.9, 0, -0.3]], float)
    for kind in TOF_KINDS:
        spec = tof_spec(kind, self_mask=kind != "vl53l1x")
        a, b = (ToFSensors(m, np.arange(m.ngeom), own, spec, 4, seed=9, jit=j) for j in (1, 0))
        for k in range(250):
            ra, rb = a.read(d, pos, normal, k * 0.001), b.read(d, pos, normal, k * 0.001)
            np.testing.assert_array_equal(ra.valid, rb.valid)
            np.testing.assert_allclose(ra.distance, rb.distance, rtol=0, atol=1e-12)
            np.testing.assert_allclose(ra.direction, rb.direction, rtol=0, atol=1e-12)
            np.testing.assert_allclose(ra.age, rb.age, rtol=0, atol=1e-12)
        assert a.casts == b.casts > 0
        np.testing.assert_allclose(a.zone_distances(), b.zone_distances(), atol=1e-12)


@pytest.mark.parametrize("kind", ["vl53l1x", "vl53l5cx-4x4", "vl53l5cx-8x8"])
def test_frames_come_at_the_rate_and_age_between_latency_and_a_period(kind: str) -> None:
    m, d, own = _wall()
    s = _sensor(m, own, kind, **EXACT)
    spec, dt = s.spec, 0.001
    ages, valid = [], []
    for k in range(2000):
        r = s.read(d, POS, NORMAL, k * dt)
        ages.append(r.age[0])
        valid.append(r.valid[0])
    assert abs(s.casts - 2.0 * spec.rate_hz) <= 1
    first = s.phase[0] + spec.latency_s
    ages, valid = np.array(ages), np.array(valid)
    t = np.arange(2000) * dt
    before = t < first - dt
    assert not valid[before].any() and np.all(np.isinf(ages[before]))
    after = t > first + dt
    assert valid[after].all()
    assert ages[after].min() >= spec.latency_s - 1e-9
    assert ages[after].max() <= spec.latency_s + spec.period_s + dt + 1e-9


def test_readings_older_than_the_timeout_fail() -> None:
    m, d, own = _wall()
    spec = tof_spec("vl53l5cx-4x4", **EXACT)
    s = _sensor(
        m,
        own,
        noise=0.0,
        noise_rel=0.0,
        dropout=0.0,
        timeout_s=spec.latency_s + 0.5 * spec.period_s,
    )
    r = [s.read(d, POS, NORMAL, k * 0.001) for k in range(500)]
    valid = np.array([x.valid[0] for x in r[100:]])
    age = np.array([x.age[0] for x in r[100:]])
    assert valid.any() and not valid.all()
    np.testing.assert_array_equal(valid, age <= s.spec.timeout)
    assert np.all(np.isnan([x.distance[0] for x in r[100:]]) == ~valid)


def test_nearer_than_the_minimum_range_fails() -> None:
    m, d, own = _wall()
    s = _sensor(m, own, "vl53l1x", **EXACT)
    r = _settle(s, d, pos=np.array([[0.48, 0.0, 0.3]]))  # 2 cm from the wall, L1X needs 4
    assert not r.valid[0] and math.isnan(r.distance[0])


def test_self_hits_are_seen_without_the_mask_and_removed_with_it() -> None:
    m, d, own = _wall()
    pos = np.array([[0.0, 0.0, 0.0]])  # the own box 0.15 m ahead, the wall behind it
    masked = _settle(_sensor(m, own, **EXACT), d, pos=pos)
    raw = _settle(_sensor(m, own, **EXACT, self_mask=False), d, pos=pos)
    best_cos = zone_rays(tof_spec("vl53l5cx-4x4"))[0][:, 2].max()
    assert raw.valid[0] and raw.distance[0] == pytest.approx(0.15 / best_cos, abs=1e-6)
    # the mask drops the zones the own box explains; the wall's outer zones remain
    assert masked.valid[0] and masked.distance[0] > 0.5
    # a sensor that sees only its own robot reads nothing with the mask
    solo = _sensor(m, own, "vl53l1x", **EXACT, geoms=[m.geom("own").id])
    assert _settle(solo, d, pos=pos).distance[0] == np.inf


@pytest.mark.parametrize("jit", [False, True], ids=["numpy", "kernel"])
def test_a_masked_zone_tells_the_memory_how_far_it_saw_free(jit) -> None:
    """The frames a memory takes: a zone the self-mask discarded reads no target and is free
    up to the own box (its expected self-distance less the mask's tolerance), never up to the
    wall behind it; the zones that see the wall read it; a sensor that sees nothing at all is
    free up to inf."""
    m, d, own = _wall()
    s = _sensor(m, own, jit=jit, **EXACT)
    # the own box 0.15 m ahead on one side of the field of view, the wall behind it
    _settle(s, d, pos=np.array([[0.0, 0.1, 0.0]]))
    fr = s.zone_frames()
    zones, free = fr.zones[0], fr.free[0]
    masked = np.isfinite(free)
    assert 0 < masked.sum() < zones.size  # some zones see the own box, some the wall
    assert np.all(zones[masked] == np.inf)
    tol = s.spec.mask_tol
    assert np.all((free[masked] >= 0.15 - tol - 1e-9) & (free[masked] < 0.3))
    assert np.all(np.isfinite(zones[~masked]) & (zones[~masked] > 0.5))
    away = _sensor(m, own, jit=jit, **EXACT)
    _settle(away, d, pos=np.array([[0.0, 0.0, 0.0]]), normal=np.array([[0.0, 0.0, 1.0]]))
    fr = away.zone_frames()
    assert np.all(fr.zones[0] == np.inf) and np.all(fr.free[0] == np.inf)


@pytest.mark.parametrize(
    ("dropout", "reflectance"), [(None, None), (0.1, 0.88), (0.1, 0.05), (0.0, 1.0)]
)
def test_noise_bias_and_dropout_follow_the_model(dropout, reflectance) -> None:
    m, d, own = _wall()
    spec = tof_spec("vl53l1x", dropout=dropout, target_reflectance=reflectance)
    s = ToFSensors(m, np.arange(m.ngeom), own, spec, 1, reach=2.0, seed=1, jit=True)
    zones = []
    for k in range(int(40 / 0.005)):
        s.read(d, POS, NORMAL, k * 0.005)
        zones.append(s.zone_distances()[0, 0])
    z = np.array(zones[10:])
    failed = np.isnan(z)
    assert abs(failed.mean() - spec.dropout) < 0.01 + spec.dropout * 0.1
    true = 0.5 / zone_rays(spec)[0][:, 2].max()
    # the bias, from the documented figures: b1 on white, growing towards black
    rho = spec.target_reflectance
    slope = spec.bias_rel + spec.bias_dark * max(0.0, 1.0 - rho / 0.88)
    expect = true + spec.bias + slope * true
    sigma = spec.noise + spec.noise_rel * true
    assert abs(np.nanmean(z) - expect) < 3 * sigma / math.sqrt(z.size / 4)
    assert np.nanstd(z) == pytest.approx(sigma, rel=0.15)
    # the bias is measurable: the mean reads long by it, well beyond the mean's noise
    assert np.nanmean(z) - true > 10 * sigma / math.sqrt(z.size / 4)


def test_specs_validate_and_overrides_apply() -> None:
    s = tof_spec("vl53l5cx-4x4", rate_hz=30.0, latency_s=0.05, rays_per_zone=9)
    assert s.rate_hz == 30.0 and s.latency_s == pytest.approx(0.05) and s.rays_per_zone == 9
    with pytest.raises(SpringskinError, match="unknown sensor model 'vl53'"):
        tof_spec("vl53")
    with pytest.raises(SpringskinError, match="rays_per_zone: expected a square number"):
        tof_spec("vl53l1x", rays_per_zone=3)
    with pytest.raises(SpringskinError, match="unknown override 'bogus'"):
        tof_spec("vl53l1x", bogus=1)
    with pytest.raises(SpringskinError, match="rate_hz"):
        tof_spec("vl53l1x", rate_hz=0.0)


def test_scenario_sensor_model_kind_and_errors(tmp_path) -> None:
    from springskin.errors import InvalidFile
    from springskin.sim.scenario import load_scenario, resolve_scenario

    base = resolve_scenario("case1")
    assert base.sensor_model.kind == "ideal" and not base.sensor_model.latency_margin
    text = (
        'name = "x"\nduration = 5.0\n[sensor_model]\nkind = "{kind}"\n{extra}\n'
        '[[robot]]\ntask = "planar"\n[robot.path]\npoints = [[0, 0], [1, 1]]\nspeed = 0.3\n'
    )
    f = tmp_path / "s.toml"
    f.write_text(text.format(kind="vl53l5cx-4x4", extra="rays_per_zone = 9\nrate_hz = 30"))
    sm = load_scenario(f).sensor_model
    assert sm.kind == "vl53l5cx-4x4" and sm.rays_per_zone == 9
    for kind, extra, needle in [
        ("vl53", "", "sensor_model.kind"),
        ("vl53l1x", "rays_per_zone = 3", "square number"),
        ("vl53l1x", "rate_hz = -1", "sensor_model.rate_hz"),
        ("vl53l1x", '[[sensor_model.group]]\nkind = "ideal"', "links or sensors"),
    ]:
        f.write_text(text.format(kind=kind, extra=extra))
        with pytest.raises(InvalidFile, match=needle):
            load_scenario(f)


def test_with_sensor_model_keeps_the_datasheet_dropout() -> None:
    from springskin.sim.scenario import resolve_scenario

    scn = resolve_scenario("case1")
    noisy = with_sensor_model(scn, "ideal", dropout=0.1)
    assert noisy.sensor_model.dropout == 0.1
    tof = with_sensor_model(noisy, "vl53l5cx-4x4", latency_margin=True)
    assert "dropout" not in tof.sensor_model.model_fields_set
    assert tof.sensor_model.latency_margin and tof.sensor_model.fov_deg == scn.sensor_model.fov_deg
    with pytest.raises(SpringskinError, match="unknown sensor model"):
        with_sensor_model(scn, "sonar")


def test_latency_margin_kernel_matches_numpy_and_vanishes_without_age() -> None:
    rng = np.random.default_rng(0)
    n, joints = 12, 8
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    direction[3] = 0.0
    jac = rng.normal(size=(n, 3, joints))
    qdot = rng.normal(size=joints)
    age = rng.uniform(0.0, 0.1, n)
    age[5] = np.inf
    valid = rng.random(n) > 0.2
    f, r = rng.uniform(0.1, 0.4, n), rng.uniform(0.5, 0.9, n)
    for speed in (0.0, 0.3):
        fk, rk = LatencyMargin(0.2, speed, jit=True).apply(f, r, direction, jac, qdot, age, valid)
        fn, rn = LatencyMargin(0.2, speed, jit=False).apply(f, r, direction, jac, qdot, age, valid)
        np.testing.assert_allclose(fk, fn, rtol=0, atol=1e-14)
        np.testing.assert_allclose(rk, rn, rtol=0, atol=1e-14)
        m = fn - f
        np.testing.assert_allclose(rn - r, m)
        assert np.all((m >= 0) & (m <= 0.2))
        assert m[3] == 0 and m[5] == 0 and np.all(m[~valid] == 0)
    closing = np.einsum("ij,ij->i", direction, jac @ qdot)
    m = latency_margin(direction, jac, qdot, age, valid, 10.0, 0.0)
    ok = valid & np.isfinite(age) & (np.abs(direction).sum(1) > 0)
    np.testing.assert_allclose(m[ok], np.maximum(closing[ok], 0) * age[ok])
    assert not latency_margin(direction, jac, qdot, np.zeros(n), valid, 1.0, 1.0).any()


@pytest.mark.usefixtures("backend")
@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(1, 30),
    joints=st.integers(1, 9),
    margin_max=st.floats(0.0, 0.5),
    obstacle_speed=st.floats(0.0, 2.0),
)
def test_latency_margin_is_the_closed_form(seed, n, joints, margin_max, obstacle_speed) -> None:
    # The margin written here with numpy, independently of sensor_margin, which both
    # backends share: min(m_max, (max(0, v^T J qdot) + u_o) a) for seen readings, else 0.
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    direction[rng.random(n) < 0.2] = 0.0  # nothing seen
    jac = rng.normal(size=(n, 3, joints))
    qdot = rng.normal(size=joints)
    age = rng.uniform(0.0, 0.3, n)
    age[rng.random(n) < 0.2] = np.inf  # no reading yet
    valid = rng.random(n) > 0.2
    f, r = rng.uniform(0.1, 0.4, n), rng.uniform(0.5, 0.9, n)
    speed = np.array([direction[k] @ (jac[k] @ qdot) for k in range(n)])
    seen = valid & (age < np.inf) & np.any(direction != 0.0, axis=1)
    expected = np.zeros(n)
    expected[seen] = np.minimum(
        margin_max, (np.maximum(speed[seen], 0.0) + obstacle_speed) * age[seen]
    )
    f2, r2 = LatencyMargin(margin_max, obstacle_speed).apply(f, r, direction, jac, qdot, age, valid)
    np.testing.assert_allclose(f2 - f, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r2 - r, expected, rtol=1e-12, atol=1e-15)
