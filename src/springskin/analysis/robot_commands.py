"""The robot commands of the command line: ``springskin model`` and ``springskin skin``.

Both work for any robot (a shipped name or an MJCF/URDF file): ``model`` prints the joints read
from the model and draws the robot with a skin; ``skin`` lays N sensors out automatically over
the moving links, writes the skin as TOML (readable by ``load_skin`` and usable as a scenario's
``skin``) and draws it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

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
    *,
    sensor_model: str | None = None,
    coverage: bool = False,
    skin: str | None = None,
    keep: str | None = None,
    q: str | None = None,
    shell: float | None = None,
    obstacle: float = 0.0,
    candidates: int = 600,
) -> tuple[Path, Path]:
    """Write an automatic skin of ``sensors`` sensors for ``robot`` and its picture.

    With a time-of-flight ``sensor_model`` the sensors are placed and tilted to maximise what
    their zones see (:func:`springskin.robot.coverage.tof_layout`, at ``q``, on the shells at
    ``shell`` or the threshold; ``keep``'s sensors stay and N more are added); without one
    they are spread evenly (:func:`springskin.robot.skin.auto_layout`). With ``coverage`` the
    zones' coverage per link is printed and its blind regions drawn; with ``skin`` that skin
    is measured and nothing is laid out.

    Returns:
        The TOML (or the skin measured) and the PNG written (default
        ``runs/skin/<robot>_auto<N>.toml``; the coverage figure ``..._coverage.png``).

    Raises:
        InvalidParameter: fewer than one sensor, ``--coverage``, ``--keep`` or ``--skin``
            without a time-of-flight ``--sensor-model``, ``--skin`` with ``--keep``.
    """
    from springskin.robot.coverage import tof_layout
    from springskin.sensing.tof import TOF_KINDS, tof_spec

    if sensors < 1:
        raise InvalidParameter("--sensors", f"an integer >= 1, got {sensors}")
    spec = None
    if sensor_model is not None and sensor_model != "ideal":
        if sensor_model not in TOF_KINDS:
            raise InvalidParameter(
                "--sensor-model", f"ideal or one of {', '.join(TOF_KINDS)}, got {sensor_model!r}"
            )
        spec = tof_spec(sensor_model)
    for flag, given in (("--coverage", coverage), ("--skin", skin), ("--keep", keep)):
        if given and spec is None:
            raise InvalidParameter(flag, "a time-of-flight --sensor-model (e.g. vl53l5cx-8x8)")
    if skin is not None and keep is not None:
        raise InvalidParameter("--keep", "no --skin: --skin measures a skin, --keep extends one")
    rm = resolve_robot(robot)
    links = moving_links(rm.model, rm.info.link_names) or rm.info.link_names
    qv = None if q is None else _parse_q(q, rm.info.n)
    qpos = None if qv is None else rm.full_q(qv)
    r, f, fs = springs
    source = robot if rm.shipped else Path(robot).name
    if skin is not None:
        sk = resolve_skin(skin, rm.model, rm.info.link_names)
        out = Path("runs/skin") / f"{rm.name}_{sk.name}.toml" if out is None else Path(out)
        png = out.with_name(out.stem + f"_{spec.kind}_coverage.png")  # type: ignore[union-attr]
        _print_coverage(console, rm, sk, spec, links, qpos, shell, obstacle, png)
        return out, png
    if spec is not None:
        kept = None if keep is None else resolve_skin(keep, rm.model, rm.info.link_names)
        total = sensors + (0 if kept is None else len(kept))
        sk = tof_layout(
            rm.model, links, sensors, spec, qpos=qpos, threshold=f if shell is None else shell,
            rest_length=r, range=fs, keep=kept, seed=seed, obstacle=obstacle, name=f"tof{total}",
            candidates=candidates,
        )  # fmt: skip
        default = f"{rm.name}_tof{total}.toml"
        words = [f"springskin skin {source} --sensors {sensors} --sensor-model {spec.kind}"]
        if keep is not None:
            words.append(f"--keep {keep}")
        if q is not None:
            words.append(f"--q {q}")
        words.append(f"--threshold {f:g} --rest-length {r:g} --range {fs:g}")
        if shell is not None:
            words.append(f"--shell {shell:g}")
        if obstacle:
            words.append(f"--obstacle {obstacle:g}")
        if candidates != 600:
            words.append(f"--candidates {candidates}")
        words.append(f"--seed {seed}")
        comment = " ".join(words)
    else:
        sk = auto_layout(rm.model, links, sensors, seed=seed, rest_length=r, threshold=f, range=fs)
        default = f"{rm.name}_auto{sensors}.toml"
        comment = f"springskin skin {source} --sensors {sensors} --seed {seed}"
    out = Path("runs/skin") / default if out is None else Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(skin_toml(sk, comment=comment))
    png = model_picture(rm, sk, qv, out=out.with_suffix(".png"))
    per = {link: sk.links.count(link) for link in dict.fromkeys(sk.links)}
    console.print(
        f"{rm.name}: {len(sk)} sensors on " + ", ".join(f"{k} ({v})" for k, v in per.items())
    )
    console.print(f"wrote {out} and {png}")
    if coverage and spec is not None:
        cov_png = out.with_name(out.stem + f"_{spec.kind}_coverage.png")
        _print_coverage(console, rm, sk, spec, links, qpos, f if shell is None else shell,
                        obstacle, cov_png)  # fmt: skip
    return out, png


def _print_coverage(
    console: Console,
    rm: Any,
    sk: Any,
    spec: Any,
    links: tuple[str, ...],
    qpos: np.ndarray | None,
    shell: float | None,
    obstacle: float,
    png: Path,
) -> None:
    """Print the zone coverage table of a skin and write its blind-region figure."""
    from springskin.analysis.coverage_picture import coverage_picture
    from springskin.robot.coverage import posed_data, zone_coverage

    cmap = zone_coverage(rm.model, sk, spec, links, qpos=qpos, threshold=shell, obstacle=obstacle)
    table = Table(
        title=f"{rm.name}, skin {sk.name} ({len(sk)} sensors), {spec.kind} zones: "
        "the threshold shells seen",
        box=box.SIMPLE_HEAD,
        header_style="bold",
    )
    for col in ("link", "f [m]", "sensors", "points", "seen", "widest blind [cm]"):
        table.add_column(col, justify="left" if col == "link" else "right")
    for row in cmap.per_link:
        width = "all" if not np.isfinite(row.blind_width) else f"{100 * row.blind_width:.1f}"
        table.add_row(
            row.link, f"{row.threshold:g}", str(row.sensors), str(row.points),
            f"{100 * row.seen:.1f} %", width,
        )  # fmt: skip
    console.print(table)
    worst = max(r.blind_width for r in cmap.per_link)
    console.print(
        f"widest blind region {'all' if not np.isfinite(worst) else f'{100 * worst:.1f} cm'}"
        + (
            f" (shell points nearer than {obstacle / 2:g} m to another link dropped)"
            if obstacle
            else ""
        ),
        highlight=False,
    )
    data = posed_data(rm.model, qpos)
    title = f"{rm.name}: skin {sk.name}, {spec.kind} zones, threshold shells"
    coverage_picture(rm.model, data, cmap, title=title, out=png)
    console.print(f"wrote {png}")
