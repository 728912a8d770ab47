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
        robot_ids, points]`` rows, root first (the wire form of ``state.nodes``; points as
        ``[[x, y], ...]``, which the sandbox sends its worker only when they change)."""
        return [
            [n.idx, n.task_name, n.node_type, n.status, self.started.get(n.idx),
             self.finished.get(n.idx), list(n.robot_ids), [[x, y] for x, y in n.points]]
            for n in tree.iter_nodes()
        ]  # fmt: skip


def dynamic_state(
    sim: Simulator,
    controller: Controller | None = None,
    nodes: list[list[Any]] | None = None,
    *,
    compact: bool = False,
    blocked: list[int] | None = None,
) -> dict[str, Any]:
    """Time, robot and object positions/velocities, region coverage and, during a run, whether
    each robot's command is done and the tree's nodes, as plain JSON-able data.

    This is the ``dynamic_state`` the sandbox worker turns into the read-only ``state`` object.
    By default ``robots`` and ``objects`` are lists of one dict per robot or object; with
    ``compact`` they are columns (``{"id": [...], "position": [x0, y0, x1, y1, ...],
    "velocity": [...], "heading": [...], "done": [...]}``, objects without heading and done):
    a few flat lists whatever the team's size, which the executive sends to the sandbox each tick
    (:func:`expand_state` gives the per-robot form of the same values). ``blocked``: the ids of
    the robots reported stuck (:mod:`.stuck`), the state's ``"blocked"`` list in both forms.
    """
    rpos = sim.robot_positions
    done = controller.done_flags(rpos) if controller is not None else [True] * len(rpos)
    coverage = (
        {str(k): v for k, v in sim.coverages().items()} if sim.coverage_tracker is not None else {}
    )
    if compact:
        return {
            "time": round(sim.time, 9),
            "robots": {
                "id": list(sim.robot_ids),
                "position": rpos.ravel().tolist(),
                "velocity": sim.robot_velocities.ravel().tolist(),
                "heading": sim.robot_headings.tolist(),
                "done": done,
            },
            "objects": {
                "id": list(sim.object_ids),
                "position": sim.object_positions.ravel().tolist(),
                "velocity": sim.object_velocities.ravel().tolist(),
            },
            "coverage": coverage,
            "nodes": nodes or [],
            "blocked": blocked or [],
        }
    pos = rpos.tolist()
    vel = sim.robot_velocities.tolist()
    head = sim.robot_headings.tolist()
    opos = sim.object_positions.tolist()
    ovel = sim.object_velocities.tolist()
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
        "coverage": coverage,
        "nodes": nodes or [],
        "blocked": blocked or [],
    }


def expand_state(state: dict[str, Any]) -> dict[str, Any]:
    """The per-robot form of a dynamic state (a state in that form already is returned as is).

    Args:
        state: a :func:`dynamic_state`, compact or not.

    Returns:
        The state with ``robots`` and ``objects`` as lists of one dict each (equal values).

    Example:
        prompt_state = expand_state(dynamic_state(sim, controller, compact=True))
    """
    robots, objects = state.get("robots"), state.get("objects")
    if type(robots) is not dict and type(objects) is not dict:
        return state
    out = dict(state)
    if type(robots) is dict:
        pos, vel = robots["position"], robots["velocity"]
        head, done = robots["heading"], robots["done"]
        out["robots"] = [
            {"id": rid, "position": pos[2 * i : 2 * i + 2], "velocity": vel[2 * i : 2 * i + 2],
             "heading": head[i], "done": done[i]}
            for i, rid in enumerate(robots["id"])
        ]  # fmt: skip
    if type(objects) is dict:
        opos, ovel = objects["position"], objects["velocity"]
        out["objects"] = [
            {"id": oid, "position": opos[2 * j : 2 * j + 2], "velocity": ovel[2 * j : 2 * j + 2]}
            for j, oid in enumerate(objects["id"])
        ]
    return out
