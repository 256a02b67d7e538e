r"""Parameter studies behind the README's claims: APF tuning, the linear ramp's width, locality.

Each study runs shipped scenarios through :func:`springskin.sim.runner.simulate` with some
parameters replaced, in the mode users run (dynamic) unless told otherwise, and returns plain
rows (dicts of numbers) that a plot function draws and a test can check. The scripts
``python benchmarks/study.py apf|epsilon|case5`` runs them at full size and writes
``docs/apf_tuning.png``, ``docs/epsilon_sweep.png`` and ``docs/case5_error.png``.

APF tuning rule (:func:`pick_apf`): among the settings of :math:`(\eta, \rho_0)` with no
collision and a minimum clearance at least the smaller of the two NSB controllers' (the same
safety), take the one that returns to the path soonest; ties go to the smaller RMS error.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from springskin.analysis.metrics import path_error, run_metrics
from springskin.sim.runner import simulate
from springskin.sim.scenario import Scenario, resolve_scenario

__all__ = [
    "with_params",
    "apf_tuning",
    "pick_apf",
    "plot_apf_tuning",
    "epsilon_sweep",
    "plot_epsilon_sweep",
    "deviation_locality",
    "case5_errors",
    "plot_case5_errors",
    "ROW_KEYS",
]

#: The metrics each study row carries.
ROW_KEYS = (
    "collisions",
    "min_clearance_m",
    "return_time_s",
    "path_rms_error_m",
    "path_max_error_m",
    "final_error_m",
    "chattering",
)

Progress = Callable[[int, int], None] | None


def with_params(scn: Scenario, **params: Any) -> Scenario:
    """The scenario with ``params`` merged into every robot's ``[robot.params]``."""
    robots = [r.model_copy(update={"params": {**r.params, **params}}) for r in scn.robot]
    return scn.model_copy(update={"robot": robots})


def _row(scn: Scenario, controller: str, kinematic: bool, **extra: Any) -> dict[str, Any]:
    m = run_metrics(simulate(scn, controller=controller, kinematic=kinematic))
    return {"controller": controller, **extra, **{k: m[k] for k in ROW_KEYS}}


def apf_tuning(
    etas: Sequence[float],
    rho0s: Sequence[float | None],
    *,
    case: str = "case1",
    kinematic: bool = False,
    progress: Progress = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    r"""APF on ``case`` for every :math:`(\eta, \rho_0)`, and the NSB controllers beside it.

    Args:
        etas: repulsive gains :math:`\eta` to try [m⁴/s].
        rho0s: influence distances :math:`\rho_0` [m] (None: each sensor's rest length).
        case: a shipped scenario or a path.
        kinematic: run in kinematic mode instead of the shipped (dynamic) one.
        progress: called as ``progress(done, total)``.

    Returns:
        ``(apf_rows, nsb_rows)``: one row per setting (keys ``eta``, ``rho_0`` and
        :data:`ROW_KEYS`), one per NSB controller.
    """
    scn = resolve_scenario(case)
    grid = [(eta, rho) for rho in rho0s for eta in etas]
    total = len(grid) + 2
    nsb = []
    for i, name in enumerate(("nsb-linear", "nsb-arctan")):
        nsb.append(_row(scn, name, kinematic))
        if progress:
            progress(i + 1, total)
    rows = []
    for i, (eta, rho) in enumerate(grid):
        params: dict[str, Any] = {"eta": eta} | ({} if rho is None else {"rho_0": rho})
        rows.append(_row(with_params(scn, **params), "apf", kinematic, eta=eta, rho_0=rho))
        if progress:
            progress(i + 3, total)
    return rows, nsb


def pick_apf(rows: Iterable[dict[str, Any]], nsb_rows: Iterable[dict[str, Any]]) -> dict:
    """The APF setting chosen by the rule of the module docstring.

    Raises:
        ValueError: no setting is as safe as the NSB controllers.
    """
    floor = min(r["min_clearance_m"] for r in nsb_rows)
    safe = [
        r
        for r in rows
        if r["collisions"] == 0
        and r["return_time_s"] is not None
        and r["min_clearance_m"] is not None
        and r["min_clearance_m"] >= floor
    ]
    if not safe:
        raise ValueError(f"no APF setting keeps a clearance of {floor:.3f} m without collision")
    return min(safe, key=lambda r: (r["return_time_s"], r["path_rms_error_m"]))


def plot_apf_tuning(
    rows: list[dict[str, Any]], nsb_rows: list[dict[str, Any]], pick: dict, path: Path
) -> Path:
    r"""Return time and clearance over :math:`\eta` for each :math:`\rho_0`; NSB as lines."""
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_c) = plt.subplots(1, 2, figsize=(10, 4))
    floor = min(r["min_clearance_m"] for r in nsb_rows)
    for rho in dict.fromkeys(r["rho_0"] for r in rows):
        sub = [r for r in rows if r["rho_0"] == rho]
        label = "ρ₀ = rest length" if rho is None else f"ρ₀ = {rho:g} m"
        eta = [r["eta"] for r in sub]
        ret = [np.nan if r["return_time_s"] is None else r["return_time_s"] for r in sub]
        ax_t.plot(eta, ret, "o-", label=label)
        ax_c.plot(eta, [r["min_clearance_m"] for r in sub], "o-", label=label)
    styles = {"nsb-linear": ":", "nsb-arctan": "--"}
    for r in nsb_rows:
        ls = styles.get(r["controller"], "-.")
        ax_t.axhline(r["return_time_s"], color="k", ls=ls, lw=1, label=r["controller"])
        ax_c.axhline(r["min_clearance_m"], color="k", ls=ls, lw=1, label=r["controller"])
    ax_t.plot([pick["eta"]], [pick["return_time_s"]], "r*", ms=14, label="chosen")
    ax_c.plot([pick["eta"]], [pick["min_clearance_m"]], "r*", ms=14)
    ax_c.axhspan(min(0.0, floor), floor, color="0.9", zorder=0)
    for ax in (ax_t, ax_c):
        ax.set_xscale("log")
        ax.set_xlabel("APF repulsive gain η [m⁴/s]")
        ax.grid(alpha=0.3)
    ax_t.set_ylabel("return time [s] (lower is better)")
    ax_c.set_ylabel("minimum clearance [m] (grey: less safe than NSB)")
    ax_t.set_title("APF on case 1: time back on the path")
    ax_c.set_title("APF on case 1: closest approach")
    ax_t.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def epsilon_sweep(
    eps_values: Sequence[float],
    *,
    case: str = "case1",
    kinematic: bool = False,
    progress: Progress = None,
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    r"""``nsb-linear`` on ``case`` for every ramp half-width :math:`\epsilon`; crisp beside.

    Returns:
        ``(rows, crisp_row)``: rows with key ``eps`` and :data:`ROW_KEYS`.
    """
    scn = resolve_scenario(case)
    crisp = _row(scn, "nsb-crisp", kinematic)
    rows = []
    for i, eps in enumerate(eps_values):
        rows.append(_row(with_params(scn, eps=eps), "nsb-linear", kinematic, eps=eps))
        if progress:
            progress(i + 1, len(eps_values))
    return rows, crisp


def plot_epsilon_sweep(rows: list[dict[str, Any]], crisp: dict[str, Any], path: Path) -> Path:
    r"""Chattering of ``nsb-linear`` over :math:`\epsilon`, against the crisp supervisor."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    eps = [r["eps"] for r in rows]
    ax.plot(eps, [r["chattering"] for r in rows], "o-", label="nsb-linear")
    ax.axhline(crisp["chattering"], color="C3", ls="--", label="nsb-crisp (ε → 0)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("linear ramp half-width ε [m]")
    ax.set_ylabel("chattering: total variation of q̇ per second")
    ax.set_title("Case 1: the linear function chatters when ε is too small")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def deviation_locality(
    rec: dict[str, np.ndarray], centre: np.ndarray, tol: float = 0.01
) -> tuple[float, float]:
    """How far from an obstacle the path was modified.

    Args:
        rec: one robot's recorded signals (``x``, ``x_d``).
        centre: (3,) the obstacle's centre [m].
        tol: an error below this is "on the path" [m].

    Returns:
        ``(reach, share)``: the largest distance [m] from ``centre`` of a planned point at
        which the error exceeded ``tol``, and the share of the ticks with such an error.
    """
    err = path_error(rec, planar=False)
    off = err > tol
    if not off.any():
        return 0.0, 0.0
    dist = np.linalg.norm(rec["x_d"][off] - np.asarray(centre, float), axis=1)
    return float(dist.max()), float(off.mean())


def case5_errors(*, kinematic: bool = False) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """End-effector error against time on the case-5 variants.

    The three shipped variants and case5-table with the thesis's unweighted pseudo-inverses.

    Returns:
        label -> (t [s], error [m]).
    """
    runs = {
        "case5 (table and box)": ("case5", {}),
        "case5-table": ("case5-table", {}),
        "case5-free": ("case5-free", {}),
        "case5-table, unweighted (the thesis's J⁺)": ("case5-table", {"joint_weights": [1.0] * 8}),
    }
    out = {}
    for label, (case, params) in runs.items():
        scn = with_params(resolve_scenario(case), **params)
        rec = simulate(scn, kinematic=kinematic)
        out[label] = (rec.t, path_error(rec.robots[0].rec, planar=False))
    return out


def plot_case5_errors(errors: dict[str, tuple[np.ndarray, np.ndarray]], path: Path) -> Path:
    """The case-5 end-effector errors over time, log scale, with the 1 cm line."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for label, (t, err) in errors.items():
        ls = "--" if "unweighted" in label else "-"
        ax.plot(t, np.maximum(err, 1e-5), ls, label=label)
    ax.axhline(0.01, color="k", lw=0.8, ls=":", label="1 cm")
    ax.set_yscale("log")
    ax.set_ylim(1e-5, 1.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("end-effector position error [m]")
    ax.set_title("Case 5: the end effector reaches the ball (dynamic mode)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
