"""Behavior trees as text: an indented outline, a Mermaid flowchart and a Graphviz DOT graph.

Statuses are coloured the same way everywhere: Idle grey, Running blue, Success green, Failure red
(:data:`STATUS_COLORS`).
"""

from __future__ import annotations

from .model import STATUSES, Node

STATUS_COLORS: dict[str, tuple[str, str]] = {
    "Idle": ("#e0e0e0", "#757575"),
    "Running": ("#90caf9", "#1565c0"),
    "Success": ("#a5d6a7", "#2e7d32"),
    "Failure": ("#ef9a9a", "#c62828"),
}
"""Fill and stroke colour (hex RGB) per status."""

_MAX_POINTS = 4

__all__ = ["STATUS_COLORS", "render_dot", "render_mermaid", "render_text"]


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
            parts.append(f"{name} [{', '.join(str(i) for i in ids)}]")
    if node.points:
        parts.append(f"points {_points_text(node.points)}")
    return ", ".join(parts)


def _head(node: Node) -> str:
    kind = f"Action {node.action_type}" if node.is_action else node.node_type
    return f"[{node.idx}] {kind} {node.task_name!r} ({node.status})"


def render_text(tree: Node, details: bool = False, indent: int = 2) -> str:
    """An indented outline of the tree, one line per node, with statuses.

    Composite lines read ``[1] Sequence 'mission' (Running)``; action lines add the action type and
    their ids: ``[3] Action visit_points 'visit regions' (Idle): robots [0, 1], regions [0]``.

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
