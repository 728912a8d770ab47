"""Mission analysis: standardise the mission with the expert template (optional), analyse the
dependencies of its atomic tasks, and build the behavior tree, validated against the world."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any

from ..bt import Node, check_tree, parse_tree, render_text
from ..errors import Problem, ValidationError
from ..jsontext import extract_object
from ..mission import Mission
from ..prompts import describe_now, describe_world, expert_template
from .dialogue import Dialogue


@dataclass
class Analysis:
    """What mission analysis produced: the text the later stages read, the dependency analysis
    (tasks and edges) and the behavior tree."""

    mission_text: str
    dependencies: dict[str, Any]
    tree: Node
    standardised: bool = False
    history: list[dict[str, Any]] = field(default_factory=list)

    @property
    def assumptions(self) -> list[str]:
        """The standardised mission's Assumptions (empty without the template)."""
        return parse_assumptions(self.mission_text) if self.standardised else []


_ASSUMPTIONS = re.compile(r"^\s*#*\s*\**assumptions\b", re.IGNORECASE)


def parse_assumptions(text: str) -> list[str]:
    """The items of the "Assumptions" section of a standardised mission, one string each (a
    "none" item is dropped). The section runs from its heading (which may wrap over a few lines)
    to the first line after its items that is neither a bullet, an indented continuation, nor
    blank.

    Args:
        text: the standardised mission.

    Returns:
        The assumptions, in order.

    Example:
        parse_assumptions("Assumptions:\n- spacing: 1 m (line up)\n")  # -> ["spacing: 1 m (line up)"]
    """
    items: list[str] = []
    heading: list[str] = []
    inside = False
    for line in text.splitlines():
        if not inside:
            inside = bool(_ASSUMPTIONS.match(line))
            continue
        stripped = line.strip()
        if not stripped:
            continue
        if stripped[0] in "-*•":
            items.append(stripped[1:].strip())
        elif items and line[:1].isspace():
            items[-1] += " " + stripped
        elif items or len(heading) >= 3:
            break
        else:
            heading.append(stripped)  # the heading may wrap over a few lines
    return [i for i in items if i and i.rstrip(".").lower() != "none"]


def parse_dependencies(text: str) -> dict[str, Any]:
    """The dependency analysis JSON: ``{"tasks": [{"id", "description", ...}], "dependencies":
    [{"task", "after"}]}``; raises ValidationError with precise reasons (any shape a reply may
    take is either accepted or described, never a crash)."""
    data = extract_object(text, lambda v: "tasks" in v, "the dependency analysis")
    problems: list[Problem] = []
    tasks = data.get("tasks")
    if not isinstance(tasks, list) or not tasks:
        problems.append(Problem("tasks", "must be a non-empty list of tasks"))
        tasks = []
    ids: set[int] = set()
    for i, task in enumerate(tasks):
        if not isinstance(task, dict) or not _is_id(task.get("id")):
            problems.append(
                Problem(f"tasks[{i}]", "each task must be an object with an integer 'id'")
            )
            continue
        if task["id"] in ids:
            problems.append(Problem(f"tasks[{i}].id", f"duplicate task id {task['id']}"))
        ids.add(task["id"])
    edges = data.get("dependencies", [])
    if edges is None:
        edges = []
    if not isinstance(edges, list):
        problems.append(Problem("dependencies", "must be a list of {task, after} objects"))
        edges = []
    for i, edge in enumerate(edges):
        where = f"dependencies[{i}]"
        if not isinstance(edge, dict):
            problems.append(Problem(where, "must be an object {task, after}"))
            continue
        after = edge.get("after") or []
        if not isinstance(after, list):
            problems.append(
                Problem(f"{where}.after", f"must be a list of task ids, got {_shown(after)}")
            )
            after = []
        for ref in (edge.get("task"), *after):
            if not _is_id(ref):
                problems.append(Problem(where, f"task ids must be integers, got {_shown(ref)}"))
            elif ref not in ids:
                problems.append(Problem(where, f"unknown task id {ref!r}"))
    if problems:
        raise ValidationError(problems)
    return {"tasks": tasks, "dependencies": edges}


def _is_id(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _shown(value: Any) -> str:
    text = json.dumps(value, default=str)
    return text if len(text) <= 60 else text[:57] + "..."


class MissionAnalyst:
    """Runs the analysis stages for one mission.

    Args:
        dialogue: the LLM dialogue (requests, repairs, counts).
        mission: the mission and its world.
        template: standardise with the expert template first (False: the paper's ablation).
    """

    def __init__(self, dialogue: Dialogue, mission: Mission, *, template: bool = True) -> None:
        self.dialogue = dialogue
        self.mission = mission
        self.template = template
        self.world_text = describe_world(mission.world)
        self.system = dialogue.prompts.render("system")

    def _ask(self, stage: str, user: str, accept: Any, **kw: Any) -> Any:
        return self.dialogue.ask(stage, self.dialogue.messages(self.system, user), accept, **kw)

    def standardise(self) -> str:
        """The mission rewritten in the expert template's form."""
        user = self.dialogue.prompts.render(
            "standardise",
            template=expert_template(),
            world=self.world_text,
            mission=self.mission.description,
        )

        def accept(text: str) -> str:
            if "[1]" not in text:
                raise ValidationError(
                    [Problem("", "the tasks must be numbered [1], [2], ... as in the template")]
                )
            return text.strip()

        return self._ask("standardise", user, accept)

    def dependencies(self, mission_text: str) -> dict[str, Any]:
        user = self.dialogue.prompts.render(
            "dependencies", world=self.world_text, mission=mission_text
        )
        return self._ask("dependencies", user, parse_dependencies)

    def accept_tree(self, text: str) -> Node:
        tree = parse_tree(text)
        problems = check_tree(tree, self.mission.world)
        if problems:
            raise ValidationError(problems)
        return tree

    def tree(self, mission_text: str, dependencies: dict[str, Any], finished: str = "") -> Node:
        user = self.dialogue.prompts.render(
            "tree",
            world=self.world_text,
            mission=mission_text,
            dependencies=json.dumps(dependencies),
            finished=finished,
        )
        return self._ask("tree", user, self.accept_tree)

    def analyse(self) -> Analysis:
        """Standardise (unless disabled), analyse dependencies, build the tree."""
        text = self.standardise() if self.template else self.mission.description
        deps = self.dependencies(text)
        tree = self.tree(text, deps)
        return Analysis(text, deps, tree, standardised=self.template)

    def replan(
        self, analysis: Analysis, tree: Node, node: Node, state: dict[str, Any] | None = None
    ) -> Node:
        """After the trigger of ``node`` fired (in ``state``): update the dependency analysis,
        build a new tree."""
        state = state or {}
        user = self.dialogue.prompts.render(
            "replan",
            task=f"{node.idx} ({node.task_name})",
            trigger=node.trigger_condition or "its trigger condition",
            time=f"{float(state.get('time', 0.0)):.2f}",
            now=describe_now(self.mission.world, state) if state else "(not known)",
            mission=analysis.mission_text,
            dependencies=json.dumps(analysis.dependencies),
            tree=render_text(tree, details=True),
        )
        deps = self._ask("replan", user, parse_dependencies, meta={"node": node.idx})
        finished = "\n".join(
            f"[{n.idx}] {n.node_type} '{n.task_name}': {n.status}"
            for n in tree.iter_nodes()
            if n.status in ("Success", "Failure") and n.idx != node.idx
        )
        new_tree = self.tree(analysis.mission_text, deps, finished=finished)
        analysis.history.append({"trigger": node.idx, "dependencies": deps})
        analysis.dependencies = deps
        return new_tree
