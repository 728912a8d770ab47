"""``--faithful``: the paper's LLM-driven bookkeeping. The LLM picks the ready actions and updates
the statuses after a finish, instead of the deterministic tree semantics (which stay the default:
cheaper, and they cannot hallucinate). Answers that name unknown or finished nodes are repaired."""

from __future__ import annotations

from ..bt import Node, render_text, tree_from_data
from ..errors import Problem, ValidationError
from ..jsontext import extract_object
from .dialogue import Dialogue

STATUSES = ("Idle", "Running", "Success", "Failure")


class FaithfulBookkeeper:
    """Ready-node selection and status updates by the LLM (``select_ready`` / ``apply_finish``)."""

    def __init__(self, dialogue: Dialogue) -> None:
        self.dialogue = dialogue
        self.system = dialogue.prompts.render("system")

    def select_ready(self, tree: Node) -> list[Node]:
        user = self.dialogue.prompts.render("ready", tree=render_text(tree, details=True))

        def accept(text: str) -> list[Node]:
            data = extract_object(text, lambda v: "ready" in v, "the ready nodes")
            idxs = data.get("ready")
            if not isinstance(idxs, list):
                raise ValidationError([Problem("ready", "must be a list of node idx")])
            nodes, problems = [], []
            for idx in idxs:
                node = tree.get(idx) if isinstance(idx, int) else None
                if node is None or not node.is_action:
                    problems.append(Problem("ready", f"{idx!r} is not an action node of the tree"))
                elif node.is_finished:
                    problems.append(
                        Problem("ready", f"node {idx} is already finished ({node.status})")
                    )
                else:
                    nodes.append(node)
            if problems:
                raise ValidationError(problems)
            return nodes

        return self.dialogue.ask("ready", self.dialogue.messages(self.system, user), accept)

    def apply_finish(self, tree: Node, idx: int, success: bool) -> Node:
        outcome = "Success" if success else "Failure"
        user = self.dialogue.prompts.render(
            "status", idx=idx, outcome=outcome, tree=render_text(tree, details=True)
        )

        def accept(text: str) -> Node:
            data = extract_object(text, lambda v: "statuses" in v, "the statuses")
            statuses = data.get("statuses")
            if not isinstance(statuses, dict):
                raise ValidationError([Problem("statuses", "must map node idx to a status")])
            problems = [
                Problem(f"statuses.{k}", f"must be one of {', '.join(STATUSES)}")
                for k, v in statuses.items()
                if v not in STATUSES
            ]
            if str(idx) in statuses and statuses[str(idx)] != outcome:
                problems.append(
                    Problem(f"statuses.{idx}", f"node {idx} has just finished: {outcome}")
                )
            for node in tree.iter_nodes():
                new = statuses.get(str(node.idx))
                if (
                    node.is_action
                    and node.idx != idx
                    and not node.is_finished
                    and new in ("Success", "Failure")
                ):
                    problems.append(
                        Problem(
                            f"statuses.{node.idx}",
                            f"action {node.idx} has not finished; only node {idx} has",
                        )
                    )
            if problems:
                raise ValidationError(problems)
            data_tree = tree.to_data()
            stack = [data_tree]
            while stack:
                node = stack.pop()
                node["status"] = statuses.get(str(node["idx"]), node["status"])
                stack.extend(node.get("children", []))
            return tree_from_data(data_tree)

        return self.dialogue.ask(
            "status", self.dialogue.messages(self.system, user), accept, meta={"node": idx}
        )
