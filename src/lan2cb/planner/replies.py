"""The JSON replies of the analysis and bookkeeping stages as pydantic models, and their checks.

Every field the planner reads is validated here; any shape a reply may take is either accepted or
described by :class:`~lan2cb.errors.ValidationError` problems that name the field path and the
reason (``dependencies[0].after: must be a list of task ids, got 2``), which go back to the LLM as
a repair prompt. Never a traceback.

Ids are strict, as in the behavior tree (:func:`lan2cb.jsontext.integer_id`): a JSON integer, or a
string of decimal digits (``"2"``: JSON object keys are strings anyway, and LLMs sometimes quote
numbers). ``true``, ``2.0``, ``null``, lists (``[[1, 2]]``) and objects (``{"id": 1}``) are not ids.
Fields the planner does not read (a task's ``description``, ``robots``, ...) are kept as written.
Wherever a list of ids goes (``after``, ``ready``), a range text (``"1-3"``) or a list mixing ids and
range texts (``[1, "4-6"]``) is accepted too and validated as the list it stands for; a text that is
not a range is a problem showing the accepted form. A task's ``robots`` (or ``robot_ids``) written
with range texts is expanded when it parses (else kept as written), and :meth:`DependencyReply.to_data`
writes a long robot list as a range text (:func:`lan2cb.bt.render.compact_ids`), as later prompts
show it.

- :class:`DependencyReply`: ``{"tasks": [{"id", ...}], "dependencies": [{"task", "after"}]}``
  (stages ``dependencies`` and ``replan``); :func:`check_dependencies` adds the whole-reply rules:
  unique task ids, known ids in the edges, no cycle.
- :class:`ReadyReply`: ``{"ready": [idx, ...]}`` (faithful mode, stage ``ready``).
- :class:`StatusReply`: ``{"statuses": {"idx": "Success", ...}}`` (faithful mode, stage ``status``).

:func:`reply_json_schemas` gives their JSON Schemas (documentation, and for providers that take a
schema; the stages do not send them, as the tree stage does not: strict structured output cannot
express an open task object or a map keyed by idx).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal, TypeVar

import networkx as nx
import pydantic
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, field_validator, model_validator

from ..bt.checks import listed_ids
from ..bt.model import STATUSES, expand_ids, expand_ranges
from ..bt.render import compact_ids
from ..errors import Problem, ValidationError
from ..idranges import IdRangeError
from ..jsontext import extract_object, integer_id, reply_error, reply_problems, shown

__all__ = [
    "TASK_ROBOT_FIELDS",
    "Dependency",
    "DependencyReply",
    "ReadyReply",
    "StatusReply",
    "Task",
    "check_dependencies",
    "parse_reply",
    "reply_json_schemas",
]

M = TypeVar("M", bound=BaseModel)


def _task_ref(value: Any) -> int:
    return integer_id(value, "task ids must be integers")


def _node_ref(value: Any) -> int:
    return integer_id(value, "node idx must be integers")


TaskRef = Annotated[int, BeforeValidator(_task_ref)]
"""A task id in an edge."""

NodeRef = Annotated[int, BeforeValidator(_node_ref)]
"""A node idx in a bookkeeping reply."""


def _status(value: Any) -> Any:
    """A status spelled in any case as its canonical form (``"success"`` -> ``"Success"``)."""
    if isinstance(value, str):
        for status in STATUSES:
            if status.casefold() == value.strip().casefold():
                return status
        raise reply_error(f"must be one of {', '.join(STATUSES)}, got {shown(value)}")
    raise reply_error(f"must be a status ({', '.join(STATUSES)}), got {shown(value)}")


StatusValue = Annotated[Literal["Idle", "Running", "Success", "Failure"], BeforeValidator(_status)]

TASK_ROBOT_FIELDS: tuple[str, ...] = ("robots", "robot_ids")
"""A task's free fields that name its robots: range texts in them are expanded when they parse,
and long lists are written as range texts by :meth:`DependencyReply.to_data`."""


def _task_robots(value: Any) -> Any:
    """A task's robots with range texts expanded, or as written when they are not ids."""
    try:
        return expand_ranges(value)
    except IdRangeError:
        return value  # a free field: "all robots" is kept, the tree stage names the ids


def _plain_ids(value: Any) -> bool:
    """True for a list of integer ids (no booleans)."""
    return isinstance(value, list) and all(
        isinstance(i, int) and not isinstance(i, bool) for i in value
    )


class Task(BaseModel):
    """One atomic task of the dependency analysis: an id, and free fields for the tree stage."""

    model_config = ConfigDict(extra="allow")

    id: int = Field(description="Unique task id (an integer).")

    @model_validator(mode="before")
    @classmethod
    def _an_object_with_an_id(cls, value: Any) -> Any:
        if not isinstance(value, dict):
            raise reply_error(
                f"each task must be an object with an integer 'id', got {shown(value)}"
            )
        if "id" not in value:
            keys = ", ".join(repr(k) for k in list(value)[:6]) or "none"
            raise reply_error(
                f"each task must be an object with an integer 'id' (this one has keys {keys})"
            )
        robots = {k: _task_robots(value[k]) for k in TASK_ROBOT_FIELDS if k in value}
        return {**value, **robots} if robots else value

    @field_validator("id", mode="before")
    @classmethod
    def _integer_id(cls, value: Any) -> int:
        return integer_id(value, "each task needs an integer 'id'")


class Dependency(BaseModel):
    """One edge set: ``task`` starts after every task of ``after`` has finished."""

    model_config = ConfigDict(extra="allow")

    task: TaskRef = Field(description="The task that waits.")
    after: list[TaskRef] = Field(
        default_factory=list, description="The tasks that must finish first."
    )

    @model_validator(mode="before")
    @classmethod
    def _an_object(cls, value: Any) -> Any:
        if not isinstance(value, dict):
            raise reply_error(
                f'must be an object {{"task": id, "after": [id, ...]}}, got {shown(value)}'
            )
        return value

    @field_validator("after", mode="before")
    @classmethod
    def _a_list(cls, value: Any) -> Any:
        if value is None:
            return []
        value = expand_ids(value)
        if not isinstance(value, list):
            raise reply_error(f"must be a list of task ids, got {shown(value)}")
        return value


class DependencyReply(BaseModel):
    """The dependency analysis: the atomic tasks and which must finish before each starts."""

    model_config = ConfigDict(extra="allow")

    tasks: list[Task] = Field(description="The atomic tasks (at least one).")
    dependencies: list[Dependency] = Field(
        default_factory=list, description="Edges; a task with none starts at once."
    )

    @field_validator("tasks", mode="before")
    @classmethod
    def _non_empty(cls, value: Any) -> Any:
        if not isinstance(value, list) or not value:
            raise reply_error(f"must be a non-empty list of tasks, got {shown(value)}")
        return value

    @field_validator("dependencies", mode="before")
    @classmethod
    def _edges(cls, value: Any) -> Any:
        if value is None:
            return []
        if not isinstance(value, list):
            raise reply_error(f"must be a list of {{task, after}} objects, got {shown(value)}")
        return value

    def to_data(self) -> dict[str, Any]:
        """The reply as plain data, ids as integers, the tasks' other fields as written (a long
        list of robot ids as a range text: ``"robots": "0-999"``, as the tree prompt shows it)."""
        tasks = []
        for task in self.tasks:
            data = task.model_dump(mode="json")
            for key in TASK_ROBOT_FIELDS:
                if _plain_ids(data.get(key)):
                    data[key] = compact_ids(data[key])
            tasks.append(data)
        return {
            "tasks": tasks,
            "dependencies": [d.model_dump(mode="json") for d in self.dependencies],
        }


class ReadyReply(BaseModel):
    """The actions the LLM says are ready to run (faithful mode)."""

    model_config = ConfigDict(extra="allow")

    ready: list[NodeRef] = Field(description="The idx of each ready action node.")

    @field_validator("ready", mode="before")
    @classmethod
    def _a_list(cls, value: Any) -> Any:
        value = expand_ids(value)
        if not isinstance(value, list):
            raise reply_error(f"must be a list of node idx, got {shown(value)}")
        return value


class StatusReply(BaseModel):
    """The statuses the LLM gives the tree's nodes after an action finished (faithful mode)."""

    model_config = ConfigDict(extra="allow")

    statuses: dict[str, StatusValue] = Field(
        description='Node idx (as a string key) to "Idle" | "Running" | "Success" | "Failure".'
    )

    @field_validator("statuses", mode="before")
    @classmethod
    def _a_map(cls, value: Any) -> Any:
        if not isinstance(value, dict):
            raise reply_error(
                f'must map node idx to a status ({{"3": "Success"}}), got {shown(value)}'
            )
        bad = [k for k in value if not _is_key(k)]
        if bad:
            raise reply_error(
                f"the keys must be node idx (integers), got {', '.join(shown(k) for k in bad[:5])}"
            )
        return {str(k).strip(): v for k, v in value.items()}

    def by_idx(self) -> dict[int, str]:
        """The statuses keyed by integer idx."""
        return {int(k): v for k, v in self.statuses.items()}


def _is_key(key: Any) -> bool:
    """True for a key that is a node idx (JSON keys are strings: ``"3"``)."""
    try:
        integer_id(key)
    except ValueError:  # PydanticCustomError is a ValueError
        return False
    return True


def parse_reply(model: type[M], text: str, key: str, what: str) -> M:
    """The reply object in ``text`` validated as ``model``.

    Args:
        model: the reply model.
        text: the LLM's reply text (the object may be fenced or surrounded by prose).
        key: a key the expected object has (to prefer it over other objects in the text).
        what: what the object is, for messages ("the dependency analysis").

    Returns:
        The validated reply.

    Raises:
        ValidationError: no object, broken JSON, or one problem per invalid field (path and
            reason).

    Example:
        reply = parse_reply(ReadyReply, response.text, "ready", "the ready nodes")
    """
    data = extract_object(text, lambda v: key in v, what)
    try:
        return model.model_validate(data)
    except pydantic.ValidationError as err:
        raise ValidationError(reply_problems(err)) from None


def check_dependencies(reply: DependencyReply) -> list[Problem]:
    """The whole-reply rules of a dependency analysis: unique task ids, edges naming known tasks,
    and no cycle (one problem per group of tasks that wait for each other, naming a cycle).

    Args:
        reply: the validated reply.

    Returns:
        The problems; empty when the analysis is sound.

    Example:
        problems = check_dependencies(parse_reply(DependencyReply, text, "tasks", "..."))
    """
    problems: list[Problem] = []
    ids: list[int] = []
    for i, task in enumerate(reply.tasks):
        if task.id in ids:
            problems.append(Problem(f"tasks[{i}].id", f"duplicate task id {task.id}"))
        else:
            ids.append(task.id)
    known = set(ids)
    graph: nx.DiGraph = nx.DiGraph()
    graph.add_nodes_from(ids)
    for i, edge in enumerate(reply.dependencies):
        refs = [(f"dependencies[{i}].task", edge.task)]
        refs += [(f"dependencies[{i}].after[{k}]", ref) for k, ref in enumerate(edge.after)]
        for where, ref in refs:
            if ref not in known:
                problems.append(
                    Problem(where, f"unknown task id {ref} (task ids: {listed_ids(known)})")
                )
        for ref in edge.after:
            if ref in known and edge.task in known:
                graph.add_edge(ref, edge.task)
    for group in nx.strongly_connected_components(graph):
        first = min(group)
        if len(group) == 1 and not graph.has_edge(first, first):
            continue
        cycle = nx.find_cycle(graph.subgraph(group), source=first)
        loop = " -> ".join(f"[{a}]" for a, _ in cycle) + f" -> [{cycle[0][0]}]"
        problems.append(
            Problem(
                "dependencies",
                f"the dependencies form a cycle: {loop} (each waits for the next to finish, so "
                "none could ever start); remove one of these edges",
            )
        )
    return problems


def reply_json_schemas() -> dict[str, dict[str, Any]]:
    """The JSON Schema of each reply, by stage (``dependencies`` also serves ``replan``).

    Returns:
        ``{"dependencies": ..., "ready": ..., "status": ...}``, JSON-able dicts.

    Example:
        schema = reply_json_schemas()["ready"]
    """
    return {
        "dependencies": DependencyReply.model_json_schema(),
        "ready": ReadyReply.model_json_schema(),
        "status": StatusReply.model_json_schema(),
    }
