"""Deterministic behavior tree semantics: which actions are ready, and status propagation.

Every function is pure: it never changes the tree it is given and returns a new tree (a deep copy)
or a list of nodes of the given tree. Statuses follow these rules:

- A finished node is ``Success`` or ``Failure``; finished subtrees are never run again.
- A ``Sequence`` runs its first unfinished child; a ``Parallel`` runs all its unfinished children.
- Starting an action marks it and all its ancestors ``Running``.
- A child that ends in ``Failure`` still counts as finished: its ``Sequence`` goes on with the next
  child and its ``Parallel`` keeps running the others (best effort; the mission finish condition and
  the oracle judge the outcome). When every child of a composite is finished, the composite becomes
  ``Success`` if every child succeeded and ``Failure`` otherwise, and this propagates upward.
- When a composite's own finish condition is met (:func:`finish_composite`), its unfinished
  descendants become ``Failure`` and it becomes ``Success``.
- The tree is done when the root is finished.

Problems with the request (an unknown idx, finishing a node twice, starting an action that is not
ready) raise :class:`~lan2cb.errors.ValidationError` naming the node.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..errors import Problem, ValidationError
from .checks import check_structure
from .model import Node, Status

__all__ = [
    "finish_action",
    "finish_composite",
    "is_done",
    "merge_statuses",
    "ready_actions",
    "replace_subtree",
    "settle",
    "start",
]


def _clone(node: Node) -> Node:
    """A deep copy of the subtree (much faster than ``model_copy(deep=True)``)."""
    return node.model_copy(
        update={
            "children": [_clone(c) for c in node.children],
            "robot_ids": list(node.robot_ids),
            "object_ids": list(node.object_ids),
            "region_ids": list(node.region_ids),
            "points": list(node.points),
        }
    )


def _fail(path: str, reason: str) -> ValidationError:
    return ValidationError([Problem(path, reason)])


def _index(tree: Node) -> tuple[dict[int, Node], dict[int, Node | None]]:
    """Nodes by idx and the parent of each idx; ValidationError on duplicate idx."""
    nodes: dict[int, Node] = {}
    parents: dict[int, Node | None] = {tree.idx: None}
    for node in tree.iter_nodes():
        if node.idx in nodes:
            raise ValidationError(check_structure(tree))
        nodes[node.idx] = node
        for child in node.children:
            parents[child.idx] = node
    return nodes, parents


def _lookup(nodes: dict[int, Node], idx: int) -> Node:
    node = nodes.get(idx)
    if node is None:
        raise _fail(f"node {idx}", "no node with this idx in the tree")
    return node


def _derived(node: Node) -> Status:
    """Status of a composite whose children are all finished."""
    return "Success" if all(c.status == "Success" for c in node.children) else "Failure"


def _propagate(parents: dict[int, Node | None], idx: int) -> None:
    """Finish, bottom-up from the parent of ``idx``, every ancestor whose children all finished."""
    parent = parents[idx]
    while parent is not None and not parent.is_finished:
        if not all(c.is_finished for c in parent.children):
            return
        parent.status = _derived(parent)
        parent = parents[parent.idx]


def _ready(tree: Node) -> list[Node]:
    out: list[Node] = []
    stack = [tree]
    while stack:
        node = stack.pop()
        if node.is_finished:
            continue
        if node.is_action:
            out.append(node)
        elif node.node_type == "Sequence":
            current = next((c for c in node.children if not c.is_finished), None)
            if current is not None:
                stack.append(current)
        else:
            stack.extend(reversed(node.children))
    return out


def ready_actions(tree: Node) -> list[Node]:
    """The actions that may run now: ``Idle`` (to start) or ``Running`` (already started).

    Walks from the root, skipping finished subtrees: a ``Sequence`` exposes its first child that is
    not finished, a ``Parallel`` all its unfinished children.

    Args:
        tree: the root node.

    Returns:
        The ready action nodes of ``tree`` itself (not copies), in pre-order; empty when done.

    Example:
        new = [n for n in ready_actions(tree) if n.status == "Idle"]
    """
    return _ready(tree)


def start(tree: Node, idxs: Iterable[int]) -> Node:
    """Mark ready actions ``Running``, and all their ancestors with them.

    Args:
        tree: the root node.
        idxs: idx of each action to start; each must be ready (see :func:`ready_actions`); an
            action that is already ``Running`` stays so.

    Returns:
        A new tree; ``tree`` is not changed.

    Raises:
        ValidationError: an idx is unknown, not an action, or not ready.

    Example:
        tree = start(tree, [n.idx for n in ready_actions(tree)])
    """
    new = _clone(tree)
    nodes, parents = _index(new)
    ready = {id(n) for n in _ready(new)}
    for idx in idxs:
        node = _lookup(nodes, idx)
        if not node.is_action:
            raise _fail(node.label, f"only actions are started; this is a {node.node_type} node")
        if id(node) not in ready:
            why = "it is finished" if node.is_finished else "an earlier step of a Sequence is not"
            raise _fail(node.label, f"cannot start: not ready ({why})")
        node.status = "Running"
        parent = parents[node.idx]
        while parent is not None:
            parent.status = "Running"
            parent = parents[parent.idx]
    return new


def finish_action(tree: Node, idx: int, success: bool = True) -> Node:
    """Finish a ready action as ``Success`` (or ``Failure``) and propagate to its ancestors.

    A composite whose children are now all finished becomes ``Success`` (all children succeeded)
    or ``Failure`` (some child failed), recursively upward; a ``Failure`` does not stop the
    remaining steps of a ``Sequence``.

    Args:
        tree: the root node.
        idx: idx of the action; it must be ready (``Idle`` or ``Running``, reachable).
        success: True for ``Success``, False for ``Failure``.

    Returns:
        A new tree; ``tree`` is not changed.

    Raises:
        ValidationError: the idx is unknown, not an action, already finished, or not ready.

    Example:
        tree = finish_action(tree, 4)
    """
    new = _clone(tree)
    nodes, parents = _index(new)
    node = _lookup(nodes, idx)
    if not node.is_action:
        raise _fail(node.label, f"is a {node.node_type} node: finish it with finish_composite")
    if node.is_finished:
        raise _fail(node.label, f"is already finished ({node.status})")
    if all(n is not node for n in _ready(new)):
        raise _fail(node.label, "cannot finish: not ready (an earlier step of a Sequence is not)")
    node.status = "Success" if success else "Failure"
    _propagate(parents, node.idx)
    return new


def finish_composite(tree: Node, idx: int) -> Node:
    """Finish a composite whose own finish condition is met, failing its unfinished descendants.

    Its ``Idle`` and ``Running`` descendants become ``Failure``, the composite becomes ``Success``,
    and its ancestors are updated as in :func:`finish_action`.

    Args:
        tree: the root node.
        idx: idx of the ``Sequence`` or ``Parallel`` node; it must not be finished already.

    Returns:
        A new tree; ``tree`` is not changed.

    Raises:
        ValidationError: the idx is unknown, an action, or already finished.

    Example:
        tree = finish_composite(tree, 2)
    """
    new = _clone(tree)
    nodes, parents = _index(new)
    node = _lookup(nodes, idx)
    if node.is_action:
        raise _fail(node.label, "is an Action node: finish it with finish_action")
    if node.is_finished:
        raise _fail(node.label, f"is already finished ({node.status})")
    for sub in node.iter_nodes():
        if not sub.is_finished:
            sub.status = "Failure"
    node.status = "Success"
    _propagate(parents, node.idx)
    return new


def is_done(tree: Node) -> bool:
    """True when the root is finished (``Success`` or ``Failure``): nothing is left to run.

    Args:
        tree: the root node.

    Returns:
        Whether the whole tree is finished.

    Example:
        finished = is_done(tree)
    """
    return tree.is_finished


def _settle(tree: Node) -> None:
    """Make composite statuses consistent with their children, in place (bottom-up)."""
    order = [n for n in tree.iter_nodes() if not n.is_action]
    for node in reversed(order):
        kids = node.children
        if all(c.is_finished for c in kids):
            if not node.is_finished:
                node.status = _derived(node)
        elif any(c.status != "Idle" for c in kids):
            node.status = "Running"
        elif node.is_finished:
            node.status = "Idle"


def settle(tree: Node) -> Node:
    """Make every composite's status consistent with its children (e.g. after an LLM wrote them).

    Bottom-up: a composite whose children are all finished and that is not finished itself gets
    the derived status (``Success`` if all succeeded, else ``Failure``); a finished composite with
    unfinished children is reopened; one with a started (non-``Idle``) child becomes ``Running``.
    Action statuses are kept.

    Args:
        tree: the root node.

    Returns:
        A new tree; ``tree`` is not changed.

    Example:
        tree = settle(parse_tree(response.text))
    """
    new = _clone(tree)
    _settle(new)
    return new


def replace_subtree(tree: Node, idx: int, new_subtree: Node) -> Node:
    """Put ``new_subtree`` where node ``idx`` is (after a replan), then settle the statuses.

    Args:
        tree: the root node.
        idx: idx of the node to replace; the root's idx replaces the whole tree.
        new_subtree: the replacement node (copied; its statuses are kept).

    Returns:
        A new tree; neither argument is changed.

    Raises:
        ValidationError: the idx is unknown, or the result has duplicate idx values.

    Example:
        tree = replace_subtree(tree, 2, parse_tree(response.text))
    """
    new = _clone(tree)
    nodes, parents = _index(new)
    node = _lookup(nodes, idx)
    replacement = _clone(new_subtree)
    parent = parents[node.idx]
    if parent is None:
        new = replacement
    else:
        parent.children = [replacement if c is node else c for c in parent.children]
    problems = [p for p in check_structure(new) if "duplicate idx" in p.reason]
    if problems:
        raise ValidationError(problems)
    _settle(new)
    return new


def merge_statuses(old: Node, new: Node, keep_running: bool = False) -> Node:
    """Carry finished work from ``old`` into a replanned tree ``new``, then settle the statuses.

    A node of ``new`` takes the ``Success``/``Failure`` status of the node of ``old`` with the same
    idx, node_type and task_name. With ``keep_running`` a ``Running`` action is carried over too
    (its code keeps running). Other nodes keep the status written in ``new``; composites are then
    made consistent with their children (see :func:`settle`), so a composite that got new
    unfinished children is reopened.

    Args:
        old: the tree before the replan.
        new: the replanned tree.
        keep_running: also carry ``Running`` statuses of matching actions.

    Returns:
        A new tree; neither argument is changed.

    Example:
        tree = merge_statuses(tree, parse_tree(response.text))
    """
    before = {(n.idx, n.node_type, n.task_name): n.status for n in old.iter_nodes()}
    out = _clone(new)
    for node in out.iter_nodes():
        status = before.get((node.idx, node.node_type, node.task_name))
        if status in ("Success", "Failure") or (
            keep_running and status == "Running" and node.is_action
        ):
            node.status = status
    _settle(out)
    return out
