"""A controller's parameters and its skin's health as a run's recording holds them: plain data."""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

import numpy as np

from springskin.controller import SkinController
from springskin.sim.recorder import plain

__all__ = ["controller_health", "controller_params"]


def controller_health(ctl: SkinController) -> tuple[dict[str, Any], ...] | None:
    """The controller's skin health as plain data (None without the health checks)."""
    h = ctl.health()
    return None if h is None else tuple(asdict(s) for s in h)


def _span(a: np.ndarray) -> float | list[float] | None:
    """One value when every sensor has it, else ``[lowest, highest]``; None for no sensor."""
    a = np.asarray(a, float)
    if a.size == 0:
        return None
    lo, hi = float(a.min()), float(a.max())
    return plain(lo) if lo == hi else [plain(lo), plain(hi)]


def controller_params(ctl: SkinController) -> dict[str, Any]:
    r"""A controller's parameters as plain data, grouped as the thesis groups them.

    Read from the control law's own ``params`` (what it runs with, defaults included, not what
    the scenario set; the controller's when the law has none), its skin and its ``repr``:
    ``springs`` (:math:`r_k`, f and the range :math:`f_s` [m]: one value, or the lowest and
    highest over the sensors), ``combination`` (its kind and K [1/m] or :math:`\epsilon` [m];
    kind ``none`` for a law without one: ``apf``, ``qp-damper``), ``gains`` (:math:`\gamma_o`,
    :math:`\gamma_g` [1/s]; None where the law has none), ``options`` (the controller-specific
    extras: APF's :math:`\eta`, :math:`\rho_0`, ...) and ``controller`` (the control law's
    ``repr``: every value it runs with).
    """
    skin = ctl.skin
    params = getattr(ctl.controller, "params", ctl.params)  # a user's own law may have none
    comb, gains = params.combination, params.gains
    combination: dict[str, Any] = {"kind": "none" if comb is None else comb.kind}
    if comb is not None and comb.kind == "arctan":
        combination["K"] = plain(comb.K)
    elif comb is not None and comb.kind == "linear":
        combination["eps"] = plain(comb.eps)
    return {
        "springs": {
            "r_k": _span(skin.rest_length),
            "f": _span(skin.threshold),
            "f_s": _span(skin.range),
        },
        "combination": combination,
        "gains": {
            "gamma_o": None if gains is None else plain(gains.gamma_o),
            "gamma_g": None if gains is None else plain(gains.gamma_g),
        },
        "options": plain(dict(params.extra)),
        "controller": repr(ctl.controller),
    }
