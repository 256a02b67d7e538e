"""Zone coverage of threshold shells, the layout that maximises it, and the shipped tof87 skin.

Known answers on small inline models: one sensor facing a flat shell sees exactly the square
its field of view cuts out of it; a geom between a sensor and the shell hides what is behind
it, and a zone whose own rays hit the robot nearer than a point does not see it (the
self-mask); the shells lie at their distance from the geometry. Then the layout beats random
ones of the same size, and the shipped real-sensor skin leaves no blind region wider than the
smallest obstacle of the case studies (docs/sensor-models.md).
"""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from springskin.robot.coverage import (
    blind_width,
    offset_area,
    point_zone,
    posed_data,
    sample_offset_surface,
    seen_mask,
    tof_layout,
    zone_coverage,
    zone_self_distance,
)
from springskin.robot.skin import SensorSpec, Skin, auto_layout, preset
from springskin.robot.surface import geom_signed_distance
from springskin.sensing.system import zone_rays
from springskin.sensing.tof import tof_spec

SPEC = tof_spec("vl53l5cx-8x8")  # 45° x 45°, 2 cm to 4 m
HALF = math.tan(math.radians(SPEC.fov_deg) / 2)

_PLATE = """
<mujoco>
  <worldbody>
    <body name="plate" pos="0 0 1">
      <freejoint/>
      <geom name="slab" type="box" size="0.1 0.1 0.01"/>
    </body>
    {extra}
  </worldbody>
</mujoco>
"""
_BLOCKER = """
    <body name="blocker" pos="0.03 0 1.06">
      <freejoint/>
      <geom name="block" type="box" size="0.03 0.1 0.005"/>
    </body>
"""


def _model(extra: str = "") -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(_PLATE.format(extra=extra))


def _up_sensor() -> Skin:
    s = SensorSpec(
        name="up", link="plate", position=(0.0, 0.0, 0.01), normal=(0.0, 0.0, 1.0),
        rest_length=0.2, threshold=0.1, range=1.0,
    )  # fmt: skip
    return Skin("one", (s,))


def _top_grid(f: float, n: int = 81) -> np.ndarray:
    u = np.linspace(-0.1, 0.1, n)
    x, y = np.meshgrid(u, u)
    return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 1.01 + f)])


def test_a_sensor_facing_a_flat_shell_sees_the_square_its_field_of_view_cuts() -> None:
    model = _model()
    data = posed_data(model, None)
    f = 0.1
    X = _top_grid(f)
    seen = seen_mask(model, data, X, np.array([0, 0, 1.01]), np.array([0, 0, 1.0]), SPEC, 1.0)
    inside = (np.abs(X[:, 0]) <= HALF * f) & (np.abs(X[:, 1]) <= HALF * f)
    # on the edge of the square the test is a floating-point tie: leave a hair's room
    edge = np.isclose(np.abs(X[:, :2]).max(axis=1), HALF * f, atol=1e-9)
    assert inside.sum() > 100
    np.testing.assert_array_equal(seen[~edge], inside[~edge])


def test_the_seen_share_of_a_plate_shell_is_the_square_over_the_shell_area() -> None:
    model = _model()
    f = 0.1
    cmap = zone_coverage(model, _up_sensor(), SPEC, ["plate"], threshold=f, spacing=0.004)
    area = offset_area(6, np.array([0.1, 0.1, 0.01]), f)
    expected = (2 * HALF * f) ** 2 / area
    n = cmap.per_link[0].points
    sigma = math.sqrt(expected * (1 - expected) / n)
    assert cmap.per_link[0].threshold == f
    assert abs(cmap.per_link[0].seen - expected) < 4 * sigma, (cmap.per_link[0].seen, expected)


def test_the_robots_own_geom_hides_what_is_behind_it() -> None:
    model = _model(_BLOCKER)  # a slab 5 cm above the sensor, over x in [0, 6] cm
    data = posed_data(model, None)
    f = 0.1
    X = _top_grid(f)
    seen = seen_mask(model, data, X, np.array([0, 0, 1.01]), np.array([0, 0, 1.0]), SPEC, 1.0)
    in_fov = (np.abs(X[:, 0]) < HALF * f - 1e-9) & (np.abs(X[:, 1]) < HALF * f - 1e-9)
    # the line from the sensor to a point crosses the blocker's underside (z = 1.055) at
    # x * 0.045 / 0.1: behind it when that is within [0, 0.06] (all of the field of view)
    behind = in_fov & (X[:, 0] * 0.045 / f >= 1e-6)
    clear = in_fov & (X[:, 0] < -1e-6)
    assert behind.sum() > 50 and clear.sum() > 50
    assert not seen[behind].any()
    assert seen[clear].all()
    # and without the blocker, the same points are seen
    bare = _model()
    seen_bare = seen_mask(
        bare, posed_data(bare, None), X, np.array([0, 0, 1.01]), np.array([0, 0, 1.0]), SPEC, 1.0
    )
    assert seen_bare[behind].all()


# A finger 5 cm over the sensor, small enough to sit on one ray of the 4x4 zone (row 2,
# column 2: tan in [0, 0.207] both ways) at its sub-cell centre tan = (0.155, 0.155).
_FINGER = """
    <body name="finger" pos="0.00775 0.00775 1.06">
      <freejoint/>
      <geom name="tip" type="box" size="0.002 0.002 0.001"/>
    </body>
"""


def test_a_zone_holding_the_robots_own_link_nearer_than_a_point_does_not_see_it() -> None:
    model = _model(_FINGER)
    data = posed_data(model, None)
    p, n = np.array([0, 0, 1.01]), np.array([0, 0, 1.0])
    # far: 10 cm up at tan (0.18, 0.02), in the finger's 4x4 zone, its straight line clear of
    # the finger (at 5 cm up it passes at y = 1 mm, the finger spans 5.75-9.75 mm); near: the
    # same direction 2.5 cm up, nearer than the finger by more than the mask's tolerance;
    # other: 10 cm up in another 4x4 zone
    far, near, other = [0.018, 0.002, 1.11], [0.0045, 0.0005, 1.035], [-0.01, 0.01, 1.11]
    X = np.array([far, near, other])
    s4, s8 = tof_spec("vl53l5cx-4x4"), tof_spec("vl53l5cx-8x8")
    B = np.eye(3)  # the sensor frame of an upward normal
    np.testing.assert_array_equal(point_zone(X - p, s4), [10, 10, 9])
    own = zone_self_distance(model, data, p, B, s4, 1.0)
    assert np.isfinite(own[10]) and abs(own[10] - 0.049) < 2e-3, own[10]
    assert np.isinf(np.delete(own, 10)).all()
    # the finger masks its whole 4x4 zone beyond it: the far point is lost with it
    np.testing.assert_array_equal(seen_mask(model, data, X, p, n, s4, 1.0), [0, 1, 1])
    # without the self-mask, the same points are seen (the line to each is clear)
    bare = dataclasses.replace(s4, self_mask=False)
    np.testing.assert_array_equal(seen_mask(model, data, X, p, n, bare, 1.0), [1, 1, 1])
    # the 8x8 zones are a quarter as wide: the far point's zone holds no finger ray
    rays, zone, _ = zone_rays(s8)
    z8 = int(point_zone((X[:1] - p), s8)[0])
    assert np.isinf(zone_self_distance(model, data, p, B, s8, 1.0)[z8]) and (zone == z8).any()
    np.testing.assert_array_equal(seen_mask(model, data, X, p, n, s8, 1.0), [1, 1, 1])


def test_points_nearer_than_the_minimum_range_or_beyond_the_reach_are_not_seen() -> None:
    model = _model()
    data = posed_data(model, None)
    p, n = np.array([0, 0, 1.01]), np.array([0, 0, 1.0])
    X = np.array([[0, 0, 1.01 + 0.015], [0, 0, 1.01 + 0.03], [0, 0, 1.01 + 0.49], [0, 0, 1.6]])
    np.testing.assert_array_equal(seen_mask(model, data, X, p, n, SPEC, 0.5), [0, 1, 1, 0])


@pytest.mark.parametrize(
    ("gtype", "size"),
    [(2, [0.05, 0, 0]), (3, [0.04, 0.1, 0]), (5, [0.05, 0.03, 0]), (6, [0.1, 0.05, 0.02])],
    ids=["sphere", "capsule", "cylinder", "box"],
)
def test_shell_samples_lie_at_their_distance_and_fill_the_shell(gtype: int, size: list) -> None:
    f = 0.07
    rng = np.random.default_rng(1)
    size_a = np.array(size, float)
    P = sample_offset_surface(gtype, size_a, f, 4000, rng)
    np.testing.assert_allclose(geom_signed_distance(gtype, size_a, P), f, atol=1e-9)
    # Steiner: the shell's area of a convex body grows as A + M f + 4 pi f^2
    small, big = offset_area(gtype, size_a, 0.0), offset_area(gtype, size_a, f)
    assert big > small + 4 * math.pi * f * f * 0.999
    # uniform by area: every octant of a symmetric shell holds about 1/8 of the points
    octant = (P[:, 0] > 0) * 4 + (P[:, 1] > 0) * 2 + (P[:, 2] > 0)
    counts = np.bincount(octant, minlength=8)
    assert counts.min() > 0.8 * 500 and counts.max() < 1.2 * 500, counts


def test_blind_width_is_the_diameter_of_the_widest_unseen_ball() -> None:
    X = np.column_stack([np.arange(11) * 0.01, np.zeros(11), np.zeros(11)])
    seen = np.ones(11, dtype=bool)
    assert blind_width(X, seen) == 0.0
    seen[4:7] = False  # point 5 is 2 cm from the nearest seen one
    assert blind_width(X, seen) == pytest.approx(0.04)
    assert blind_width(X, np.zeros(11, dtype=bool)) == math.inf


ARM = ("arm_link_2", "arm_link_3", "arm_link_4", "gripper")


def test_the_layout_sees_more_than_random_layouts_of_as_many_sensors(model) -> None:
    n, f = 5, 0.1
    laid = tof_layout(model, ARM, n, SPEC, threshold=f, candidates=120, spacing=0.02, seed=2)
    assert len(laid) == n
    share = zone_coverage(model, laid, SPEC, ARM, threshold=f, spacing=0.02).seen.mean()
    cand = auto_layout(model, ARM, 120, seed=2)
    rng = np.random.default_rng(0)
    for _ in range(5):
        pick = rng.choice(len(cand), n, replace=False)
        rand = Skin("random", tuple(cand.sensors[i] for i in pick))
        other = zone_coverage(model, rand, SPEC, ARM, threshold=f, spacing=0.02).seen.mean()
        assert share >= other, (share, other)
    even = auto_layout(model, ARM, n, seed=2)
    assert share > zone_coverage(model, even, SPEC, ARM, threshold=f, spacing=0.02).seen.mean()


def test_the_layout_keeps_a_skin_and_adds_to_it(model) -> None:
    keep = preset("full17")
    laid = tof_layout(model, ARM, 2, SPEC, threshold=0.1, keep=keep, candidates=60, spacing=0.03)
    assert laid.sensors[: len(keep)] == keep.sensors
    assert len(laid) == len(keep) + 2 and laid.name == "tof19"


# The design of the shipped skin (benchmarks/skin_coverage.py): case 3's start, f = 0.1 m,
# the smallest obstacle of the cases 4 cm.
Q_CASE3 = np.array([0, 0, 0, -0.8766, 0.4385, -0.6385, 1.6138, 0])


def test_the_shipped_real_sensor_skin_leaves_no_blind_region_wider_than_4_cm(model, info) -> None:
    from springskin.robot.skin_source import moving_links

    tof = preset("tof87", info.link_names)
    full = preset("full17")
    assert len(tof) == 87
    assert tof.sensors[: len(full)] == full.sensors  # the cases' switches and springs apply
    links = moving_links(model, info.link_names)
    for kind in ("vl53l5cx-4x4", "vl53l5cx-8x8", "vl53l7cx-8x8"):
        cmap = zone_coverage(
            model, tof, tof_spec(kind), links, qpos=Q_CASE3, threshold=0.1, obstacle=0.04
        )
        worst = max(r.blind_width for r in cmap.per_link)
        assert worst <= 0.04, (kind, worst)
        assert cmap.seen.mean() > 0.99
    before = zone_coverage(model, full, SPEC, links, qpos=Q_CASE3, threshold=0.1, obstacle=0.04)
    assert max(r.blind_width for r in before.per_link) > 0.3  # full17 is blind to most of it


def test_auto_n_with_a_time_of_flight_model_is_laid_out_for_its_zones(arm2_urdf) -> None:
    from springskin.robot.resolve import resolve_robot
    from springskin.robot.skin_source import moving_links, resolve_skin

    rm = resolve_robot(arm2_urdf)
    links = moving_links(rm.model, rm.info.link_names)
    spec = tof_spec("vl53l7cx-8x8")
    tof = resolve_skin("auto:3", rm.model, rm.info.link_names, zones=spec)
    even = resolve_skin("auto:3", rm.model, rm.info.link_names)
    assert tof.name == even.name == "auto3" and len(tof) == 3

    def seen(skin: Skin) -> float:
        return zone_coverage(rm.model, skin, spec, links, spacing=0.02).seen.mean()

    assert seen(tof) > seen(even)


def test_bad_shells_and_springs_are_clear_errors(model) -> None:
    from springskin.errors import SpringskinError

    with pytest.raises(SpringskinError, match="threshold"):
        zone_coverage(model, preset("full17"), SPEC, ARM, threshold=-0.1)
    with pytest.raises(SpringskinError, match="obstacle"):
        zone_coverage(model, preset("full17"), SPEC, ARM, threshold=0.1, obstacle=math.nan)
    with pytest.raises(SpringskinError, match="rest_length"):
        tof_layout(model, ARM, 2, SPEC, threshold=0.3, rest_length=0.2)
