"""Mission analysis: standardise the mission with the expert template (optional), analyse the
dependencies of its atomic tasks, and build the behavior tree, validated against the world."""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from typing import Any

from ..bt import Node, check_tree, parse_tree, render_text
from ..bt.checks import check_runnable
from ..errors import Problem, ValidationError
from ..mission import Mission
from ..prompts import describe_now, describe_world, expert_template
from .dialogue import Dialogue
from .replies import DependencyReply, check_dependencies, parse_reply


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
    [{"task", "after"}]}`` (see :class:`~lan2cb.planner.replies.DependencyReply`).

    Any shape a reply may take is either accepted or described, never a crash: wrong types name
    the field path and the value, then unknown or duplicate task ids and cycles are problems too.

    Args:
        text: the reply text.

    Returns:
        ``{"tasks": [...], "dependencies": [...]}``, ids as integers, other task fields as written.

    Raises:
        ValidationError: every problem found.

    Example:
        deps = parse_dependencies('{"tasks": [{"id": 1}], "dependencies": []}')
    """
    reply = parse_reply(DependencyReply, text, "tasks", "the dependency analysis")
    problems = check_dependencies(reply)
    if problems:
        raise ValidationError(problems)
    return reply.to_data()


SECTIONS: tuple[tuple[str, re.Pattern[str]], ...] = tuple(
    (
        name,
        re.compile(
            rf"^[ ]{{0,3}}(?:#+[ \t]*)?(?:[*_]+[ \t]*)?{pattern}", re.IGNORECASE | re.MULTILINE
        ),
    )
    for name, pattern in (
        ("Tasks", r"(?:atomic[ \t]+)?tasks?\b"),
        ("Dependencies", r"dependenc(?:y|ies)\b"),
        ("Triggers", r"triggers?\b"),
        ("Mission finish condition", r"(?:mission[ \t]+)?finish(?:ing)?[ \t]+conditions?\b"),
        ("Assumptions", r"assumptions?\b"),
    )
)
"""The section headings of the expert template a standardised mission must have (each at the
start of a line indented by at most 3 spaces, in any case, optionally as a Markdown heading or
in bold). The template's first
line ("MISSION (standardised)") is a title, not required."""


def missing_sections(text: str) -> list[str]:
    """The expert template's sections that ``text`` lacks (see :data:`SECTIONS`).

    Args:
        text: a standardised mission.

    Returns:
        The names of the missing sections, in template order; empty when all are there.

    Example:
        missing_sections("Tasks:\n[1] ...")  # -> ["Dependencies", "Triggers", ...]
    """
    return [name for name, heading in SECTIONS if not heading.search(text)]


def accept_standardised(text: str) -> str:
    """The standardised mission, once it has the template's sections and numbered tasks.

    Raises:
        ValidationError: one problem listing the missing sections, one if the tasks are not
            numbered ``[1], [2], ...``.
    """
    problems = []
    missing = missing_sections(text)
    if missing:
        problems.append(
            Problem(
                "",
                f"the standardised mission lacks the template's section(s) {', '.join(missing)}; "
                "write every section of the template, each under its own heading (write 'none' "
                "in a section that has nothing)",
            )
        )
    if "[1]" not in text:
        problems.append(Problem("", "the tasks must be numbered [1], [2], ... as in the template"))
    if problems:
        raise ValidationError(problems)
    return text.strip()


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
        return self._ask("standardise", user, accept_standardised)

    def dependencies(self, mission_text: str) -> dict[str, Any]:
        """The dependency analysis of the (standardised) mission."""
        user = self.dialogue.prompts.render(
            "dependencies", world=self.world_text, mission=mission_text
        )
        return self._ask("dependencies", user, parse_dependencies)

    def accept_tree(self, text: str) -> Node:
        """The tree in an LLM reply (tree and replan stages), checked against the world; a tree
        with no action left to run is refused too."""
        tree = parse_tree(text)
        problems = check_tree(tree, self.mission.world) or check_runnable(tree)
        if problems:
            raise ValidationError(problems)
        return tree

    def tree(
        self,
        mission_text: str,
        dependencies: dict[str, Any],
        replan: dict[str, Any] | None = None,
    ) -> Node:
        """The behavior tree of the dependency analysis; ``replan`` (the variables of
        :func:`replan_context`) makes it a replan's tree, the request showing the current tree,
        the situation now, what fired and the rule about idx values."""
        user = self.dialogue.prompts.render(
            "tree",
            world=self.world_text,
            mission=mission_text,
            dependencies=json.dumps(dependencies),
            replan=replan is not None,
            **(replan or {}),
        )
        return self._ask("tree", user, self.accept_tree)

    def analyse(self) -> Analysis:
        """Standardise (unless disabled), analyse dependencies, build the tree."""
        text = self.standardise() if self.template else self.mission.description
        deps = self.dependencies(text)
        tree = self.tree(text, deps)
        return Analysis(text, deps, tree, standardised=self.template)

    def replan(
        self,
        analysis: Analysis,
        tree: Node,
        node: Node,
        state: dict[str, Any] | None = None,
        memory: dict[str, Any] | None = None,
    ) -> Node:
        """After the trigger of ``node`` fired (in ``state``, the node's ``memory`` then):
        update the dependency analysis, build a new tree; both requests show the current tree,
        the situation now and what fired (the executive reconciles the reply with the current
        tree, :func:`lan2cb.bt.reconcile`)."""
        context = replan_context(self.mission.world, tree, node, state, memory)
        user = self.dialogue.prompts.render(
            "replan",
            task=context["task"],
            trigger=context["trigger"],
            time=context["time"],
            evidence=context["evidence"],
            now=context["now"],
            mission=analysis.mission_text,
            dependencies=json.dumps(analysis.dependencies),
            tree=context["current_tree"],
        )
        deps = self._ask("replan", user, parse_dependencies, meta={"node": node.idx})
        new_tree = self.tree(analysis.mission_text, deps, replan=context)
        analysis.history.append({"trigger": node.idx, "dependencies": deps})
        analysis.dependencies = deps
        return new_tree


FIRED_BY = "fired_by"
"""The memory key where a trigger may store what made it true (``memory["fired_by"] =
{"objects": [2], "robots": [0, 1]}``); replan requests show it first."""

MEMORY_CHARS = 600
"""At most this many characters of a stopped node's memory (compact JSON) in a replan request."""


def compact_json(value: Any, limit: int = MEMORY_CHARS) -> str:
    """``value`` as one line of JSON, cut to ``limit`` characters (ending ``... (cut)``).

    Args:
        value: JSON-able data (other values are written with ``str``).
        limit: the most characters returned.

    Returns:
        The JSON text.

    Example:
        compact_json({"robots": [0, 1]})  # -> '{"robots": [0, 1]}'
    """
    text = json.dumps(value, ensure_ascii=False, default=str)
    if len(text) <= limit:
        return text
    tail = " ... (cut)"
    return text[: max(0, limit - len(tail))] + tail


def describe_evidence(node: Node, memory: dict[str, Any] | None) -> str:
    """What the stopped node's memory says about its trigger, for replan requests: the value of
    :data:`FIRED_BY` (when stored) and the rest of the memory (when any), each as compact JSON
    of at most :data:`MEMORY_CHARS` characters; "" when there is nothing.

    Args:
        node: the node whose trigger fired.
        memory: its memory at that step, or None when not known.

    Returns:
        Up to two lines of text.

    Example:
        describe_evidence(node, {"fired_by": {"objects": [2]}})
        # -> 'What made it true (fired_by): {"objects": [2]}'
    """
    if not memory:
        return ""
    lines = []
    if FIRED_BY in memory:
        lines.append(f"What made it true (fired_by): {compact_json(memory[FIRED_BY])}")
    rest = {k: v for k, v in memory.items() if k != FIRED_BY}
    if rest:
        lines.append(f"Node {node.idx} memory at that step: {compact_json(rest)}")
    return "\n".join(lines)


def replan_context(
    world: Any,
    tree: Node,
    node: Node,
    state: dict[str, Any] | None,
    memory: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The variables both replan requests (``replan.j2`` and the tree stage) show: the stopped
    node (``task``), its ``trigger`` text, the ``time``, the ``evidence`` from its memory
    (:func:`describe_evidence`), the situation ``now``, the ``current_tree`` with statuses and
    the first ``free`` idx (above every idx of the tree).

    Args:
        world: the mission's world.
        tree: the tree when the trigger fired.
        node: the node whose trigger fired.
        state: the dynamic state then (None or empty: not known).
        memory: the node's memory then (None: not known).

    Returns:
        A dict of template variables.
    """
    state = state or {}
    return {
        "task": f"{node.idx} ({node.task_name})",
        "trigger": node.trigger_condition or "its trigger condition",
        "time": f"{float(state.get('time', 0.0)):.2f}",
        "evidence": describe_evidence(node, memory),
        "now": describe_now(world, state) if state else "(not known)",
        "current_tree": render_text(tree, details=True),
        "free": max(n.idx for n in tree.iter_nodes()) + 1,
    }
