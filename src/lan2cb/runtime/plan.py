"""Plans: a behavior tree plus its code units, as the LLM produces them or as hand-written fixtures.

A plan folder holds ``bt.json`` and one ``.py`` file per code unit::

    plan/bt.json
    plan/mission_finished.py          def mission_finished(state, memory) -> bool
    plan/node<idx>_execute.py         def execute(state, lib, memory) -> {robot_id: command}
    plan/node<idx>_trigger.py         def trigger(state, memory) -> bool      (optional)
    plan/node<idx>_finished.py        def finished(state, memory) -> bool
    plan/replans/<idx>/...            (fixtures only) the plan that replaces this one when the
                                      trigger of action <idx> fires
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ..bt import Node, parse_tree, save_tree
from ..errors import Problem, ValidationError
from ..sandbox.gate import UnitKind
from ..sandbox.snapshot import node_group

MISSION_UNIT = "mission_finished"
_UNIT_FILE = re.compile(r"^node(\d+)_(execute|trigger|finished)\.py$")


@dataclass(frozen=True)
class Unit:
    """One code unit: its id (``node3.execute``, ``mission_finished``), kind, node and source."""

    unit_id: str
    kind: UnitKind
    source: str
    node: int | None = None

    @property
    def memory_group(self) -> str:
        """The units that share this unit's ``memory``: all units of one node (``node3``)."""
        return MISSION_UNIT if self.node is None else node_group(self.node)

    @property
    def filename(self) -> str:
        return f"{MISSION_UNIT}.py" if self.node is None else f"node{self.node}_{self.kind}.py"


def unit_id(node: int | None, kind: UnitKind) -> str:
    """The id of a node's unit of ``kind`` (or of the mission-finish unit)."""
    return MISSION_UNIT if node is None else f"node{node}.{kind}"


@dataclass
class Plan:
    """A tree and the units for its nodes (not every node needs every unit)."""

    tree: Node
    units: dict[str, Unit] = field(default_factory=dict)

    def unit(self, node: int | None, kind: UnitKind) -> Unit | None:
        return self.units.get(unit_id(node, kind))

    def add(self, unit: Unit) -> None:
        self.units[unit.unit_id] = unit

    def save(self, folder: str | Path) -> None:
        """Write ``bt.json`` and every unit as a ``.py`` file into ``folder``."""
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        save_tree(self.tree, out / "bt.json")
        for unit in self.units.values():
            (out / unit.filename).write_text(unit.source, encoding="utf-8")


def load_plan(folder: str | Path, *, complete: bool = True) -> Plan:
    """Read a plan folder (``bt.json`` and the unit files); errors name the file and the reason.

    With ``complete`` every action must have its execute and finished units and the plan its
    mission-finish unit (a replan fixture may leave out units the plan it replaces already has).
    """
    root = Path(folder)
    bt_path = root / "bt.json"
    if not bt_path.is_file():
        raise ValidationError([Problem("", "no bt.json in the plan folder", str(root))])
    try:
        tree = parse_tree(bt_path.read_text(encoding="utf-8"))
    except ValidationError as err:
        raise err.with_file(str(bt_path)) from None
    plan = Plan(tree)
    problems: list[Problem] = []
    for path in sorted(root.glob("*.py")):
        source = path.read_text(encoding="utf-8")
        if path.name == f"{MISSION_UNIT}.py":
            plan.add(Unit(MISSION_UNIT, "mission_finished", source))
            continue
        m = _UNIT_FILE.match(path.name)
        if not m:
            problems.append(
                Problem(
                    "",
                    "not a unit file name (node<idx>_execute|trigger|finished.py, mission_finished.py)",
                    str(path),
                )
            )
            continue
        node, kind = int(m.group(1)), m.group(2)
        plan.add(Unit(unit_id(node, kind), kind, source, node))  # type: ignore[arg-type]
    if complete:
        problems += [Problem(p.path, p.reason, str(root)) for p in missing_units(plan)]
    if problems:
        raise ValidationError(problems)
    return plan


def missing_units(plan: Plan) -> list[Problem]:
    """Units a runnable plan must have: an execute and a finished unit per action, one mission unit."""
    problems = []
    idxs = set()
    for node in plan.tree.iter_nodes():
        idxs.add(node.idx)
        if node.node_type != "Action":
            continue
        for kind in ("execute", "finished"):
            if plan.unit(node.idx, kind) is None:  # type: ignore[arg-type]
                problems.append(
                    Problem(
                        f"node{node.idx}_{kind}.py",
                        f"missing for action {node.idx} ({node.task_name!r})",
                    )
                )
    for unit in plan.units.values():
        if unit.node is not None and unit.node not in idxs:
            problems.append(Problem(unit.filename, f"the tree has no node {unit.node}"))
    if plan.unit(None, "mission_finished") is None:
        problems.append(
            Problem(f"{MISSION_UNIT}.py", "missing (every plan has one mission-finish unit)")
        )
    return problems
