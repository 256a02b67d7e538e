"""Near-contact reporting without phantom forces, for both of MuJoCo's gap semantics.

The simulation wants MuJoCo to *report* every robot-obstacle pair closer than
:data:`CONTACT_MARGIN` with its exact distance (for the clearance signal and the collision
events), while only pairs that really touch produce contact forces. MuJoCo has two per-geom
numbers for that, ``margin`` and ``gap``, and their meaning changed between major versions:

=================  =============================  ==================================
MuJoCo             a pair is reported within       its constraint is active within
=================  =============================  ==================================
3.x (e.g. 3.3.7)   ``margin``                      ``margin - gap``
4.0.x              ``margin + gap``                ``margin``
=================  =============================  ==================================

So the old recipe ``margin = gap = M`` reports near pairs inactive in 3.x but makes them
*active* at distance ``M`` in 4.0.x (a dropped sphere rests ``M`` above a box), and the new
recipe ``margin = 0, gap = M`` reports nothing below contact in 3.x. Rather than trusting a
version number, :func:`near_contact_settings` compiles a two-sphere probe once per process and
picks the recipe whose behaviour it observes: a pair 0.1 m apart must come back reported
(``exclude = 1``, no constraint rows, zero ``qfrc_constraint``). If neither recipe behaves so,
the MuJoCo in use is refused with a :class:`~springskin.errors.SpringskinError`.

Checked on MuJoCo 3.3.7 (the probe picks ``margin = gap = M``) and 4.0.1 (``margin = 0,
gap = M``); tests/sim/test_physics.py runs the probe and the physics it guards on the installed
version. ``pyproject.toml`` admits MuJoCo >= 4.0.1 only: on 3.3.7 the clearance check of those
tests failed (its ``mj_geomDistance`` gave 0 for box pairs 0.1-0.2 m apart in a world), so the
3.x recipe is kept for the probe's sake, not as a supported configuration.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import mujoco
import numpy as np

from springskin.errors import SpringskinError

__all__ = ["CONTACT_MARGIN", "NearContact", "near_contact_settings", "probe"]

#: Distance within which robot-obstacle pairs are reported with their exact distance [m].
CONTACT_MARGIN = 0.2

_PROBE_XML = """
<mujoco>
  <worldbody>
    <geom name="a" type="sphere" size="0.1" margin="{margin}" gap="{gap}"/>
    <body pos="{x} 0 0"><freejoint/><geom name="b" type="sphere" size="0.1"/></body>
  </worldbody>
</mujoco>
"""


@dataclass(frozen=True)
class NearContact:
    """The per-geom ``margin`` and ``gap`` that report near pairs without forces.

    Attributes:
        margin: the geom's ``margin`` [m].
        gap: the geom's ``gap`` [m].
        semantics: ``"mujoco-3"`` (reported within margin, active within margin - gap) or
            ``"mujoco-4"`` (reported within margin + gap, active within margin).
    """

    margin: float
    gap: float
    semantics: str


def probe(margin: float, gap: float, distance: float) -> tuple[int, int, float]:
    """What MuJoCo does with a pair of spheres ``distance`` apart.

    Returns:
        (number of contacts reported, number of constraint rows, max |qfrc_constraint| [N]).
    """
    xml = _PROBE_XML.format(margin=margin, gap=gap, x=0.2 + distance)
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return int(d.ncon), int(d.nefc), float(np.abs(d.qfrc_constraint).max(initial=0.0))


@cache
def near_contact_settings(band: float = CONTACT_MARGIN) -> NearContact:
    """The recipe that makes the installed MuJoCo report pairs within ``band`` as inactive.

    Raises:
        SpringskinError: neither known recipe reports a near pair without a force.
    """
    probe_d = 0.5 * band
    for cand in (
        NearContact(0.0, band, "mujoco-4"),
        NearContact(band, band, "mujoco-3"),
    ):
        ncon, nefc, force = probe(cand.margin, cand.gap, probe_d)
        if ncon == 1 and nefc == 0 and force == 0.0:
            return cand
    raise SpringskinError(
        f"MuJoCo {mujoco.__version__} reports no pair {probe_d} m apart without a contact "
        "force under either known margin/gap semantics; springskin supports MuJoCo 3.2-4.x"
    )
