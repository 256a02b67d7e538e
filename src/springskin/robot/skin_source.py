"""Where a robot's skin comes from: a preset, a TOML file, or an automatic layout.

``auto:N`` spreads N sensors evenly over the collision geometry of the robot's moving links
(:func:`springskin.robot.skin.auto_layout`; links welded to the world are left bare, since
their sensors could not move away from anything); ``auto`` alone lays out
:data:`AUTO_DEFAULT_N`. With a time-of-flight sensor model (``zones``) the N sensors
are placed and tilted instead so that their zones see as much of the links' threshold shells
as they can, at the model's reference pose (:func:`springskin.robot.coverage.tof_layout`).
The springs of an automatic skin start at :data:`AUTO_SPRINGS` and are usually set with
:class:`springskin.control.params.Springs` or a scenario's ``skin_params``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import mujoco

from springskin.errors import InvalidName, InvalidParameter
from springskin.robot.skin import PRESET_NAMES, Skin, auto_layout, load_skin, preset

if TYPE_CHECKING:
    from springskin.robot.coverage import ZoneModel

__all__ = [
    "AUTO_DEFAULT_N",
    "AUTO_SPRINGS",
    "moving_links",
    "parse_auto",
    "resolve_skin",
    "skin_toml",
]

#: Sensors of ``skin = "auto"`` without a count.
AUTO_DEFAULT_N = 24
#: Springs of an automatic skin [m]: r_k, f, f_s.
AUTO_SPRINGS = {"rest_length": 0.3, "threshold": 0.15, "range": 0.5}


def moving_links(model: mujoco.MjModel, links: tuple[str, ...]) -> tuple[str, ...]:
    """The links (bodies with geometry) that some joint moves."""
    out = []
    for link in links:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, link)
        if bid > 0 and model.body_weldid[bid] != 0:
            out.append(link)
    return tuple(out)


def parse_auto(spec: str) -> int | None:
    """The sensor count of ``auto`` / ``auto:N``, None if ``spec`` is not automatic.

    Raises:
        InvalidParameter: ``auto:`` followed by anything but an integer >= 1.
    """
    if spec == "auto":
        return AUTO_DEFAULT_N
    if not spec.startswith("auto:"):
        return None
    tail = spec[5:]
    if not tail.isdigit() or int(tail) < 1:
        raise InvalidParameter("skin", f"'auto:N' with N an integer >= 1, got {spec!r}")
    return int(tail)


def resolve_skin(
    spec: Skin | str | Path,
    model: mujoco.MjModel,
    links: tuple[str, ...],
    *,
    base_dir: Path | None = None,
    seed: int = 0,
    zones: ZoneModel | None = None,
) -> Skin:
    """A skin for the robot of ``model``.

    Args:
        spec: a :class:`Skin`; a preset name (``base8``, ...); a TOML path (relative to
            ``base_dir``); or ``auto`` / ``auto:N``.
        model: the robot alone, compiled.
        links: the robot's links with geometry (:attr:`springskin.robot.model.RobotInfo.
            link_names`); a sensor's link must be one of them.
        base_dir: folder a relative skin path is resolved against.
        seed: the automatic layout's seed.
        zones: a time-of-flight model (:class:`springskin.sensing.tof.ToFSpec`) that
            ``auto:N`` is laid out for; None: spread evenly.

    Raises:
        InvalidName: not a preset, not a file, not ``auto``; or a sensor's link is unknown.
        InvalidFile: the skin file is malformed.
        InvalidParameter: a malformed ``auto:N``.
    """
    if isinstance(spec, Skin):
        unknown = sorted(set(spec.links) - set(links))
        if unknown:
            raise InvalidName("link", unknown[0], links)
        return spec
    text = str(spec)
    n = parse_auto(text)
    if n is not None:
        moving = moving_links(model, links) or links
        if zones is not None:
            from springskin.robot.coverage import tof_layout

            return tof_layout(
                model, moving, n, zones, seed=seed, name=f"auto{n}", spacing=0.02,
                **AUTO_SPRINGS,
            )  # fmt: skip
        return auto_layout(model, moving, n, seed=seed, **AUTO_SPRINGS)
    if text in PRESET_NAMES:
        return preset(text, links)
    p = Path(text)
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    if not p.is_file():
        raise InvalidName("skin preset or file", text, PRESET_NAMES + ("auto:N",))
    return load_skin(p, links)


def _num(v: float) -> str:
    return repr(float(round(v, 6)))


def skin_toml(skin: Skin, *, comment: str = "") -> str:
    """A skin as the TOML that :func:`springskin.robot.skin.load_skin` reads back.

    Args:
        skin: the skin.
        comment: a first comment line (where the skin came from).
    """
    lines = [f"# {comment}"] if comment else []
    lines.append(f"name = {skin.name!r}".replace("'", '"'))
    for s in skin.sensors:
        lines += [
            "",
            "[[sensor]]",
            f'name = "{s.name}"',
            f'link = "{s.link}"',
            "position = [" + ", ".join(_num(v) for v in s.position) + "]",
            "normal = [" + ", ".join(_num(v) for v in s.normal) + "]",
            f"rest_length = {_num(s.rest_length)}",
            f"threshold = {_num(s.threshold)}",
            f"range = {_num(s.range)}",
        ]
        if not s.enabled:
            lines.append("enabled = false")
    return "\n".join(lines) + "\n"
