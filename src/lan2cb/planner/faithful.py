"""``--faithful``: the paper's LLM-driven bookkeeping. The LLM picks the ready actions and updates
the statuses after a finish, instead of the deterministic tree semantics (which stay the default:
cheaper, and they cannot hallucinate).

The replies are validated as :class:`~lan2cb.planner.replies.ReadyReply` and
:class:`~lan2cb.planner.replies.StatusReply`; answers that name unknown, non-action or finished
nodes, that start two actions driving one robot (or one a running action drives), that finish an
action that has not finished, or whose statuses break the tree's rules (a robot of two unfinished
actions under a Parallel), are repaired like any other bad answer.
"""

from __future__ import annotations

from ..bt import Node, check_tree, render_text, tree_from_data
from ..bt.model import STATUSES
from ..errors import Problem, ValidationError
from .dialogue import Dialogue
from .replies import ReadyReply, StatusReply, parse_reply

__all__ = ["STATUSES", "FaithfulBookkeeper", "accept_ready", "accept_statuses"]


def _idx_text(tree: Node) -> str:
    idxs = [n.idx for n in tree.iter_nodes()]
    shown = ", ".join(str(i) for i in idxs[:20])
    return shown + (", ..." if len(idxs) > 20 else "")


def accept_ready(tree: Node, text: str) -> list[Node]:
    """The ready actions an LLM reply ``{"ready": [idx, ...]}`` names (duplicates dropped).

    Args:
        tree: the current tree.
        text: the reply.

    Returns:
        The nodes of ``tree`` (not copies), in the reply's order.

    Raises:
        ValidationError: a bad shape, an idx that is not a node of the tree, a composite, or a
            finished action.
    """
    reply = parse_reply(ReadyReply, text, "ready", "the ready nodes")
    nodes: list[Node] = []
    problems: list[Problem] = []
    for k, idx in enumerate(reply.ready):
        node = tree.get(idx)
        where = f"ready[{k}]"
        if node is None:
            problems.append(
                Problem(where, f"{idx} is not a node of the tree (its idx: {_idx_text(tree)})")
            )
        elif not node.is_action:
            problems.append(Problem(where, f"{idx} is a {node.node_type} node, not an action node"))
        elif node.is_finished:
            problems.append(Problem(where, f"node {idx} is already finished ({node.status})"))
        elif node not in nodes:
            nodes.append(node)
    problems += _shared_robots(tree, nodes)
    if problems:
        raise ValidationError(problems)
    return nodes


def _shared_robots(tree: Node, ready: list[Node]) -> list[Problem]:
    """A problem per ready action that would drive a robot another ready or running action
    drives (a robot follows one action at a time, whatever the tree's structure allows)."""
    driver: dict[int, Node] = {}
    for node in tree.actions():
        if node.status == "Running" and node not in ready:
            for robot in node.robot_ids:
                driver.setdefault(robot, node)
    problems = []
    for k, node in enumerate(ready):
        clash = next(((r, driver[r]) for r in node.robot_ids if r in driver), None)
        if clash is not None:
            robot, other = clash
            how = "is running" if other.status == "Running" and other not in ready else "is ready"
            problems.append(Problem(
                f"ready[{k}]",
                f"node {node.idx} drives robot {robot}, which node {other.idx} also drives (it "
                f"{how}): a robot can follow one action at a time, so name only one of them",
            ))  # fmt: skip
        for robot in node.robot_ids:
            driver.setdefault(robot, node)
    return problems


def accept_statuses(tree: Node, idx: int, outcome: str, text: str) -> Node:
    """The tree with the statuses of an LLM reply ``{"statuses": {"<idx>": status, ...}}``.

    Nodes the reply leaves out keep their status; the action that has just finished gets
    ``outcome`` even when the reply leaves it out.

    Args:
        tree: the tree before the finish.
        idx: the action that has just finished.
        outcome: ``"Success"`` or ``"Failure"``.
        text: the reply.

    Returns:
        A new tree.

    Raises:
        ValidationError: a bad shape or status, an idx that is not a node of the tree, another
            outcome for ``idx``, or another action finished.
    """
    reply = parse_reply(StatusReply, text, "statuses", "the statuses")
    statuses = reply.by_idx()
    problems: list[Problem] = []
    nodes = {n.idx: n for n in tree.iter_nodes()}
    for key, status in statuses.items():
        node = nodes.get(key)
        where = f"statuses.{key}"
        if node is None:
            problems.append(
                Problem(where, f"{key} is not a node of the tree (its idx: {_idx_text(tree)})")
            )
        elif key == idx and status != outcome:
            problems.append(Problem(where, f"node {idx} has just finished: {outcome}"))
        elif (
            node.is_action
            and key != idx
            and not node.is_finished
            and status in ("Success", "Failure")
        ):
            problems.append(Problem(where, f"action {key} has not finished; only node {idx} has"))
    if problems:
        raise ValidationError(problems)
    statuses[idx] = outcome
    data = tree.to_data()
    stack = [data]
    while stack:
        node = stack.pop()
        node["status"] = statuses.get(node["idx"], node["status"])
        stack.extend(node.get("children", []))
    updated = tree_from_data(data)
    problems = check_tree(updated)  # (a finished action set back may now share its robots)
    if problems:
        raise ValidationError(problems)
    return updated


class FaithfulBookkeeper:
    """Ready-node selection and status updates by the LLM (``select_ready`` / ``apply_finish``)."""

    def __init__(self, dialogue: Dialogue) -> None:
        self.dialogue = dialogue
        self.system = dialogue.prompts.render("system")

    def select_ready(self, tree: Node) -> list[Node]:
        """The actions the LLM says may run now (repaired until they are actions of ``tree``)."""
        user = self.dialogue.prompts.render("ready", tree=render_text(tree, details=True))
        return self.dialogue.ask(
            "ready",
            self.dialogue.messages(self.system, user),
            lambda text: accept_ready(tree, text),
        )

    def apply_finish(self, tree: Node, idx: int, success: bool) -> Node:
        """The tree after action ``idx`` finished, with the statuses the LLM gives."""
        outcome = "Success" if success else "Failure"
        user = self.dialogue.prompts.render(
            "status", idx=idx, outcome=outcome, tree=render_text(tree, details=True)
        )
        return self.dialogue.ask(
            "status",
            self.dialogue.messages(self.system, user),
            lambda text: accept_statuses(tree, idx, outcome, text),
            meta={"node": idx},
        )
