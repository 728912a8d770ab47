"""Compact text for prompts: the world (ids, positions, shapes) and the ``state`` API reference.

The state reference is rendered from the sandbox's own view classes, so it cannot drift from what
generated code really receives.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

from ..behaviors.knowledge import render_compact
from ..idranges import format_ids
from ..world.model import HerdingParams, Shaped, TargetMotion, World
from .layout import LIST_MAX, describe_layout

Member = tuple[int, tuple[float, float]]


def _num(v: float) -> str:
    return f"{v:.2f}".rstrip("0").rstrip(".")


def _pt(p: tuple[float, float]) -> str:
    return f"({_num(p[0])}, {_num(p[1])})"


def _shape(s: Shaped) -> str:
    if s.circle is not None:
        return f"circle centre {_pt(s.circle.center)} radius {_num(s.circle.radius)}"
    assert s.polygon is not None
    return "polygon " + " ".join(_pt(p) for p in s.polygon)


def describe_world(world: World) -> str:
    """The scene in a few lines per kind: arena, robots, objects (grouped), regions, obstacles.

    Robots are grouped by kind and limits, objects by kind and colour. A group of at most
    :data:`~.layout.LIST_MAX` members lists every ``id@(x, y)``; a larger one is headed by its ids
    as ranges and says where they are as a layout (grid, line, circle: :mod:`.layout`), block by
    block when it splits into a few, or as a bounding box with samples; a last line then says where
    code reads exact positions.
    """
    a = world.arena
    lines = [
        f"arena x {_num(a.xmin)}..{_num(a.xmax)}, y {_num(a.ymin)}..{_num(a.ymax)} m; dt {world.dt} s"
    ]
    groups: dict[tuple, list[Member]] = defaultdict(list)
    for r in world.robots:
        groups[(r.kind, r.max_speed, r.radius, r.sensing_radius)].append((r.id, r.position))
    summarised: list[str] = []
    for (kind, speed, radius, sensing), members in groups.items():
        limits = (
            f"({kind}, max {_num(speed)} m/s, radius {_num(radius)} m, sensing radius "
            f"{_num(sensing)} m)"
        )
        if len(members) <= LIST_MAX:
            lines.append(f"robots {limits}: " + _items(members))
        else:
            lines += _group(f"robots {format_ids(sorted(m[0] for m in members))} {limits}", members)
            summarised.append("state.robot(id).position")
    lines.append(_separation(world))
    objects: dict[tuple, list[Member]] = defaultdict(list)
    for o in world.objects:
        objects[(o.kind, o.color)].append((o.id, o.position))
    for (kind, color), members in objects.items():
        if len(members) <= LIST_MAX:
            lines.append(f"objects {kind} {color}: " + _items(members))
        else:
            ids = format_ids(sorted(m[0] for m in members))
            lines += _group(f"objects {kind} {color} {ids}", members)
            summarised.append("state.object(id).position")
    if summarised:
        lines.append(
            "large groups are described by layout; exact positions in code: "
            + " and ".join(dict.fromkeys(summarised))
        )
    for o in world.objects:
        if o.motion is not None:
            m = o.motion
            if m.goal_region is not None:
                how = (
                    f"heads straight for region {m.goal_region} (its centroid) at "
                    f"{_num(m.speed)} m/s and waits there"
                )
            elif m.path is not None:
                path = " ".join(_pt(p) for p in m.path)
                how = f"moves along {path} at {_num(m.speed)} m/s, " + _path_end(m)
            else:
                how = f"moves with velocity {_pt(m.velocity)} m/s, bouncing off walls"  # type: ignore[arg-type]
            lines.append(f"object {o.id} {how}" + _reaction(m))
    for r in world.regions:
        tag = " FORBIDDEN" if r.forbidden else ""
        name = f" '{r.name}'" if r.name else ""
        lines.append(f"region {r.id}{name}{tag}: {_shape(r)}")
    herding = _herding(world)
    if herding:
        lines.append(herding)
    for o in world.obstacles:
        lines.append(f"obstacle {o.id}: {_shape(o)}")
    return "\n".join(lines)


def _herding(world: World) -> str:
    """How herdable objects treat forbidden regions, when the world changes the default ("" when
    it does not: by default they turn away within 0.5 m, as the knowledge base says)."""
    h = world.herding
    defaults = HerdingParams()
    if not world.forbidden_regions or not any(o.kind == "herdable" for o in world.objects):
        return ""
    if not h.avoid_forbidden:
        return (
            "herdable objects do not avoid FORBIDDEN regions (herding avoid_forbidden false): "
            "they walk into them as into open ground; herd the flock around them"
        )
    if h.forbidden_radius != defaults.forbidden_radius:
        return (
            "herdable objects turn away from FORBIDDEN regions within "
            f"{_num(h.forbidden_radius)} m of them (herding forbidden_radius)"
        )
    return ""


def _items(members: list[Member]) -> str:
    """A small group in full, in world order: ``id@(x, y), ...``."""
    return ", ".join(f"{i}@{_pt(p)}" for i, p in members)


def _group(head: str, members: list[Member]) -> list[str]:
    """Lines for a large group: one when it is in one layout, else one per block, indented."""
    blocks = describe_layout(members)
    if len(blocks) == 1:
        return [f"{head}: {len(members)} {blocks[0].text}"]
    lines = [f"{head}: {len(members)} in {len(blocks)} blocks"]
    lines += [f"  {format_ids(b.ids)}: {len(b.ids)} {b.text}" for b in blocks]
    return lines


def _separation(world: World) -> str:
    """The robot-to-robot distance the safety shield keeps (``world.min_separation``)."""
    radii = {r.radius for r in world.robots}
    if not radii:
        return "no robots"
    if world.separation is not None or len(radii) == 1:
        a = world.robots[0]
        gap = f"{_num(world.min_separation(a, a))} m"
    else:
        gap = "the two radii + 0.05 m"
    return f"min_separation {gap}: the safety shield keeps robot centres at least this far apart"


def _reaction(motion: TargetMotion) -> str:
    """How a target reacts to robots ("" when it ignores them), for its world-text line."""
    parts = []
    if motion.flee is not None:
        back = (
            "heads for its region again"
            if motion.goal_region is not None
            else "walks back to its path and goes on"
        )
        parts.append(
            f"flees robots closer than {_num(motion.flee.radius)} m at "
            f"{_num(motion.flee.speed)} m/s (straight away from them, nearest weigh most; "
            f"stays in the arena), otherwise {back}"
        )
    if motion.capture_radius is not None:
        parts.append(
            f"caught when a robot's centre is within {_num(motion.capture_radius)} m of its "
            "centre: then it stops for good (velocity 0)"
        )
    return "; " + "; ".join(parts) if parts else ""


def _path_end(motion: TargetMotion) -> str:
    if motion.loop:
        return "looping (back to the first point after the last)"
    if motion.at_end == "stop":
        return "stopping for good at the last point"
    return "turning back at each end (ping-pong)"


def describe_now(world: World, state: dict[str, Any]) -> str:
    """The situation mid-mission for prompts: the time, every robot's and moving object's
    position and, where the mission measures coverage, each region's coverage so far.

    Args:
        world: the scene (which objects move).
        state: the dynamic state (as the executive sends it to the sandbox).

    Returns:
        A few lines of text.

    Example:
        text = describe_now(world, executive.state())
    """
    lines = [f"time now: {_num(float(state.get('time', 0.0)))} s"]
    robots = [(r["id"], tuple(r["position"])) for r in state.get("robots", ())]
    if len(robots) <= LIST_MAX:
        lines.append("robot positions now: " + ", ".join(f"{i}@{_pt(p)}" for i, p in robots))
    else:  # a large team: by the world's groups, each as a layout (as describe_world does)
        where = dict(robots)
        groups: dict[tuple, list[Member]] = defaultdict(list)
        for r in world.robots:
            if r.id in where:
                groups[(r.kind, r.max_speed, r.radius)].append((r.id, where[r.id]))
        for members in groups.values():
            ids = format_ids(sorted(m[0] for m in members))
            lines += _group(f"robots {ids} now", members)
        lines.append("exact positions now in code: state.robot(id).position")
    moving = {o.id for o in world.objects if o.kind != "static"}
    objects = [
        (o["id"], tuple(o["position"])) for o in state.get("objects", ()) if o["id"] in moving
    ]
    if 0 < len(objects) <= LIST_MAX:
        lines.append("object positions now: " + ", ".join(f"{i}@{_pt(p)}" for i, p in objects))
    elif objects:
        lines += _group(f"moving objects {format_ids(sorted(i for i, _ in objects))} now", objects)
    cov = state.get("coverage") or {}
    if cov:
        lines.append("coverage so far: " + ", ".join(
            f"region {k} {100 * float(v):.0f}%" for k, v in sorted(cov.items(), key=lambda kv: int(kv[0]))
        ))  # fmt: skip
    return "\n".join(lines)


def state_reference() -> str:
    """The ``state`` object's API for code prompts, from the sandbox view classes' docstrings."""
    from ..sandbox.snapshot import StateView
    from ..sandbox.views import (
        ArenaView,
        NodeView,
        ObjectView,
        ObstacleView,
        RegionView,
        RobotView,
        ShapeView,
    )

    parts = ["# The state argument (read-only; positions (x, y) in metres)"]
    for cls in (StateView, RobotView, NodeView, ObjectView, ShapeView, ArenaView):
        text = render_compact("state", cls.__name__, cls).replace("``", "")
        parts.append(
            text.replace("state.StateView", "state", 1).replace("  StateView.", "  state.")
        )
    for cls in (RegionView, ObstacleView):
        summary = " ".join((cls.__doc__ or "").split("\n\n")[0].split()).replace("``", "")
        parts.append(f"state.{cls.__name__}: {summary}")
    return "\n".join(parts)
