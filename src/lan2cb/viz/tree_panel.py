"""The GIF's side panel: the tree's nodes coloured by status, and a legend of the status colours.

Labels are fitted to the panel: the font size follows the space each node gets (9 pt down to
6 pt), a long task name is wrapped onto a second line or shortened with "…", and the ``[idx]``
prefix is always kept whole. When even the smallest font leaves no room for every node, the last
line says how many nodes are not shown.
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from matplotlib.axes import Axes
from matplotlib.font_manager import FontProperties
from matplotlib.legend import Legend
from matplotlib.patches import Patch

from .palette import legend_entries, status_colors

FONT_MAX = 9.0
"""Largest label font size, points."""
FONT_MIN = 6.0
"""Smallest label font size, points."""
WRAP_FONT_MIN = 6.5
"""Below this font size labels are shortened on one line rather than wrapped onto two."""
LEGEND_FONT = 7.0
"""Font size of the legend, points."""

_LABEL = re.compile(r"^(?P<indent> *)(?P<idx>\[[^\]]*\])?\s*(?P<name>.*)$", re.S)
_BOX_PAD = 0.2
"""Padding of a label's box, in font sizes (matplotlib's ``round,pad=``)."""
_LINE = 1.1
"""Line spacing of a wrapped label, in font sizes."""
_MARGIN_PX = 3.0

__all__ = [
    "FONT_MAX",
    "FONT_MIN",
    "PanelLabel",
    "PanelLayout",
    "draw_status_legend",
    "draw_tree_panel",
    "fit_label",
    "layout_panel",
    "split_label",
]


@dataclass(frozen=True)
class PanelLabel:
    """One node's label as drawn: its text (one or two lines), status and position.

    Attributes:
        text: the label, lines joined by newlines.
        status: the node's status (chooses the colour).
        x: left edge, axes fraction.
        y: vertical centre, axes fraction.
    """

    text: str
    status: str
    x: float
    y: float


@dataclass(frozen=True)
class PanelLayout:
    """Where and how big the panel's labels are.

    Attributes:
        font_size: points.
        labels: the labels shown, top to bottom.
        hidden: nodes left out for lack of room (0 normally).
        more_y: vertical centre of the "… N more" line (axes fraction; used when ``hidden``).
    """

    font_size: float
    labels: tuple[PanelLabel, ...]
    hidden: int = 0
    more_y: float = 0.0


def split_label(label: str) -> tuple[int, str, str]:
    """A timeline label's depth, ``[idx]`` prefix and task name.

    Args:
        label: ``"  [3] herd the sheep"`` (two spaces per depth level), as the executive writes it.

    Returns:
        ``(depth, "[3]", "herd the sheep")``; the prefix is ``""`` if the label has none.
    """
    m = _LABEL.match(label)
    assert m is not None  # the pattern matches any text
    return len(m.group("indent")) // 2, m.group("idx") or "", " ".join(m.group("name").split())


def _shorten(head: str, name: str, chars: int) -> str:
    text = f"{head} {name}" if head and name else head or name
    if len(text) <= chars:
        return text
    room = max(chars - len(head) - (2 if head else 1), 0)
    return (f"{head} " if head else "") + name[:room].rstrip() + "…"


def fit_label(head: str, name: str, chars: int, lines: int = 2) -> list[str]:
    """The label as at most ``lines`` lines of at most ``chars`` characters.

    The ``head`` (the ``[idx]`` prefix) is kept whole even when that exceeds ``chars``; the name is
    wrapped at spaces, its second line indented under the name, and the last line shortened with
    "…" when it still does not fit.

    Args:
        head: the ``[idx]`` prefix (may be ``""``).
        name: the task name.
        chars: characters per line.
        lines: most lines (1: shorten only).

    Returns:
        The lines.

    Example:
        fit_label("[4]", "herd every sheep into the north pen", 20)
    """
    full = f"{head} {name}" if head and name else head or name
    if len(full) <= chars or lines <= 1:
        return [_shorten(head, name, chars)]
    indent = " " * (len(head) + 1 if head else 0)
    wrapped = textwrap.wrap(full, width=max(chars, len(indent) + 4), subsequent_indent=indent)
    if len(wrapped) <= lines:
        return wrapped
    kept = wrapped[: lines - 1]
    rest = " ".join(w.strip() for w in wrapped[lines - 1 :])
    last = indent + rest
    if len(last) > chars:
        last = last[: max(chars - 1, len(indent) + 1)].rstrip() + "…"
    return [*kept, last]


def _char_px(renderer: Any, size: float) -> float:
    """Width of one monospace character at ``size`` points, pixels."""
    prop = FontProperties(family="monospace", size=size)
    width, _, _ = renderer.get_text_width_height_descent("0" * 20, prop, ismath=False)
    return float(width) / 20


def _slot_px(lines: int, size: float, dpi: float) -> float:
    """Height a label of ``lines`` lines takes, box and gap included, pixels."""
    return ((lines - 1) * _LINE + 1.2 + 2 * _BOX_PAD + 0.3) * size * dpi / 72


def layout_panel(
    nodes: Sequence[tuple[str, str]],
    width_px: float,
    height_px: float,
    renderer: Any,
    dpi: float,
    bottom_px: float = 0.0,
) -> PanelLayout:
    """Fit the nodes' labels into a panel.

    Args:
        nodes: ``(label, status)`` per node, in tree order (labels as :func:`split_label` reads).
        width_px: panel width, pixels.
        height_px: panel height, pixels.
        renderer: a matplotlib renderer (measures the font).
        dpi: the figure's dots per inch.
        bottom_px: height kept free at the bottom (for the legend), pixels.

    Returns:
        The layout: the largest font (from :data:`FONT_MAX` down to :data:`FONT_MIN`) at which every
        label fits, wrapped onto two lines where needed (down to 6.5 pt), else shortened.
    """
    parts = [(*split_label(label), status) for label, status in nodes]
    usable = max(height_px - bottom_px - 2 * _MARGIN_PX, 1.0)
    sizes = [FONT_MAX - 0.5 * k for k in range(int((FONT_MAX - FONT_MIN) / 0.5) + 1)]
    tries = [(s, 2) for s in sizes if s >= WRAP_FONT_MIN] + [(s, 1) for s in sizes]
    for size, lines in tries:
        char = _char_px(renderer, size)  # measured per size: hinting rounds glyph widths
        texts = _fit_all(parts, width_px, char, _BOX_PAD * size * dpi / 72, lines)
        if sum(_slot_px(len(t), size, dpi) for t in texts) <= usable:
            break
    slots = [_slot_px(len(t), size, dpi) for t in texts]
    more = _slot_px(1, size, dpi)
    shown = len(texts)
    while shown and sum(slots[:shown]) + (more if shown < len(texts) else 0.0) > usable:
        shown -= 1
    labels = []
    y_px = height_px - _MARGIN_PX
    pad_px = _BOX_PAD * size * dpi / 72
    for (depth, _, _, status), text, slot in zip(parts, texts[:shown], slots, strict=False):
        x_px = _MARGIN_PX + _indent_px(depth, width_px, char) + pad_px
        labels.append(
            PanelLabel("\n".join(text), status, x_px / width_px, (y_px - slot / 2) / height_px)
        )
        y_px -= slot
    return PanelLayout(size, tuple(labels), len(texts) - shown, (y_px - more / 2) / height_px)


def _indent_px(depth: int, width_px: float, char_px: float) -> float:
    """Indentation of a node at ``depth``: 1.5 characters per level, at most 30 % of the panel."""
    return min(depth * 1.5 * char_px, 0.3 * width_px)


def _fit_all(
    parts: list[tuple[int, str, str, str]],
    width_px: float,
    char_px: float,
    pad_px: float,
    lines: int,
) -> list[list[str]]:
    """Every label fitted to the characters its row has room for (box padding included)."""
    out = []
    for depth, head, name, _ in parts:
        room = width_px - 2 * _MARGIN_PX - _indent_px(depth, width_px, char_px) - 2 * pad_px
        chars = max(math.floor(room / char_px), len(head) + 2)
        out.append(fit_label(head, name, chars, lines))
    return out


def draw_tree_panel(ax: Axes, nodes: Sequence[tuple[str, str]], bottom_px: float = 0.0) -> list:
    """Draw the nodes' labels, coloured by status and fitted to ``ax``; returns the artists.

    Args:
        ax: the panel's axes (limits 0..1, axis off).
        nodes: ``(label, status)`` per node, in tree order.
        bottom_px: height kept free at the bottom (the legend's), pixels.

    Returns:
        The text artists (remove them to redraw the panel).
    """
    fig = ax.figure
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    box = ax.bbox
    layout = layout_panel(nodes, box.width, box.height, renderer, fig.dpi, bottom_px)
    artists = []
    for label in layout.labels:
        fill, stroke = status_colors(label.status)
        artists.append(
            ax.text(
                label.x,
                label.y,
                label.text,
                fontsize=layout.font_size,
                va="center",
                ha="left",
                family="monospace",
                linespacing=_LINE,
                bbox={"boxstyle": f"round,pad={_BOX_PAD}", "fc": fill, "ec": stroke, "lw": 0.6},
            )
        )
    if layout.hidden:
        artists.append(
            ax.text(
                _MARGIN_PX / box.width,
                layout.more_y,
                f"… {layout.hidden} more nodes",
                fontsize=layout.font_size,
                va="center",
                family="monospace",
                color="#616e7c",
            )
        )
    return artists


def draw_status_legend(ax: Axes) -> tuple[Legend, float]:
    """Draw the legend of status colours at the bottom of ``ax``.

    Args:
        ax: the panel's axes.

    Returns:
        The legend and its height in pixels (keep that much free below the labels).
    """
    handles = [
        Patch(facecolor=e["fill"], edgecolor=e["stroke"], label=e["status"])
        for e in legend_entries()
    ]
    renderer = ax.figure.canvas.get_renderer()  # type: ignore[attr-defined]
    legend = None
    for ncol in (len(handles), 3, 2, 1):
        if legend is not None:
            legend.remove()
        legend = ax.legend(
            handles=handles,
            loc="lower left",
            bbox_to_anchor=(0.0, 0.0),
            ncol=ncol,
            fontsize=LEGEND_FONT,
            frameon=False,
            handlelength=1.2,
            handletextpad=0.4,
            columnspacing=0.8,
            borderaxespad=0.2,
            title="node status",
            title_fontsize=LEGEND_FONT,
            alignment="left",
        )
        if legend.get_window_extent(renderer).width <= ax.bbox.width:
            break
    assert legend is not None
    return legend, float(legend.get_window_extent(renderer).height) + _MARGIN_PX
