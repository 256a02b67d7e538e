"""The skin file's schema (pydantic): :class:`SensorSpec`, :class:`SkinFile`, their errors.

The file-loading layer: a skin TOML (and a scenario, whose errors are formatted by the same
:func:`schema_problems`) is validated here, with messages that name the field, its unit and
the closest valid name. It needs ``pydantic`` (the ``sim`` extra); the skin itself
(:class:`springskin.robot.skin.Skin` of :class:`springskin.robot.skin.Sensor`) does not, and
:func:`springskin.robot.skin.parse_skin` checks a file without it when pydantic is absent.
"""

from __future__ import annotations

import math
import re
import types
import typing
from collections.abc import Sequence
from typing import Any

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

from springskin.errors import InvalidFile, closest, did_you_mean, file_error

__all__ = [
    "SensorSpec",
    "SkinFile",
    "fields_at",
    "schema_problems",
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
