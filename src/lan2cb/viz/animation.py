"""The run animation (``replay.gif``): arena, regions, obstacles, robot trails, objects, and the
behavior tree's statuses over time in a side panel (idle grey, running blue, finished green, failed
red, stopped amber) with a legend of those colours; labels are fitted to the panel
(:mod:`.tree_panel`)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from PIL import Image

from ..world.model import World
from .palette import STATUS_PALETTE
from .picture import draw_world, robot_color
from .tree_panel import draw_status_legend, draw_tree_panel


@dataclass(frozen=True)
class StatusFrame:
    """The tree's statuses from simulated time ``t`` on: ``(label, status)`` per node, in tree order."""

    t: float
    nodes: tuple[tuple[str, str], ...]


def _status_at(timeline: Sequence[StatusFrame], t: float) -> StatusFrame | None:
    current = None
    for frame in timeline:
        if frame.t <= t + 1e-9:
            current = frame
        else:
            break
    return current


def make_figure(world: World, *, tree: bool) -> tuple[Figure, Axes, Axes | None]:
    """The GIF's figure: the arena drawn on the left and, with ``tree``, an empty side panel.

    Args:
        world: the scene (its aspect ratio sets the figure's height).
        tree: whether to add the tree panel.

    Returns:
        ``(figure, arena axes, panel axes or None)``; the panel's limits are 0..1, its axis off.
    """
    aspect = world.arena.height / world.arena.width
    fig = plt.figure(figsize=(10.0 if tree else 6.0, max(3.8, 6 * aspect + 0.6)), dpi=80)
    ax = fig.add_axes((0.07, 0.08, 0.52 if tree else 0.9, 0.84))
    draw_world(ax, world)
    if not tree:
        return fig, ax, None
    panel = fig.add_axes((0.62, 0.02, 0.37, 0.91))
    panel.set_axis_off()
    panel.set_xlim(0, 1)
    panel.set_ylim(0, 1)
    return fig, ax, panel


def save_gif(
    world: World,
    times: np.ndarray,
    robots: np.ndarray,
    objects: np.ndarray,
    path: str | Path,
    timeline: Sequence[StatusFrame] = (),
    *,
    max_frames: int = 80,
    fps: int = 10,
    title: str = "",
) -> Path:
    """Write an animated GIF of a recorded run.

    Args:
        world: the scene.
        times: (T,) simulated times of the recorded frames, s.
        robots: (T, N, 2) robot positions, metres.
        objects: (T, M, 2) object positions, metres.
        path: output .gif path.
        timeline: tree statuses over time (drawn as a side panel when given).
        max_frames: frames are sampled evenly from the recording down to this many.
        fps: frames per second of the GIF.
        title: text above the arena.
    """
    n_t = len(times)
    picks = np.unique(np.linspace(0, n_t - 1, min(max_frames, n_t)).round().astype(int))
    has_tree = bool(timeline)
    fig, ax, tree_ax = make_figure(world, tree=has_tree)
    colors = [robot_color(world, i) for i in range(len(world.robots))]
    trails = LineCollection([], lw=0.8, colors=colors, alpha=0.6, zorder=2, animated=True)
    ax.add_collection(trails, autolim=False)  # one collection: 10,000 trails draw like one
    robot_dots = ax.scatter(robots[0, :, 0], robots[0, :, 1], s=60, c=colors, edgecolors="black",
                            zorder=5, animated=True)  # fmt: skip
    dynamic: list[Any] = [trails, robot_dots]
    obj_dots = None
    if len(world.objects):
        obj_dots = ax.scatter(objects[0, :, 0], objects[0, :, 1], s=18,
                              c=[o.color for o in world.objects], edgecolors="black",
                              linewidths=0.3, zorder=4, animated=True)  # fmt: skip
        dynamic.append(obj_dots)
    heading = fig.text(0.33 if has_tree else 0.52, 0.95, "", ha="center", fontsize=9, animated=True)
    frames = []
    try:
        legend_px = draw_status_legend(tree_ax)[1] if tree_ax is not None else 0.0
        fig.canvas.draw()  # the static background; redrawn only when the tree's statuses change
        background = fig.canvas.copy_from_bbox(fig.bbox)
        panel: list[Any] = []
        shown: StatusFrame | None = None
        for k in picks:
            if tree_ax is not None:
                status = _status_at(timeline, float(times[k]))
                if status is not shown:
                    for artist in panel:
                        artist.remove()
                    panel = draw_tree_panel(tree_ax, status.nodes, legend_px) if status else []
                    shown = status
                    fig.canvas.draw()
                    background = fig.canvas.copy_from_bbox(fig.bbox)
            fig.canvas.restore_region(background)
            trails.set_segments(list(robots[: k + 1].swapaxes(0, 1)))
            robot_dots.set_offsets(robots[k])
            if obj_dots is not None:
                obj_dots.set_offsets(objects[k])
            heading.set_text(f"{title}  t = {times[k]:.1f} s" if title else f"t = {times[k]:.1f} s")
            for artist in dynamic:
                ax.draw_artist(artist)
            fig.draw_artist(heading)
            fig.canvas.blit(fig.bbox)
            frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    finally:
        plt.close(fig)
    return _write_gif(frames, Path(path), fps)


def _write_gif(frames: list[np.ndarray], out: Path, fps: int) -> Path:
    """Encode frames with one palette shared by all frames (far faster than quantising each).

    The palette is computed from a montage of frames spread over the run and the status colours,
    so colours that appear only late (finished nodes in green) are in it.
    """
    sample = [*frames[:: max(1, len(frames) // 8)], frames[-1]]
    swatch = np.zeros((8, sample[0].shape[1], 3), dtype=np.uint8)
    for i, (fill, stroke) in enumerate(STATUS_PALETTE.values()):
        rgb = [int(fill[k : k + 2], 16) for k in (1, 3, 5)]
        swatch[:, i * 20 : (i + 1) * 20] = rgb
        swatch[:, i * 20 + 16 : (i + 1) * 20] = [int(stroke[k : k + 2], 16) for k in (1, 3, 5)]
    montage = Image.fromarray(np.concatenate([*sample, swatch], axis=0))
    palette = montage.quantize(colors=192, method=Image.Quantize.MEDIANCUT)
    images = [
        Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames
    ]
    images[0].save(out, save_all=True, append_images=images[1:], duration=1000 // fps, loop=0)
    return out
