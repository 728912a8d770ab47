"""The dynamic part of the state handed to code units each tick (the static world is sent once):
time, robots (with whether their command is done), objects, coverage and the behavior tree's
nodes with their statuses and start/finish times."""

from __future__ import annotations

from typing import Any

from ..behaviors.controller import Controller
from ..bt import FINISHED, Node
from ..sim import Simulator


class NodeClock:
    """When each behavior-tree node started and finished running, in simulated seconds.

    Example:
        clock.observe(tree, sim.time); started = clock.started[3]
    """

    def __init__(self) -> None:
        self.started: dict[int, float] = {}
        self.finished: dict[int, float] = {}

    def observe(self, tree: Node, t: float) -> None:
        """Record the nodes that started or finished since the last observation, at time ``t``.

        A node that is Idle or Running again (after a replan) loses its finish time.
        """
        for node in tree.iter_nodes():
            if node.status != "Idle":
                self.started.setdefault(node.idx, t)
            if node.status in FINISHED:
                self.finished.setdefault(node.idx, t)
            else:
                self.finished.pop(node.idx, None)
                if node.status == "Idle":
                    self.started.pop(node.idx, None)

    def rows(self, tree: Node) -> list[list[Any]]:
        """The nodes as ``[idx, task_name, node_type, status, started_at, finished_at,
        robot_ids]`` rows, root first (the wire form of ``state.nodes``)."""
        return [
            [n.idx, n.task_name, n.node_type, n.status, self.started.get(n.idx),
             self.finished.get(n.idx), list(n.robot_ids)]
            for n in tree.iter_nodes()
        ]  # fmt: skip


def dynamic_state(
    sim: Simulator,
    controller: Controller | None = None,
    nodes: list[list[Any]] | None = None,
) -> dict[str, Any]:
    """Time, robot and object positions/velocities, region coverage and, during a run, whether
    each robot's command is done and the tree's nodes, as plain JSON-able data.

    This is the ``dynamic_state`` the sandbox worker turns into the read-only ``state`` object.
    """
    pos = sim.robot_positions.tolist()
    vel = sim.robot_velocities.tolist()
    head = sim.robot_headings.tolist()
    opos = sim.object_positions.tolist()
    ovel = sim.object_velocities.tolist()
    done = controller.done_flags(pos) if controller is not None else [True] * len(pos)
    return {
        "time": round(sim.time, 9),
        "robots": [
            {"id": rid, "position": pos[i], "velocity": vel[i], "heading": head[i], "done": done[i]}
            for i, rid in enumerate(sim.robot_ids)
        ],
        "objects": [
            {"id": oid, "position": opos[j], "velocity": ovel[j]}
            for j, oid in enumerate(sim.object_ids)
        ],
        "coverage": {str(k): v for k, v in sim.coverages().items()}
        if sim.coverage_tracker is not None
        else {},
        "nodes": nodes or [],
    }
