"""The scenario file reference (``docs/scenarios.md``) and JSON Schemas, from the models.

Everything here is generated from the pydantic models of :mod:`springskin.sim.scenario` and
:mod:`springskin.robot.skin` (their field types, defaults, bounds and descriptions), from the
robot model (joint order and limits) and from the controller registry, so the reference cannot
drift from what the loader accepts: ``tests/sim/test_reference.py`` compares
``docs/scenarios.md`` with :func:`scenario_reference`. Regenerate it with::

    springskin schema --markdown > docs/scenarios.md
"""

from __future__ import annotations

import json
import math
import types
import typing
from typing import Any, Literal

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

__all__ = ["scenario_reference", "json_schema", "SCHEMAS", "field_rows"]

#: The files ``springskin schema`` describes: name -> what it is.
SCHEMAS = {"scenario": "a scenario TOML file", "skin": "a sensor-skin TOML file"}


def _models() -> dict[str, type[BaseModel]]:
    from springskin.robot.skin import SkinFile
    from springskin.sim.scenario import Scenario

    return {"scenario": Scenario, "skin": SkinFile}


def json_schema(which: str = "scenario") -> dict[str, Any]:
    """The JSON Schema of a scenario or skin file (for editors that validate TOML).

    Raises:
        InvalidName: ``which`` is not one of :data:`SCHEMAS`.
    """
    from springskin.errors import InvalidName

    models = _models()
    if which not in models:
        raise InvalidName("schema", which, models)
    schema = models[which].model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = f"springskin {which} file"
    return schema


def _type_name(ann: Any) -> str:
    """A field's type in words, e.g. ``[x, y, z] numbers`` or ``"sphere" | "box"``."""
    origin = typing.get_origin(ann)
    args = typing.get_args(ann)
    if ann is type(None):
        return "none"
    if origin is Literal:
        return " \\| ".join(f'"{a}"' for a in args)
    if origin in (typing.Union, types.UnionType):
        parts = [_type_name(a) for a in args if a is not type(None)]
        return " \\| ".join(parts) + (" (optional)" if type(None) in args else "")
    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return "table"
    if origin is tuple:
        if all(a in (float, int) for a in args):
            return f"{len(args)} numbers"
        return f"{len(args)} values"
    if origin is list:
        inner = _type_name(args[0]) if args else "value"
        if args and isinstance(args[0], type) and issubclass(args[0], BaseModel):
            return "array of tables"
        return f"list of {inner}"
    if origin is dict:
        return f"table of {_type_name(args[1])}" if len(args) == 2 else "table"
    names = {str: "string", float: "number", int: "integer", bool: "boolean"}
    return names.get(ann, getattr(ann, "__name__", str(ann)))


def _toml(value: Any) -> str:
    """A default value as TOML would write it."""
    if isinstance(value, BaseModel):
        return "(see below)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    if value is None:
        return "(none)"
    return str(value)


def _bounds(info: Any) -> str:
    out = []
    for meta in info.metadata:
        for attr, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
            v = getattr(meta, attr, None)
            if v is not None:
                out.append(f"{sym} {v}")
        for attr, word in (("min_length", "at least"), ("max_length", "at most")):
            v = getattr(meta, attr, None)
            if v is None:
                continue
            if info.annotation is str:
                out.append("not empty" if attr == "min_length" and v == 1 else f"{word} {v} chars")
            else:
                out.append(f"{word} {v} item(s)")
    return ", ".join(out)


def field_rows(model: type[BaseModel]) -> list[tuple[str, str, str, str]]:
    """``(field, type, default, meaning)`` for every field of a model."""
    rows = []
    for name, info in model.model_fields.items():
        if info.default is not PydanticUndefined:
            default = _toml(info.default)
        elif info.default_factory is not None:
            default = _toml(info.default_factory())  # type: ignore[call-arg]
        else:
            default = "**required**"
        meaning = info.description or ""
        bounds = _bounds(info)
        if bounds:
            meaning += f" ({bounds})" if meaning else bounds
        rows.append((f"`{name}`", _type_name(info.annotation), default, meaning))
    return rows


def _table(model: type[BaseModel]) -> str:
    lines = ["| field | type | default | meaning |", "|---|---|---|---|"]
    for row in field_rows(model):
        lines.append("| " + " | ".join(c.replace("\n", " ") for c in row) + " |")
    return "\n".join(lines)


def _doc(model: type[BaseModel]) -> str:
    """The model's docstring, its paragraphs kept and each one on a line."""
    paragraphs = (model.__doc__ or "").strip().split("\n\n")
    return "\n\n".join(" ".join(ln.strip() for ln in p.splitlines()) for p in paragraphs)


def _joints() -> str:
    from springskin.robot.model import DEFAULT_QDOT_MAX, robot_info

    info = robot_info("youbot")
    lines = [
        "| index | joint | type | lower | upper | default speed limit |",
        "|---|---|---|---|---|---|",
    ]
    for j, (nm, kind) in enumerate(zip(info.joint_names, info.joint_types, strict=True)):
        lo, hi = float(info.q_min[j]), float(info.q_max[j])
        unit, sunit = ("m", "m/s") if kind == "slide" else ("rad", "rad/s")

        def lim(v: float, unit: str = unit, kind: str = kind) -> str:
            if not math.isfinite(v):
                return "none"
            deg = f" ({math.degrees(v):.1f}°)" if kind == "hinge" else ""
            return f"{v:.4f} {unit}{deg}"

        speed = DEFAULT_QDOT_MAX["youbot"][j]
        lines.append(f"| {j} | `{nm}` | {kind} | {lim(lo)} | {lim(hi)} | {speed} {sunit} |")
    return "\n".join(lines)


def _controllers() -> str:
    from springskin.control.registry import APF_PARAMETERS, COMMON_KEYS, NSB_PARAMETERS
    from springskin.peers import QP_DAMPER_PARAMETERS

    common = ", ".join(f"`{k}`" for k in COMMON_KEYS)
    rows = [
        ("`nsb-linear`", "linear task combination over ±`eps` around f_k", NSB_PARAMETERS),
        ("`nsb-arctan`", "arctan task combination of steepness `K`", NSB_PARAMETERS),
        ("`nsb-crisp`", "the thesis's crisp supervisor (λ jumps at f_k)", NSB_PARAMETERS),
        ("`apf`", "Khatib's artificial potential field", APF_PARAMETERS),
        ("`qp-damper`", "velocity-damper QP (mink, NEO)", QP_DAMPER_PARAMETERS),
    ]
    lines = [
        f"Every controller accepts {common}; the others are its own. A key a controller does "
        "not know is an error that lists the valid ones. `jit` is not a parameter: it says "
        "how to run, not what the law is (`SPRINGSKIN_NO_JIT=1` for the numpy reference; "
        "`SkinController(..., jit=...)` in Python).",
        "",
        "| controller | what it is | its own parameters |",
        "|---|---|---|",
    ]
    for name, what, keys in rows:
        lines.append(f"| {name} | {what} | {', '.join(f'`{k}`' for k in keys)} |")
    return "\n".join(lines)


_SIZES = """\
| `type` | `size` | meaning | example |
|---|---|---|---|
| `sphere` | [r] | radius | `size = [0.15]`: a ball 0.30 m across |
| `box` | [hx, hy, hz] | half-extents along its x, y, z | `size = [0.2, 0.1, 0.3]`: 0.4 × 0.2 × 0.6 m |
| `cylinder` | [r, h] | radius, half-length along its z | `size = [0.1, 0.5]`: 1 m tall |
| `capsule` | [r, h] | radius, half-length of the segment between the caps | `size = [0.05, 0.2]`: 0.5 m long overall |
| `plane` | [hx, hy] | half-extents drawn; for sensing and contacts an infinite half-space z < 0 in its frame | a wall: `euler = [90, 0, 0]` |

`pos` is the centre (for a box standing on the floor: z = hz). Rotations (`euler`, x-y-z
angles in degrees) turn the local axes above."""  # noqa: E501

_EXAMPLE = """\
```toml
name = "my-scene"
story = "The base drives past a ball."
duration = 12.0          # [s]
t_s = 0.01               # control period [s]
mode = "kinematic"       # or "dynamic" (the default)

[[robot]]
skin = "base8"
initial_q = [0, 0, 0, 0, 1.4, 1.0, 0.5, 0]   # base x, y, yaw, then the arm (stowed)
controller = "nsb-linear"
task = "planar"
params = { gamma_o = 1.0, gamma_g = 2.0, eps = 0.08 }

[robot.path]
points = [[0, 0], [2.5, 0]]   # the base centre, [x, y] in metres
speed = 0.25                  # [m/s]

[[obstacle]]
name = "ball"
type = "sphere"
size = [0.15]                 # radius [m]
pos = [1.2, 0.3, 0.15]        # centre [m]; resting on the floor
rgba = [0.85, 0.2, 0.2, 1.0]
```

`springskin new NAME --template base|arm|two-robots` writes a commented, runnable file like
this one."""


def scenario_reference() -> str:
    """The whole reference as Markdown (the content of ``docs/scenarios.md``)."""
    from springskin.robot.skin import SensorSpec, SkinFile
    from springskin.sim.scenario import (
        CompareSpec,
        FaultSpec,
        HealthSpec,
        LimitsSpec,
        MemorySpec,
        MotionSpec,
        ObstacleSpec,
        PathSpec,
        RobotSpec,
        Scenario,
        SensorModelSpec,
        SensorSwitch,
        TableSpec,
    )

    sections: list[tuple[str, type[BaseModel], str]] = [
        ("Top level", Scenario, ""),
        ("`[sensor_model]`", SensorModelSpec, ""),
        ("`[[sensor_model.faults]]`", FaultSpec, "See docs/reliability.md."),
        ("`[[robot]]`", RobotSpec, ""),
        ("`[robot.path]`", PathSpec, ""),
        ("`[robot.limits]`", LimitsSpec, ""),
        ("`[[robot.sensor_switch]]`", SensorSwitch, ""),
        ("`[robot.memory]`", MemorySpec, "See docs/memory.md."),
        ("`[robot.health]`", HealthSpec, "See docs/reliability.md."),
        ("`[[obstacle]]`", ObstacleSpec, "Sizes follow MuJoCo's conventions, below."),
        ("`[obstacle.motion]`", MotionSpec, ""),
        ("`[[table]]`", TableSpec, ""),
        ("`[compare]`", CompareSpec, ""),
    ]
    out = [
        "# Scenario files",
        "",
        "<!-- Generated by `springskin schema --markdown` from the models in "
        "src/springskin/sim/scenario.py; do not edit by hand (tests/sim/test_reference.py "
        "keeps it in sync). -->",
        "",
        "A scenario is a TOML file: the robots with their skins, controllers and paths, the "
        "obstacles, the simulated sensors. `springskin run FILE` validates it at load (every "
        "error at once, each with its field path) and refuses a start that is broken: an "
        "obstacle overlapping a robot, an `initial_q` outside the joint limits. All lengths "
        "are in metres, times in seconds, angles in the unit their name or description says. "
        "The world frame has z up and the floor at z = 0. `springskin schema` prints the "
        "JSON Schema of this format for editors; `springskin list` shows the shipped "
        "scenarios, the best examples.",
        "",
        "## Example",
        "",
        _EXAMPLE,
        "",
    ]
    for title, model, note in sections:
        out += [f"## {title}", "", _doc(model), ""]
        if note:
            out += [note, ""]
        out += [_table(model), ""]
        if model is ObstacleSpec:
            out += ["### Sizes of the primitives", "", _SIZES, ""]
    out += [
        "## Joints of the youBot (`initial_q`, `limits.qdot_max`)",
        "",
        "`initial_q` and `limits.qdot_max` list one value per joint in this order. A value "
        "outside the limits is refused at load unless `allow_outside_limits = true`.",
        "",
        _joints(),
        "",
        "## Controllers and their parameters (`controller`, `params`)",
        "",
        _controllers(),
        "",
        '## Skin files (`skin = "my_skin.toml"`)',
        "",
        _doc(SkinFile) or "A skin file lists the sensors, one `[[sensor]]` table each.",
        "",
        _table(SkinFile),
        "",
        "### `[[sensor]]`",
        "",
        _doc(SensorSpec),
        "",
        _table(SensorSpec),
        "",
    ]
    return "\n".join(out)
