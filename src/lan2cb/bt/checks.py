"""Checks of a whole behavior tree, alone and against a world.

Each check returns :class:`~lan2cb.errors.Problem` values (path ``node 4 (task 'visit regions')``)
rather than raising, so a planner sees every problem of a tree at once and can repair them together.
"""

from __future__ import annotations

from collections.abc import Iterable

from ..errors import Problem, ValidationError
from ..world.model import World
from .model import ACTION_FIELDS, Node

__all__ = [
    "can_run_together",
    "check_runnable",
    "check_structure",
    "check_tree",
    "validate_tree",
]

_MAX_LISTED = 12


def listed_ids(ids: Iterable[int]) -> str:
    """Sorted ids for a problem's message: the first 12, then ``...`` (``none`` for no ids)."""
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


def _some(items: list[str], noun: str) -> str:
    """``items`` joined, the first :data:`_MAX_LISTED` of them, the rest counted as ``noun``."""
    shown = ", ".join(items[:_MAX_LISTED])
    left = len(items) - _MAX_LISTED
    return f"{shown} and {left} more {noun}" if left > 0 else shown


def _world_problems(node: Node, world: World) -> list[Problem]:
    """Unknown ids and points outside the arena of one action: at most one problem of each kind
    per field (the ids or points are listed, a long list is cut), so a reply with thousands of
    bad ids gives a few problems, not thousands."""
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
        twice: list[str] = []
        unknown: list[str] = []
        for i in ids:
            if i in listed:
                if str(i) not in twice:
                    twice.append(str(i))
                continue
            listed.add(i)
            if i not in known[what]:
                unknown.append(str(i))
        if unknown:
            ids_word = "id" if len(unknown) == 1 else "ids"
            problems.append(
                Problem(
                    node.label,
                    f"unknown {what} {ids_word} {_some(unknown, 'ids')} ({what} ids in the "
                    f"world: {listed_ids(known[what])})",
                )
            )
        if twice:
            ids_word = "id" if len(twice) == 1 else "ids"
            verb = "is" if len(twice) == 1 else "are"
            problems.append(
                Problem(node.label, f"{what} {ids_word} {_some(twice, 'ids')} {verb} listed twice")
            )
    arena = world.arena
    outside = [
        f"{k} ({x:g}, {y:g})" for k, (x, y) in enumerate(node.points) if not arena.contains((x, y))
    ]
    if outside:
        word, verb = ("point", "is") if len(outside) == 1 else ("points", "are")
        problems.append(
            Problem(
                node.label,
                f"{word} {_some(outside, 'points')} {verb} outside the arena "
                f"(x {arena.xmin:g}..{arena.xmax:g}, y {arena.ymin:g}..{arena.ymax:g})",
            )
        )
    return problems


_MAX_NAMED = 5
"""Most other actions one concurrency problem names (the rest are counted)."""


def _subtree_robots(order: list[Node]) -> dict[int, set[int]]:
    """Robots of the unfinished actions under each node (keyed by ``id(node)``), bottom-up."""
    robots: dict[int, set[int]] = {}
    for node in reversed(order):  # pre-order reversed: children before their parent
        if node.is_action:
            robots[id(node)] = set() if node.is_finished else set(node.robot_ids)
        else:
            robots[id(node)] = set().union(*(robots[id(c)] for c in node.children))
    return robots


def _users(node: Node, robot: int) -> list[Node]:
    """The unfinished actions of the subtree at ``node`` that drive ``robot``, in pre-order."""
    return [
        n for n in node.iter_nodes() if n.is_action and not n.is_finished and robot in n.robot_ids
    ]


def _concurrency_problems(tree: Node) -> list[Problem]:
    """A robot used by unfinished actions that can run at the same time: one problem per robot.

    The problem names the first such action (in pre-order of the first ``Parallel`` where two of
    its branches use the robot), the actions in the other branches (a few named, the rest
    counted) and how many more ``Parallel`` nodes share the robot the same way. Linear in the
    tree size times the number of robots, so a thousand actions sharing one robot give one
    problem, not half a million.
    """
    order = list(tree.iter_nodes())
    position = {id(n): k for k, n in enumerate(order)}
    robots = _subtree_robots(order)
    shared_at: dict[int, list[Node]] = {}
    for node in order:
        if node.node_type != "Parallel":
            continue
        seen: set[int] = set()
        shared: set[int] = set()
        for child in node.children:
            mine = robots[id(child)]
            shared |= seen & mine
            seen |= mine
        for r in shared:
            shared_at.setdefault(r, []).append(node)
    found: list[tuple[int, int, Problem]] = []
    for r, parallels in shared_at.items():
        parallel = parallels[0]
        branches = [c for c in parallel.children if r in robots[id(c)]]
        b = _users(branches[1], r)[0]
        others = [a for c in branches if c is not branches[1] for a in _users(c, r)]
        named = ", ".join(a.label for a in others[:_MAX_NAMED])
        if len(others) > _MAX_NAMED:
            named += f" and {len(others) - _MAX_NAMED} more actions"
        both = "both" if len(others) == 1 else "all"
        extra = len(parallels) - 1
        more = (
            f"; robot {r} is shared the same way under {extra} more Parallel "
            + ("node" if extra == 1 else "nodes")
            if extra
            else ""
        )
        found.append(
            (
                position[id(b)],
                r,
                Problem(
                    b.label,
                    f"robot {r} is also driven by {named}, which can run at the same time "
                    f"({both} under Parallel {parallel.label}){more}; a robot can follow one "
                    "action at a time: order them with a Sequence or give them different robots",
                ),
            )
        )
    return [p for _, _, p in sorted(found, key=lambda f: (f[0], f[1]))]


def check_runnable(tree: Node) -> list[Problem]:
    """A problem when no action of ``tree`` is left to run (every one is Success or Failure).

    Such a tree, coming from the LLM as a new plan, would end the mission at once without any
    code; :func:`check_tree` allows it (a finished run's ``bt.json`` is such a tree), the planner
    checks it too.

    Args:
        tree: the root node.

    Returns:
        One problem, or none when some action is still ``Idle`` or ``Running``.

    Example:
        problems = check_tree(tree, world) + check_runnable(tree)
    """
    actions = tree.actions()
    if any(not a.is_finished for a in actions):
        return _finished_over_unfinished(tree)
    what = "every node" if all(n.is_finished for n in tree.iter_nodes()) else "every action"
    return [
        Problem(
            "",
            f"{what} of the tree is already finished (Success or Failure), so nothing would run "
            "and the mission would end without doing anything: give the tasks still to do the "
            "status Idle",
        )
    ]


def _finished_over_unfinished(tree: Node) -> list[Problem]:
    """One problem per composite that is already finished while actions below it are not (those
    actions could never run: the semantics skip a finished subtree)."""
    problems = []
    for node in tree.iter_nodes():
        if node.is_action or not node.is_finished:
            continue
        left = [a.idx for a in node.actions() if not a.is_finished]
        if left:
            shown = ", ".join(str(i) for i in left[:5]) + (" ..." if len(left) > 5 else "")
            problems.append(
                Problem(
                    f"node {node.idx}",
                    f"is already {node.status} but its actions {shown} have not run: a node "
                    "still to do and its parents have the status Idle",
                )
            )
    return problems


def check_tree(tree: Node, world: World | None = None) -> list[Problem]:
    """Every problem of a behavior tree, on its own and (if given) against ``world``.

    Rules: unique ``idx``; actions have an ``action_type`` and no children; composites have
    children and no action fields; actions name at least one robot (a ``hold`` too; its points,
    where to hold, are optional), a ``trace_path`` at least 2 points (its path), only robots,
    objects and regions of the world, each once, and points inside the arena; no robot is used by two
    unfinished actions that can run at the same time (different branches of a ``Parallel``; two
    steps of a ``Sequence`` are fine; one problem per shared robot, however many actions share
    it). Finished actions are ignored by the concurrency rule.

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
        if node.action_type == "trace_path" and len(node.points) < 2:
            problems.append(
                Problem(
                    node.label,
                    "a trace_path action needs at least 2 points: the path, in order "
                    f"(it has {len(node.points)})",
                )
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
