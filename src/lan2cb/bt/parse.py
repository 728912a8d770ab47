"""Reading behavior trees: from LLM text, from plain data and from ``bt.json`` files.

Every failure is a :class:`~lan2cb.errors.ValidationError` whose problems name the field path from
the root node (``children[1].children[0].action_type``) or, for broken JSON, the line and column in
the text with a short excerpt. Bad input never produces a traceback. Id lists may be range texts
(``"robot_ids": "0-999"``, see :data:`~lan2cb.bt.model.IdList`); trees keep plain lists.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pydantic

from ..errors import Problem, ValidationError, with_field_hints
from ..files import read_text
from ..jsontext import decode_bounded, extract_object, json_error, reply_problems
from .checks import check_structure
from .model import Node

MAX_DEPTH = 40
"""Deepest nesting of nodes accepted (the root is depth 1)."""

MAX_NODES = 300
"""Most nodes a tree may have. A larger tree is refused with one problem before the per-node
checks (a mission of the dataset needs a handful; a thousand-node reply is a runaway answer)."""

WRAPPER_KEYS: tuple[str, ...] = ("behavior_tree", "root", "tree")
"""Keys of a one-key wrapper object around the root node, as LLMs often write."""

__all__ = [
    "MAX_DEPTH",
    "MAX_NODES",
    "WRAPPER_KEYS",
    "load_tree",
    "parse_tree",
    "save_tree",
    "tree_from_data",
]

_FIELDS = tuple(Node.model_fields)


def _tree_like(value: dict[str, Any]) -> bool:
    """True for an object that looks like a node or a one-key wrapper around one."""
    return "node_type" in value or (len(value) == 1 and next(iter(value)) in WRAPPER_KEYS)


def _extract_object(text: str) -> dict[str, Any]:
    """The root object of an LLM response (see :func:`parse_tree`)."""
    return extract_object(text, _tree_like, "the root node")


def _size(data: Any) -> tuple[int, int]:
    """Nesting depth (1 for a node without children) and number of nodes of plain data.

    Stops counting once either passes its limit (:data:`MAX_DEPTH`, :data:`MAX_NODES`), so a
    huge reply costs no more than the limits.
    """
    depth = count = 0
    stack: list[tuple[Any, int]] = [(data, 1)]
    while stack:
        node, d = stack.pop()
        depth, count = max(depth, d), count + 1
        if depth > MAX_DEPTH or count > MAX_NODES:
            break
        if isinstance(node, dict) and isinstance(node.get("children"), list):
            stack.extend((c, d + 1) for c in node["children"])
    return depth, count


def tree_from_data(data: Any) -> Node:
    """Validate plain data (parsed JSON) into a behavior tree.

    A one-key wrapper ``{"behavior_tree": {...}}`` (or ``"root"``, ``"tree"``) around the root node
    is removed first. Refuses a tree deeper than :data:`MAX_DEPTH` or larger than
    :data:`MAX_NODES` with one problem; then checks the node fields, the structure and unique
    ``idx`` values; checks against a world are :func:`~lan2cb.bt.checks.check_tree`.

    Args:
        data: the root node as a dict (JSON-like values).

    Returns:
        The root :class:`Node`.

    Raises:
        ValidationError: one problem per error, each naming the field path from the root node
            (a duplicate idx names the node: ``node 3 (task 'b')``).

    Example:
        tree = tree_from_data(json.loads(Path("plan/bt.json").read_text()))
    """
    if isinstance(data, dict) and "node_type" not in data and len(data) == 1:
        (key, inner), *_ = data.items()
        if key in WRAPPER_KEYS and isinstance(inner, dict):
            data = inner
    if not isinstance(data, dict):
        kind = "an array" if isinstance(data, list) else type(data).__name__
        raise ValidationError([Problem("", f"expected a JSON object (the root node), got {kind}")])
    if "node_type" not in data and "idx" not in data:
        keys = ", ".join(repr(k) for k in list(data)[:6]) or "(none)"
        raise ValidationError(
            [
                Problem(
                    "",
                    "expected the root node (an object with 'idx', 'node_type', 'task_name', ...) "
                    f'or {{"behavior_tree": {{...}}}}; got an object with keys {keys}',
                )
            ]
        )
    depth, count = _size(data)
    if depth > MAX_DEPTH:
        raise ValidationError(
            [Problem("", f"the tree is nested more than {MAX_DEPTH} levels deep")]
        )
    if count > MAX_NODES:
        raise ValidationError(
            [
                Problem(
                    "",
                    f"the tree has more than {MAX_NODES} nodes; a mission needs far fewer: "
                    "group robots into one action per task instead of one action per robot or "
                    "point",
                )
            ]
        )
    try:
        tree = Node.model_validate(data)
    except pydantic.ValidationError as err:
        raise ValidationError(with_field_hints(reply_problems(err), _FIELDS)) from None
    problems = check_structure(tree)
    if problems:
        raise ValidationError(problems)
    return tree


def parse_tree(text: str) -> Node:
    """Parse a behavior tree from an LLM response.

    Accepts a bare JSON object, one inside a ```json fenced block, or one with prose around it: the
    first top-level JSON object that parses is used (braces inside JSON strings are handled). A
    one-key ``{"behavior_tree": {...}}`` / ``{"root": {...}}`` wrapper is removed.

    Args:
        text: the response text.

    Returns:
        The validated root :class:`Node`.

    Raises:
        ValidationError: no object, invalid JSON (line and column in ``text`` with an excerpt), or
            invalid fields (field path from the root node and the reason).

    Example:
        tree = parse_tree(response.text)
    """
    if not isinstance(text, str):
        raise ValidationError([Problem("", f"expected text, got {type(text).__name__}")])
    return tree_from_data(_extract_object(text))


def load_tree(path: str | Path) -> Node:
    """Load and validate a behavior tree from a JSON file such as ``plan/bt.json``.

    Args:
        path: the file path.

    Returns:
        The validated root :class:`Node`.

    Raises:
        ValidationError: every problem, each naming the file.

    Example:
        tree = load_tree(run_dir / "plan" / "bt.json")
    """
    p = Path(path)
    text = read_text(p)
    try:
        try:
            data = decode_bounded(text)
        except json.JSONDecodeError as err:
            raise ValidationError([json_error(text, 0, err)]) from None
        return tree_from_data(data)
    except ValidationError as err:
        raise err.with_file(str(p)) from None


def save_tree(tree: Node, path: str | Path) -> None:
    """Write ``tree`` as indented JSON; :func:`load_tree` reads it back to an equal tree.

    Args:
        tree: the root node.
        path: the file path (parent folders are created).

    Returns:
        None.

    Example:
        save_tree(tree, run_dir / "plan" / "bt.json")
    """
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(tree.to_json(indent=2) + "\n", encoding="utf-8")
