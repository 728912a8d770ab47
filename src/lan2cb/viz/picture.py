"""Static pictures: the arena, regions, obstacles, robot trails and objects (matplotlib Agg)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.patches import Rectangle

from ..world.model import Shaped, World

ROBOT_COLORS = plt.get_cmap("tab10").colors
LABELLED_ROBOTS = 200
"""Pictures label robots with their ids in teams up to this size (beyond, labels only overlap)."""


def robot_color(world: World, index: int) -> str | tuple[float, ...]:
    """The robot's own colour, or a tab10 colour by its index."""
    c = world.robots[index].color
    return c if c else ROBOT_COLORS[index % len(ROBOT_COLORS)]


def _patch(shape: Shaped, **style: object) -> CirclePatch | PolygonPatch:
    if shape.circle is not None:
        return CirclePatch(shape.circle.center, shape.circle.radius, **style)
    assert shape.polygon is not None
    return PolygonPatch(shape.polygon, closed=True, **style)


def draw_world(ax: Axes, world: World) -> None:
    """Draw the arena, regions (forbidden ones hatched red), and obstacles on ``ax``."""
    a = world.arena
    ax.add_patch(Rectangle((a.xmin, a.ymin), a.width, a.height, fill=False, lw=1.5, ec="black"))
    for region in world.regions:
        if region.forbidden:
            ax.add_patch(_patch(region, fc="#f4c7c3", ec="#c0392b", hatch="//", lw=1, alpha=0.8))
        else:
            ax.add_patch(_patch(region, fc="#d6eaf8", ec="#2e86c1", lw=1, alpha=0.7))
        cx, cy = region.centroid
        label = f"{region.id}" + (f" {region.name}" if region.name else "")
        ax.text(cx, cy, label, ha="center", va="center", fontsize=7, color="#1b4f72")
    for obstacle in world.obstacles:
        ax.add_patch(_patch(obstacle, fc="#7f8c8d", ec="#2c3e50", lw=1))
    ax.set_xlim(a.xmin - 0.02 * a.width, a.xmax + 0.02 * a.width)
    ax.set_ylim(a.ymin - 0.02 * a.height, a.ymax + 0.02 * a.height)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def draw_state(
    ax: Axes,
    world: World,
    robots: np.ndarray,
    objects: np.ndarray,
    trails: np.ndarray | None = None,
) -> None:
    """Draw robots (discs with ids), objects and optional robot trails (T, N, 2) on ``ax``.

    Robots and trails are one collection each (a 10,000-robot picture takes a second, not a
    minute); robots are labelled with their ids in teams of up to :data:`LABELLED_ROBOTS`.
    """
    colors = [robot_color(world, i) for i in range(len(world.robots))]
    if trails is not None and len(trails) > 1:
        segments = [trails[:, i, :] for i in range(trails.shape[1])]
        ax.add_collection(LineCollection(segments, lw=0.8, colors=colors, alpha=0.6, zorder=2))
    discs = [CirclePatch((x, y), r.radius) for (x, y), r in zip(robots, world.robots, strict=True)]
    ax.add_collection(
        PatchCollection(discs, facecolors=colors, edgecolors="black", linewidths=0.6, zorder=1)
    )
    if len(world.robots) <= LABELLED_ROBOTS:
        for (x, y), robot in zip(robots, world.robots, strict=True):
            ax.text(x, y, str(robot.id), ha="center", va="center", fontsize=6, color="white")
    groups: dict[tuple[str, str], list[int]] = {}  # one marker line per kind and colour
    for j, obj in enumerate(world.objects):
        groups.setdefault((obj.kind, obj.color), []).append(j)
    for (kind, color), members in groups.items():
        marker = {"herdable": "o", "target": "*", "static": "s"}[kind]
        ax.plot(
            objects[members, 0],
            objects[members, 1],
            marker,
            ms=5 if kind != "target" else 9,
            color=color,
            mec="black",
            mew=0.4,
        )


def save_run_picture(
    world: World,
    robot_trails: np.ndarray,
    object_positions: np.ndarray,
    path: str | Path,
    title: str = "",
) -> Path:
    """Save a PNG of the world with robot trails (T, N, 2) and final object positions (M, 2)."""
    fig, ax = plt.subplots(figsize=(6, 6 * world.arena.height / world.arena.width + 0.5), dpi=110)
    try:
        draw_world(ax, world)
        draw_state(ax, world, robot_trails[-1], object_positions, trails=robot_trails)
        if title:
            ax.set_title(title, fontsize=9)
        fig.tight_layout()
        out = Path(path)
        fig.savefig(out)
    finally:
        plt.close(fig)
    return out
