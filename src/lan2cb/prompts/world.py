"""Compact text for prompts: the world (ids, positions, shapes) and the ``state`` API reference.

The state reference is rendered from the sandbox's own view classes, so it cannot drift from what
generated code really receives.
"""

from __future__ import annotations

from collections import defaultdict
from typing import Any

from ..behaviors.knowledge import render_compact
from ..world.model import Shaped, TargetMotion, World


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
    """The scene in a few lines per kind: arena, robots, objects (grouped), regions, obstacles."""
    a = world.arena
    lines = [
        f"arena x {_num(a.xmin)}..{_num(a.xmax)}, y {_num(a.ymin)}..{_num(a.ymax)} m; dt {world.dt} s"
    ]
    groups: dict[tuple, list[str]] = defaultdict(list)
    for r in world.robots:
        key = (r.kind, r.max_speed, r.radius, r.sensing_radius)
        groups[key].append(f"{r.id}@{_pt(r.position)}")
    for (kind, speed, radius, sensing), items in groups.items():
        lines.append(
            f"robots ({kind}, max {_num(speed)} m/s, radius {_num(radius)} m, sensing radius "
            f"{_num(sensing)} m): " + ", ".join(items)
        )
    lines.append(_separation(world))
    objects: dict[tuple, list[str]] = defaultdict(list)
    for o in world.objects:
        objects[(o.kind, o.color)].append(f"{o.id}@{_pt(o.position)}")
    for (kind, color), items in objects.items():
        lines.append(f"objects {kind} {color}: " + ", ".join(items))
    for o in world.objects:
        if o.motion is not None:
            m = o.motion
            how = (
                f"moves along {' '.join(_pt(p) for p in m.path)} at {_num(m.speed)} m/s, "
                + _path_end(m)
                if m.path is not None
                else f"moves with velocity {_pt(m.velocity)} m/s, bouncing off walls"  # type: ignore[arg-type]
            )
            lines.append(f"object {o.id} {how}")
    for r in world.regions:
        tag = " FORBIDDEN" if r.forbidden else ""
        name = f" '{r.name}'" if r.name else ""
        lines.append(f"region {r.id}{name}{tag}: {_shape(r)}")
    for o in world.obstacles:
        lines.append(f"obstacle {o.id}: {_shape(o)}")
    return "\n".join(lines)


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
    robots = ", ".join(f"{r['id']}@{_pt(r['position'])}" for r in state.get("robots", ()))
    lines.append(f"robot positions now: {robots}")
    moving = {o.id for o in world.objects if o.kind != "static"}
    objects = [f"{o['id']}@{_pt(o['position'])}" for o in state.get("objects", ())
               if o["id"] in moving]  # fmt: skip
    if objects:
        lines.append("object positions now: " + ", ".join(objects))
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
