"""Plans: a behavior tree plus its code units, as the LLM produces them or as hand-written fixtures.

A plan folder holds ``bt.json`` and one ``.py`` file per code unit::

    plan/bt.json
    plan/mission_finished.py          def mission_finished(state, memory) -> bool
    plan/node<idx>_execute.py         def execute(state, lib, memory) -> {robot_id: command}
    plan/node<idx>_trigger.py         def trigger(state, memory) -> bool      (optional)
    plan/node<idx>_finished.py        def finished(state, memory) -> bool
    plan/replans/<idx>/...            (fixtures only) the plan that replaces this one when the
                                      trigger of action <idx> fires

Every file is checked before it is used (:func:`read_plan_file`): a file that is a folder (or no
regular file), empty, not UTF-8 text or too long (a unit: the code gate's
:data:`~lan2cb.sandbox.gate.MAX_SOURCE_CHARS`; ``bt.json``: :data:`MAX_TREE_CHARS`) is one problem
naming the file and the reason.
"""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from ..bt import Node, parse_tree
from ..errors import Problem, ValidationError
from ..llm.redact import known_secrets, redact, secret_values
from ..sandbox.gate import MAX_SOURCE_CHARS, UnitKind
from ..sandbox.snapshot import node_group

MISSION_UNIT = "mission_finished"
_UNIT_FILE = re.compile(r"^node(\d+)_(execute|trigger|finished)\.py$")

MAX_TREE_CHARS = 1_000_000
"""Longest accepted ``bt.json``, in characters (a tree of the most nodes the parser accepts,
:data:`lan2cb.bt.parse.MAX_NODES`, fits in far less)."""

_UTF8_BYTES = 4  # most bytes one character takes in UTF-8


def read_plan_file(path: str | Path, max_chars: int) -> str:
    """The UTF-8 text of a plan file (``bt.json`` or a code unit), checked before it is used.

    What the path is (a folder, a FIFO) is checked before the file is opened, and at most
    ``4 * max_chars + 1`` bytes are read (a huge file is never read whole).

    Args:
        path: the file.
        max_chars: the most characters the file may have.

    Returns:
        The text.

    Raises:
        ValidationError: one problem naming the file: not found, a folder, not a regular file,
            unreadable, empty (or only whitespace), not UTF-8 text (with the offending byte and its
            line), or longer than ``max_chars``.
    """
    p = Path(path)

    def bad(reason: str) -> ValidationError:
        return ValidationError([Problem("", reason, str(p))])

    try:
        mode = os.stat(p).st_mode
        if stat.S_ISDIR(mode):
            raise bad("is a folder, not a file")
        if not stat.S_ISREG(mode):
            raise bad("not a regular file")
        with open(p, "rb") as f:
            data = f.read(_UTF8_BYTES * max_chars + 1)
    except FileNotFoundError:
        raise bad("file not found") from None
    except PermissionError:
        raise bad("cannot read: permission denied") from None
    except OSError as exc:
        raise bad(f"cannot read: {exc.strerror or exc}") from None
    if len(data) > _UTF8_BYTES * max_chars:
        raise bad(
            f"too long (more than {_UTF8_BYTES * max_chars} bytes; at most {max_chars} characters)"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise bad(
            f"not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line}, byte offset "
            f"{exc.start}); save the file as UTF-8"
        ) from None
    if not text.strip():
        raise bad("the file is empty" if not text else "the file has only whitespace")
    if len(text) > max_chars:
        raise bad(f"too long ({len(text)} characters; at most {max_chars})")
    return text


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

    def save(self, folder: str | Path, secrets: Iterable[str] | None = None) -> None:
        """Write ``bt.json`` and every unit as a ``.py`` file into ``folder``, secrets redacted
        (:func:`write_plan_file`).

        Args:
            folder: the plan folder (created).
            secrets: the secret values to redact; the environment's when None.
        """
        out = Path(folder)
        out.mkdir(parents=True, exist_ok=True)
        values = secret_values(known_secrets() if secrets is None else secrets)
        write_plan_file(out / "bt.json", self.tree.to_json(indent=2) + "\n", values)
        for unit in self.units.values():
            write_plan_file(out / unit.filename, unit.source, values)


def write_plan_file(path: Path, text: str, secrets: Iterable[str]) -> None:
    """Write one plan file (``bt.json`` or a unit) with every secret redacted, in clear or
    escaped (:func:`lan2cb.llm.redact.redact`): a reply may have carried the key into a task
    name or a unit's source.

    Args:
        path: the file.
        text: its text.
        secrets: the secret values to redact.
    """
    path.write_text(redact(text, secrets), encoding="utf-8")


def load_plan(folder: str | Path, *, complete: bool = True) -> Plan:
    """Read a plan folder (``bt.json`` and the unit files); errors name the file and the reason.

    With ``complete`` every action must have its execute and finished units and the plan its
    mission-finish unit (a replan fixture may leave out units the plan it replaces already has).
    """
    root = Path(folder)
    bt_path = root / "bt.json"
    if not os.path.lexists(bt_path):
        raise ValidationError([Problem("", "no bt.json in the plan folder", str(root))])
    text = read_plan_file(bt_path, MAX_TREE_CHARS)
    try:
        tree = parse_tree(text)
    except ValidationError as err:
        raise err.with_file(str(bt_path)) from None
    plan = Plan(tree)
    problems: list[Problem] = []
    unreadable: set[str] = set()  # unit files with a problem of their own: not also "missing"
    for path in sorted(root.glob("*.py")):
        if path.name == f"{MISSION_UNIT}.py" or _UNIT_FILE.match(path.name):
            try:
                source = read_plan_file(path, MAX_SOURCE_CHARS)
            except ValidationError as err:
                problems += err.problems
                unreadable.add(path.name)
                continue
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
        problems += [
            Problem(p.path, p.reason, str(root))
            for p in missing_units(plan)
            if p.path not in unreadable
        ]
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
