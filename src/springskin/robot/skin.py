r"""The sensor skin: where the proximity sensors sit on the robot and their springs.

A skin is a list of sensor placements, read from TOML::

    [[sensor]]
    name = "base_front"
    link = "base_link"          # the body the sensor is fixed to
    position = [0.29, 0.0, 0.0] # in the link's frame [m]
    normal = [1.0, 0.0, 0.0]    # outward normal in the link's frame (normalised on load)
    rest_length = 0.9           # r_k [m], the spring's rest length
    threshold = 0.4             # f_k [m], where the task combination function is 1/2
    range = 1.0                 # f_s [m], the sensor's field-of-view radius
    enabled = true

Each placement must satisfy the thesis's constraint :math:`f_k \le r_k \le f_{s,k}` and all
numbers must be finite. Errors name the file, the sensor and the field.
"""

from __future__ import annotations

import builtins
import math
import re
import tomllib
import types
import typing
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
    ValidationError,
    field_validator,
    model_validator,
)

from springskin.errors import InvalidFile, InvalidName, closest, did_you_mean, file_error

__all__ = [
    "SensorSpec",
    "SkinFile",
    "Skin",
    "load_skin",
    "parse_skin",
    "preset",
    "PRESET_NAMES",
    "auto_layout",
    "schema_problems",
    "COVER_RADIUS",
    "LinkCoverage",
    "skin_coverage",
    "validation_error_to_invalid_file",
]


class SensorSpec(BaseModel):
    """One sensor placement (validated)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str = Field(min_length=1, description="unique within the skin")
    link: str = Field(min_length=1, description="the robot body the sensor is fixed to")
    position: tuple[StrictFloat, StrictFloat, StrictFloat] = Field(
        description="where it sits, in the link's frame [m]"
    )
    normal: tuple[StrictFloat, StrictFloat, StrictFloat] = Field(
        description="outward direction it looks along, in the link's frame (normalised)"
    )
    rest_length: StrictFloat = Field(
        gt=0, description="r_k, the spring's rest length: closer obstacles compress it [m]"
    )
    threshold: StrictFloat = Field(
        ge=0, description="f_k, where the task combination function gives avoidance 1/2 [m]"
    )
    range: StrictFloat = Field(gt=0, description="f_s, how far the sensor sees [m]")
    enabled: StrictBool = Field(default=True, description="false: the sensor is ignored")

    @field_validator("position", "normal", "rest_length", "threshold", "range", mode="after")
    @classmethod
    def _finite(cls, v: Any) -> Any:
        vals = v if isinstance(v, tuple) else (v,)
        if not all(math.isfinite(x) for x in vals):
            raise ValueError("expected finite numbers")
        return v

    @field_validator("normal", mode="after")
    @classmethod
    def _unit(cls, v: tuple[float, float, float]) -> tuple[float, float, float]:
        n = math.sqrt(sum(x * x for x in v))
        if n < 1e-9:
            raise ValueError("expected a non-zero vector")
        return (v[0] / n, v[1] / n, v[2] / n)

    @model_validator(mode="after")
    def _order(self) -> SensorSpec:
        if not self.threshold <= self.rest_length <= self.range:
            raise ValueError(
                f"expected threshold <= rest_length <= range (f <= r_k <= f_s), got "
                f"{self.threshold} <= {self.rest_length} <= {self.range}"
            )
        return self


class SkinFile(BaseModel):
    """A skin file: an optional name and one ``[[sensor]]`` table per sensor.

    Every sensor must satisfy threshold <= rest_length <= range (f_k <= r_k <= f_s).
    """

    model_config = ConfigDict(extra="forbid")
    name: str | None = Field(default=None, description="default: the file's name")
    sensor: list[SensorSpec] = Field(min_length=1, description="one table per sensor")


def _loc(loc: Sequence[Any], data: dict[str, Any]) -> str:
    """Format a pydantic error location, naming list entries that have a ``name``.

    ``("obstacle", 0, "size")`` becomes ``obstacle[0] ('ball').size``.
    """
    out = ""
    node: Any = data
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
            try:
                node = node[part]
                nm = node.get("name") if isinstance(node, dict) else None
            except (KeyError, IndexError, TypeError, AttributeError):
                node, nm = None, None
            if isinstance(nm, str) and nm:
                out += f" ({nm!r})"
        else:
            out += ("." if out else "") + str(part)
            node = node.get(part) if isinstance(node, dict) else None
    return out or "(top level)"


def _model_in(annotation: Any) -> type[BaseModel] | None:
    """The pydantic model inside a field's annotation (``list[RobotSpec] | None`` -> RobotSpec)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def fields_at(model: type[BaseModel], loc: Sequence[Any]) -> list[str]:
    """The field names valid at a location inside ``model`` ([] when it cannot be followed)."""
    current: type[BaseModel] | None = model
    for part in loc:
        if isinstance(part, int) or current is None:
            continue
        info = current.model_fields.get(str(part))
        current = _model_in(info.annotation) if info is not None else None
    return list(current.model_fields) if current is not None else []


def _field_at(model: type[BaseModel] | None, loc: Sequence[Any]) -> tuple[Any, int]:
    """The deepest model field a location passes through, and its index in ``loc``.

    ``(None, -1)`` when the location names no field of ``model``. The parts after the index
    are inside the field's value: list indices, a table's keys, a union member's tag.
    """
    current, info, at = model, None, -1
    for k, part in enumerate(loc):
        if isinstance(part, int):
            continue
        if current is None:
            break
        found = current.model_fields.get(str(part))
        if found is None:
            break
        info, at = found, k
        current = _model_in(found.annotation)
    return info, at


def _strip_optional(annotation: Any) -> Any:
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if typing.get_origin(annotation) in (typing.Union, types.UnionType) and len(args) == 1:
        return args[0]
    return annotation


def _annotation_at(annotation: Any, parts: Sequence[Any]) -> Any:
    """The annotation of the value at ``parts`` inside a field (list items, tuple members)."""
    ann = _strip_optional(annotation)
    for part in parts:
        origin, args = typing.get_origin(ann), typing.get_args(ann)
        if origin is list and args:
            ann = args[0]
        elif origin is tuple and args and args[-1] is not Ellipsis and isinstance(part, int):
            ann = args[part] if part < len(args) else None
        elif origin is dict and len(args) == 2:
            ann = args[1]
        else:
            return None
        ann = _strip_optional(ann)
    return ann


def _tuple_length(annotation: Any) -> int | None:
    """N for a fixed-length ``tuple[X, ..., X]`` annotation, else None."""
    ann = _strip_optional(annotation)
    args = typing.get_args(ann)
    if typing.get_origin(ann) is tuple and args and args[-1] is not Ellipsis:
        return len(args)
    return None


#: The unit at the end of a field's description, ``[m/s]``; a bracket with a comma is a
#: list or an interval, no unit.
_UNIT = re.compile(r"\[([^\[\],]+)\]")
#: Unit slips worth naming: a value that fits its bounds once scaled by the factor.
_SCALES = {
    "s": ((1e-3, "milliseconds"),),
    "m": ((1e-2, "centimetres"), (1e-3, "millimetres")),
    "rad": ((math.pi / 180, "degrees"),),
}
_FORMS = {2: "[x, y]", 3: "[x, y, z]"}
_KINDS = {
    "float": "a number",
    "int": "a whole number",
    "bool": "true/false",
    "string": "a string in quotes",
    "list": "a list [...]",
    "tuple": "a list [...]",
    "dict": "a table",
    "model": "a table",
}
_BOUNDS = {
    "greater_than": ("gt", "greater than"),
    "greater_than_equal": ("ge", "at least"),
    "less_than": ("lt", "less than"),
    "less_than_equal": ("le", "at most"),
}


def _unit(description: str) -> str:
    found = _UNIT.findall(description or "")
    return found[-1].strip() if found else ""


def _num(x: Any) -> str:
    return f"{x:g}" if isinstance(x, int | float) and not isinstance(x, bool) else repr(x)


def _within(value: float, info: Any) -> bool:
    """Whether ``value`` meets every bound of a field (``gt``, ``ge``, ``lt``, ``le``)."""
    for m in getattr(info, "metadata", ()):
        for attr, ok in (
            ("gt", lambda b: value > b),
            ("ge", lambda b: value >= b),
            ("lt", lambda b: value < b),
            ("le", lambda b: value <= b),
        ):
            bound = getattr(m, attr, None)
            if bound is not None and not ok(bound):
                return False
    return True


def _bound_message(e: Any, info: Any) -> str:
    """``must be at most 0.1 s, got 10 (control period [s]; 10 looks like milliseconds: ...)``."""
    key, words = _BOUNDS[e["type"]]
    bound = (e.get("ctx") or {}).get(key)
    desc = getattr(info, "description", None) or ""
    unit = _unit(desc)
    value = e.get("input")
    if isinstance(value, float) and not math.isfinite(value):
        return f"expected a finite number, got {value}" + _describe(info)
    notes = [desc] if desc else []
    if isinstance(value, int | float) and not isinstance(value, bool):
        for factor, name in _SCALES.get(unit, ()):
            if _within(value * factor, info):
                notes.append(f"{_num(value)} looks like {name}: {_num(value * factor)} {unit}")
                break
    text = f"must be {words} {_num(bound)}{' ' + unit if unit else ''}, got {_num(value)}"
    return text + (f" ({'; '.join(notes)})" if notes else "")


def _shape_message(n: int, value: Any, info: Any) -> str:
    """``needs [x, y, z] (3 numbers), got 2: [2.5, 2.9] (centre ... [m])``."""
    form = _FORMS.get(n)
    text = f"needs {form} ({n} numbers)" if form else f"needs {n} numbers"
    if isinstance(value, list | tuple):
        text += f", got {len(value)}: {list(value)}"
    desc = getattr(info, "description", None)
    return text + (f" ({desc})" if desc else "")


def _describe(info: Any) -> str:
    desc = getattr(info, "description", None)
    return f" ({desc})" if desc else ""


def _value_at(data: Any, loc: Sequence[Any]) -> tuple[bool, Any]:
    """(found, value) of the document at ``loc``."""
    node = data
    for part in loc:
        if isinstance(part, int) and isinstance(node, list) and 0 <= part < len(node):
            node = node[part]
        elif isinstance(part, str) and isinstance(node, dict) and part in node:
            node = node[part]
        else:
            return False, None
    return True, node


def _problem(
    e: Any, data: dict[str, Any], model: type[BaseModel] | None
) -> tuple[tuple[Any, ...], str, str | None]:
    """One pydantic error as ``(location, message, expected kind)``.

    The location is the one the user wrote: a union member's tag or a key marker is dropped,
    and a tuple with an item too few or too many is named as a whole. The kind is set for a
    value of the wrong type (``a number``), so the errors of a union's members merge.
    """
    loc = tuple(e["loc"])
    info, at = _field_at(model, loc)
    key_error = bool(loc) and loc[-1] == "[key]"
    if key_error:
        loc = loc[:-1]
    # drop what the user did not write after the field: a union member's tag
    while len(loc) > at + 1 and isinstance(loc[-1], str) and not _value_at(data, loc)[0]:
        loc = loc[:-1]
    rest = loc[at + 1 :] if at >= 0 else ()
    kind = e["type"]
    if key_error and kind == "literal_error":
        valid = re.findall(r"'([^']*)'", str((e.get("ctx") or {}).get("expected", "")))
        hint = did_you_mean(str(loc[-1]), valid)
        return loc, f"unknown field{hint or ';'} valid: {', '.join(valid)}", None
    if kind == "extra_forbidden" and model is not None:
        valid = fields_at(model, e["loc"][:-1])
        if valid:
            hint = did_you_mean(str(loc[-1]), valid)
            return loc, f"unknown field{hint or ';'} valid: {', '.join(valid)}", None
    if info is not None and rest and isinstance(rest[-1], int) and kind == "missing":
        n = _tuple_length(_annotation_at(info.annotation, rest[:-1]))
        if n is not None:
            return loc[:-1], _shape_message(n, e.get("input"), info), None
    if kind == "missing":
        return loc, "a required field is missing" + _describe(info), None
    if kind == "too_long" and (e.get("ctx") or {}).get("field_type") == "Tuple":
        n = _tuple_length(_annotation_at(info.annotation, rest)) if info is not None else None
        if n is not None:
            return loc, _shape_message(n, e.get("input"), info), None
    if kind in ("too_short", "too_long"):
        ctx = e.get("ctx") or {}
        side, bound = (
            ("least", ctx.get("min_length"))
            if kind == "too_short"
            else ("most", ctx.get("max_length"))
        )
        got = ctx.get("actual_length")
        return loc, f"needs at {side} {bound} item(s), got {got}" + _describe(info), None
    if kind in _BOUNDS:
        return loc, _bound_message(e, info), None
    if kind == "finite_number":
        return loc, f"expected a finite number, got {e.get('input')}" + _describe(info), None
    head = kind.split("_", 1)[0]
    if head in _KINDS and kind.endswith(("_type", "_parsing", "_from_float")):
        return loc, "", _KINDS[head] if kind != "int_from_float" else "a whole number"
    if kind == "literal_error":
        valid = re.findall(r"'([^']*)'", str((e.get("ctx") or {}).get("expected", "")))
        value = e.get("input")
        if valid:
            hint = did_you_mean(value, valid) if isinstance(value, str) else ""
            return loc, f"unknown value {value!r}{hint or ';'} valid: {', '.join(valid)}", None
    if kind == "string_pattern_mismatch":
        return loc, f"{e.get('input')!r} does not fit" + _describe(info), None
    if kind == "string_too_short":
        return loc, "must not be empty" + _describe(info), None
    msg = str(e["msg"])
    if msg.startswith("Value error, "):  # our validators' own words
        return loc, msg.removeprefix("Value error, "), None
    return loc, msg + _describe(info), None


def schema_problems(
    err: ValidationError, data: dict[str, Any], model: type[BaseModel] | None = None
) -> list[tuple[str, str]]:
    """Every error pydantic found, as ``(field path, message)`` pairs, each once.

    A field path is the one the user wrote (list entries named by their ``name``); with the
    model, an unknown field gets the valid names and the closest one, a required field whose
    name is misspelt is reported once (as the misspelling, not also as missing), and a
    message says what was expected: the bound with the field's unit and description, the
    number of values of a tuple, the type of a value.

    Args:
        err: pydantic's error.
        data: the document that was validated.
        model: the document's model.
    """
    errors = err.errors()
    suggested = set()
    for e in errors:
        if e["type"] == "extra_forbidden" and model is not None:
            best = closest(str(e["loc"][-1]), fields_at(model, e["loc"][:-1]))
            if best:
                suggested.add((*e["loc"][:-1], best[0]))
    found: dict[tuple[Any, ...], list[str]] = {}  # a wrong type's expected kinds, per field
    out: list[tuple[tuple[Any, ...], str]] = []
    for e in errors:
        if e["type"] == "missing" and tuple(e["loc"]) in suggested:
            continue
        loc, msg, kind = _problem(e, data, model)
        if kind is not None:
            if loc not in found:
                found[loc] = []
                out.append((loc, ""))
            found[loc].append(kind)
            continue
        out.append((loc, msg))
    problems: list[tuple[str, str]] = []
    for loc, msg in out:
        if loc in found:
            kinds = " or ".join(dict.fromkeys(found[loc]))
            ok, value = _value_at(data, loc)
            info, _ = _field_at(model, loc)
            msg = f"expected {kinds}" + (f", got {value!r}" if ok else "") + _describe(info)
        item = (_loc(loc, data), msg)
        if item not in problems:
            problems.append(item)
    return problems


def validation_error_to_invalid_file(
    path: object,
    err: ValidationError,
    data: dict[str, Any],
    model: type[BaseModel] | None = None,
) -> InvalidFile:
    """Turn every error pydantic found into one :class:`InvalidFile` naming each field.

    Args:
        path: the file, for the message.
        err: pydantic's error.
        data: the document that was validated (to name list entries by their ``name``).
        model: the document's model; with it, an unknown field gets the valid names and the
            closest one as a suggestion, and a message the field's unit and description
            (:func:`schema_problems`).

    Returns:
        An :class:`InvalidFile` for one error, a :class:`~springskin.errors.FileErrors`
        listing all of them for several.
    """
    return file_error(path, schema_problems(err, data, model))


@dataclass(frozen=True)
class Skin:
    """A validated skin with its data as read-only arrays.

    Attributes:
        name: the preset's or file's name.
        sensors: the placements.
    """

    name: str
    sensors: tuple[SensorSpec, ...]

    def __post_init__(self) -> None:
        arrays = {
            "positions": np.array([s.position for s in self.sensors], float).reshape(-1, 3),
            "normals": np.array([s.normal for s in self.sensors], float).reshape(-1, 3),
            "rest_length": np.array([s.rest_length for s in self.sensors], float),
            "threshold": np.array([s.threshold for s in self.sensors], float),
            "range": np.array([s.range for s in self.sensors], float),
            "enabled": np.array([s.enabled for s in self.sensors], bool),
        }
        for key, arr in arrays.items():
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)

    positions: np.ndarray = None  # type: ignore[assignment]
    normals: np.ndarray = None  # type: ignore[assignment]
    rest_length: np.ndarray = None  # type: ignore[assignment]
    threshold: np.ndarray = None  # type: ignore[assignment]
    range: np.ndarray = None  # type: ignore[assignment]
    enabled: np.ndarray = None  # type: ignore[assignment]

    def __len__(self) -> int:
        return len(self.sensors)

    def __repr__(self) -> str:
        return f"Skin({self.name!r}, N={len(self)}, links={sorted(set(self.links))})"

    @property
    def links(self) -> tuple[str, ...]:
        """The link of each sensor."""
        return tuple(s.link for s in self.sensors)

    @property
    def names(self) -> tuple[str, ...]:
        """The name of each sensor."""
        return tuple(s.name for s in self.sensors)

    def with_params(
        self,
        *,
        per_link: dict[str, dict[str, float | bool]] | None = None,
        **common: float | bool,
    ) -> Skin:
        """A copy with spring parameters replaced (validated again).

        Args:
            per_link: link name -> fields (rest_length, threshold, range, enabled) for the
                sensors on that link; applied after ``common``.
            **common: the same fields for every sensor.

        Raises:
            InvalidFile: a resulting sensor breaks f <= r_k <= f_s.
            InvalidName: a link in ``per_link`` carries no sensor.
        """
        per_link = per_link or {}
        unknown = set(per_link) - set(self.links)
        if unknown:
            raise InvalidName("link with sensors", sorted(unknown)[0], set(self.links))
        out = []
        for k, s in enumerate(self.sensors):
            fields = s.model_dump()
            fields.update(common)
            fields.update(per_link.get(s.link, {}))
            try:
                out.append(SensorSpec(**fields))
            except ValidationError as err:
                first = err.errors()[0]
                loc = ".".join(str(p) for p in first["loc"])
                where = f"sensor[{k}] ({s.name!r})" + (f".{loc}" if loc else "")
                raise InvalidFile(
                    f"skin {self.name}", where, first["msg"].removeprefix("Value error, ")
                ) from None
        return Skin(self.name, tuple(out))


def parse_skin(data: dict[str, Any], source: str, links: Iterable[str] | None = None) -> Skin:
    """Validate a skin given as a dict (the TOML's content).

    Args:
        data: the parsed document.
        source: where it came from, for messages.
        links: the robot's valid link names; None skips that check.
    """
    try:
        doc = SkinFile(**data)
    except ValidationError as err:
        raise validation_error_to_invalid_file(source, err, data, SkinFile) from None
    names = [s.name for s in doc.sensor]
    for k, nm in enumerate(names):
        if names.index(nm) != k:
            raise InvalidFile(source, f"sensor[{k}] ({nm!r}).name", "expected a unique name")
    if links is not None:
        valid = set(links)
        for k, s in enumerate(doc.sensor):
            if s.link not in valid:
                raise InvalidFile(
                    source,
                    f"sensor[{k}] ({s.name!r}).link",
                    f"unknown link {s.link!r}; valid: {', '.join(sorted(valid))}",
                )
    return Skin(doc.name or Path(source).stem, tuple(doc.sensor))


def load_skin(path: str | Path, links: Iterable[str] | None = None) -> Skin:
    """Read and validate a skin TOML file.

    Raises:
        InvalidFile: unreadable, not TOML, or a field is wrong (the message names it).
    """
    p = Path(path)
    return parse_skin(read_toml(p), str(p), links)


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file; an unreadable file or bad syntax is an :class:`InvalidFile`."""
    try:
        return tomllib.loads(path.read_text())
    except OSError as err:
        raise InvalidFile(path, "(file)", f"cannot read: {err.strerror}") from None
    except tomllib.TOMLDecodeError as err:
        raise InvalidFile(path, "(syntax)", f"expected TOML: {err}") from None


def _preset_files() -> dict[str, Path]:
    root = resources.files("springskin.skins")
    return {Path(str(f)).stem: Path(str(f)) for f in root.iterdir() if str(f).endswith(".toml")}


PRESET_NAMES: tuple[str, ...] = ("base8", "base_arm16", "full17", "tof66")


def preset(name: str, links: Iterable[str] | None = None) -> Skin:
    """A shipped skin preset by name (``base8``, ``base_arm16``, ``full17``, ``tof66``).

    ``tof66`` is full17 with 49 more sensors laid out for the VL53L5CX's zones
    (:mod:`springskin.robot.coverage`; its file says how).

    Raises:
        InvalidName: not a preset; the message lists them.
    """
    files = _preset_files()
    if name not in files:
        raise InvalidName("skin preset", name, files)
    return load_skin(files[name], links)


def auto_layout(
    model: Any,
    links: Sequence[str],
    n: int,
    *,
    seed: int = 0,
    rest_length: float = 0.3,
    threshold: float = 0.2,
    range: float = 0.5,  # noqa: A002 - the field's name
    candidates_per_point: int = 40,
) -> Skin:
    """Spread N sensors evenly over the collision geometry of chosen links.

    Candidates are drawn uniformly over the surfaces of the links' collision geoms
    (area-weighted; boxes, spheres, capsules, cylinders, and meshes on their triangles), so
    each link gets sensors in proportion to its area; then N of them are kept by
    farthest-point sampling, which spreads them evenly. Each sensor sits on the surface with
    its outward normal. Geoms that collide with nothing (visual ones) are left bare.
    Deterministic for a given seed.

    Args:
        model: the robot's ``mujoco.MjModel``.
        links: bodies to cover.
        n: number of sensors.
        seed: random seed.
        rest_length: r_k for all [m].
        threshold: f_k for all [m].
        range: f_s for all [m].
        candidates_per_point: candidate density.

    Raises:
        InvalidName: a link is not a body of the model or has no supported geometry.
    """
    import mujoco

    from springskin.robot.surface import (
        geom_area,
        geom_signed_distance,
        mesh_triangles,
        sample_geom_surface,
        sample_triangles,
    )

    if n < 1:
        raise InvalidFile("auto_layout", "n", f"expected at least 1 sensor, got {n}")
    springs = {"rest_length": rest_length, "threshold": threshold, "range": range}
    try:
        SensorSpec(name="auto", link="auto", position=(0, 0, 0), normal=(0, 0, 1), **springs)
    except ValidationError as err:
        raise validation_error_to_invalid_file("auto_layout", err, {}) from None
    rng = np.random.default_rng(seed)
    valid_links = {model.body(i).name for i in builtins.range(model.nbody)}
    geoms: list[tuple[str, int]] = []
    for link in links:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
        if bid < 0:
            raise InvalidName("link", link, valid_links)
        geoms += [(link, int(g)) for g in np.flatnonzero(model.geom_bodyid == bid)]

    collidable = [lg for lg in geoms if model.geom_contype[lg[1]] or model.geom_conaffinity[lg[1]]]
    geoms = collidable or geoms  # visual-only geoms (contype = conaffinity = 0) carry no sensor
    mesh_type = int(mujoco.mjtGeom.mjGEOM_MESH)
    tris = {
        g: mesh_triangles(model, int(model.geom_dataid[g]))
        for _, g in geoms
        if int(model.geom_type[g]) == mesh_type
    }

    def shape(g: int) -> tuple[int, np.ndarray, np.ndarray]:
        return int(model.geom_type[g]), model.geom_size[g], np.zeros(3)

    def area_of(g: int) -> float:
        if g in tris:
            return sample_triangles(tris[g], 0, rng)[2]
        return geom_area(*shape(g)[:2])

    areas = np.array([area_of(g) for _, g in geoms])
    if len(geoms) == 0 or areas.sum() <= 0:
        raise InvalidName("link with supported geometry", ",".join(links), valid_links)
    # Spread the points in the world at the model's reference pose, store them per link.
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    counts = rng.multinomial(n * candidates_per_point, areas / areas.sum())
    local, normal, world, owner, source = [], [], [], [], []
    for (link, g), c in zip(geoms, counts, strict=True):
        if c == 0:
            continue
        if g in tris:
            p, nn, _ = sample_triangles(tris[g], c, rng)
        else:
            p, nn = sample_geom_surface(*shape(g)[:2], c, rng)
        Rg = np.empty(9)
        mujoco.mju_quat2Mat(Rg, model.geom_quat[g])
        Rg = Rg.reshape(3, 3)
        local.append(p @ Rg.T + model.geom_pos[g])
        normal.append(nn @ Rg.T)
        b = int(model.geom_bodyid[g])
        world.append(local[-1] @ data.xmat[b].reshape(3, 3).T + data.xpos[b])
        owner += [link] * c
        source += [g] * c
    P, Nn, W = np.vstack(local), np.vstack(normal), np.vstack(world)
    # Drop candidates buried inside another geom (a wheel's side inside the chassis): blind.
    src = np.array(source)
    keep = np.ones(len(W), dtype=bool)
    for g in builtins.range(model.ngeom):
        gtype, size, centre = shape(g)
        if geom_area(gtype, size) <= 0:  # primitives only: a mesh buries nothing here
            continue
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        local_w = (W - data.geom_xpos[g]) @ data.geom_xmat[g].reshape(3, 3) - centre
        keep &= (geom_signed_distance(gtype, size, local_w) >= -1e-6) | (src == g)
    idx = np.flatnonzero(keep)
    P, Nn, W = P[idx], Nn[idx], W[idx]
    owner = [owner[i] for i in idx]
    chosen = [int(rng.integers(len(P)))]
    dist = np.full(len(P), np.inf)
    for _ in builtins.range(1, n):
        dist = np.minimum(dist, np.linalg.norm(W - W[chosen[-1]], axis=1))
        chosen.append(int(np.argmax(dist)))
    sensors = tuple(
        SensorSpec(
            name=f"auto_{i}",
            link=owner[c],
            position=(float(P[c, 0]), float(P[c, 1]), float(P[c, 2])),
            normal=(float(Nn[c, 0]), float(Nn[c, 1]), float(Nn[c, 2])),
            rest_length=rest_length,
            threshold=threshold,
            range=range,
        )
        for i, c in enumerate(chosen)
    )
    return Skin(f"auto{n}", sensors)


#: Radius around a sensor within which a link's surface counts as covered [m].
COVER_RADIUS = 0.05


@dataclass(frozen=True)
class LinkCoverage:
    """How well a skin covers one link.

    Attributes:
        link: the body.
        area: its collision geometry's surface area [m^2].
        sensors: the sensors on it.
        covered: the fraction of its surface within :data:`COVER_RADIUS` of one of them.
    """

    link: str
    area: float
    sensors: int
    covered: float


def skin_coverage(
    model: Any, skin: Skin, links: Sequence[str], *, samples: int = 4000, seed: int = 0
) -> list[LinkCoverage]:
    """Per link, its area, its sensors and the share of its surface they cover.

    The surface is sampled uniformly (``samples`` points over all ``links``, by area, as
    :func:`auto_layout` draws them); a sample is covered when a sensor of the same link lies
    within :data:`COVER_RADIUS` of it, in the link's frame.
    """
    import mujoco

    from springskin.robot.surface import (
        geom_area,
        mesh_triangles,
        sample_geom_surface,
        sample_triangles,
    )

    rng = np.random.default_rng(seed)
    out = []
    per: dict[str, list[tuple[int, float]]] = {}
    for link in links:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
        gs = [int(g) for g in np.flatnonzero(model.geom_bodyid == bid)]
        col = [g for g in gs if model.geom_contype[g] or model.geom_conaffinity[g]] or gs
        items = []
        for g in col:
            if int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH):
                area = sample_triangles(mesh_triangles(model, int(model.geom_dataid[g])), 0, rng)[2]
            else:
                area = geom_area(int(model.geom_type[g]), model.geom_size[g])
            items.append((g, area))
        per[link] = items
    total = sum(a for items in per.values() for _, a in items) or 1.0
    for link, items in per.items():
        area = sum(a for _, a in items)
        pos = np.array([p for lk, p in zip(skin.links, skin.positions, strict=True) if lk == link])
        pts = []
        for g, a in items:
            c = max(1, int(round(samples * a / total))) if a > 0 else 0
            if c == 0:
                continue
            if int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_MESH):
                p, _, _ = sample_triangles(mesh_triangles(model, int(model.geom_dataid[g])), c, rng)
            else:
                p, _ = sample_geom_surface(int(model.geom_type[g]), model.geom_size[g], c, rng)
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, model.geom_quat[g])
            pts.append(p @ R.reshape(3, 3).T + model.geom_pos[g])
        if pts and len(pos):
            P = np.vstack(pts)
            d = np.linalg.norm(P[:, None, :] - pos[None, :, :], axis=2).min(axis=1)
            covered = float(np.mean(d <= COVER_RADIUS))
        else:
            covered = 0.0
        out.append(LinkCoverage(link, float(area), len(pos), covered))
    return out
