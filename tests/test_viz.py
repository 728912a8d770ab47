"""The replay GIF's tree panel: labels fitted inside the picture, the status legend, "Stopped"."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

from itertools import pairwise
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest
from PIL import Image

from lan2cb.bt import STATUS_COLORS
from lan2cb.viz import StatusFrame, save_gif
from lan2cb.viz.animation import make_figure
from lan2cb.viz.palette import STATUS_PALETTE, legend_entries, status_colors
from lan2cb.viz.tree_panel import draw_status_legend, draw_tree_panel, fit_label, split_label
from lan2cb.world import World

LONG = (
    "Herd every sheep into the northern pen while staying well clear of the forbidden lake",
    "Go",
    "Form a circle of radius two metres around region three and hold it until the others finish",
)
STATUSES = ("Idle", "Running", "Success", "Failure", "Stopped")


def _nodes(n: int) -> tuple[tuple[str, str], ...]:
    """``n`` nodes with long names, up to 5 levels deep, in every status."""
    return tuple((f"{'  ' * min(i, 5)}[{i}] {LONG[i % 3]}", STATUSES[i % 5]) for i in range(n))


def _draw(world: World, nodes: tuple[tuple[str, str], ...]):  # type: ignore[no-untyped-def]
    fig, _, panel = make_figure(world, tree=True)
    assert panel is not None
    legend, legend_px = draw_status_legend(panel)
    artists = draw_tree_panel(panel, nodes, legend_px)
    fig.canvas.draw()
    return fig, panel, legend, artists


@pytest.mark.parametrize("n", [3, 12, 60])
def test_tree_labels_fit_inside_the_picture(world: World, n: int) -> None:
    nodes = _nodes(n)
    fig, panel, legend, artists = _draw(world, nodes)
    try:
        image = fig.bbox
        legend_box = legend.get_window_extent()
        boxes = []
        labels = [a for a in artists if a.get_bbox_patch() is not None]
        for artist in labels:
            box = artist.get_bbox_patch().get_window_extent()
            assert image.x0 <= box.x0 and box.x1 <= image.x1, artist.get_text()
            assert image.y0 <= box.y0 and box.y1 <= image.y1, artist.get_text()
            assert panel.bbox.x0 - 1 <= box.x0 and box.x1 <= panel.bbox.x1 + 1
            assert box.y0 >= legend_box.y1 - 1, "a label covers the legend"
            boxes.append(box)
        for upper, lower in pairwise(boxes):
            assert lower.y1 <= upper.y0 + 0.5, "labels overlap"
        shown = [a.get_text() for a in labels]
        for k, text in enumerate(shown):  # the [idx] prefix is always kept whole
            assert text.startswith(f"[{k}] "), text
            assert max(len(line) for line in text.splitlines()) < len(nodes[k][0])
        font = labels[0].get_fontsize()
        assert 6 <= font <= 9
        if n == 60:
            more = [a.get_text() for a in artists if a.get_bbox_patch() is None]
            assert more == [f"… {n - len(shown)} more nodes"] and len(shown) < n
            assert all(a.get_window_extent().y0 >= legend_box.y1 - 1 for a in artists)
        else:
            assert len(shown) == n
        if n == 3:  # room to spare: the long names are wrapped, not cut, at the largest font
            assert font == 9 and "\n" in shown[0]
    finally:
        plt.close(fig)


def test_legend_lists_every_status_colour(world: World) -> None:
    fig, panel, legend, _ = _draw(world, _nodes(2))
    try:
        assert [t.get_text() for t in legend.get_texts()] == list(STATUSES)
        assert legend.get_title().get_text() == "node status"
        fills = [matplotlib.colors.to_hex(h.get_facecolor()) for h in legend.legend_handles]
        assert fills == [status_colors(s)[0] for s in STATUSES]
        box = legend.get_window_extent()
        assert panel.bbox.x0 - 1 <= box.x0 and box.x1 <= fig.bbox.x1 and box.y0 >= fig.bbox.y0
    finally:
        plt.close(fig)


def test_stopped_has_its_own_colour() -> None:
    stopped = STATUS_PALETTE["Stopped"]
    assert all(stopped[0] != fill for s, (fill, _) in STATUS_COLORS.items() if s != "Stopped")
    assert [e["status"] for e in legend_entries()] == list(STATUSES)
    assert "still running" in legend_entries()[-1]["meaning"]
    assert status_colors("Nonsense") == ("#ffffff", "#9e9e9e")


def test_fit_label_keeps_the_idx() -> None:
    assert split_label("    [12] herd   the sheep") == (2, "[12]", "herd the sheep")
    assert split_label("no index") == (0, "", "no index")
    assert fit_label("[3]", "short", 20) == ["[3] short"]
    assert fit_label("[3]", "herd every sheep into the pen", 16, lines=1) == ["[3] herd every…"]
    two = fit_label("[3]", "herd every sheep into the northern pen now", 18)
    assert two[0] == "[3] herd every" and two[1].startswith("    ") and two[1].endswith("…")
    assert all(len(line) <= 18 for line in two)
    assert fit_label("[123456]", "x y z", 4, lines=1)[0].startswith("[123456]")


def _near(image: np.ndarray, hex_color: str, tol: int = 12) -> np.ndarray:
    """Pixels within ``tol`` of the colour (the GIF's shared palette shifts colours slightly)."""
    rgb = np.array([int(hex_color[i : i + 2], 16) for i in (1, 3, 5)])
    return np.all(np.abs(image.astype(int) - rgb) <= tol, axis=-1)


def test_gif_shows_the_panel_legend_and_stopped(world: World, tmp_path: Path) -> None:
    times = np.linspace(0.0, 2.0, 6)
    robots = np.tile(np.array([[1.0, 1.0], [2.0, 1.0], [3.0, 1.0]]), (6, 1, 1))
    objects = np.tile(np.array([[5.0, 5.0]]), (6, 1, 1))
    running = tuple((label, "Running") for label, _ in _nodes(4))
    stopped = tuple(
        (label, "Stopped" if i == 1 else "Success") for i, (label, _) in enumerate(running)
    )
    timeline = [StatusFrame(0.0, running), StatusFrame(2.0, stopped)]
    path = save_gif(world, times, robots, objects, tmp_path / "r.gif", timeline, title="t")
    gif = Image.open(path)
    gif.seek(gif.n_frames - 1)
    last = np.asarray(gif.convert("RGB"))
    hits = _near(last, STATUS_PALETTE["Stopped"][0])
    assert hits.sum() > 200  # the stopped node's box (and the legend swatch)
    right = last.shape[1] * 0.6
    assert np.nonzero(hits)[1].min() >= right  # only in the side panel
    gif.seek(0)
    first = np.asarray(gif.convert("RGB"))
    assert _near(first, STATUS_PALETTE["Stopped"][0]).sum() < hits.sum()  # the legend swatch only
