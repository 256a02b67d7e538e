"""The figures of a run (PNG): the thesis's plots, with several controllers overlaid.

Each figure function takes ``recs`` (controller name ->
:class:`~springskin.sim.recorder.Recording`, the main one first) and draws one figure; the
figures read the recordings' plain data only (signals, skins, the replay frames and the world's
description), so ``springskin report DIR`` draws them again from a run's folder.
:func:`make_figures` writes those a scenario asks for in its ``figures`` list.

Figure names: ``paths`` (top view: planned and executed paths of every robot and controller,
obstacles to scale, moving obstacles' tracks), ``paths3d`` (the controlled point in 3-D),
``energy`` (pseudo-energy eps_k of every sensor over time), ``base_velocity`` (base x and y
velocity commands of every controller), ``lambda`` (the task combination value and
the smallest margin d_k - f_k), ``error`` (path error over time), ``joints`` (q1..q4 and
q5..q8 over time), ``snapshots`` (robot poses at six times, each panel a window of one size
on the robots, seen from one angle). Obstacles are drawn in their scenario colours, each
sensor in a colour of its own (:func:`sensor_colours`) and σ in bold black. Every title names
the controllers the figure plots. :data:`CAPTIONS` says in a sentence what each figure shows,
for the report. :func:`draw_figure` gives a figure unsaved (to look at or test), and
:func:`make_figures` writes them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from springskin.analysis.metrics import path_error  # noqa: E402
from springskin.sim.recorder import Recording  # noqa: E402

__all__ = [
    "make_figures",
    "draw_figure",
    "sensor_colours",
    "FIGURES",
    "CAPTIONS",
    "caption",
    "still_frame",
    "scene_view",
    "draw_frame",
]

Recs = dict[str, Recording]
_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]


def _color(controller: int, robot: int, robots: int) -> str:
    """One colour per (controller, robot) pair."""
    return _COLORS[(controller * robots + robot) % len(_COLORS)]


#: Resolution of every figure file [dots per inch].
DPI = 110


def _save(fig: plt.Figure, path: Path) -> Path:
    """Write a drawn figure (laid out by its drawer) and close it."""
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def _shown(recs: Recs) -> str:
    """The controllers a figure plots, for its title: ``controller a`` or ``controllers a, b``."""
    names = list(recs)
    return ("controller " if len(names) == 1 else "controllers ") + ", ".join(names)


def sensor_colours(count: int) -> list[tuple[float, float, float]]:
    """``count`` distinct colours for sensors, none grey or black (σ is drawn in black).

    Up to 18: matplotlib's ``tab20`` without its two greys, its nine dark hues first, then
    their light pairs; more: hues spaced evenly around the ``hsv`` circle at two lightnesses.
    """
    if count <= 18:
        tab = plt.get_cmap("tab20").colors
        order = [i for i in range(0, 20, 2) if i != 14] + [i for i in range(1, 20, 2) if i != 15]
        return [tuple(float(v) for v in tab[i]) for i in order[:count]]
    hsv = plt.get_cmap("hsv")
    out = []
    for k in range(count):
        r, g, b, _ = hsv(k / count)
        dim = 0.75 if k % 2 else 1.0
        out.append((float(r * dim), float(g * dim), float(b * dim)))
    return out


def _main(recs: Recs) -> Recording:
    return next(iter(recs.values()))


def _draw_obstacles_top(ax: plt.Axes, rec: Recording) -> None:
    """Draw every obstacle geom's footprint (top view) at its initial pose, to scale."""
    rp = rec.replay
    owner = rp["geom_owner"]
    types, sizes = rp["geom_type"], rp["geom_size"]
    pos0, mat0 = rp["geom_pos"][0], rp["geom_mat"][0]
    names = dict(rec.world.obstacle_names)
    names.update(rec.world.target_names)
    moving = {int(b) for b in rec.world.mover_bodies}
    model = rec.world.model
    for g in np.flatnonzero(owner < 0):
        if int(g) not in names:
            continue  # the floor
        t, s, p = int(types[g]), sizes[g], pos0[g]
        R = mat0[g].reshape(3, 3)
        face = tuple(float(c) for c in rp["geom_rgba"][g][:3])  # the scenario's rgba
        alpha = 0.35 if int(model.geom_bodyid[g]) in moving else 0.8
        if t == 2 or (t in (3, 5) and abs(R[2, 2]) > 0.9):  # sphere, upright capsule/cylinder
            ax.add_patch(Circle((p[0], p[1]), s[0], color=face, alpha=alpha, zorder=3))
        elif t == 6:
            corners = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]]) * s[:2]
            xy = corners @ R[:2, :2].T + p[:2]
            ax.add_patch(Polygon(xy, closed=True, color=face, alpha=alpha, zorder=3))
        elif t in (3, 5):  # lying capsule or cylinder: its shadow as a rectangle
            axis = R[:2, 2] * s[1]
            perp = np.array([-R[1, 2], R[0, 2]])
            perp = perp / max(np.linalg.norm(perp), 1e-9) * s[0]
            xy = np.array([axis + perp, axis - perp, -axis - perp, -axis + perp]) + p[:2]
            ax.add_patch(Polygon(xy, closed=True, color=face, alpha=alpha, zorder=3))
    for j, body in enumerate(rec.world.mover_bodies):
        track = rec.obstacle_pos[:, j, :2]
        geoms = np.flatnonzero(model.geom_bodyid == body)
        colour = tuple(float(c) for c in rp["geom_rgba"][geoms[0]][:3]) if len(geoms) else "0.4"
        ax.plot(track[:, 0], track[:, 1], ":", color=colour, lw=1.2, zorder=2)


def fig_paths(recs: Recs) -> plt.Figure:
    """Top view of planned and executed paths of every robot and controller."""
    fig, ax = plt.subplots(figsize=(7, 6))
    main = _main(recs)
    _draw_obstacles_top(ax, main)
    for r in main.robots:
        xd = r.rec["x_d"]
        ax.plot(xd[:, 0], xd[:, 1], "k--", lw=1.2, label=f"{r.name} planned" if True else None)
    for c, (name, rec) in enumerate(recs.items()):
        for i, r in enumerate(rec.robots):
            x = r.rec["x"]
            label = name if len(rec.robots) == 1 else f"{r.name} · {name}"
            col = _color(c, i, len(rec.robots))
            ax.plot(x[:, 0], x[:, 1], color=col, lw=1.6, label=label)
            ax.plot(x[0, 0], x[0, 1], "o", color=col, ms=4)
    kind = "base centre" if main.robots[0].task == "planar" else "end effector"
    ax.set_title(f"{main.scenario.name}: planned and executed paths ({kind})\n{_shown(recs)}")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    return fig


def fig_paths3d(recs: Recs) -> plt.Figure:
    """The controlled point's planned and executed paths in 3-D, with the obstacles."""
    from springskin.analysis.draw3d import draw_geoms

    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    main = _main(recs)
    rp = main.replay
    obs = [
        int(g) for g in np.flatnonzero(rp["geom_owner"] < 0) if int(g) in main.world.obstacle_names
    ]
    pts = []
    for r in main.robots:
        xd = r.rec["x_d"]
        ax.plot(xd[:, 0], xd[:, 1], xd[:, 2], "k--", lw=1.2, label=f"{r.name} planned")
        pts.append(xd)
    for c, (name, rec) in enumerate(recs.items()):
        for r in rec.robots:
            x = r.rec["x"]
            ax.plot(x[:, 0], x[:, 1], x[:, 2], color=_COLORS[c % len(_COLORS)], lw=1.6, label=name)
            pts.append(x)
    allp = np.vstack(pts)
    lo, hi = allp.min(0), allp.max(0)
    near = [
        g
        for g in obs
        if np.all(rp["geom_pos"][0, g] > lo - 0.6) and np.all(rp["geom_pos"][0, g] < hi + 0.6)
    ]
    if near:
        draw_geoms(
            ax,
            rp["geom_type"][near],
            rp["geom_size"][near],
            rp["geom_pos"][0, near],
            rp["geom_mat"][0, near],
            rp["geom_rgba"][near],
            alpha=0.35,
        )
    centre, half = (lo + hi) / 2, max((hi - lo).max() / 2, 0.1) * 1.15
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(max(0.0, centre[2] - half), centre[2] + half)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(f"{main.scenario.name}: end-effector path, planned and executed\n{_shown(recs)}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_energy(recs: Recs) -> plt.Figure:
    """Pseudo-energy of every sensor over time (the main controller)."""
    ctrl, main = next(iter(recs.items()))
    n_rob = len(main.robots)
    fig, axes = plt.subplots(n_rob, 1, figsize=(8, 3.2 * n_rob), squeeze=False)
    for ax, r in zip(axes[:, 0], main.robots, strict=True):
        energy = r.rec["energy"]
        seen = [k for k in range(len(r.skin)) if np.any(energy[:, k] > 0)]
        for k, colour in zip(seen, sensor_colours(len(seen)), strict=True):
            ax.plot(main.t, energy[:, k], lw=1.2, color=colour, label=r.skin.names[k])
        ax.plot(main.t, r.rec["sigma"], color="k", lw=2.4, label="σ = Σ ε_k", zorder=3)
        ax.set_ylabel("pseudo-energy ε_k [m²]")
        ax.set_title(
            f"{r.name}: pseudo-energy of the {len(r.skin)} sensors and their sum σ\n"
            f"controller {ctrl}"
        )
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def fig_base_velocity(recs: Recs) -> plt.Figure:
    """Commanded base x and y velocity, every controller overlaid."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for c, (name, rec) in enumerate(recs.items()):
        r = rec.robots[0]
        for j, ax in enumerate(axes):
            ax.plot(
                rec.t,
                r.rec["qdot_cmd"][:, j],
                color=_COLORS[c % len(_COLORS)],
                lw=0.9,
                label=name,
                alpha=0.9,
            )
    for j, ax in enumerate(axes):
        ax.set_ylabel(f"base {'xy'[j]} velocity [m/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    robot = _main(recs).robots[0].name
    axes[0].set_title(f"{robot}: commanded base velocity\n{_shown(recs)}")
    axes[1].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def fig_lambda(recs: Recs) -> plt.Figure:
    """The task combination value and the smallest sensor distance over time."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for c, (name, rec) in enumerate(recs.items()):
        for i, r in enumerate(rec.robots):
            lbl = name if len(rec.robots) == 1 else f"{r.name} · {name}"
            col = _color(c, i, len(rec.robots))
            axes[0].plot(rec.t, r.rec["lam"], color=col, lw=1, label=lbl)
            axes[1].plot(rec.t, r.rec["d_min"], color=col, lw=1, label=lbl)
    axes[0].set_ylabel("λ")
    axes[0].set_title(f"Task combination value λ and smallest sensor distance\n{_shown(recs)}")
    axes[1].set_ylabel("min_k d_k [m]")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_error(recs: Recs) -> plt.Figure:
    """Path error ||x - x_d|| over time, every controller overlaid."""
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for c, (name, rec) in enumerate(recs.items()):
        for i, r in enumerate(rec.robots):
            err = path_error(r.rec, r.task == "planar")
            lbl = name if len(rec.robots) == 1 else f"{r.name} · {name}"
            ax.plot(rec.t, err, color=_color(c, i, len(rec.robots)), lw=1.2, label=lbl)
    ax.axhline(0.01, color="gray", ls=":", lw=1, label="1 cm")
    ax.set_yscale("symlog", linthresh=1e-3)
    ax.set_ylim(bottom=0.0)  # a distance: no negative ticks
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position error [m]")
    ax.set_title(f"Controlled-point position error against the planned path\n{_shown(recs)}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig_joints(recs: Recs) -> plt.Figure:
    """The joint positions over time, in two panels (the main controller, first robot).

    The youBot's eight split as q1..q4 (base and first arm joint) and q5..q8; any other robot
    in two halves.
    """
    ctrl, main = next(iter(recs.items()))
    r = main.robots[0]
    names = r.joint_names
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    q = r.rec["q"]
    n = q.shape[1]
    split = 4 if n == 8 else max(1, (n + 1) // 2)
    for j in range(n):
        ax = axes[0] if j < split else axes[1]
        unit = "m" if r.joint_types[j] == "slide" else "rad"
        ax.plot(main.t, q[:, j], lw=1.2, label=f"q{j + 1} {names[j]} [{unit}]")
    first, second = f"q1..q{split}", f"q{split + 1}..q{n}" if n > split else ""
    axes[0].set_title(
        f"{r.name}: configuration variables {first}"
        + (f" and {second}" if second else "")
        + f"\ncontroller {ctrl}"
    )
    axes[0].set_ylabel(f"{first} [m, rad]")
    axes[1].set_ylabel(f"{second} [m, rad]" if second else "")
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def scene_view(rec: Recording) -> dict[str, Any]:
    """One fixed camera for a whole run, framing the robots and the obstacles near them.

    The bounds hold the robots over every replay frame.

    Returns:
        ``show`` (geom ids drawn: robots and the obstacles near their reach), ``lo``, ``hi``
        (the box shown [m]), ``elev`` and ``azim`` (matplotlib's view angles [deg]).
    """
    from springskin.analysis.draw3d import initial_view

    rp = rec.replay
    owner = rp["geom_owner"]
    pos = rp["geom_pos"]
    visible = set(rec.world.obstacle_names) | set(rec.world.target_names)
    robot_g = [g for g in range(len(owner)) if owner[g] >= 0]
    reach = pos[:, robot_g].reshape(-1, 3)
    lo, hi = reach.min(0) - 0.25, reach.max(0) + 0.25
    near = [
        int(g)
        for g in visible
        if np.all(pos[:, g].min(0) < hi + 0.5) and np.all(pos[:, g].max(0) > lo - 0.5)
    ]
    pts = np.vstack([reach, pos[:, near].reshape(-1, 3)]) if near else reach
    lo = np.minimum(lo, pts.min(0) - 0.1)
    hi = np.maximum(hi, pts.max(0) + 0.1)
    lo[2], hi[2] = 0.0, max(hi[2], 0.8)
    position, look_at = initial_view(pts, margin=0.3)
    d = position - look_at
    return {
        "show": robot_g + sorted(near),
        "lo": lo,
        "hi": hi,
        "elev": float(np.degrees(np.arctan2(d[2], np.hypot(d[0], d[1])))),
        "azim": float(np.degrees(np.arctan2(d[1], d[0]))),
    }


def draw_frame(ax: Any, rec: Recording, frame: int, view: dict[str, Any]) -> None:
    """Draw replay frame ``frame`` of a recording on a 3-D axis, seen as ``view`` says.

    ``view`` is :func:`scene_view`'s (one camera for the run) or one of
    :func:`snapshot_views` (faces outside its window hidden).
    """
    from matplotlib.ticker import MaxNLocator

    from springskin.analysis.draw3d import draw_geoms

    rp = rec.replay
    show = view["show"]
    draw_geoms(
        ax,
        rp["geom_type"][show],
        rp["geom_size"][show],
        rp["geom_pos"][frame, show],
        rp["geom_mat"][frame, show],
        rp["geom_rgba"][show],
        clip=bool(view.get("clip", False)),
    )
    lo, hi = view["lo"], view["hi"]
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(float(v) for v in np.maximum(hi - lo, 1e-3)), zoom=1.0)
    ax.view_init(elev=view["elev"], azim=view["azim"])
    ax.set_zticks([round(float(lo[2]), 1), round(float(hi[2]), 1)])  # legible: two ticks
    ax.xaxis.set_major_locator(MaxNLocator(4))
    ax.yaxis.set_major_locator(MaxNLocator(4))
    ax.set_xlabel("x [m]", fontsize=9)
    ax.set_ylabel("y [m]", fontsize=9)
    ax.tick_params(labelsize=8)


#: Room around the robots in each snapshot [m].
SNAPSHOT_MARGIN = 0.6


def snapshot_views(rec: Recording, frames: Any) -> list[dict[str, Any]]:
    """One view per replay frame: :func:`scene_view`'s camera angle, a window on the robots.

    Every window is the same size (the robots' widest extent over the run plus
    :data:`SNAPSHOT_MARGIN` on each side, so the panels share one scale) and is centred on
    the robots at its frame; the obstacles drawn are those reaching into it, and faces outside
    it are hidden.

    Returns:
        :func:`scene_view`'s dictionaries, with ``clip`` True.
    """
    base = scene_view(rec)
    rp = rec.replay
    owner, pos, size = rp["geom_owner"], rp["geom_pos"], rp["geom_size"]
    robot_g = [g for g in range(len(owner)) if owner[g] >= 0]
    obstacles = [g for g in base["show"] if owner[g] < 0]
    reach = np.linalg.norm(size[obstacles], axis=1) if obstacles else np.zeros(0)
    xy = pos[:, robot_g, :2]
    span = (xy.max(axis=1) - xy.min(axis=1)).max(axis=0)
    half = float(span.max() / 2 + SNAPSHOT_MARGIN)
    views = []
    for f in np.asarray(frames, dtype=int):
        centre = (xy[f].min(axis=0) + xy[f].max(axis=0)) / 2
        lo = np.array([centre[0] - half, centre[1] - half, base["lo"][2]])
        hi = np.array([centre[0] + half, centre[1] + half, base["hi"][2]])
        near = [
            g
            for g, r in zip(obstacles, reach, strict=True)
            if np.all(pos[f, g, :2] + r > lo[:2]) and np.all(pos[f, g, :2] - r < hi[:2])
        ]
        views.append(dict(base, show=robot_g + near, lo=lo, hi=hi, clip=True))
    return views


def _path_in_window(
    ax: Any,
    x: np.ndarray,
    view: dict[str, Any],
    task: str,
    colour: Any,
    ls: str,
    lw: float,
    label: str,
) -> None:
    """A path in a snapshot, cut at its window (on the floor for a planar task)."""
    p = np.array(x, dtype=float)
    if task == "planar":
        p[:, 2] = 0.0
    outside = np.any((p < view["lo"]) | (p > view["hi"]), axis=1)
    p[outside] = np.nan
    if np.isfinite(p).any():
        ax.plot(p[:, 0], p[:, 1], p[:, 2], ls, color=colour, lw=lw, label=label)


def fig_snapshots(recs: Recs, count: int = 6) -> plt.Figure:
    """Robot poses over time (the main controller), each panel a window on the robots."""
    name, main = next(iter(recs.items()))
    rp = main.replay
    F = len(rp["t"])
    idx = np.linspace(0, F - 1, count).round().astype(int)
    cols = 3
    rows = int(np.ceil(count / cols))
    fig = plt.figure(figsize=(15, 5.4 * rows + 0.6))
    for i, (f, view) in enumerate(zip(idx, snapshot_views(main, idx), strict=True)):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        draw_frame(ax, main, int(f), view)
        tick = int(np.searchsorted(main.t, rp["t"][f], side="right"))
        for j, r in enumerate(main.robots):
            _path_in_window(ax, r.rec["x_d"], view, r.task, "k", "--", 1.0, "planned")
            col = _color(0, j, len(main.robots))
            _path_in_window(ax, r.rec["x"][:tick], view, r.task, col, "-", 2.0, "executed")
        ax.set_title(f"t = {rp['t'][f]:.1f} s", fontsize=12)
        if i == 0:
            ax.legend(fontsize=9, loc="upper left")
    fig.suptitle(f"{main.scenario.name}: robot poses over time, controller {name}", fontsize=14)
    fig.subplots_adjust(left=0.03, right=0.95, bottom=0.04, top=0.9, wspace=0.12, hspace=0.12)
    return fig


def still_frame(rec: Recording, path: Path, frame: int = 0) -> Path:
    """One replay frame as a PNG (the report's still picture before the 3-D replay opens)."""
    fig = plt.figure(figsize=(10, 5.6))
    ax = fig.add_subplot(projection="3d")
    draw_frame(ax, rec, frame, scene_view(rec))
    ax.set_title(f"t = {rec.replay['t'][frame]:.1f} s", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


#: What each figure shows, for the report; ``{all}`` and ``{main}`` name the controllers.
CAPTIONS: dict[str, str] = {
    "paths": "Top view: the planned path (dashed) and the executed path of the controlled "
    "point, {all}; obstacles to scale in their own colours (moving ones faded, their tracks "
    "dotted).",
    "paths3d": "The end effector's planned (dashed) and executed paths in 3-D, {all}, with "
    "the obstacles near them.",
    "energy": "Pseudo-energy ε_k = ½ (d_k − r_k)² of each compressed sensor spring (one "
    "colour each), and their sum σ (bold black), over time [m²]; controller {main}.",
    "base_velocity": "Commanded base velocity in x and y over time [m/s], {all}.",
    "lambda": "The task combination value λ (1: avoidance alone, 0: the path alone) and the "
    "smallest sensor distance min d_k [m] over time, {all}.",
    "error": "Distance between the controlled point and its planned path point over time [m] "
    "(linear below 1 mm, logarithmic above; dotted: 1 cm), {all}.",
    "joints": "Joint positions over time: base x, y [m] and yaw [rad], arm joints [rad]; "
    "controller {main}.",
    "snapshots": "Robot poses at six times, each panel a window of one size centred on the "
    "robots, seen from one angle, with the obstacles reaching into it, the planned path "
    "(dashed) and the path executed so far; controller {main}.",
}


def caption(figure: str, controllers: list[str]) -> str:
    """The caption of a figure (by its name) for a run of these controllers (main first)."""
    text = CAPTIONS.get(figure, figure.replace("_", " "))
    every = controllers[0] if len(controllers) == 1 else "controllers " + ", ".join(controllers)
    if len(controllers) == 1:
        every = f"controller {every}"
    return text.format(all=every, main=controllers[0] if controllers else "?")


FIGURES: dict[str, Callable[[Recs], plt.Figure]] = {
    "paths": fig_paths,
    "paths3d": fig_paths3d,
    "energy": fig_energy,
    "base_velocity": fig_base_velocity,
    "lambda": fig_lambda,
    "error": fig_error,
    "joints": fig_joints,
    "snapshots": fig_snapshots,
}


def draw_figure(name: str, recs: Recs) -> plt.Figure:
    """Draw figure ``name`` of these runs (controller name -> recording, main first).

    Returns:
        The matplotlib figure, laid out and not yet written (:func:`make_figures` writes it);
        close it with ``matplotlib.pyplot.close``.

    Raises:
        InvalidName: no figure has that name.
    """
    if name not in FIGURES:
        from springskin.errors import InvalidName

        raise InvalidName("figure", name, FIGURES)
    return FIGURES[name](recs)


def make_figures(recs: Recs, main: str, out: Path) -> list[Path]:
    """Write the figures the scenario lists; returns their paths."""
    rec = recs[main]
    ordered = {main: rec} | {k: v for k, v in recs.items() if k != main}
    out.mkdir(parents=True, exist_ok=True)
    return [_save(draw_figure(name, ordered), out / f"{name}.png") for name in rec.scenario.figures]
