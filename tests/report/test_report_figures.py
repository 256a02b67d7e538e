"""The run's figures as a person reads them: titles, colours, sizes, nothing cut off.

Drawn from real recordings (:mod:`report_runs`: a scenario validated from TOML, a compiled
world, a scripted motion), unsaved, so that the figures' artists can be inspected.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from report_runs import scripted_recording  # noqa: E402

from springskin.analysis.figures import (  # noqa: E402
    CAPTIONS,
    DPI,
    FIGURES,
    caption,
    draw_figure,
    sensor_colours,
)

#: The figures that overlay every controller, and those of the main controller alone.
OVERLAID = ("paths", "paths3d", "base_velocity", "lambda", "error")
MAIN_ONLY = ("energy", "joints", "snapshots")


@pytest.fixture(scope="module")
def one():
    return {"nsb-arctan": scripted_recording(controller="nsb-arctan")}


@pytest.fixture(scope="module")
def four():
    names = ("nsb-arctan", "nsb-linear", "nsb-crisp", "apf")
    return {c: scripted_recording(phase=0.7 * i, controller=c) for i, c in enumerate(names)}


def _titles(fig) -> str:
    texts = [ax.get_title() for ax in fig.axes]
    if fig._suptitle is not None:
        texts.append(fig._suptitle.get_text())
    return "\n".join(t for t in texts if t)


def test_every_figure_is_tested():
    assert set(FIGURES) == set(OVERLAID) | set(MAIN_ONLY)


@pytest.mark.parametrize("name", OVERLAID + MAIN_ONLY)
def test_a_title_names_the_controllers_it_plots_and_no_other(name, one, four):
    fig = draw_figure(name, one)
    single = _titles(fig)
    plt.close(fig)
    assert "controller nsb-arctan" in single, single
    assert "crisp" not in single and "combination function" not in single, single
    fig = draw_figure(name, four)
    several = _titles(fig)
    plt.close(fig)
    if name in OVERLAID:
        assert "controllers nsb-arctan, nsb-linear, nsb-crisp, apf" in several, several
    else:
        assert "controller nsb-arctan" in several, several
        for other in ("nsb-linear", "nsb-crisp", "apf"):
            assert other not in several, several


def test_the_base_velocity_plots_the_controllers_its_title_names(four):
    fig = draw_figure("base_velocity", four)
    for ax in fig.axes:
        assert ax.get_legend_handles_labels()[1] == list(four)
    plt.close(fig)


def test_a_caption_claims_nothing_about_controllers_not_shown():
    text = caption("base_velocity", ["nsb-arctan"])
    assert "crisp" not in text and "controller nsb-arctan" in text
    assert all("{" not in caption(name, ["a", "b"]) for name in CAPTIONS)


@pytest.mark.parametrize("name", OVERLAID + MAIN_ONLY)
def test_nothing_drawn_is_cut_at_the_figures_edge(name, four):
    fig = draw_figure(name, four)
    fig.set_dpi(DPI)
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    drawn = fig.get_tightbbox(renderer)  # every drawn artist: titles, labels, ticks [in]
    width, height = fig.get_size_inches()
    slack = 1.0 / DPI  # one pixel
    assert drawn.x0 >= -slack and drawn.y0 >= -slack, drawn
    assert drawn.x1 <= width + slack and drawn.y1 <= height + slack, (drawn, width, height)
    plt.close(fig)


def _robot_width_px(ax, rec, frame: int) -> float:
    """How wide the robot's geoms (boxes of their largest size around them) are drawn [px]."""
    from itertools import product

    from mpl_toolkits.mplot3d import proj3d

    rp = rec.replay
    mine = np.flatnonzero(rp["geom_owner"] >= 0)
    centres = rp["geom_pos"][frame, mine].astype(float)
    reach = rp["geom_size"][mine].max(axis=1)
    corners = np.array(list(product((-1.0, 1.0), repeat=3)))
    p = (centres[:, None, :] + reach[:, None, None] * corners[None]).reshape(-1, 3)
    x, y, _ = proj3d.proj_transform(p[:, 0], p[:, 1], p[:, 2], ax.get_proj())
    px = ax.transData.transform(np.column_stack([x, y]))
    return float(np.ptp(px[:, 0]))


def test_snapshots_are_large_and_show_the_robot_large(one):
    rec = one["nsb-arctan"]
    fig = draw_figure("snapshots", one)
    fig.set_dpi(DPI)
    renderer = fig.canvas.get_renderer()
    fig.draw(renderer)
    panels = [ax for ax in fig.axes if ax.name == "3d"]
    frames = np.linspace(0, len(rec.replay["t"]) - 1, 6).round().astype(int)
    assert len(panels) == 6
    for ax, f in zip(panels, frames, strict=True):
        panel = ax.get_window_extent(renderer)
        assert panel.width >= 450 and panel.height >= 400, panel
        # the robot (about 0.8 m wide) spans a good part of the panel: about an inch or more
        # (one camera on the whole run drew it 56 to 77 px wide in panels of 360 px)
        width = _robot_width_px(ax, rec, int(f))
        assert width >= 100 and width >= 0.2 * panel.width, (width, panel.width)
    plt.close(fig)


def test_sigma_is_bold_black_and_every_sensor_has_a_colour_of_its_own(one):
    fig = draw_figure("energy", one)
    lines = fig.axes[0].get_lines()
    sigma = [ln for ln in lines if ln.get_label().startswith("σ")]
    sensors = [ln for ln in lines if not ln.get_label().startswith("σ")]
    assert len(sigma) == 1 and len(sensors) == 2  # both springs of the scripted run compress
    (s,) = sigma
    assert to_rgb(s.get_color()) == (0.0, 0.0, 0.0) and s.get_alpha() in (None, 1.0)
    assert all(s.get_linewidth() >= 1.5 * ln.get_linewidth() for ln in sensors)
    colours = [to_rgb(ln.get_color()) for ln in sensors]
    assert len(set(colours)) == len(colours)
    assert [ln.get_label() for ln in sensors] == ["front", "tip"]
    plt.close(fig)


@pytest.mark.parametrize("count", [1, 2, 8, 9, 17, 18, 19, 24, 64])
def test_sensor_colours_are_distinct_and_never_grey(count):
    colours = np.array(sensor_colours(count))
    assert colours.shape == (count, 3)
    assert len({tuple(c) for c in colours.round(3)}) == count
    spread = colours.max(axis=1) - colours.min(axis=1)
    assert spread.min() > 0.1  # a grey or black has r = g = b
    if count <= 9:  # as many hues as sensors: no two of one hue
        hues = [matplotlib.colors.rgb_to_hsv(c)[0].round(2) for c in colours]
        assert len(set(hues)) == count
