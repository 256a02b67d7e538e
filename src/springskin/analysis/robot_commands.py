"""The robot commands of the command line: ``springskin model`` and ``springskin skin``.

Both work for any robot (a shipped name or an MJCF/URDF file): ``model`` prints the joints read
from the model and draws the robot with a skin; ``skin`` lays N sensors out automatically over
the moving links, writes the skin as TOML (readable by ``load_skin`` and usable as a scenario's
``skin``) and draws it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rich import box
from rich.console import Console
from rich.table import Table

from springskin.analysis.picture import joint_table, model_picture
from springskin.errors import InvalidParameter, SpringskinError
from springskin.robot.resolve import resolve_robot
from springskin.robot.skin import auto_layout
from springskin.robot.skin_source import moving_links, resolve_skin, skin_toml

__all__ = ["model_command", "skin_command"]


def _parse_q(q: str, n: int) -> np.ndarray:
    try:
        qv = np.array([float(v) for v in q.split(",")])
    except ValueError:
        raise SpringskinError(f"--q: expected {n} comma-separated numbers") from None
    if qv.shape != (n,):
        raise SpringskinError(f"--q: expected {n} values, got {qv.size}")
    return qv


def model_command(
    robot: str,
    skin: str | None,
    q: str | None,
    out: Path,
    console: Console,
    *,
    sensor_model: str | None = None,
) -> Path:
    """Print the joints of ``robot`` and write ``<out>/<robot>_<skin>[_<model>].png``.

    With a time-of-flight ``sensor_model`` the picture draws each sensor's zone cones.
    """
    rm = resolve_robot(robot)
    info = rm.info
    if skin is None:
        skin = "full17" if rm.name == "youbot" else "auto:24"
    sk = resolve_skin(skin, rm.model, info.link_names)
    qv = None if q is None else _parse_q(q, info.n)
    table = Table(
        title=f"{rm.name}: {info.n} joints (initial_q order)",
        box=box.SIMPLE_HEAD,
        header_style="bold",
        show_edge=False,
        pad_edge=False,
    )
    for col in ("joint", "type", "lower limit", "upper limit", "speed limit"):
        table.add_column(col, justify="left" if col in ("joint", "type") else "right")

    def limit(v: float, kind: str) -> str:
        if not np.isfinite(v):
            return "none"
        if kind == "hinge":
            return f"{np.radians(v):.3f} rad ({v:.1f}°)"
        return f"{v:.3f} m"

    for (name, kind, lo, hi), vmax in zip(joint_table(rm), rm.qdot_max, strict=True):
        speed = f"{vmax:.3g} rad/s" if kind == "hinge" else f"{vmax:.3g} m/s"
        table.add_row(name, kind, limit(lo, kind), limit(hi, kind), speed)
    console.print(table)
    console.print(f"controlled frame {info.ee_site!r}, base frame {info.base_site!r}")
    out.mkdir(parents=True, exist_ok=True)
    spec = None
    if sensor_model is not None and sensor_model != "ideal":
        from springskin.sensing.tof import tof_spec

        spec = tof_spec(sensor_model)
    suffix = "" if spec is None else f"_{spec.kind}"
    png = model_picture(rm, sk, qv, out=out / f"{rm.name}_{sk.name}{suffix}.png", tof=spec)
    console.print(f"skin {sk.name}: {len(sk)} sensors on {', '.join(sorted(set(sk.links)))}")
    console.print(f"wrote {png}")
    return png


def skin_command(
    robot: str,
    sensors: int,
    out: Path | None,
    seed: int,
    springs: tuple[float, float, float],
    console: Console,
) -> tuple[Path, Path]:
    """Write an automatic skin of ``sensors`` sensors for ``robot`` and its picture.

    Returns:
        The TOML and PNG written (default ``runs/skin/<robot>_auto<N>.toml``).

    Raises:
        InvalidParameter: fewer than one sensor.
    """
    if sensors < 1:
        raise InvalidParameter("--sensors", f"an integer >= 1, got {sensors}")
    rm = resolve_robot(robot)
    links = moving_links(rm.model, rm.info.link_names) or rm.info.link_names
    r, f, fs = springs
    sk = auto_layout(rm.model, links, sensors, seed=seed, rest_length=r, threshold=f, range=fs)
    out = Path("runs/skin") / f"{rm.name}_auto{sensors}.toml" if out is None else Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    source = robot if rm.shipped else Path(robot).name
    out.write_text(
        skin_toml(sk, comment=f"springskin skin {source} --sensors {sensors} --seed {seed}")
    )
    png = model_picture(rm, sk, out=out.with_suffix(".png"))
    per = {link: sk.links.count(link) for link in dict.fromkeys(sk.links)}
    console.print(
        f"{rm.name}: {sensors} sensors on " + ", ".join(f"{k} ({v})" for k, v in per.items())
    )
    console.print(f"wrote {out} and {png}")
    return out, png
