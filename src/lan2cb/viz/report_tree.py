"""The behavior-tree parts of the run report: each node's status over simulated time (from the
session's ``tree`` events) and the final tree, as plain data for the report template, coloured with
:data:`lan2cb.viz.palette.STATUS_PALETTE` (idle grey, running blue, finished green, failed red, and
amber for ``Stopped``: still running when the run ended)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

from ..idranges import format_ids
from .palette import status_colors

__all__ = ["build_timeline", "ids_text", "status_colors", "tree_view"]


def ids_text(ids: list[Any]) -> str:
    """Integer ids as short text, consecutive runs collapsed (``[0, 1, 2, 5]`` -> ``"0–2, 5"``).

    Args:
        ids: the ids (non-integers are shown as they are).

    Returns:
        The text, ``""`` for no ids.

    Example:
        ids_text([0, 1, 2, 3, 7])
    """
    if not all(isinstance(i, int) and not isinstance(i, bool) for i in ids):
        return ", ".join(str(i) for i in ids)
    return format_ids(ids, dash="–")


def _walk(node: dict[str, Any], depth: int = 0) -> Iterator[tuple[int, dict[str, Any]]]:
    yield depth, node
    for child in node.get("children") or []:
        if isinstance(child, dict):
            yield from _walk(child, depth + 1)


def tree_view(node: dict[str, Any]) -> dict[str, Any]:
    """A tree (its JSON data, as in ``bt.json``) for the report template, recursively.

    Args:
        node: the node's data (``idx``, ``node_type``, ``task_name``, ``status``, ``children``, ...).

    Returns:
        ``{"idx", "kind", "task", "status", "fill", "stroke", "details", "conditions": [(label,
        text)], "children": [...]}``.

    Example:
        view = tree_view(json.loads(Path("plan/bt.json").read_text()))
    """
    fill, stroke = status_colors(node.get("status"))
    details = []
    for key, label in (
        ("robot_ids", "robots"),
        ("object_ids", "objects"),
        ("region_ids", "regions"),
    ):
        if node.get(key):
            details.append(f"{label} {ids_text(list(node[key]))}")
    if node.get("points"):
        details.append(f"{len(node['points'])} points")
    conditions = [
        (label, str(node[key]))
        for key, label in (
            ("constraints", "constraints"),
            ("trigger_condition", "trigger"),
            ("finish_condition", "finish"),
            ("hints", "hints"),
        )
        if node.get(key)
    ]
    kind = str(node.get("node_type", "?"))
    if node.get("action_type"):
        kind = f"{kind} · {node['action_type']}"
    return {
        "idx": node.get("idx", "?"),
        "kind": kind,
        "task": str(node.get("task_name", "")),
        "status": str(node.get("status", "?")),
        "fill": fill,
        "stroke": stroke,
        "details": " · ".join(details),
        "conditions": conditions,
        "children": [tree_view(c) for c in node.get("children") or [] if isinstance(c, dict)],
    }


def _tick_step(span: float) -> float:
    for step in (0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000):
        if span / step <= 10:
            return float(step)
    return 10.0 ** math.ceil(math.log10(max(span, 1.0) / 10))


def _pct(t: float, axis: float) -> float:
    return round(100.0 * t / axis, 3)


def build_timeline(events: list[dict[str, Any]], end_time: float) -> dict[str, Any]:
    """Each node's status over simulated time, from the session's ``tree`` events.

    Nodes of every tree the run had (replans included) get one row each, in a merged depth-first
    order; a row's segments are its statuses between tree changes, drawn up to the axis end.

    Args:
        events: the session events, in order.
        end_time: the simulated end of the run in seconds.

    Returns:
        ``{"rows": [{"idx", "depth", "kind", "task", "was", "segments": [{"status", "start",
        "end", "left", "width", "fill", "stroke"}], "marks": [...]}], "ticks": [{"t", "left"}],
        "end": {"t", "left"}, "axis_s"}``; ``left``/``width`` are percentages of the axis.

    Example:
        timeline = build_timeline(list(read_session(path)), 17.0)
    """
    frames = [
        (float(e.get("t") or 0.0), e["tree"])
        for e in events
        if e.get("event") == "tree" and isinstance(e.get("tree"), dict)
    ]
    end = max([end_time, *(t for t, _ in frames)]) if frames else max(end_time, 0.0)
    axis = end * 1.06 if end > 0 else 1.0
    order: list[Any] = []
    rows: dict[Any, dict[str, Any]] = {}
    for t, tree in frames:
        present = list(_walk(tree))
        here = {n.get("idx") for _, n in present}
        prev = None
        for depth, node in present:
            idx = node.get("idx")
            if idx not in rows:
                pos = 0 if prev is None else order.index(prev) + 1
                while (
                    pos < len(order)
                    and order[pos] not in here
                    and rows[order[pos]]["depth"] >= depth
                ):
                    pos += 1
                order.insert(pos, idx)
                rows[idx] = {"idx": idx, "was": [], "changes": [], "marks": []}
            row = rows[idx]
            task = str(node.get("task_name", ""))
            if row.get("task") not in (None, task) and row["task"] not in row["was"]:
                row["was"].append(row["task"])
            kind = str(node.get("node_type", "?"))
            if node.get("action_type"):
                kind = f"{kind} · {node['action_type']}"
            row.update(depth=depth, task=task, kind=kind)
            row["changes"].append((t, str(node.get("status", "?"))))
            prev = idx
        for idx, row in rows.items():
            if idx not in here and row["changes"] and row["changes"][-1][1] is not None:
                row["changes"].append((t, None))
    for e in events:
        if e.get("event") in ("trigger", "fault") and e.get("node") in rows:
            t = float(e.get("t") or 0.0)
            label = "trigger fired" if e["event"] == "trigger" else f"fault: {e.get('error', '')}"
            rows[e["node"]]["marks"].append(
                {"kind": e["event"], "left": _pct(t, axis), "title": f"{label} at {t:g} s"}
            )
    out_rows = []
    for idx in order:
        row = rows[idx]
        segments: list[dict[str, Any]] = []
        changes = row.pop("changes")
        for i, (start, status) in enumerate(changes):
            stop = changes[i + 1][0] if i + 1 < len(changes) else axis
            if status is None or stop <= start:
                continue
            if segments and segments[-1]["status"] == status and segments[-1]["end"] == start:
                segments[-1]["end"] = stop
            else:
                segments.append({"status": status, "start": start, "end": stop})
        for s in segments:
            s["fill"], s["stroke"] = status_colors(s["status"])
            s["left"], s["width"] = _pct(s["start"], axis), _pct(s["end"] - s["start"], axis)
            s["title"] = f"{s['status']} {s['start']:g}–{min(s['end'], end):g} s"
        out_rows.append({**row, "segments": segments})
    step = _tick_step(end if end > 0 else 1.0)
    ticks = [
        {"t": f"{k * step:g}", "left": _pct(k * step, axis)}
        for k in range(int(end / step + 1e-9) + 1)
    ]
    return {
        "rows": out_rows,
        "ticks": ticks,
        "end": {"t": f"{end:g}", "left": _pct(end, axis)},
        "axis_s": axis,
    }
