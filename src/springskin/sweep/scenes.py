"""The sweep's scenes: the scene seed of each, what the sweep records of it, its TOML file.

The scenes themselves come from :mod:`springskin.scenes.random_scenes` (one seed, one scene);
which of them are feasible says :mod:`springskin.scenes.feasibility`.
"""

from __future__ import annotations

from typing import Any

from springskin.errors import SpringskinError
from springskin.scenes.feasibility import scenario_feasibility
from springskin.scenes.random_scenes import generate_scene
from springskin.sim.scenario import Scenario

__all__ = ["SCENE_STRIDE", "scene_info", "scene_seed", "scene_toml"]

#: Scene seeds of one sweep are ``seed * SCENE_STRIDE + index``.
SCENE_STRIDE = 100_000


def scene_seed(sweep_seed: int, index: int) -> int:
    """The seed of scene ``index`` of a sweep with seed ``sweep_seed``.

    Raises:
        SpringskinError: a negative seed, or an index outside [0, :data:`SCENE_STRIDE`).
    """
    if sweep_seed < 0:
        raise SpringskinError(f"the sweep seed must be >= 0, got {sweep_seed}")
    if not 0 <= index < SCENE_STRIDE:
        raise SpringskinError(f"a sweep holds at most {SCENE_STRIDE} scenes, got index {index}")
    return sweep_seed * SCENE_STRIDE + index


def scene_info(
    seed: int, scn: Scenario | None = None, sensor_model: str = "ideal"
) -> dict[str, Any]:
    """What the sweep records about a scene: seed, kind, noise, obstacles, feasibility.

    ``sensor_model``: the sensor model the sweep runs the scene with, for the feasibility
    rule (:func:`springskin.scenes.feasibility.scenario_feasibility`).
    """
    scn = generate_scene(seed) if scn is None else scn
    kind = "base" if scn.robot[0].task == "planar" else "arm"
    sm = scn.sensor_model
    return {
        "seed": seed,
        "kind": kind,
        "noisy": bool(sm.noise_std > 0 or sm.dropout > 0),
        "noise_std_m": sm.noise_std,
        "dropout": sm.dropout,
        "duration_s": scn.duration,
        "steps": scn.steps,
        "obstacles": len(scn.obstacle),
        "moving_obstacles": sum(1 for o in scn.obstacle if o.motion is not None),
        **scenario_feasibility(scn, sensor_model).as_dict(),
    }


# -- TOML --------------------------------------------------------------------------------------
def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write a {type(v).__name__} to TOML")


def _inline(v: Any) -> bool:
    """Scalars, lists of scalars or lists, and small flat dicts are written inline."""
    if isinstance(v, dict):
        return bool(v) and len(v) <= 4 and not any(isinstance(x, dict | list) for x in v.values())
    if isinstance(v, list):
        return not any(isinstance(x, dict) for x in v)
    return True


def _toml_table(data: dict[str, Any], prefix: str, out: list[str]) -> None:
    for k, v in data.items():
        if _inline(v):
            out.append(f"{k} = {_toml_value(v)}")
    for k, v in data.items():
        if _inline(v):
            continue
        name = f"{prefix}{k}"
        if isinstance(v, dict):
            out.append(f"\n[{name}]")
            _toml_table(v, f"{name}.", out)
        else:
            for item in v:
                out.append(f"\n[[{name}]]")
                _toml_table(item, f"{name}.", out)


def scene_toml(data: dict[str, Any]) -> str:
    """A scenario dict (as :func:`generate_scene_data` makes it) as a TOML scenario file."""
    out = [f"# springskin sweep scene {data.get('seed', '?')}: {data.get('story', '')}"]
    _toml_table(data, "", out)
    return "\n".join(out) + "\n"
