"""Skin files: malformed placements are rejected with messages naming file, sensor and field."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from springskin.errors import InvalidFile, InvalidName, SpringskinError
from springskin.robot.model import RobotInfo
from springskin.robot.skin import PRESET_NAMES, SensorSpec, Skin, load_skin, parse_skin, preset

DATA = Path(__file__).parent / "data"

#: file -> (the sensor the message must name, or None; words the message must contain).
MALFORMED: dict[str, tuple[str | None, tuple[str, ...]]] = {
    "threshold_above_rest_length.toml": ("left", ("threshold", "rest_length")),
    "rest_length_above_range.toml": ("left", ("rest_length", "range")),
    "nan_rest_length.toml": ("left", ("rest_length",)),
    "inf_range.toml": ("left", ("range", "finite")),
    "inf_position.toml": ("left", ("position", "finite")),
    "unknown_link.toml": ("left", ("link", "base_plate", "base_link")),
    "zero_normal.toml": ("left", ("normal", "non-zero")),
    "missing_range.toml": ("left", ("range", "required")),
    "position_wrong_type.toml": ("left", ("position",)),
    "position_two_numbers.toml": ("left", ("position",)),
    "duplicate_name.toml": ("front", ("name", "unique")),
    "extra_field.toml": ("left", ("colour",)),
    "negative_threshold.toml": ("left", ("threshold",)),
    "empty_sensor_list.toml": (None, ("sensor",)),
    "no_sensors.toml": (None, ("sensor", "required")),
    "broken_syntax.toml": (None, ("syntax", "TOML")),
    "extra_top_level_key.toml": (None, ("version",)),
}

_GOOD = {
    "name": "front",
    "link": "base_link",
    "position": [0.29, 0.0, 0.0],
    "normal": [2.0, 0.0, 0.0],
    "rest_length": 0.9,
    "threshold": 0.4,
    "range": 1.0,
}


def test_every_data_file_has_an_expectation() -> None:
    files = {p.name for p in DATA.glob("*.toml")}
    assert files == set(MALFORMED)
    assert len(files) >= 8


@pytest.mark.parametrize("name", sorted(MALFORMED))
def test_malformed_file_is_rejected(name: str, info: RobotInfo) -> None:
    path = DATA / name
    sensor, words = MALFORMED[name]
    with pytest.raises(InvalidFile) as exc:
        load_skin(path, info.link_names)
    msg = str(exc.value)
    assert str(path) in msg and exc.value.path == str(path)
    if sensor is not None:
        assert f"sensor[1] ({sensor!r})" in msg, msg
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"
    assert isinstance(exc.value, SpringskinError) and isinstance(exc.value, ValueError)


def test_unknown_link_is_only_checked_when_links_are_given() -> None:
    skin = load_skin(DATA / "unknown_link.toml")
    assert skin.links == ("base_link", "base_plate")


def test_missing_file_is_an_invalid_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.toml"
    with pytest.raises(InvalidFile, match="cannot read") as exc:
        load_skin(path)
    assert str(path) in str(exc.value)


def test_valid_file_loads_with_unit_normals(tmp_path: Path, info: RobotInfo) -> None:
    path = tmp_path / "two.toml"
    path.write_text(
        "[[sensor]]\n"
        + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in _GOOD.items())
        + '\n[[sensor]]\nname = "top"\nlink = "arm_link_2"\nposition = [0.1, 0, 0.04]\n'
        + "normal = [0, 0, 3]\nrest_length = 0.3\nthreshold = 0.3\nrange = 0.3\nenabled = false\n"
    )
    skin = load_skin(path, info.link_names)
    assert skin.name == "two" and len(skin) == 2
    assert skin.names == ("front", "top")
    np.testing.assert_allclose(skin.normals, [[1, 0, 0], [0, 0, 1]])
    np.testing.assert_array_equal(skin.enabled, [True, False])
    np.testing.assert_allclose(skin.rest_length, [0.9, 0.3])
    with pytest.raises(ValueError):
        skin.positions[0, 0] = 1.0  # read-only


def test_parse_skin_names_the_source() -> None:
    with pytest.raises(InvalidFile, match=r"^inline: sensor\[0\] \('front'\)\.range"):
        parse_skin({"sensor": [{**_GOOD, "range": -1.0}]}, "inline")


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("field", ["rest_length", "threshold", "range"])
def test_non_finite_spring_parameters_are_rejected(field: str, bad: float) -> None:
    with pytest.raises(InvalidFile, match=field):
        parse_skin({"sensor": [{**_GOOD, field: bad}]}, "inline")


@pytest.mark.parametrize(
    ("field", "value"), [("enabled", "yes"), ("rest_length", "0.9"), ("range", True)]
)
def test_values_of_the_wrong_toml_type_are_rejected(field: str, value: object) -> None:
    with pytest.raises(InvalidFile, match=field):
        parse_skin({"sensor": [{**_GOOD, field: value}]}, "inline")


def test_boundary_f_equal_r_equal_fs_is_allowed() -> None:
    skin = parse_skin(
        {"sensor": [{**_GOOD, "threshold": 0.5, "rest_length": 0.5, "range": 0.5}]}, "x"
    )
    assert skin.threshold[0] == skin.rest_length[0] == skin.range[0] == 0.5


# --- Skin.with_params ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def arm16() -> Skin:
    return preset("base_arm16")


def test_with_params_common_and_per_link(arm16: Skin) -> None:
    out = arm16.with_params(
        threshold=0.2, per_link={"arm_link_3": {"rest_length": 0.25, "enabled": False}}
    )
    assert out is not arm16 and len(out) == len(arm16)
    np.testing.assert_allclose(out.threshold, 0.2)
    on3 = np.array([link == "arm_link_3" for link in out.links])
    np.testing.assert_allclose(out.rest_length[on3], 0.25)
    np.testing.assert_allclose(out.rest_length[~on3], arm16.rest_length[~on3])
    np.testing.assert_array_equal(out.enabled, ~on3)
    np.testing.assert_array_equal(out.positions, arm16.positions)
    np.testing.assert_allclose(arm16.threshold[:8], 0.4)  # the original is untouched


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"rest_length": 0.1}, ("base_front", "threshold", "rest_length")),
        ({"range": 0.5}, ("base_front", "rest_length", "range")),
        ({"rest_length": math.nan}, ("base_front", "rest_length")),
        ({"range": math.inf}, ("base_front", "range", "finite")),
        ({"colour": 1.0}, ("base_front", "colour")),
        ({"per_link": {"arm_link_3": {"threshold": 0.3}}}, ("link3_left", "threshold")),
    ],
)
def test_with_params_rejects_broken_springs(
    arm16: Skin, kwargs: dict, words: tuple[str, ...]
) -> None:
    with pytest.raises(InvalidFile) as exc:
        arm16.with_params(**kwargs)
    msg = str(exc.value)
    assert "base_arm16" in msg
    for word in words:
        assert word in msg, f"{word!r} not in {msg!r}"


def test_with_params_rejects_a_link_without_sensors(arm16: Skin) -> None:
    with pytest.raises(InvalidName, match="arm_link_4") as exc:
        arm16.with_params(per_link={"arm_link_4": {"threshold": 0.1}})
    assert set(exc.value.valid) == {"base_link", "arm_link_2", "arm_link_3"}


# --- presets (names only; geometry in test_robot_presets.py) -------------------------------


def test_preset_names_are_the_shipped_files() -> None:
    assert PRESET_NAMES == ("base8", "base_arm16", "full17", "tof87")
    for name in PRESET_NAMES:
        assert preset(name).name == name


def test_unknown_preset_lists_the_presets() -> None:
    with pytest.raises(InvalidName) as exc:
        preset("base9")
    assert set(PRESET_NAMES) <= set(exc.value.valid)
    assert "base8" in str(exc.value)


def test_sensor_spec_is_frozen() -> None:
    s = SensorSpec(**_GOOD)
    with pytest.raises(Exception):  # noqa: B017 - pydantic's frozen-instance error
        s.range = 2.0  # type: ignore[misc]
