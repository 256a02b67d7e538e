"""Collision and clearance accounting: what touched what, and how close everything came.

Contacts are counted as collision events after every physics step: MuJoCo's contact list holds
every robot-obstacle pair within the contact band (:data:`springskin.sim.contacts.
CONTACT_MARGIN`, set on the obstacles by :func:`springskin.sim.contacts.near_contact_settings`)
with its distance; only pairs that touch (distance <= 0) are collisions, and a pair counts once
per contact, from the step it starts touching. The clearance between each robot's geometry and
everything else is exact: the nearest reported pair, robot-robot pairs within the band measured
with ``mj_geomDistance`` every tick, and, while nothing is that close, every
:data:`CLEARANCE_EVERY` ticks the exact minimum over all pairs (NaN in between). A robot's
self-clearance (its own collidable geom pairs) is measured exactly at the replay rate.
"""

from __future__ import annotations

import mujoco
import numpy as np

from springskin._jit import jit_enabled
from springskin.sim.contact_scan import contact_scanner
from springskin.sim.contacts import CONTACT_MARGIN as MARGIN
from springskin.sim.recorder import CollisionEvent
from springskin.sim.world import RobotInWorld, World

__all__ = ["CLEARANCE_EVERY", "CollisionEvent", "ContactAccounting"]

#: Ticks between exact clearance computations while nothing is within the contact margin.
CLEARANCE_EVERY = 50


class ContactAccounting:
    """Collision events and clearances of the robots of a world, step by step.

    Args:
        world: the compiled world.
        events: one list per robot that collision events are appended to.
    """

    def __init__(self, world: World, events: list[list[CollisionEvent]]) -> None:
        self.world = world
        self.events = events
        self.names = [rw.spec.name for rw in world.robots]
        m = world.model
        owner = np.full(m.ngeom, -1, int)
        for rw in self.world.robots:
            owner[rw.geoms] = rw.index
        self._owner = owner
        rb = m.geom_rbound
        plane = int(mujoco.mjtGeom.mjGEOM_PLANE)

        def pairs(rw: RobotInWorld, with_obstacles: bool) -> tuple[np.ndarray, ...]:
            others = [int(g) for o in self.world.robots if o is not rw for g in o.geoms]
            targets = np.array(
                (list(self.world.obstacle_geoms) if with_obstacles else []) + others, int
            )
            a = np.repeat(rw.geoms, len(targets))
            b = np.tile(targets, len(rw.geoms))
            return a, b, rb[a] + rb[b], m.geom_type[b] == plane

        # robot-robot pairs (checked every tick when close), and all pairs (sparse fallback)
        self._robot_pairs = [pairs(rw, False) for rw in self.world.robots]
        self._self_pairs = [_self_pairs(m, rw.geoms) for rw in self.world.robots]
        self._all_pairs = [pairs(rw, True) for rw in self.world.robots]
        self._touching: set[tuple[int, int]] = set()
        self._fromto = np.zeros(6)
        self._near = np.full(len(self.world.robots), np.inf)
        self._scan = contact_scanner()
        self._scan_compiled = jit_enabled()

    # -- per tick ----------------------------------------------------------------------------

    def warm(self) -> None:
        """Load the compiled contact scan (before the clock of a run starts)."""
        if self._scan_compiled:
            d = self.world.data
            self._scan(d.contact.geom[:0], d.contact.dist[:0], self._owner, self._near)

    @property
    def owner(self) -> np.ndarray:
        """(ngeom,) the robot index owning each world geom, -1 for the others."""
        return self._owner

    def after_step(self, t: float) -> None:
        """Account for the contacts of the physics step that ended at time t [s]."""
        if self.world.data.ncon:
            self.check_contacts(t)
        elif self._touching:
            self._touching = set()

    def self_clearance(self, i: int, out: list[np.ndarray]) -> None:
        """Write each robot's exact self-clearance now into ``out[robot][i]`` [m].

        Over the robot's own geom pairs that MuJoCo would collide (:func:`_self_pairs`); inf
        when it has none.
        """
        for r, sp in enumerate(self._self_pairs):
            out[r][i] = self.clearance_exact(sp)

    def tick_clearance(
        self, k: int, last: int, out: list[np.ndarray], at: int | None = None
    ) -> None:
        """Write each robot's clearance of tick k into ``out[i][at]`` and start the next tick.

        Args:
            k: the tick.
            last: the last tick of the run (always measured exactly).
            out: per robot, the clearance array [m].
            at: where in ``out`` (default k; a run without recording reuses a block's).
        """
        at = k if at is None else at
        for i in range(len(self.names)):
            near = self._near[i]
            if len(self._robot_pairs[i][0]):
                near = min(near, self.clearance_exact(self._robot_pairs[i], MARGIN))
            if near < np.inf:
                out[i][at] = near
            elif k % CLEARANCE_EVERY == 0 or k == last:
                out[i][at] = self.clearance_exact(self._all_pairs[i])
            else:
                out[i][at] = np.nan
            self._near[i] = np.inf

    def clearance_exact(self, pairs: tuple[np.ndarray, ...], within: float = np.inf) -> float:
        """Exact minimum distance over geom pairs [m] (inf if none is closer than ``within``).

        Pairs are visited in the order of a bounding-sphere lower bound and the search stops
        once no pair can be closer.
        """
        m, d = self.world.model, self.world.data
        a, b, rsum, plane = pairs
        if len(a) == 0:
            return np.inf
        centre = np.linalg.norm(d.geom_xpos[a] - d.geom_xpos[b], axis=1)
        lower = np.where(plane, -np.inf, centre - rsum)
        best = within
        for j in np.argsort(lower):
            if lower[j] >= best:
                break
            dist = mujoco.mj_geomDistance(m, d, int(a[j]), int(b[j]), 10.0, self._fromto)
            best = min(best, dist)
        return float(best) if best < within else np.inf

    def check_contacts(self, t: float) -> None:
        """Collision events and near distances from MuJoCo's contact list.

        Obstacle geoms carry the margin and gap of :func:`springskin.sim.contacts.
        near_contact_settings`: MuJoCo then reports every robot-obstacle pair closer than
        :data:`CONTACT_MARGIN` with its exact distance, and only pairs that touch
        (distance <= 0) produce contact forces.
        """
        d = self.world.data
        ncon = d.ncon
        if ncon == 0:
            if self._touching:
                self._touching = set()
            return
        contact = d.contact
        geom = contact.geom[:ncon]
        dist = contact.dist[:ncon]
        owner = self._owner
        hits = self._scan(geom, dist, owner, self._near)
        if len(hits) == 0:
            if self._touching:
                self._touching = set()
            return
        now: set[tuple[int, int]] = set()
        for c in hits:
            g1, g2 = int(geom[c, 0]), int(geom[c, 1])
            o1, o2 = int(owner[g1]), int(owner[g2])
            if o1 < 0:
                g1, g2, o1, o2 = g2, g1, o2, o1
            pair = (g1, g2)
            if pair in now:  # another contact point of a pair already counted in this step
                continue
            now.add(pair)
            if pair in self._touching:
                continue
            kind = "obstacle" if o2 < 0 else ("self" if o1 == o2 else "robot")
            ev = CollisionEvent(
                t, self.names[o1], kind, self.world.geom_name(g1), self.world.geom_name(g2)
            )
            self.events[o1].append(ev)
            if kind == "robot":
                self.events[o2].append(CollisionEvent(t, self.names[o2], kind, ev.geom2, ev.geom1))
        self._touching = now


def _self_pairs(m: mujoco.MjModel, geoms: np.ndarray) -> tuple[np.ndarray, ...]:
    """A robot's own geom pairs that MuJoCo would collide: what a self-collision can be.

    Pairs on one rigid body, on a parent and its child (MuJoCo's parent filter) or excluded by
    the model are left out, as are pairs whose contype and conaffinity bits never meet.
    """
    weld = m.body_weldid
    excluded = {int(sig) for sig in m.exclude_signature}
    a, b = [], []
    for i, g1 in enumerate(geoms):
        for g2 in geoms[i + 1 :]:
            w1, w2 = int(weld[m.geom_bodyid[g1]]), int(weld[m.geom_bodyid[g2]])
            if w1 == w2 or weld[m.body_parentid[w1]] == w2 or weld[m.body_parentid[w2]] == w1:
                continue
            b1, b2 = int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2])
            if ((min(b1, b2) << 16) + max(b1, b2)) in excluded:  # MuJoCo excludes body pairs
                continue
            bits = (m.geom_contype[g1] & m.geom_conaffinity[g2]) | (
                m.geom_contype[g2] & m.geom_conaffinity[g1]
            )
            if bits:
                a.append(int(g1))
                b.append(int(g2))
    a_arr, b_arr = np.array(a, int), np.array(b, int)
    rsum = m.geom_rbound[a_arr] + m.geom_rbound[b_arr]
    return a_arr, b_arr, rsum, np.zeros(len(a_arr), bool)
