"""The allowed-collision matrix: link pairs that touch by construction, as MoveIt computes it.

A robot file's links often touch where they are joined (a link and its grandchild at an
elbow, a gripper's fingers and its palm); counting those as self-collisions, or letting a
sensor see them, is wrong. :func:`compute_acm` finds them as MoveIt's Setup Assistant does,
for the *rigid groups* of the robot (a jointed body with the fixed links welded to it):

- ``adjacent``: one group is the parent of the other (MuJoCo never collides these);
- ``default``: the two are in contact at the model's reference pose (q = 0, locked joints at
  their positions);
- ``always``: in contact in at least :data:`ALWAYS_FRACTION` of N poses drawn uniformly within
  the joint limits (``[-pi, pi]`` for an unlimited hinge, 0 for an unlimited slide);
- ``never``: in contact in none of them.

The first three are *allowed*: excluded from MuJoCo's contacts (so from the self-collision
accounting) and from self-sensing. ``never`` pairs are listed for information only: MoveIt
disables them to plan faster, but a pair the samples missed can still really collide (an arm
folded into its torso), and springskin counts contacts, so they stay checked.

The matrix is saved beside the robot file as ``FILE.acm.toml`` (:func:`acm_path`,
``springskin robot check FILE --write``), which :func:`springskin.robot.resolve.resolve_robot`
reads when it is there.
"""

from __future__ import annotations

import copy
import tomllib
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from springskin.errors import InvalidFile

__all__ = [
    "ALLOWED",
    "ALWAYS_FRACTION",
    "Acm",
    "acm_path",
    "acm_toml",
    "body_pairs",
    "compute_acm",
    "group_names",
    "groups",
    "read_acm",
]

#: Fraction of the sampled poses in contact above which a pair is ``always`` in contact.
ALWAYS_FRACTION = 0.95
#: The reasons that make a pair allowed (excluded from contacts and self-sensing).
ALLOWED = ("adjacent", "default", "always")


@dataclass(frozen=True)
class Acm:
    """An allowed-collision matrix.

    Attributes:
        pairs: ``(link_a, link_b) -> reason`` (``adjacent``, ``default``, ``always``,
            ``never``), links named by the jointed body of their rigid group.
        samples: the number of poses drawn.
        seed: their seed.
    """

    pairs: dict[tuple[str, str], str]
    samples: int
    seed: int

    @property
    def allowed(self) -> tuple[tuple[str, str], ...]:
        """The pairs excluded from contacts and self-sensing."""
        return tuple(p for p, why in self.pairs.items() if why in ALLOWED)

    def count(self, reason: str) -> int:
        """How many pairs have that reason."""
        return sum(1 for why in self.pairs.values() if why == reason)


def acm_path(robot_file: Path) -> Path:
    """Where a robot file's matrix is kept: beside it, ``FILE.acm.toml``."""
    return robot_file.with_name(robot_file.name + ".acm.toml")


def groups(m: mujoco.MjModel) -> dict[int, list[int]]:
    """Rigid group (weld body id) -> its collidable geoms, for groups that have some."""
    out: dict[int, list[int]] = {}
    for g in range(m.ngeom):
        if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
            continue
        out.setdefault(int(m.body_weldid[m.geom_bodyid[g]]), []).append(g)
    return out


def _contacts(m: mujoco.MjModel, d: mujoco.MjData) -> set[tuple[int, int]]:
    mujoco.mj_kinematics(m, d)
    mujoco.mj_collision(m, d)
    out = set()
    for c in range(d.ncon):
        if d.contact.dist[c] > 0:
            continue
        w1 = int(m.body_weldid[m.geom_bodyid[d.contact.geom[c, 0]]])
        w2 = int(m.body_weldid[m.geom_bodyid[d.contact.geom[c, 1]]])
        if w1 != w2:
            out.add((min(w1, w2), max(w1, w2)))
    return out


def compute_acm(
    m: mujoco.MjModel,
    samples: int = 1000,
    seed: int = 0,
    full_q=None,  # noqa: ANN001 - a callable q -> qpos (mimic followers), identity when None
    q_min: np.ndarray | None = None,
    q_max: np.ndarray | None = None,
) -> Acm:
    """The allowed-collision matrix of a robot model (see the module).

    Args:
        m: the robot alone, compiled (its locked joints welded).
        samples: N, the poses drawn within the limits.
        seed: their seed.
        full_q: maps the controlled joints' q (n,) to the model's qpos (mimic followers);
            q is qpos when None.
        q_min: (n,) the controlled joints' lower limits [m, rad]; the model's when None.
        q_max: (n,) their upper limits [m, rad]; the model's when None.
    """
    m = _without_excludes(m)
    d = mujoco.MjData(m)
    grp = groups(m)
    ids = sorted(grp)
    pairs: dict[tuple[int, int], str] = {}
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            if int(m.body_weldid[m.body_parentid[b]]) == a or (
                int(m.body_weldid[m.body_parentid[a]]) == b
            ):
                pairs[(a, b)] = "adjacent"
    d.qpos[:] = m.qpos0
    for p in _contacts(m, d):
        pairs.setdefault(p, "default")
    n = m.nq if full_q is None else len(q_min)
    if q_min is None or q_max is None:
        lim = m.jnt_limited.astype(bool)
        q_min = np.where(lim, m.jnt_range[:, 0], np.where(m.jnt_type == 3, -np.pi, 0.0))
        q_max = np.where(lim, m.jnt_range[:, 1], np.where(m.jnt_type == 3, np.pi, 0.0))
    lo = np.where(np.isfinite(q_min), q_min, -np.pi)
    hi = np.where(np.isfinite(q_max), q_max, np.pi)
    rng = np.random.default_rng(seed)
    counts: dict[tuple[int, int], int] = {}
    for _ in range(samples):
        q = rng.uniform(lo, hi) if n else np.zeros(0)
        d.qpos[:] = q if full_q is None else full_q(q)
        for p in _contacts(m, d):
            counts[p] = counts.get(p, 0) + 1
    for i, a in enumerate(ids):
        for b in ids[i + 1 :]:
            if (a, b) in pairs:
                continue
            c = counts.get((a, b), 0)
            if samples and c >= ALWAYS_FRACTION * samples:
                pairs[(a, b)] = "always"
            elif c == 0:
                pairs[(a, b)] = "never"
    label = group_names(m)
    named = {(label[a], label[b]): why for (a, b), why in sorted(pairs.items())}
    return Acm(named, samples, seed)


def group_names(m: mujoco.MjModel) -> dict[int, str]:
    """Rigid group -> its name: the jointed body's, or the fixed base's first body with geoms.

    Never the world itself, which a simulated world shares with its obstacles.
    """
    out = {}
    for w, gs in groups(m).items():
        if w != 0:
            out[w] = m.body(w).name
        else:
            bodies = sorted({int(m.geom_bodyid[g]) for g in gs})
            out[w] = m.body(bodies[0]).name
    return out


def body_pairs(
    m: mujoco.MjModel, pairs: tuple[tuple[str, str], ...]
) -> tuple[tuple[str, str], ...]:
    """The body pairs to exclude for the link pairs of a matrix.

    Every body with collidable geoms of one link's rigid group against every such body of the
    other's (MuJoCo excludes bodies, not rigid groups; the world body is never excluded).
    """
    grp = groups(m)
    members = {
        w: sorted({int(m.geom_bodyid[g]) for g in gs if m.geom_bodyid[g] != 0})
        for w, gs in grp.items()
    }
    out = []
    for a, b in pairs:
        wa = int(m.body_weldid[m.body(a).id])
        wb = int(m.body_weldid[m.body(b).id])
        for x in members.get(wa, []):
            for y in members.get(wb, []):
                out.append((m.body(x).name, m.body(y).name))
    return tuple(out)


def _without_excludes(m: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of the model that collides every pair (an earlier matrix's exclusions undone)."""
    if m.nexclude == 0:
        return m
    m2 = copy.copy(m)
    m2.exclude_signature[:] = -1
    return m2


def acm_toml(acm: Acm, robot_file: str) -> str:
    """The matrix as the TOML file :func:`read_acm` reads."""
    lines = [
        f"# Allowed-collision matrix of {robot_file}, written by",
        f"# springskin robot check {robot_file} --write",
        "# adjacent, default and always pairs are excluded from contacts and self-sensing;",
        "# never pairs are listed for information and stay checked.",
        f"samples = {acm.samples}",
        f"seed = {acm.seed}",
        "",
    ]
    for (a, b), why in acm.pairs.items():
        lines += ["[[pair]]", f'links = ["{a}", "{b}"]', f'reason = "{why}"', ""]
    return "\n".join(lines)


def read_acm(path: Path, m: mujoco.MjModel) -> tuple[tuple[str, str], ...]:
    """The allowed pairs of a matrix file, checked against the robot's bodies.

    Raises:
        InvalidFile: malformed TOML, a pair that is not two body names of the robot, or an
            unknown reason (names the file and ``pair[i]``).
    """
    try:
        data = tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as err:
        raise InvalidFile(path, "(toml)", f"expected an allowed-collision matrix: {err}") from None
    bodies = {m.body(b).name for b in range(m.nbody)}
    out = []
    for i, pair in enumerate(data.get("pair", [])):
        links = pair.get("links") if isinstance(pair, dict) else None
        if not (isinstance(links, list) and len(links) == 2 and set(links) <= bodies):
            raise InvalidFile(
                path, f"pair[{i}].links", f"expected two links of the robot, got {links!r}"
            )
        why = pair.get("reason", "")
        if why not in (*ALLOWED, "never"):
            raise InvalidFile(
                path, f"pair[{i}].reason", f"expected one of {(*ALLOWED, 'never')}, got {why!r}"
            )
        if why in ALLOWED:
            out.append((str(links[0]), str(links[1])))
    return tuple(out)
