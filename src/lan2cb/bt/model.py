"""The behavior tree node (the paper's ``BehaviorTreeNode`` table) as a pydantic model.

A tree is its root :class:`Node`. Structural rules are checked on the fields, so every error names
its field path (``children[1].children[0].action_type``): an ``Action`` has an ``action_type`` and
no children; a ``Sequence`` or ``Parallel`` has at least one child and no action fields (empty lists
and ``null`` are fine). Rules that need the whole tree or the world (unique ``idx``, known ids,
concurrency) are in :mod:`.checks`.

Leniency for LLM output: ``null`` becomes the empty value (``""``, ``[]``, status ``Idle``); the text
fields (``constraints``, ``trigger_condition``, ``finish_condition``, ``hints``) also accept a list of
strings, joined with ``"; "``, and are always stored as one string; ``node_type``, ``status`` and
``action_type`` are matched ignoring case (and ``-``/space for ``_`` in action types). Ids (``idx``,
``robot_ids``, ``object_ids``, ``region_ids``) are :data:`Id` values: integers, or digit strings such
as ``"2"``; ``true`` is not robot 1 and ``2.0`` is not an id. A list of ids (:data:`IdList`) may also
be written as a range text (``"0-999"``, ``"0-9, 12, 20-29"``) or a list mixing ids and range texts
(``[0, "2-5", 9]``); it is stored as the plain list of ids (``""`` is the empty list, like ``null``).
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    ValidationInfo,
    WithJsonSchema,
    field_validator,
)

from ..idranges import IdRangeError, parse_ids
from ..jsontext import integer_id, reply_error
from ..world.model import Point

Id = Annotated[int, BeforeValidator(integer_id)]
"""An id in a tree: a JSON integer or a digit string (see :func:`lan2cb.jsontext.integer_id`)."""


def expand_ranges(value: Any) -> Any:
    """``value`` with its range texts expanded: ``"0-3, 7"`` and ``[0, "2-3", 7]`` become
    ``[0, 1, 2, 3, 7]``; a value without a range text is returned unchanged (digit strings and
    other items of a list are kept for the list validation).

    Args:
        value: the parsed JSON value of an id list.

    Returns:
        The list the range texts stand for, or ``value`` itself.

    Raises:
        IdRangeError: a text that is not an id range, or ranges standing for more than
            :data:`~lan2cb.idranges.MAX_RANGE_IDS` ids in all.

    Example:
        expand_ranges([0, "2-3"])  # -> [0, 2, 3]
    """
    ids = parse_ids(value)
    return value if ids is None else ids


def expand_ids(value: Any) -> Any:
    """:func:`expand_ranges` as a pydantic before validator of a list of ids.

    Args:
        value: the parsed JSON value of the field.

    Returns:
        The list of ids the range texts stand for, or ``value`` itself.

    Raises:
        PydanticCustomError: a text that is not an id range; the one-line message shows the
            accepted form (``'0-x' is not an id range: write ids and ranges like "0-9, 12"``).

    Example:
        expand_ids("0-2")  # -> [0, 1, 2]
    """
    try:
        return expand_ranges(value)
    except IdRangeError as err:
        raise reply_error(str(err)) from None


ID_LIST_SCHEMA: dict[str, Any] = {
    "anyOf": [
        {"type": "array", "items": {"anyOf": [{"type": "integer"}, {"type": "string"}]}},
        {"type": "string"},
    ],
    "examples": [[0, 1, 2], "0-999", "0-9, 12, 20-29", [0, "2-5", 9]],
}
"""The JSON Schema of an :data:`IdList`: a list of ids (or digit strings, or range texts) or one
range text."""

IdList = Annotated[list[Id], BeforeValidator(expand_ids), WithJsonSchema(ID_LIST_SCHEMA)]
"""A list of ids in a reply: a list of :data:`Id`, a range text (``"0-999"``), or a list mixing ids
and range texts; validated as the plain list of ids."""

NodeType = Literal["Parallel", "Sequence", "Action"]
Status = Literal["Idle", "Running", "Success", "Failure"]
ActionType = Literal["visit_points", "follow_targets", "herd", "hold", "trace_path"]

NODE_TYPES: tuple[str, ...] = ("Parallel", "Sequence", "Action")
STATUSES: tuple[str, ...] = ("Idle", "Running", "Success", "Failure")
ACTION_TYPES: tuple[str, ...] = ("visit_points", "follow_targets", "herd", "hold", "trace_path")
"""What an action does: visit points, follow moving targets, herd objects, hold (stay where the
robots are, or at the node's points, until the finish condition) or trace a path (follow the
node's points in order)."""
FINISHED: frozenset[str] = frozenset({"Success", "Failure"})
"""The statuses of a finished node."""

ACTION_FIELDS: tuple[str, ...] = ("action_type", "robot_ids", "object_ids", "region_ids", "points")
_TEXT_FIELDS = ("constraints", "trigger_condition", "finish_condition", "hints")
_LIST_FIELDS = ("children", "robot_ids", "object_ids", "region_ids", "points")
_ID_FIELDS = ("robot_ids", "object_ids", "region_ids")

__all__ = [
    "ACTION_FIELDS",
    "ACTION_TYPES",
    "FINISHED",
    "ID_LIST_SCHEMA",
    "NODE_TYPES",
    "STATUSES",
    "ActionType",
    "Id",
    "IdList",
    "Node",
    "NodeType",
    "Status",
    "expand_ids",
    "expand_ranges",
    "tree_json_schema",
]


def _canonical(value: Any, choices: tuple[str, ...], underscores: bool = False) -> Any:
    """``value`` spelled as one of ``choices`` when it matches ignoring case, else unchanged."""
    if not isinstance(value, str):
        return value
    key = value.strip().casefold()
    if underscores:
        key = key.replace("-", "_").replace(" ", "_")
    for choice in choices:
        if choice.casefold() == key:
            return choice
    return value


class Node(BaseModel):
    """One behavior tree node; the root node is the whole tree.

    Attributes:
        idx: unique index of the node in the tree.
        node_type: ``Parallel`` (children run together), ``Sequence`` (children run in order) or
            ``Action`` (a leaf the robots execute).
        task_name: concise task description.
        status: ``Idle`` | ``Running`` | ``Success`` | ``Failure``.
        constraints: max speed, time limit, regions to avoid, ... (one string; a list is joined).
        trigger_condition: condition that ends the node early and activates new nodes ("" if none).
        finish_condition: condition for task completion.
        hints: hints or suggestions for the code generator.
        children: child nodes (empty for actions).
        action_type: actions only: ``visit_points`` | ``follow_targets`` | ``herd`` | ``hold``
            (stay, or at ``points``) | ``trace_path`` (follow ``points`` in order).
        robot_ids: actions only: ids of the robots this action controls.
        object_ids: actions only: ids of the objects it concerns.
        region_ids: actions only: ids of the regions it concerns.
        points: actions only: (x, y) points in metres.

    Example:
        node = Node(idx=2, node_type="Action", task_name="go", action_type="herd", robot_ids=[0])
    """

    model_config = ConfigDict(extra="forbid")

    idx: Id = Field(description="Unique index of the node.")
    node_type: NodeType = Field(description="Parallel | Sequence | Action.")
    task_name: str = Field(min_length=1, description="Concise task description of the node.")
    status: Status = Field(default="Idle", description="Idle | Running | Success | Failure.")
    constraints: str = Field(
        default="", description="Constraints such as max speed, time limit, regions to avoid."
    )
    trigger_condition: str = Field(
        default="",
        description="Condition(s) that trigger node termination and activate new nodes.",
    )
    finish_condition: str = Field(
        default="", description="Condition(s) for determining task completion."
    )
    hints: str = Field(default="", description="Hints or suggestions.")
    children: list[Node] = Field(
        default_factory=list,
        validate_default=True,
        description="List of child nodes (empty for Action nodes).",
    )
    action_type: ActionType | None = Field(
        default=None,
        validate_default=True,
        description=(
            "Action nodes only: visit_points | follow_targets | herd | hold (stay where they "
            "are, or at points) | trace_path (follow points in order as a path)."
        ),
    )
    robot_ids: IdList = Field(
        default_factory=list, description="Action nodes only: ids of the robots it controls."
    )
    object_ids: IdList = Field(
        default_factory=list, description="Action nodes only: ids of the related objects."
    )
    region_ids: IdList = Field(
        default_factory=list, description="Action nodes only: ids of the related regions."
    )
    points: list[Point] = Field(
        default_factory=list, description="Action nodes only: related (x, y) points, metres."
    )

    # ----------------------------------------------------------------- leniency (before)

    @field_validator("node_type", mode="before")
    @classmethod
    def _node_type_case(cls, v: Any) -> Any:
        return _canonical(v, NODE_TYPES)

    @field_validator("status", mode="before")
    @classmethod
    def _status_case(cls, v: Any) -> Any:
        return "Idle" if v is None else _canonical(v, STATUSES)

    @field_validator(*_TEXT_FIELDS, mode="before")
    @classmethod
    def _text(cls, v: Any) -> Any:
        if v is None:
            return ""
        if isinstance(v, list) and all(isinstance(s, str) for s in v):
            return "; ".join(s.strip() for s in v if s.strip())
        return v

    @field_validator(*_LIST_FIELDS, mode="before")
    @classmethod
    def _none_list(cls, v: Any, info: ValidationInfo) -> Any:
        if v is None:
            return []
        if info.field_name in _ID_FIELDS and isinstance(v, str) and not v.strip():
            return []  # an empty range text
        return v

    @field_validator("action_type", mode="before")
    @classmethod
    def _action_type_case(cls, v: Any) -> Any:
        if v == "":
            return None
        return _canonical(v, ACTION_TYPES, underscores=True)

    # ----------------------------------------------------------------- structure (after)

    @field_validator("children")
    @classmethod
    def _children_fit_type(cls, v: list[Node], info: ValidationInfo) -> list[Node]:
        kind = info.data.get("node_type")
        if kind == "Action" and v:
            raise ValueError(
                "an Action node has no children (group actions under a Sequence or Parallel)"
            )
        if kind in ("Sequence", "Parallel") and not v:
            raise ValueError(f"a {kind} node needs at least one child")
        return v

    @field_validator("action_type")
    @classmethod
    def _action_type_fits(cls, v: str | None, info: ValidationInfo) -> str | None:
        kind = info.data.get("node_type")
        if kind == "Action" and v is None:
            raise ValueError("required for Action nodes")
        if kind in ("Sequence", "Parallel") and v is not None:
            raise ValueError(f"only Action nodes have an action_type; this is a {kind} node")
        return v

    @field_validator("robot_ids", "object_ids", "region_ids", "points")
    @classmethod
    def _action_only(cls, v: list[Any], info: ValidationInfo) -> list[Any]:
        kind = info.data.get("node_type")
        if kind in ("Sequence", "Parallel") and v:
            raise ValueError(
                f"only Action nodes have {info.field_name}; this is a {kind} node "
                "(put them on its Action children)"
            )
        return v

    # ----------------------------------------------------------------- helpers

    @property
    def is_action(self) -> bool:
        """True for an ``Action`` node (a leaf)."""
        return self.node_type == "Action"

    @property
    def is_finished(self) -> bool:
        """True when the status is ``Success`` or ``Failure``."""
        return self.status in FINISHED

    @property
    def label(self) -> str:
        """How problems and logs name the node: ``node 4 (task 'visit regions')``."""
        return f"node {self.idx} (task {self.task_name!r})"

    def iter_nodes(self) -> Iterator[Node]:
        """Every node of the subtree rooted here, in pre-order (parent before children, left first).

        Returns:
            An iterator over the nodes, this node first.

        Example:
            ids = [n.idx for n in tree.iter_nodes()]
        """
        stack: list[Node] = [self]
        while stack:
            node = stack.pop()
            yield node
            stack.extend(reversed(node.children))

    def actions(self) -> list[Node]:
        """The ``Action`` nodes of the subtree, in pre-order.

        Returns:
            A list of action nodes (the tree's own objects, not copies).

        Example:
            robots = {r for a in tree.actions() for r in a.robot_ids}
        """
        return [n for n in self.iter_nodes() if n.is_action]

    def get(self, idx: int) -> Node | None:
        """The node with this ``idx`` in the subtree, or None.

        Args:
            idx: node index.

        Returns:
            The first node in pre-order with that ``idx``, or None.

        Example:
            node = tree.get(4)
        """
        return next((n for n in self.iter_nodes() if n.idx == idx), None)

    def find(self, idx: int) -> Node:
        """The node with this ``idx`` in the subtree (KeyError if none).

        Args:
            idx: node index.

        Returns:
            The node (the tree's own object, not a copy).

        Example:
            node = tree.find(4)
        """
        node = self.get(idx)
        if node is None:
            raise KeyError(f"no node with idx {idx}")
        return node

    def ancestors(self, idx: int) -> list[Node]:
        """The ancestors of node ``idx``, root first, the node itself excluded (KeyError if none).

        Args:
            idx: node index.

        Returns:
            The chain of composite nodes from this node down to the parent of ``idx``.

        Example:
            parents = tree.ancestors(4)
        """
        stack: list[tuple[Node, list[Node]]] = [(self, [])]
        while stack:
            node, chain = stack.pop()
            if node.idx == idx:
                return chain
            stack.extend((c, [*chain, node]) for c in reversed(node.children))
        raise KeyError(f"no node with idx {idx}")

    def parent_of(self, idx: int) -> Node | None:
        """The parent of node ``idx`` (None for the root; KeyError if there is no such node).

        Args:
            idx: node index.

        Returns:
            The parent node, or None when ``idx`` is this node.

        Example:
            parent = tree.parent_of(4)
        """
        chain = self.ancestors(idx)
        return chain[-1] if chain else None

    def to_data(self) -> dict[str, Any]:
        """The subtree as plain JSON-able data; action fields are written for actions only.

        Returns:
            A dict in the paper's field order; :func:`~lan2cb.bt.parse.tree_from_data` reads it back.

        Example:
            data = tree.to_data()
        """
        out: dict[str, Any] = {
            "idx": self.idx,
            "node_type": self.node_type,
            "task_name": self.task_name,
            "status": self.status,
            "constraints": self.constraints,
            "trigger_condition": self.trigger_condition,
            "finish_condition": self.finish_condition,
            "hints": self.hints,
            "children": [c.to_data() for c in self.children],
        }
        if self.is_action:
            out["action_type"] = self.action_type
            out["robot_ids"] = list(self.robot_ids)
            out["object_ids"] = list(self.object_ids)
            out["region_ids"] = list(self.region_ids)
            out["points"] = [[float(x), float(y)] for x, y in self.points]
        return out

    def to_json(self, indent: int | None = 2) -> str:
        """The subtree as JSON text (the ``bt.json`` format).

        Args:
            indent: spaces per indentation level; None for one line.

        Returns:
            JSON text of :meth:`to_data`.

        Example:
            text = tree.to_json(indent=None)
        """
        return json.dumps(self.to_data(), indent=indent, ensure_ascii=False)


def tree_json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a behavior tree: one root node with nested children.

    Returns:
        A JSON-able dict; the node definition is under ``$defs.Node``.

    Example:
        schema_text = json.dumps(tree_json_schema(), indent=2)
    """
    schema = Node.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "lan2cb behavior tree"
    description = (
        "A behavior tree node. Action nodes need action_type and have no children; "
        "Sequence and Parallel nodes need at least one child and no action fields."
    )
    node_def = schema.get("$defs", {}).get("Node", schema)
    node_def["description"] = description
    return schema
