"""Checks of a whole behavior tree, alone and against a world.

Each check returns :class:`~lan2cb.errors.Problem` values (path ``node 4 (task 'visit regions')``)
rather than raising, so a planner sees every problem of a tree at once and can repair them together.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..errors import Problem, ValidationError
from ..world.model import World
from .model import ACTION_FIELDS, Node

__all__ = ["can_run_together", "check_structure", "check_tree", "validate_tree"]

_MAX_LISTED = 12


def _ids_text(ids: Iterable[int]) -> str:
    ids = sorted(ids)
    shown = ", ".join(str(i) for i in ids[:_MAX_LISTED])
    return shown + (", ..." if len(ids) > _MAX_LISTED else "") if ids else "none"


def check_structure(tree: Node) -> list[Problem]:
    """Problems of the tree on its own, without a world (the rules that need no world).

    Finds duplicate ``idx``, actions with children or without an ``action_type``, and composites
    without children or with action fields. The model already enforces the per-node rules when a tree is parsed; this also catches trees
    built or edited in code.

    Args:
        tree: the root node.

    Returns:
        One :class:`Problem` per finding, path ``node <idx> (task '<name>')``; empty when sound.

    Example:
        problems = check_structure(tree)
    """
    problems: list[Problem] = []
    seen: dict[int, Node] = {}
    for node in tree.iter_nodes():
        if node.idx in seen:
            other = seen[node.idx]
            problems.append(
                Problem(
                    node.label,
                    f"duplicate idx {node.idx} (also task {other.task_name!r}); "
                    "every node needs its own idx",
                )
            )
        else:
            seen[node.idx] = node
        if node.is_action:
            if node.children:
                problems.append(Problem(node.label, "an Action node cannot have children"))
            if node.action_type is None:
                problems.append(Problem(node.label, "an Action node needs an action_type"))
        else:
            if not node.children:
                problems.append(
                    Problem(node.label, f"a {node.node_type} node needs at least one child")
                )
            used = [f for f in ACTION_FIELDS if getattr(node, f)]
            if used:
                problems.append(
                    Problem(
                        node.label,
                        f"only Action nodes have {', '.join(used)}; this is a {node.node_type} node",
                    )
                )
    return problems


def _paths(tree: Node) -> dict[int, list[Node]]:
    """Root-to-node chain (node included) of every action, keyed by position in pre-order."""
    out: dict[int, list[Node]] = {}
    stack: list[list[Node]] = [[tree]]
    k = 0
    while stack:
        chain = stack.pop()
        node = chain[-1]
        if node.is_action:
            out[k] = chain
            k += 1
        stack.extend([*chain, c] for c in reversed(node.children))
    return out


def _common_ancestor(a: list[Node], b: list[Node]) -> Node | None:
    """The deepest node on both root-to-node chains (compared by identity); None if disjoint."""
    common = None
    for x, y in zip(a, b, strict=False):
        if x is not y:
            break
        common = x
    return common


def can_run_together(tree: Node, a: int, b: int) -> bool:
    """True if nodes ``a`` and ``b`` could be Running at the same time.

    That is the case when their deepest common ancestor is a ``Parallel`` (they sit in different
    branches of it); under a ``Sequence`` they run one after the other. Statuses are ignored.

    Args:
        tree: the root node.
        a: idx of the first node.
        b: idx of the second node (different from ``a``).

    Returns:
        Whether the two nodes may run concurrently.

    Example:
        clash = can_run_together(tree, 3, 4)
    """
    chain_a = [*tree.ancestors(a), tree.find(a)]
    chain_b = [*tree.ancestors(b), tree.find(b)]
    common = _common_ancestor(chain_a, chain_b)
    if common is None or common is chain_a[-1] or common is chain_b[-1]:
        return False
    return common.node_type == "Parallel"


def _world_problems(node: Node, world: World) -> list[Problem]:
    """Unknown ids and points outside the arena of one action."""
    problems: list[Problem] = []
    known = {
        "robot": {r.id for r in world.robots},
        "object": {o.id for o in world.objects},
        "region": {r.id for r in world.regions},
    }
    for what, ids in (
        ("robot", node.robot_ids),
        ("object", node.object_ids),
        ("region", node.region_ids),
    ):
        listed: set[int] = set()
        for i in ids:
            if i in listed:
                problems.append(Problem(node.label, f"{what} id {i} is listed twice"))
                continue
            listed.add(i)
            if i not in known[what]:
                problems.append(
                    Problem(
                        node.label,
                        f"unknown {what} id {i} ({what} ids in the world: "
                        f"{_ids_text(known[what])})",
                    )
                )
    arena = world.arena
    for k, (x, y) in enumerate(node.points):
        if not arena.contains((x, y)):
            problems.append(
                Problem(
                    node.label,
                    f"point {k} ({x:g}, {y:g}) is outside the arena "
                    f"(x {arena.xmin:g}..{arena.xmax:g}, y {arena.ymin:g}..{arena.ymax:g})",
                )
            )
    return problems


def _concurrency_problems(tree: Node) -> list[Problem]:
    """A robot used by two unfinished actions that can run at the same time."""
    problems: list[Problem] = []
    chains = [c for c in _paths(tree).values() if not c[-1].is_finished]
    for j, chain_b in enumerate(chains):
        b = chain_b[-1]
        for chain_a in chains[:j]:
            a = chain_a[-1]
            shared = sorted(set(a.robot_ids) & set(b.robot_ids))
            if not shared:
                continue
            common = _common_ancestor(chain_a, chain_b)
            if common is None or common.node_type != "Parallel":
                continue
            for r in shared:
                problems.append(
                    Problem(
                        b.label,
                        f"robot {r} is also driven by {a.label}, which can run at the same time "
                        f"(both under Parallel {common.label}); a robot can follow one action at "
                        "a time: order them with a Sequence or give them different robots",
                    )
                )
    return problems


def check_tree(tree: Node, world: World | None = None) -> list[Problem]:
    """Every problem of a behavior tree, on its own and (if given) against ``world``.

    Rules: unique ``idx``; actions have an ``action_type`` and no children; composites have
    children and no action fields; actions name at least one robot, only robots, objects and
    regions of the world, each once, and points inside the arena; no robot is used by two
    unfinished actions that can run at the same time (different branches of a ``Parallel``; two
    steps of a ``Sequence`` are fine). Finished actions are ignored by the concurrency rule.

    Args:
        tree: the root node.
        world: the scene the tree will run in; None checks the structure only.

    Returns:
        One :class:`Problem` per finding, path ``node <idx> (task '<name>')``; empty when sound.

    Example:
        problems = check_tree(tree, world)
    """
    problems = check_structure(tree)
    for node in tree.iter_nodes():
        if node.is_action and not node.robot_ids:
            problems.append(
                Problem(node.label, "an action needs robot_ids: the robots it controls")
            )
        if world is not None and node.is_action:
            problems += _world_problems(node, world)
    problems += _concurrency_problems(tree)
    return problems


def validate_tree(tree: Node, world: World | None = None) -> Node:
    """Check a behavior tree like :func:`check_tree` and raise if there is any problem.

    Args:
        tree: the root node.
        world: the scene the tree will run in; None checks the structure only.

    Returns:
        ``tree`` itself, unchanged, when it is sound.

    Raises:
        ValidationError: listing every problem.

    Example:
        tree = validate_tree(parse_tree(response.text), world)
    """
    problems = check_tree(tree, world)
    if problems:
        raise ValidationError(problems)
    return tree
