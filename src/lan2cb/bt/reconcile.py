"""Reconciling a replanned tree with the tree it replaces: nodes are matched by what they are,
never by idx alone.

When a trigger stops node N, the replanner writes a whole new tree. Its nodes are the old ones
kept, and new ones. :func:`reconcile` decides which is which and what each is called:

- An action matches an old action when everything but ``idx``, ``status`` and ``children`` is
  equal: ``node_type``, ``action_type``, ``task_name``, the text fields (``constraints``,
  ``trigger_condition``, ``finish_condition``, ``hints``; compared with case and runs of
  whitespace ignored), ``robot_ids``, ``object_ids``, ``region_ids`` (in order) and ``points``
  (to 6 significant digits, as prompts show them). A composite matches an old composite of the
  same ``node_type`` and ``task_name`` (case and whitespace ignored). The old node with the same
  idx is preferred, else the first unmatched one in pre-order. The two roots stand for the whole
  mission: a composite root that matches nothing else matches an unmatched old composite root of
  the same ``node_type`` whatever its name (replans often rename the root).
- A matched node takes the old node's idx and its ``Success``/``Failure`` status (an action also
  its ``Running``: its code keeps running). The stopped node's task is over: a node that matches
  it is ``Failure``.
- An unmatched node is new: it starts ``Idle``, whatever the reply wrote, and keeps its idx
  unless an old node had that idx (or it is already taken in the new tree): then it gets a fresh
  idx, greater than every idx of both trees (max + 1, max + 2, ... in pre-order). So a stopped
  node's status never passes to a different task that reuses its idx.
- Composites are then made consistent with their children (:func:`~lan2cb.bt.settle`).
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import NamedTuple

from .model import FINISHED, Node, Status
from .semantics import _clone, _settle

__all__ = ["Reconciled", "reconcile", "same_task"]


class Reconciled(NamedTuple):
    """What :func:`reconcile` returns (unpacks as ``tree, renumbered``)."""

    tree: Node
    """The reconciled tree: statuses carried, new nodes ``Idle``, composites settled."""
    renumbered: dict[int, int]
    """``{idx in the reply: final idx}`` of every node whose idx changed (empty: none did)."""


def _norm(text: str) -> str:
    return " ".join(text.split()).casefold()


def _key(node: Node) -> tuple[object, ...]:
    """What a node is, without its idx, status, children and exact points (hashable)."""
    if not node.is_action:
        return (node.node_type, _norm(node.task_name))
    return (
        node.node_type,
        node.action_type,
        _norm(node.task_name),
        tuple(node.robot_ids),
        tuple(node.object_ids),
        tuple(node.region_ids),
        _norm(node.constraints),
        _norm(node.trigger_condition),
        _norm(node.finish_condition),
        _norm(node.hints),
        len(node.points),
    )


def _close(a: float, b: float) -> bool:
    return math.isclose(float(a), float(b), rel_tol=1e-5, abs_tol=1e-6)


def _same_points(a: Node, b: Node) -> bool:
    return len(a.points) == len(b.points) and all(
        _close(p[0], q[0]) and _close(p[1], q[1]) for p, q in zip(a.points, b.points, strict=True)
    )


def same_task(a: Node, b: Node) -> bool:
    """True when ``a`` and ``b`` are the same task for :func:`reconcile` (idx, status and
    children aside).

    Args:
        a: a node.
        b: another node (of another tree, typically).

    Returns:
        Whether a replan keeps ``a`` as ``b``.

    Example:
        same_task(old.find(2), new.find(5))
    """
    return _key(a) == _key(b) and (not a.is_action or _same_points(a, b))


def _match(old: Node, new: Node) -> dict[int, Node]:
    """``{id(new node): old node}`` for every new node that matches an old one (one-to-one)."""
    olds = list(old.iter_nodes())
    news = list(new.iter_nodes())
    by_idx: dict[int, Node] = {}
    for node in olds:
        by_idx.setdefault(node.idx, node)
    buckets: dict[tuple[object, ...], list[Node]] = defaultdict(list)
    for node in olds:
        buckets[_key(node)].append(node)
    taken: set[int] = set()
    match: dict[int, Node] = {}
    for node in news:  # the old node with the same idx first
        twin = by_idx.get(node.idx)
        if twin is not None and id(twin) not in taken and same_task(twin, node):
            match[id(node)] = twin
            taken.add(id(twin))
    for node in news:  # then any unmatched old node that is the same task
        if id(node) in match:
            continue
        for cand in buckets.get(_key(node), ()):
            if id(cand) not in taken and same_task(cand, node):
                match[id(node)] = cand
                taken.add(id(cand))
                break
    if (
        id(new) not in match
        and id(old) not in taken
        and not new.is_action
        and new.node_type == old.node_type
    ):
        match[id(new)] = old  # the roots: the whole mission, renamed
    return match


def _status(old: Node | None, node: Node, stopped: int | None) -> Status:
    if old is None:
        return "Idle"
    if old.status in FINISHED:
        return old.status
    if stopped is not None and old.idx == stopped and old.is_action:
        return "Failure"  # the stopped task is over
    if old.status == "Running" and node.is_action:
        return "Running"
    return "Idle"  # a composite: settled from its children


def reconcile(old: Node, new: Node, stopped: int | None = None) -> Reconciled:
    """The replanned tree ``new`` reconciled with the tree ``old`` it replaces (rules in the
    module docstring): kept nodes keep their idx and finished (or running) status, new nodes
    start ``Idle`` under idx values no old node had.

    Args:
        old: the tree before the replan, with its statuses.
        new: the tree of the reply (its statuses are ignored).
        stopped: idx of the node whose trigger fired (in ``old``): a node of ``new`` that is the
            same task is ``Failure``; None when no node stopped.

    Returns:
        :class:`Reconciled`: the new tree (neither argument is changed) and ``{reply idx: final
        idx}`` of the renumbered nodes.

    Example:
        tree, renumbered = reconcile(tree, plan.tree, stopped=1)
    """
    match = _match(old, new)
    out = _clone(new)
    pairs = list(zip(new.iter_nodes(), out.iter_nodes(), strict=True))
    old_idxs = {n.idx for n in old.iter_nodes()}
    fresh = max(old_idxs | {n.idx for n, _ in pairs}) + 1
    used = {m.idx for m in match.values()}
    renumbered: dict[int, int] = {}
    seen: set[int] = set()
    for reply, node in pairs:
        twin = match.get(id(reply))
        if twin is not None:
            final = twin.idx
        elif reply.idx in old_idxs or reply.idx in used:
            final, fresh = fresh, fresh + 1
        else:
            final = reply.idx
        used.add(final)
        node.status = _status(twin, node, stopped)
        node.idx = final
        if reply.idx not in seen and final != reply.idx:
            renumbered[reply.idx] = final
        seen.add(reply.idx)
    _settle(out)
    return Reconciled(out, renumbered)
