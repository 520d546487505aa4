"""The house map of a multi-storey house: one panel per storey, stairs and episode on theirs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.image import imread
from matplotlib.patches import FancyArrow, Rectangle

from fsenav.sim.toy_scenes import open_room, two_floor_house
from fsenav.viz.house_map import EpisodeOverlay, draw_house_map, house_map_figure, storey_of

SCENE = two_floor_house(
    objects=(("tv", (6.8, 2.7, 3.0), (7.6, 3.5, 3.3)), ("chair", (6.0, 0.0, 2.0), (6.5, 0.9, 2.5)))
)
"""8 x 4 m storeys, floors at 0 and 2.7 m; a tv upstairs (instance 1), a chair below (2)."""

EPISODE = EpisodeOverlay(
    start_xyz=(0.6, 0.0, 0.5),
    start_heading_rad=0.0,
    goal_instance_ids=(1,),
    view_points_xz=np.array([[6.5, 2.5], [1.0, 2.0]]),
    path_xz=np.array([[0.6, 0.5], [2.0, 0.5], [4.0, 0.5], [6.0, 2.0]]),
    view_points_y_m=np.array([2.7, 0.0]),
    path_y_m=np.array([0.0, 0.9, 1.8, 2.7]),
)


def _hatched(ax: Axes) -> list[tuple[float, float, float, float]]:
    """(x0, z0, width, depth) of the hatched patches (flights) of one panel."""
    return [
        (p.get_x(), p.get_y(), p.get_width(), p.get_height())
        for p in ax.patches
        if isinstance(p, Rectangle) and p.get_hatch()
    ]


def test_storey_of_takes_the_highest_floor_within_the_slack() -> None:
    """Floors at 0 and 2.7 m: the landing (1.26 m) and a tread at 2.34 m are the ground's,
    2.52 m (within 0.3 m of the upper floor) and the upper floor are storey 1."""
    heights = np.array([-0.1, 0.0, 1.26, 2.34, 2.52, 2.7, 5.0])
    assert storey_of(heights, (0.0, 2.7)).tolist() == [0, 0, 0, 0, 1, 1, 1]


def test_two_storeys_are_two_panels_side_by_side(tmp_path: Path) -> None:
    """Two axes at one scale: 4 in per panel (the 9 m extent at 40 px/m is less than the
    4 in minimum) plus 2.2 in for the legend, 4.6 in high at 100 dpi: a 1020 x 460 PNG; the
    single-storey house of the same size is one panel, 620 x 460."""
    fig = house_map_figure(SCENE, EPISODE)
    assert len(fig.axes) == 2
    assert tuple(np.round(fig.get_size_inches() * fig.dpi)) == (1020.0, 460.0)
    assert fig.axes[0].get_xlim() == fig.axes[1].get_xlim()
    draw_house_map(SCENE, tmp_path / "two.png", EPISODE)
    assert imread(tmp_path / "two.png").shape[:2] == (460, 1020)
    one = house_map_figure(open_room(8.0, 4.0))
    assert len(one.axes) == 1
    assert tuple(np.round(one.get_size_inches() * one.dpi)) == (620.0, 460.0)


def test_each_panel_holds_its_storeys_stairs_objects_and_episode() -> None:
    """The ground panel has the lower flight (x 1-2.5) and the start arrow, the upper one the
    upper flight (x 3.5-5.25) and no arrow; the chair is drawn below, the tv (the goal, black
    edge) above; each panel has the view point of its storey, and the path's points off the
    panel's storey are NaN (the 0.9 m and 1.8 m treads are the ground's)."""
    fig = house_map_figure(SCENE, EPISODE)
    lower, upper = fig.axes
    assert [h[:1] + h[2:3] for h in _hatched(lower)] == [(1.0, 1.5)]
    assert [(h[0], round(h[2], 2)) for h in _hatched(upper)] == [(3.5, 1.75)]
    arrows = [sum(isinstance(p, FancyArrow) for p in ax.patches) for ax in (lower, upper)]
    assert arrows == [1, 0]
    goal_edges = [
        [p.get_x() for p in ax.patches if isinstance(p, Rectangle) and p.get_linewidth() == 2.0]
        for ax in (lower, upper)
    ]
    assert goal_edges == [[], [6.8]]
    chairs = [
        [p.get_x() for p in ax.patches if isinstance(p, Rectangle) and p.get_x() == 6.0]
        for ax in (lower, upper)
    ]
    assert chairs == [[6.0], []]
    on_ground = EPISODE.on_storey(0, SCENE.floor_heights_m)
    assert on_ground.view_points_xz is not None and on_ground.view_points_xz.tolist() == [
        [1.0, 2.0]
    ]
    assert on_ground.path_xz is not None
    assert np.isnan(on_ground.path_xz[:, 0]).tolist() == [False, False, False, True]
