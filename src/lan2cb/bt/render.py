"""Behavior trees as text: an indented outline, a Mermaid flowchart and a Graphviz DOT graph.

Statuses are coloured the same way everywhere: Idle grey, Running blue, Success green, Failure red
(:data:`STATUS_COLORS`). Long id lists are written as range texts (``robots [0-999]``, see
:func:`compact_ids`); short ones as they are.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..idranges import format_ids
from .model import STATUSES, Node

STATUS_COLORS: dict[str, tuple[str, str]] = {
    "Idle": ("#e0e0e0", "#757575"),
    "Running": ("#90caf9", "#1565c0"),
    "Success": ("#a5d6a7", "#2e7d32"),
    "Failure": ("#ef9a9a", "#c62828"),
}
"""Fill and stroke colour (hex RGB) per status."""

_MAX_POINTS = 4

LONG_IDS = 8
"""An id list longer than this, with a run of at least 3 consecutive ids, is shown as a range
text; shorter lists are shown as they are (so the prompts of small teams do not change)."""

__all__ = [
    "LONG_IDS",
    "STATUS_COLORS",
    "compact_ids",
    "ids_text",
    "render_dot",
    "render_mermaid",
    "render_text",
]


def compact_ids(ids: Iterable[int]) -> list[int] | str:
    """The ids as prompts show them: a range text (:func:`lan2cb.idranges.format_ids`) when the
    list has more than :data:`LONG_IDS` ids and a run of 3 or more consecutive ones, else the list.

    Every reply format reads both forms back (:func:`lan2cb.idranges.parse_ids`), in order.

    Args:
        ids: the ids, in their order.

    Returns:
        ``"0-999"`` / ``"0-9, 12, 20-29"``, or the ids as a new list.

    Example:
        compact_ids(range(1000))  # -> "0-999" ; compact_ids([0, 1, 2])  # -> [0, 1, 2]
    """
    items = list(ids)
    if len(items) > LONG_IDS and all(
        isinstance(i, int) and not isinstance(i, bool) and i >= 0 for i in items
    ):
        text = format_ids(items)
        if "-" in text:
            return text
    return items


def ids_text(ids: Iterable[int]) -> str:
    """The ids of :func:`compact_ids` as text: ``"0-999"``, or ``"0, 1, 2"`` for a short list."""
    value = compact_ids(ids)
    return value if isinstance(value, str) else ", ".join(str(i) for i in value)


def _points_text(points: list[tuple[float, float]]) -> str:
    shown = ", ".join(f"({x:g}, {y:g})" for x, y in points[:_MAX_POINTS])
    more = len(points) - _MAX_POINTS
    return f"[{shown}{f', ... +{more} more' if more > 0 else ''}]"


def _action_details(node: Node) -> str:
    parts = []
    for name, ids in (
        ("robots", node.robot_ids),
        ("objects", node.object_ids),
        ("regions", node.region_ids),
    ):
        if ids:
            parts.append(f"{name} [{ids_text(ids)}]")
    if node.points:
        parts.append(f"points {_points_text(node.points)}")
    return ", ".join(parts)


def _head(node: Node) -> str:
    kind = f"Action {node.action_type}" if node.is_action else node.node_type
    return f"[{node.idx}] {kind} {node.task_name!r} ({node.status})"


def render_text(tree: Node, details: bool = False, indent: int = 2) -> str:
    """An indented outline of the tree, one line per node, with statuses.

    Composite lines read ``[1] Sequence 'mission' (Running)``; action lines add the action type and
    their ids: ``[3] Action visit_points 'visit regions' (Idle): robots [0, 1], regions [0]``; a
    long id list is a range text (``robots [0-999]``, :func:`compact_ids`).

    Args:
        tree: the root node.
        details: also print each node's non-empty constraints, trigger, finish condition and hints
            on indented lines below it.
        indent: spaces per tree level.

    Returns:
        The outline, lines joined with newlines (no trailing newline).

    Example:
        print(render_text(tree, details=True))
    """
    lines: list[str] = []
    stack: list[tuple[Node, int]] = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        pad = " " * (indent * depth)
        line = pad + _head(node)
        if node.is_action:
            extra = _action_details(node)
            if extra:
                line += ": " + extra
        lines.append(line)
        if details:
            for name, value in (
                ("constraints", node.constraints),
                ("trigger", node.trigger_condition),
                ("finish", node.finish_condition),
                ("hints", node.hints),
            ):
                if value:
                    lines.append(f"{pad}{' ' * indent}| {name}: {' '.join(value.split())}")
        stack.extend((c, depth + 1) for c in reversed(node.children))
    return "\n".join(lines)


def _numbered(tree: Node) -> list[tuple[int, Node, int | None]]:
    """(pre-order number, node, parent's number) of every node; numbers make safe diagram ids."""
    out: list[tuple[int, Node, int | None]] = []
    stack: list[tuple[Node, int | None]] = [(tree, None)]
    while stack:
        node, parent = stack.pop()
        k = len(out)
        out.append((k, node, parent))
        stack.extend((c, k) for c in reversed(node.children))
    return out


def _mermaid_text(text: str) -> str:
    text = " ".join(text.split())
    for raw, code in (("#", "#35;"), ('"', "#quot;"), ("<", "#lt;"), (">", "#gt;")):
        text = text.replace(raw, code)
    return text


def render_mermaid(tree: Node) -> str:
    """The tree as a Mermaid flowchart (``graph TD``), one CSS class per status.

    Composites are rectangles, actions rounded boxes; each label holds idx, type, task name,
    status, and for actions their robots and regions.

    Args:
        tree: the root node.

    Returns:
        Mermaid source text.

    Example:
        html = f'<pre class="mermaid">{render_mermaid(tree)}</pre>'
    """
    lines = ["graph TD"]
    for status in STATUSES:
        fill, stroke = STATUS_COLORS[status]
        lines.append(f"  classDef {status} fill:{fill},stroke:{stroke},color:#000")
    edges = []
    for k, node, parent in _numbered(tree):
        kind = f"{node.action_type}" if node.is_action else node.node_type
        label = f"[{node.idx}] {kind}<br/>{_mermaid_text(node.task_name)}<br/>{node.status}"
        if node.is_action and (extra := _action_details(node)):
            label += f"<br/>{_mermaid_text(extra)}"
        left, right = ('("', '")') if node.is_action else ('["', '"]')
        lines.append(f"  n{k}{left}{label}{right}:::{node.status}")
        if parent is not None:
            edges.append(f"  n{parent} --> n{k}")
    return "\n".join(lines + edges)


def _dot_text(text: str) -> str:
    return " ".join(text.split()).replace("\\", "\\\\").replace('"', '\\"')


def render_dot(tree: Node) -> str:
    """The tree as a Graphviz DOT digraph, nodes filled by status colour.

    Args:
        tree: the root node.

    Returns:
        DOT source text (``dot -Tsvg`` draws it).

    Example:
        Path("bt.dot").write_text(render_dot(tree))
    """
    lines = [
        "digraph behavior_tree {",
        "  rankdir=TB;",
        '  node [shape=box, fontname="Helvetica"];',
    ]
    edges = []
    for k, node, parent in _numbered(tree):
        kind = f"{node.action_type}" if node.is_action else node.node_type
        parts = [f"[{node.idx}] {kind}", _dot_text(node.task_name), f"({node.status})"]
        if node.is_action and (extra := _action_details(node)):
            parts.append(_dot_text(extra))
        fill, stroke = STATUS_COLORS[node.status]
        label = "\\n".join(parts)
        style = "rounded,filled" if node.is_action else "filled"
        lines.append(
            f'  n{k} [label="{label}", style="{style}", fillcolor="{fill}", color="{stroke}"];'
        )
        if parent is not None:
            edges.append(f"  n{parent} -> n{k};")
    return "\n".join([*lines, *edges, "}"])
