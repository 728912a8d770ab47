"""``lan2cb validate``: check any input file (world, mission, plan folder, tree, code unit)."""

from __future__ import annotations

import re
from pathlib import Path

from .bt import check_structure, check_tree, parse_tree
from .errors import Problem, ValidationError
from .files import read_text
from .mission import load_mission
from .runtime.plan import load_plan
from .sandbox.gate import gate_problems
from .world import load_world

_UNIT_NAME = re.compile(r"^(?:node\d+_(execute|trigger|finished)|(mission_finished))\.py$")


def unit_kind(path: Path) -> str | None:
    """The unit kind a file name implies (``node3_execute.py`` -> execute), or None."""
    m = _UNIT_NAME.match(path.name)
    return (m.group(1) or m.group(2)) if m else None


def _units_problems(folder: Path, plan_units: dict) -> list[Problem]:
    problems = []
    for unit in plan_units.values():
        for p in gate_problems(unit.source, unit.kind):
            problems.append(
                Problem(f"line {p.line}" if p.line else "", p.reason, str(folder / unit.filename))
            )
    return problems


def validate_path(path: str | Path) -> str:
    """Validate ``path`` and return a one-line summary; raise :class:`ValidationError` listing
    every problem (file, field, reason)."""
    p = Path(path)
    if p.is_dir() and (p / "plan").is_dir():
        return _validate_plan_folder(p)
    if p.suffix == ".json":
        tree = parse_tree(read_text(p))
        problems = [Problem(x.path, x.reason, str(p)) for x in check_structure(tree)]
        if problems:
            raise ValidationError(problems)
        return f"ok: {p}: behavior tree with {sum(1 for _ in tree.iter_nodes())} nodes"
    if p.suffix == ".py":
        kind = unit_kind(p)
        if kind is None:
            raise ValidationError(
                [
                    Problem(
                        "",
                        "a code unit is named node<idx>_execute|trigger|finished.py or mission_finished.py",
                        str(p),
                    )
                ]
            )
        problems = [
            Problem(f"line {g.line}" if g.line else "", g.reason, str(p))
            for g in gate_problems(read_text(p), kind)
        ]
        if problems:
            raise ValidationError(problems)
        return f"ok: {p}: {kind} unit passes the gate"
    world = load_world(p)
    return (
        f"ok: {p}: world with {len(world.robots)} robots, {len(world.objects)} objects, "
        f"{len(world.regions)} regions, {len(world.obstacles)} obstacles"
    )


def _validate_plan_folder(root: Path) -> str:
    mission = load_mission(root)
    plan_dir = root / "plan"
    plan = load_plan(plan_dir)
    problems = [
        Problem(x.path, x.reason, str(plan_dir / "bt.json"))
        for x in check_tree(plan.tree, mission.world)
    ]
    problems += _units_problems(plan_dir, plan.units)
    replans = plan_dir / "replans"
    count = 0
    if replans.is_dir():
        for folder in sorted(q for q in replans.iterdir() if q.is_dir()):
            fixture = load_plan(folder, complete=False)
            problems += [
                Problem(x.path, x.reason, str(folder / "bt.json"))
                for x in check_tree(fixture.tree, mission.world)
            ]
            problems += _units_problems(folder, fixture.units)
            count += 1
    if problems:
        raise ValidationError(problems)
    return (
        f"ok: {root}: mission {mission.id!r}, tree of {sum(1 for _ in plan.tree.iter_nodes())} nodes, "
        f"{len(plan.units)} code units" + (f", {count} replan fixtures" if count else "")
    )
