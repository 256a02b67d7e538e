"""``springskin robot check FILE``: everything springskin decided about a robot file, printed.

The joints (controlled, locked, mimic) with their limits and where each speed limit came from,
the frames and the chosen one, what was repaired or converted, the allowed-collision matrix
(computed as MoveIt's Setup Assistant does, :mod:`springskin.robot.collision`; ``--write``
saves it beside the file, where every later load reads it), the contacts at the reference
pose that the matrix does not allow, and the coverage of an automatic skin per link.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from rich import box
from rich.console import Console
from rich.table import Table

from springskin.robot.collision import Acm, acm_path, acm_toml, body_pairs, compute_acm
from springskin.robot.resolve import RobotFileWarning, RobotModel, choose_frame, resolve_robot
from springskin.robot.skin import LinkCoverage, skin_coverage
from springskin.robot.skin_source import moving_links, resolve_skin

__all__ = ["RobotCheck", "check_robot", "robot_check_command"]


@dataclass(frozen=True)
class RobotCheck:
    """What ``springskin robot check`` found.

    Attributes:
        robot: the resolved robot.
        acm: the allowed-collision matrix computed now.
        contacts: link pairs in contact at the reference pose that the matrix does not allow.
        coverage: the automatic skin's coverage per moving link.
        written: the matrix file written (None without ``--write``).
    """

    robot: RobotModel
    acm: Acm
    contacts: tuple[tuple[str, str], ...]
    coverage: tuple[LinkCoverage, ...]
    written: Path | None


def _contacts(rm: RobotModel, acm: Acm) -> tuple[tuple[str, str], ...]:
    """Pairs in contact at the reference pose (q = 0 clipped into the limits), not allowed."""
    spec = rm.spec()
    for b1, b2 in body_pairs(rm.model, acm.allowed):
        spec.add_exclude(bodyname1=b1, bodyname2=b2)
    m = spec.compile()
    d = mujoco.MjData(m)
    q = np.clip(np.zeros(rm.n), rm.info.q_min, rm.info.q_max)
    d.qpos[:] = rm.full_q(q)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    out = set()
    for c in range(d.ncon):
        if d.contact.dist[c] <= 0:
            b1 = m.body(int(m.geom_bodyid[d.contact.geom[c, 0]])).name
            b2 = m.body(int(m.geom_bodyid[d.contact.geom[c, 1]])).name
            out.add(tuple(sorted((b1, b2))))
    return tuple(sorted(out))


def check_robot(
    robot: str | Path,
    *,
    packages: Mapping[str, str] | None = None,
    joints: Sequence[str] | None = None,
    locked: Mapping[str, float] | None = None,
    base: str = "fixed",
    samples: int = 1000,
    seed: int = 0,
    skin: str = "auto:24",
    write: bool = False,
) -> RobotCheck:
    """Resolve a robot, compute its allowed-collision matrix and its skin's coverage.

    Args:
        robot: a shipped name or an MJCF/URDF file.
        packages: ROS package name -> folder.
        joints: the joints to drive (the others locked).
        locked: joint -> position of joints not driven [m, rad].
        base: ``fixed`` or ``planar``.
        samples: poses drawn for the matrix.
        seed: their seed.
        skin: the skin whose coverage is shown (``auto:N`` or any skin source).
        write: save the matrix beside the robot file (``FILE.acm.toml``).
    """
    with warnings.catch_warnings():  # everything they say is in the notes, printed below
        warnings.simplefilter("ignore", RobotFileWarning)
        rm = resolve_robot(
            robot, packages=packages, joints=joints, locked=locked, base=base, acm=None
        )
    acm = compute_acm(
        rm.model,
        samples,
        seed,
        full_q=None if rm.coupling is None else rm.full_q,
        q_min=rm.info.q_min,
        q_max=rm.info.q_max,
    )
    written = None
    if write and rm.source is not None and not rm.shipped:
        written = acm_path(rm.source)
        source = rm.source.name
        written.write_text(acm_toml(acm, source))
    links = moving_links(rm.model, rm.info.link_names) or rm.info.link_names
    sk = resolve_skin(skin, rm.model, rm.info.link_names)
    cov = tuple(skin_coverage(rm.model, sk, links))
    return RobotCheck(rm, acm, _contacts(rm, acm), cov, written)


def _table(title: str, cols: Sequence[str]) -> Table:
    t = Table(title=title, box=box.SIMPLE_HEAD, header_style="bold", show_edge=False)
    for c in cols:
        t.add_column(c)
    return t


def robot_check_command(console: Console, **kw: object) -> RobotCheck:
    """Print :func:`check_robot`'s findings (the arguments are :func:`check_robot`'s)."""
    chk = check_robot(**kw)  # type: ignore[arg-type]
    rm = chk.robot
    m, info, choice = rm.model, rm.info, rm.joints
    jt = _table(f"{rm.name}: {info.n} controlled joints", ["joint", "", "limits", "speed", "from"])
    units = {"hinge": ("rad", "rad/s"), "slide": ("m", "m/s")}
    for j, nm in enumerate(info.joint_names):
        u, v = units[info.joint_types[j]]
        lo, hi = info.q_min[j], info.q_max[j]
        lim = f"[{lo:.3g}, {hi:.3g}] {u}" if np.isfinite(lo) or np.isfinite(hi) else "none"
        speed = f"{rm.qdot_max[j]:.3g} {v}"
        jt.add_row(nm, "controlled", lim, speed, rm.qdot_source[j])
    if choice is not None:
        for nm, (lead, c0, c1) in choice.mimic.items():
            jt.add_row(nm, f"mimic of {lead}", f"q = {c0:g} + {c1:g} q_{lead}", "-", "")
        for nm, val in choice.locked.items():
            jt.add_row(nm, "locked", f"at {val:g}", "-", "")
    console.print(jt)
    ee, candidates, why = choose_frame(m)
    nsite = sum(1 for i in range(m.nsite) if m.site(i).name)
    console.print(
        f"frames: {nsite} sites, {m.nbody - 1} bodies; controlled frame {info.ee_site!r}"
        + (f", chosen {why}" if ee == info.ee_site else "")
        + (f"; candidates: {', '.join(candidates)}" if len(candidates) > 1 else "")
        + f"; base frame {info.base_site!r}",
        highlight=False,
    )
    repairs = [n for n in rm.notes if "repaired" in n or "converted" in n or "planar" in n]
    for line in repairs:
        console.print(f"repaired: {line}", highlight=False)
    if rm.file is not None and rm.file.packages:
        for name, root in rm.file.packages.items():
            console.print(f"package {name}: {root}", highlight=False)
    counts = ", ".join(
        f"{chk.acm.count(r)} {r}" for r in ("adjacent", "default", "always", "never")
    )
    console.print(
        f"allowed-collision matrix over {chk.acm.samples} poses: {counts} "
        f"({len(chk.acm.allowed)} allowed; never pairs stay checked)",
        highlight=False,
    )
    at = _table("allowed pairs", ["link", "link", "why"])
    for (a, b), why in chk.acm.pairs.items():
        if why != "never":
            at.add_row(a, b, why)
    console.print(at)
    if chk.contacts:
        console.print(
            "in contact at the reference pose and not allowed: "
            + ", ".join(f"{a}-{b}" for a, b in chk.contacts),
            highlight=False,
        )
    else:
        console.print("no contact at the reference pose beyond the allowed pairs")
    ct = _table(f"skin {kw.get('skin', 'auto:24')}", ["link", "area [m²]", "sensors", "covered"])
    for c in chk.coverage:
        ct.add_row(c.link, f"{c.area:.4f}", str(c.sensors), f"{100 * c.covered:.0f} %")
    console.print(ct)
    if chk.written is not None:
        console.print(f"wrote {chk.written} (read by every load of {rm.source.name})")
    elif rm.source is not None and not rm.shipped:
        console.print(f"--write saves the matrix as {acm_path(rm.source).name} beside the file")
    return chk
