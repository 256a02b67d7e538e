"""Fuzzing the messages the node decodes: any message a publisher can send gives a sane frame
or a named ``BadMessage``, never another exception, never a NaN that passes as a reading.

The messages are built with the real ``sensor_msgs`` classes, so every field holds what its
type allows (any string, any bytes, any uint32), as a faulty or hostile driver could publish.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

pytest.importorskip("sensor_msgs.msg")

from sensor_msgs.msg import CameraInfo, Image, PointCloud2, PointField, Range  # noqa: E402

from springskin.errors import BadMessage  # noqa: E402
from springskin.ros2.zones import (  # noqa: E402
    ZoneLayout,
    frame_from_cloud,
    frame_from_image,
    frame_from_range,
)

FUZZ = settings(max_examples=150, suppress_health_check=[HealthCheck.too_slow])
u32 = st.integers(0, 2**32 - 1)
small = st.integers(0, 12)
floats = st.floats(allow_nan=True, allow_infinity=True, width=32)


def _stamp(msg, sec: int, nanosec: int) -> None:
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = nanosec


def _check(frame) -> None:
    """A decoded frame a tick may hold: finite stamp, sane zones, a sane reduced reading."""
    assert math.isfinite(frame.stamp)
    d, v, ok = frame.distance, frame.direction, frame.valid
    assert d.shape == ok.shape and v.shape == (d.size, 3)
    assert np.isnan(d[~ok]).all()
    assert (d[ok] >= 0).all() and not np.isnan(d[ok]).any()
    seen = ok & np.isfinite(d)
    np.testing.assert_allclose(np.linalg.norm(v[seen], axis=1), 1.0, atol=1e-6)
    dist, direction, valid = frame.reading()
    if valid:
        assert dist >= 0 and not math.isnan(dist)
        assert np.isfinite(direction).all()


@st.composite
def zone_images(draw):
    """Mostly images the size of the layout with any content, sometimes anything at all."""
    if draw(st.booleans()):
        h, w = 4, 4
        encoding = draw(st.sampled_from(["16UC1", "mono16"]))
        step = draw(st.sampled_from([8, 10, 16]))
        data = draw(st.binary(min_size=step * h, max_size=step * h + 8))
    else:
        h, w = draw(small), draw(small)
        encoding = draw(st.sampled_from(["16UC1", "32FC1", "", "rgb8"]) | st.text(max_size=6))
        step = draw(st.integers(0, 40) | u32)
        data = draw(st.binary(max_size=400))
    msg = Image()
    msg.encoding, msg.height, msg.width, msg.step = encoding, h, w, step
    msg.data, msg.is_bigendian = data, draw(st.booleans())
    _stamp(msg, draw(st.integers(-(2**31), 2**31 - 1)), draw(u32))
    return msg


@FUZZ
@given(msg=zone_images(), zero=st.sampled_from(["invalid", "no-target"]))
def test_any_zone_image_decodes_sanely_or_is_named(msg, zero) -> None:
    layout = ZoneLayout.from_model("vl53l5cx-4x4")
    try:
        frame = frame_from_image(msg, layout, zero=zero, max_range=4.0)
    except BadMessage:
        return
    _check(frame)


@st.composite
def point_clouds(draw):
    """Mostly clouds with float x, y, z fields and any points, sometimes anything at all."""
    msg = PointCloud2()
    if draw(st.booleans()):
        t = draw(st.sampled_from([7, 8]))  # FLOAT32, FLOAT64
        size = 4 if t == 7 else 8
        msg.fields = [
            PointField(name=c, offset=i * size, datatype=t, count=1) for i, c in enumerate("xyz")
        ]
        msg.point_step = 3 * size + draw(st.sampled_from([0, 4]))
        msg.width, msg.height = draw(st.integers(0, 20)), 1
        n = msg.width * msg.point_step
        msg.data = draw(st.binary(min_size=n, max_size=n + 4))
    else:
        names = draw(st.lists(st.sampled_from(["x", "y", "z", "intensity", ""]), max_size=5))
        msg.fields = [
            PointField(
                name=c, offset=draw(st.integers(0, 40) | u32), datatype=draw(st.integers(0, 9)),
                count=1,
            )
            for c in names
        ]  # fmt: skip
        msg.width, msg.height = draw(small), draw(st.integers(0, 3))
        msg.point_step, msg.row_step = draw(st.integers(0, 40) | u32), draw(st.integers(0, 200))
        msg.data = draw(st.binary(max_size=600))
    msg.is_bigendian = draw(st.booleans())
    return msg


@FUZZ
@given(msg=point_clouds(), n_zones=st.none() | st.integers(0, 20))
def test_any_point_cloud_decodes_sanely_or_is_named(msg, n_zones) -> None:
    try:
        frame = frame_from_cloud(msg, max_range=4.0, n_zones=n_zones)
    except BadMessage:
        return
    _check(frame)


@FUZZ
@given(value=floats, lo=floats, hi=floats)
def test_any_range_decodes_sanely(value, lo, hi) -> None:
    msg = Range()
    msg.range, msg.min_range, msg.max_range = value, lo, hi
    try:
        frame = frame_from_range(msg)
    except BadMessage:
        return
    _check(frame)


@FUZZ
@given(w=u32, h=u32, k=st.lists(floats, min_size=9, max_size=9))
def test_any_camera_info_gives_a_layout_or_is_named(w, h, k) -> None:
    msg = CameraInfo()
    msg.width, msg.height, msg.k = w % 20, h % 20, [float(x) for x in k]
    try:
        layout = ZoneLayout.from_camera_info(msg)
    except BadMessage:
        return
    axes = layout.axes
    assert axes.shape == (layout.rows * layout.cols, 3)
    np.testing.assert_allclose(np.linalg.norm(axes, axis=1), 1.0, atol=1e-6)
