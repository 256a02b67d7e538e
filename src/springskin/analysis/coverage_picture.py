"""A picture of the blind regions of a time-of-flight skin (``springskin skin --coverage``).

Two views, as :mod:`.picture` draws a robot: the robot translucent at the configuration the
coverage was measured in, its sensors, and its threshold shells' points, the seen ones small
and pale, the blind ones (no zone sees them, :mod:`springskin.robot.coverage`) red. Rendering
uses matplotlib's Agg canvas directly, never pyplot's global state.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from springskin.analysis.draw3d import draw_model, draw_sensors, set_equal_aspect
from springskin.analysis.picture import VIEWS
from springskin.robot.coverage import CoverageMap

__all__ = ["coverage_picture"]

_SIZE_PX = (1100, 760)
_DPI = 100


def coverage_picture(
    model: Any, data: Any, cmap: CoverageMap, *, title: str, out: Path | str
) -> Path:
    """Write a PNG of the robot (posed in ``data``), its sensors and its shells' blind points.

    Args:
        model: the robot's ``mujoco.MjModel``.
        data: its ``mujoco.MjData`` at the coverage's configuration (kinematics computed).
        cmap: the coverage (:func:`springskin.robot.coverage.zone_coverage`).
        title: the figure's title.
        out: the PNG to write (its folder is created).

    Returns:
        The path written.
    """
    fig = Figure(figsize=(_SIZE_PX[0] / _DPI, _SIZE_PX[1] / _DPI), dpi=_DPI)
    X, seen = cmap.points, cmap.seen
    for i, (name, elev, azim, proj) in enumerate(VIEWS):
        ax = fig.add_subplot(1, len(VIEWS), i + 1, projection="3d")
        ax.computed_zorder = False
        draw_model(ax, model, data, alpha=0.35)
        if seen.any():
            S = X[seen]
            ax.scatter(S[:, 0], S[:, 1], S[:, 2], s=0.4, c="#9bb7d4", alpha=0.25,
                       depthshade=False)  # fmt: skip
        if (~seen).any():
            U = X[~seen]
            ax.scatter(U[:, 0], U[:, 1], U[:, 2], s=1.5, c="#d62728", depthshade=False)
        if len(cmap.sensor_pos):
            draw_sensors(ax, cmap.sensor_pos, cmap.sensor_normal, length=0.05)
        set_equal_aspect(ax, X if len(X) else np.zeros((1, 3)), margin=0.03, zoom=0.9)
        ax.view_init(elev=elev, azim=azim)
        ax.set_proj_type(proj)
        ax.set_title(name, fontsize=11)
        ax.tick_params(labelsize=7)
        if elev == 0.0 and azim == -90.0:  # y points into the page: its ticks only clutter
            ax.set_yticks([])
    worst = max(cmap.per_link, key=lambda r: r.blind_width, default=None)
    share = float(seen.mean()) if len(seen) else 1.0
    sub = f"shell points seen {100 * share:.1f} %"
    if worst is not None:
        sub += f", widest blind region {_width(worst.blind_width)} ({worst.link})"
    fig.suptitle(f"{title}\n{sub}; red: no zone sees it", fontsize=12)
    fig.subplots_adjust(left=0.02, right=0.98, top=0.9, bottom=0.04, wspace=0.05)
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=_DPI)
    return path


def _width(w: float) -> str:
    return "all blind" if not np.isfinite(w) else f"{100 * w:.1f} cm"
