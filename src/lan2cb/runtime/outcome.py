"""What a run did (:class:`RunOutcome`), the tree's statuses over time, and the final plan.

``Stopped`` is not a tree status (a tree holds ``Idle``, ``Running``, ``Success``, ``Failure``):
it is how the run's record shows a node that was still ``Running`` when the run ended, whatever
ended it (the mission-finish condition, a limit, an interruption, an error), so that the end of a
run never looks like work still going on. It appears in ``result.json``'s ``final_statuses``, in
the last frame of the executive's timeline (the GIF's last frames) and as the ``stopped`` list of
the session's ``run_end`` event; ``plan/bt.json`` keeps the tree as it was (``Running``).

Faults are kept as :class:`FaultRecord` s (``result.json``'s ``fault_list``), and
:func:`fault_lines` turns them into the bounded console lines that end a run.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..bt import Node
from ..viz.animation import StatusFrame
from .plan import Unit

STOPPED = "Stopped"
"""The recorded status of a node that was running when the run ended."""

MAX_FAULT_MESSAGE_CHARS = 1000
"""Longest message of one fault in ``result.json`` (``session.jsonl`` has it whole)."""
MAX_FAULT_LINES = 10
"""Most faults the end of a run lists on the console (then "... and K more")."""
MAX_FAULT_LINE_CHARS = 240
"""Longest reason on one fault's console line, characters."""


@dataclass
class FaultRecord:
    """One fault of a run: a unit that faulted or that the gate rejected when its node started,
    or the plant's own (a fleet robot's stale pose).

    Attributes:
        unit: the unit id (None for a plant fault).
        node: its node (None for the mission unit and the plant).
        kind: the unit's kind ("execute", "trigger", "finished", "mission_finished"; "fleet").
        error: the error type ("ZeroDivisionError", "Timeout", "budget", "crash", "protocol",
            "bad_return", "gate", "reload", "fleet", ...).
        message: what went wrong, in plain words (with the unit's line when known).
        t: simulated seconds when it happened.
        effect: what it did to the run ("node 2 failed", "mission_finished can no longer end the
            run", or for the plant the robot or object concerned).
    """

    unit: str | None
    node: int | None
    kind: str
    error: str
    message: str
    t: float
    effect: str = ""

    def describe(self) -> str:
        """``Error: message`` (the message alone for the gate and the plant)."""
        return describe_fault(self.error, self.message)

    def to_data(self) -> dict[str, Any]:
        """The record as ``result.json`` holds it (the message bounded)."""
        message = self.message
        if len(message) > MAX_FAULT_MESSAGE_CHARS:
            message = f"{message[:MAX_FAULT_MESSAGE_CHARS]} ... ({len(message)} characters)"
        return {"unit": self.unit, "node": self.node, "kind": self.kind, "error": self.error,
                "message": message, "t": self.t, "effect": self.effect}  # fmt: skip


def describe_fault(error: str, message: str) -> str:
    """A fault's reason: ``Error: message``, or the message alone for the gate (it says so) and
    the plant."""
    return f"{error}: {message}" if error and error not in ("fleet", "gate") else message


def fault_line(fault: dict[str, Any]) -> str:
    """One fault of ``result.json``'s ``fault_list`` as one console line: who, why, what it did.

    Example:
        fault_line(f)  # "fault: node2.execute at 0.05 s: Timeout: still running ...; node 2 failed"
    """
    who = fault.get("unit") or f"fleet {fault.get('effect', '')}".strip()
    message = " ".join(str(fault.get("message", "")).split())
    reason = describe_fault(str(fault.get("error") or ""), message)
    if len(reason) > MAX_FAULT_LINE_CHARS:
        reason = reason[: MAX_FAULT_LINE_CHARS - 3].rstrip() + "..."
    effect = fault.get("effect") if fault.get("unit") else ""
    t = fault.get("t")
    when = f" at {float(t):.2f} s" if isinstance(t, int | float) else ""
    return f"fault: {who}{when}: {reason}" + (f"; {effect}" if effect else "")


def fault_lines(faults: list[dict[str, Any]], limit: int = MAX_FAULT_LINES) -> list[str]:
    """The console lines of a run's faults: one per fault, at most ``limit``, then
    "... and K more faults (session.jsonl has every one)"."""
    lines = [fault_line(f) for f in faults[:limit]]
    if len(faults) > limit:
        lines.append(f"... and {len(faults) - limit} more faults (session.jsonl has every one)")
    return lines


@dataclass(frozen=True)
class Deployment:
    """One deployment of a unit: the unit, the identity of its node then (idx, node type, task
    name; None for the mission unit) and its number in deployment order (from 1)."""

    unit: Unit
    node_key: tuple[int, str, str] | None
    seq: int


@dataclass
class RunOutcome:
    """What a run did: why it stopped, the final tree, counts and the timeline of statuses."""

    mission_finished: bool
    stop_reason: str
    sim_time: float
    ticks: int
    wall_s: float
    tree: Node
    faults: int
    gate_failures: int
    replans: int
    shield: dict[str, int]
    timeline: list[StatusFrame] = field(default_factory=list)
    deployed: dict[str, Unit] = field(default_factory=dict)
    """The last unit deployed under each unit id."""
    stop_message: str = ""
    unit_times: dict[str, float] = field(default_factory=dict)
    """Seconds each unit ran in the sandbox (by unit id; empty if the sandbox does not count)."""
    sandbox: dict[str, Any] = field(default_factory=dict)
    """The sandbox worker's hardening report (``Sandbox.hardening``)."""
    deployments: list[Deployment] = field(default_factory=list)
    """Every deployment, in order (units of nodes a replan replaced included)."""
    fault_list: list[dict[str, Any]] = field(default_factory=list)
    """Every fault, in order (:meth:`FaultRecord.to_data`)."""
    fault_decided: bool = False
    """True when a fault decided the outcome: a node ended as Failure because one of its units
    faulted, or the mission-finish unit faulted (and could no longer end the run)."""

    @property
    def final_statuses(self) -> dict[str, str]:
        """Each node's status at the end, ``Stopped`` for a node still running (by idx)."""
        return final_statuses(self.tree)

    def plan_units(self) -> tuple[dict[str, Unit], list[Deployment]]:
        """The units of the final plan (by unit id) and the superseded deployments."""
        return split_units(self.tree, self.deployments)


def stop_message(
    reason: str, error: str, limit: float, max_wall: float | None, grace_s: float
) -> str:
    """Why a run ended, in one line (``error``: the message of an error or interruption)."""
    if reason == "mission_finished":
        return "mission_finished returned True"
    if reason == "tree_done":
        return (f"every task of the behavior tree finished but mission_finished stayed False "
                f"for {grace_s:g} s")  # fmt: skip
    if reason == "max_time":
        return f"the time limit of {limit:g} s simulated was reached"
    if reason == "max_wall":
        return f"the wall-clock limit of {max_wall:g} s (--max-wall) was reached"
    return error or reason


def node_key(node: Node) -> tuple[int, str, str]:
    """A node's identity across replans (as :func:`lan2cb.bt.merge_statuses` matches nodes)."""
    return (node.idx, node.node_type, node.task_name)


def final_statuses(tree: Node) -> dict[str, str]:
    """``{idx: status}`` of every node, ``Stopped`` for the ones still ``Running``."""
    return {str(n.idx): STOPPED if n.status == "Running" else n.status for n in tree.iter_nodes()}


def running_nodes(tree: Node) -> list[int]:
    """The idx of every node still ``Running``, in pre-order."""
    return [n.idx for n in tree.iter_nodes() if n.status == "Running"]


def timeline_frame(tree: Node, t: float) -> StatusFrame:
    """The tree's statuses at time ``t``, as (indented label, status) pairs in pre-order."""
    nodes: list[tuple[str, str]] = []

    def walk(node: Node, depth: int) -> None:
        # the GIF panel wraps and shortens labels to its room; this only bounds absurd names
        name = node.task_name if len(node.task_name) <= 120 else node.task_name[:119] + "…"
        nodes.append((f"{'  ' * depth}[{node.idx}] {name}", node.status))
        for child in node.children:
            walk(child, depth + 1)

    walk(tree, 0)
    return StatusFrame(t, tuple(nodes))


def stopped_frame(tree: Node, t: float) -> StatusFrame:
    """The last frame of a run ended at ``t``: running nodes shown as ``Stopped``."""
    frame = timeline_frame(tree, t)
    nodes = tuple((label, STOPPED if s == "Running" else s) for label, s in frame.nodes)
    return StatusFrame(t, nodes)


def split_units(
    tree: Node, deployments: list[Deployment]
) -> tuple[dict[str, Unit], list[Deployment]]:
    """Split a run's deployments into the final plan's units and the superseded ones.

    A unit belongs to the final plan when it is the last one deployed under its id and its node
    is still the same node in the final tree (same idx, type and task name); the mission unit
    always does. Units of nodes a replan replaced (or renamed) are superseded.
    """
    current = {n.idx: node_key(n) for n in tree.iter_nodes()}
    final: dict[str, Deployment] = {}
    superseded: list[Deployment] = []
    for deployment in deployments:
        unit = deployment.unit
        if unit.node is None or current.get(unit.node) == deployment.node_key:
            earlier = final.get(unit.unit_id)
            if earlier is not None:
                superseded.append(earlier)
            final[unit.unit_id] = deployment
        else:
            superseded.append(deployment)
    superseded.sort(key=lambda d: d.seq)
    return {uid: d.unit for uid, d in final.items()}, superseded
