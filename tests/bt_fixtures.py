"""Hand-written behavior trees and a six-robot world shared by the behavior tree tests.

The trees are fixtures written the way an LLM is asked to write them; they are not model output.
"""

from __future__ import annotations

import copy
from typing import Any

from lan2cb.bt import Node, tree_from_data
from lan2cb.world import World, world_from_data

SIX_ROBOT_WORLD: dict[str, Any] = {
    "arena": {"xmin": 0, "xmax": 12, "ymin": 0, "ymax": 8},
    "robots": [{"id": i, "position": [1.0 + i, 1.0]} for i in range(6)],
    "objects": [
        {"id": 0, "kind": "herdable", "position": [6, 5]},
        {"id": 1, "kind": "target", "position": [3, 6], "motion": {"velocity": [0.2, 0]}},
    ],
    "regions": [
        {"id": 0, "name": "r0", "circle": {"center": [2, 6], "radius": 0.8}},
        {"id": 1, "name": "r1", "circle": {"center": [5, 6], "radius": 0.8}},
        {"id": 2, "name": "r2", "circle": {"center": [8, 6], "radius": 0.8}},
        {"id": 3, "name": "r3", "polygon": [[9, 1], [11, 1], [11, 3], [9, 3]]},
    ],
}


def six_robot_world() -> World:
    """Six robots (ids 0-5), objects 0-1, regions 0-3 in a 12 m x 8 m arena."""
    return world_from_data(copy.deepcopy(SIX_ROBOT_WORLD))


def action(idx: int, name: str, robots: list[int], **extra: Any) -> dict[str, Any]:
    """An action node as plain data (``visit_points`` unless ``action_type`` is given)."""
    data: dict[str, Any] = {
        "idx": idx,
        "node_type": "Action",
        "task_name": name,
        "action_type": "visit_points",
        "robot_ids": robots,
    }
    data.update(extra)
    return data


def composite(kind: str, idx: int, name: str, *children: dict[str, Any]) -> dict[str, Any]:
    """A Sequence or Parallel node as plain data."""
    return {"idx": idx, "node_type": kind, "task_name": name, "children": list(children)}


def paper_tree_data() -> dict[str, Any]:
    """The paper's example: three robots visit regions 0-2 while three gather at region 3; then
    all six enclose region 3. Root Sequence[Parallel[visit, gather], enclose]."""
    return composite(
        "Sequence",
        1,
        "mission",
        composite(
            "Parallel",
            2,
            "visit and gather",
            action(3, "visit regions 0-2", [0, 1, 2], region_ids=[0, 1, 2]),
            action(4, "gather at region 3", [3, 4, 5], region_ids=[3]),
        ),
        action(5, "enclose region 3", [0, 1, 2, 3, 4, 5], region_ids=[3]),
    )


def paper_tree() -> Node:
    """:func:`paper_tree_data` validated into a tree."""
    return tree_from_data(paper_tree_data())
