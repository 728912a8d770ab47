"""Code generation: the mission-finish unit once, and the execute / trigger / finished units of the
actions. In the default mode (``"tree"``) one call writes the units of every action of the tree
and the mission unit, right after the tree is built; later calls write only the actions a replan
adds or changes (matched by what they are: :func:`node_fingerprint`). The paper's mode
(``"ready"``) writes the units of the actions that become ready, one call per batch. Every unit
passes the gate and a dry run on the current state in the
sandbox before it is deployed; a failure goes back to the LLM (gate message or traceback), with a
bounded number of repairs, and counts as an error. A reply cut off at the output limit is not used
(one error, and a repair asking for a shorter reply); when the repairs are spent, the message keeps
each failing unit's cause on one line (``node1.execute: running it on the current state failed:
ZeroDivisionError: division by zero (line 3)``). Every rejected unit (and a cut-off reply) is
reported to the dialogue (:meth:`~.dialogue.Dialogue.reject`) with its cause: the gate, the dry run,
a time budget of the dry run, or missing from the reply."""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Literal

from ..behaviors.commands import LARGE_TEAM
from ..behaviors.knowledge import knowledge_base_compact
from ..bt import Node, render_text
from ..bt.render import compact_ids
from ..errors import Lan2cbError
from ..llm import Message, Request
from ..llm.codeblocks import Block, code_blocks, join_blocks
from ..prompts import describe_now, state_reference
from ..runtime.plan import MISSION_UNIT, Unit, unit_id
from ..sandbox import GateError, Sandbox
from ..sandbox.dialect import allowed_python
from ..wording import plural
from ..world import World
from .dialogue import (
    CUT_OFF,
    Dialogue,
    Rejection,
    RejectionCause,
    RepairFailed,
    bounded_list,
    clip,
    is_truncated,
)

KIND_ORDER = ("execute", "trigger", "finished", "mission_finished")
NODE_FIELDS = ("idx", "action_type", "robot_ids", "object_ids", "region_ids", "points")
"""The fields of a node brief; its task name, constraints, trigger, finish condition and hints are
in the tree the same prompt shows (with details), so they are not repeated. Long id lists are
range texts (``"robot_ids": "0-999"``, :func:`~lan2cb.bt.render.compact_ids`), as in the tree."""

ID_FIELDS = ("robot_ids", "object_ids", "region_ids")
"""The id lists of a node brief."""


CodeMode = Literal["tree", "ready"]
"""When code is written: ``"tree"`` (every action of the tree in one call, the default) or
``"ready"`` (the actions that become ready, one call per batch, as in the paper)."""

CODE_MODES: tuple[CodeMode, ...] = ("tree", "ready")

FINGERPRINT_SKIP = frozenset({"idx", "status", "children"})
"""Node fields that do not change what a node's code must do."""


def node_fingerprint(node: Node) -> str:
    """What an action is, as text: every field but idx, status and children. Units written for
    a node serve a later node with the same idx and fingerprint (a replan that kept it)."""
    data = node.to_data()
    return json.dumps({k: v for k, v in data.items() if k not in FINGERPRINT_SKIP}, sort_keys=True)


MAX_CAUSE_CHARS = 300
"""Longest cause of one unit in the message of a code stage that gave up, characters."""

MAX_UNIT_CHARS = 6000
"""Longest repair text of one failing unit (its source and problem), characters."""


BUDGET_ERRORS = frozenset({"Timeout", "budget"})
"""Dry-run errors that mean a time budget ran out (the rejection's cause ``budget``)."""


@dataclass(frozen=True)
class Failure:
    """Why a code unit was not accepted: the repair text, its cause on one line, and the kind of
    cause (:data:`~.dialogue.REJECTION_CAUSES`)."""

    text: str
    cause: str
    category: RejectionCause = "dry_run"

    def __bool__(self) -> bool:
        return bool(self.text)


def _one_line(text: str) -> str:
    """``text`` with every run of whitespace (newlines too) as one space."""
    return " ".join(text.split())


def node_brief(node: Node) -> str:
    """The ids and full point list of an action node (the tree shows the rest), as one JSON line;
    a long id list is a range text (``{"idx": 3, ..., "robot_ids": "0-999"}``)."""
    data = node.to_data()
    for key in ID_FIELDS:
        if key in data:
            data[key] = compact_ids(data[key])
    return json.dumps(
        {k: data[k] for k in NODE_FIELDS if k in data and data[k] not in ("", [], None)}
    )


def has_ranges(nodes: list[Node]) -> bool:
    """True when a brief of ``nodes`` writes an id list as a range text (the code prompt then
    says how to read one and to take the robots from the state rather than a literal list)."""
    return any(
        isinstance(compact_ids(ids), str)
        for n in nodes
        for ids in (n.robot_ids, n.object_ids, n.region_ids)
    )


class CodeGenerator:
    """Generates, checks and repairs code units; a :class:`~lan2cb.runtime.executive.UnitSource`.

    Args:
        dialogue: the LLM dialogue.
        mission_text: the (standardised) mission text.
        world_text: the compact world description.
        sandbox: where units are gated, loaded and dry-run.
        world: the scene (for the situation mid-mission); None leaves it out of prompts.
        mode: when code is written (:data:`CodeMode`).
    """

    def __init__(
        self,
        dialogue: Dialogue,
        mission_text: str,
        world_text: str,
        sandbox: Sandbox,
        world: World | None = None,
        mode: CodeMode = "tree",
    ) -> None:
        if mode not in CODE_MODES:
            raise Lan2cbError(f"code mode must be one of {', '.join(CODE_MODES)}, got {mode!r}")
        self.mode: CodeMode = mode
        self._written: dict[int, tuple[str, list[Unit]]] = {}  # idx -> (fingerprint, units)
        self.dialogue = dialogue
        self.mission_text = mission_text
        self.world_text = world_text
        self.sandbox = sandbox
        self.world = world
        self.mission_written = False
        self._mission: list[Unit] = []  # the mission unit until the call after it was written
        # the stable part of every code prompt, byte-identical across the calls of a run (servers
        # with prefix caching reuse it): contract, allowed Python, state reference, library
        common = {"state_reference": state_reference(), "allowed_python": allowed_python(),
                  "time_limits": sandbox.limits.contract()}  # fmt: skip
        self.system = dialogue.prompts.render(
            "code_system",
            knowledge_base=knowledge_base_compact(
                sandbox.packs, large_team=world is None or len(world.robots) > LARGE_TEAM
            ),
            **common,
        )
        self.system_conditions = dialogue.prompts.render("code_system", knowledge_base="", **common)

    # -- checking ----------------------------------------------------------------------------
    def check(self, unit: Unit, state: dict[str, Any], robot_ids: list[int] | None) -> str:
        """Gate, load and dry-run ``unit``; the problem text, or "" when it is fine (left loaded)."""
        return self._check(unit, state, robot_ids).text

    def _check(self, unit: Unit, state: dict[str, Any], robot_ids: list[int] | None) -> Failure:
        """:meth:`check`, with the one-line cause kept for a give-up message."""
        try:
            self.sandbox.load(
                unit.unit_id, unit.kind, unit.source, robot_ids, memory_group=unit.memory_group
            )
        except GateError as exc:
            head = "the code was rejected before running"
            return Failure(
                f"{head}:\n{exc}",
                _one_line(f"{head}: {'; '.join(str(exc).splitlines())}"),
                "gate",
            )
        result = self.sandbox.dry_run(unit.unit_id, state)
        if not result.ok:
            self.sandbox.unload(unit.unit_id)
            head = "running it on the current state failed"
            error = f"{result.error}: {result.message}" if result.error else result.message
            where = f" (line {result.line})" if result.line else ""
            category: RejectionCause = "budget" if result.error in BUDGET_ERRORS else "dry_run"
            return Failure(
                f"{head}:\n{result.describe()}", _one_line(f"{head}: {error}{where}"), category
            )
        return Failure("", "")

    # -- the mission unit ---------------------------------------------------------------------
    def mission_unit(self, state: dict[str, Any], tree: Node) -> Unit:
        """The mission-finish unit alone, checked: only when no action was ready at the start
        (it is normally written in the first code call, with the first actions' units)."""
        user = self.dialogue.prompts.render(
            "mission_code",
            world=self.world_text,
            mission=self.mission_text,
            tree=render_text(tree, details=True),
        )
        units = self._generate(
            "mission_code", self.system_conditions, user, [(None, "mission_finished", None)], state
        )
        self.mission_written = True
        return units[MISSION_UNIT]

    # -- action units -------------------------------------------------------------------------
    def units_for(self, tree: Node, nodes: list[Node], state: dict[str, Any]) -> list[Unit]:
        """Execute, trigger (when the node has a trigger) and finished units for ``nodes``, which
        start now; in the first call also the mission-finish unit (one call fewer per mission).

        In ``"tree"`` mode a node whose units were written before (same idx and
        :func:`node_fingerprint`) costs no call; otherwise one call writes the units of every
        unfinished action of ``tree`` still without them. Units of the nodes that do not start
        now are gated and dry-run on ``state`` too, then unloaded until their node starts."""
        if self.mode == "ready":
            todo = list(nodes)
        else:
            todo = [n for n in tree.iter_nodes() if n.is_action and n.status in ("Idle", "Running")
                    and not self._has_units(n)]  # fmt: skip
            listed = {n.idx for n in todo}
            todo += [n for n in nodes if not self._has_units(n) and n.idx not in listed]
        if todo:
            self._write(tree, todo, state)
            starting = {n.idx for n in nodes}
            for node in todo:
                if node.idx not in starting:  # checked; loaded again when the node starts
                    for unit in self._written[node.idx][1]:
                        self.sandbox.unload(unit.unit_id)
        mission, self._mission = self._mission, []
        return [u for n in nodes for u in self._written[n.idx][1]] + mission

    def _has_units(self, node: Node) -> bool:
        written = self._written.get(node.idx)
        return written is not None and written[0] == node_fingerprint(node)

    def _write(self, tree: Node, nodes: list[Node], state: dict[str, Any]) -> None:
        """One code call for ``nodes`` (and the mission unit in the first call)."""
        wanted: list[tuple[int | None, str, list[int] | None]] = []
        with_mission = not self.mission_written
        if with_mission:
            wanted.append((None, "mission_finished", None))
        for node in nodes:
            wanted.append((node.idx, "execute", list(node.robot_ids)))
            if node.trigger_condition:
                wanted.append((node.idx, "trigger", None))
            wanted.append((node.idx, "finished", None))
        user = self.dialogue.prompts.render(
            "code",
            world=self.world_text,
            mission=self.mission_text,
            tree=render_text(tree, details=True),
            nodes=[node_brief(n) for n in nodes],
            ranges=has_ranges(nodes),
            now=self.now(state),
            mission_unit=with_mission,
            whole_tree=self.mode == "tree",
        )
        meta = {"nodes": [n.idx for n in nodes], "mode": self.mode,
                "units": [[n, k] for n, k, _ in wanted]}  # fmt: skip
        units = self._generate("code", self.system, user, wanted, state, meta=meta)
        self.mission_written = True
        self._mission = [units[MISSION_UNIT]] if MISSION_UNIT in units else []
        for node in nodes:
            own = [u for u in units.values() if u.node == node.idx]
            self._written[node.idx] = (node_fingerprint(node), own)

    def now(self, state: dict[str, Any]) -> str:
        """The situation for nodes that start mid-mission ("" at the start)."""
        if self.world is None or float(state.get("time", 0.0)) <= 0.0:
            return ""
        return describe_now(self.world, state)

    def _repair_text(self, uid: str, source: str, error: str) -> str:
        node, _, kind = uid.partition(".")
        return self.dialogue.prompts.render(
            "repair_code",
            source=source or "(missing)",
            error=error,
            node=node.removeprefix("node") if kind else "",
            kind=kind or uid,
        )

    def _generate(
        self,
        stage: str,
        system: str,
        user: str,
        wanted: list[tuple[int | None, str, list[int] | None]],
        state: dict[str, Any],
        meta: dict[str, Any] | None = None,
    ) -> dict[str, Unit]:
        robots = {unit_id(n, k): r for n, k, r in wanted}  # type: ignore[arg-type]
        places = {unit_id(n, k): (n, k) for n, k, _ in wanted}  # type: ignore[arg-type]
        good: dict[str, Unit] = {}
        bad: dict[str, tuple[str, Failure]] = {}
        history = self.dialogue.messages(system, user)
        nodes = {n for n, _, _ in wanted if n is not None}
        single = next(iter(nodes)) if len(nodes) == 1 else None
        for attempt in range(self.dialogue.max_repairs + 1):
            request = Request(stage if attempt == 0 else f"repair_{stage}", tuple(history),
                              meta={**(meta or {}), "attempt": attempt})  # fmt: skip
            response = self.dialogue.llm.complete(request)
            text = response.text
            cut = is_truncated(response)
            # execute first: the trials of a node's conditions see what its execute stored
            blocks = [] if cut else code_blocks(text)
            for block in sorted(blocks, key=lambda b: KIND_ORDER.index(b.kind)):
                node = block.node if block.node is not None else single
                if block.kind == "mission_finished":
                    node = None
                uid = unit_id(node, block.kind)  # type: ignore[arg-type]
                if uid not in robots or uid in good:
                    continue
                unit = Unit(uid, block.kind, block.source, node)  # type: ignore[arg-type]
                failure = self._check(unit, state, robots[uid])
                if failure:
                    bad[uid] = (block.source, failure)
                else:
                    good[uid] = unit
                    bad.pop(uid, None)
            for uid in robots:
                if uid not in good and (cut or uid not in bad):
                    why = CUT_OFF if cut else "this unit is missing from the reply"
                    source = bad[uid][0] if uid in bad else ""
                    bad[uid] = (source, Failure(why, why, "cut_off" if cut else "missing"))
            if not bad:
                return good
            most = self.dialogue.max_repairs
            if cut:  # one bad answer, whatever it held
                self.dialogue.reject(
                    Rejection(
                        stage, None, None, "reply", "cut_off", CUT_OFF, CUT_OFF, attempt, most
                    )
                )
            else:
                for uid, (_, f) in bad.items():
                    node, kind = places[uid]
                    self.dialogue.reject(
                        Rejection(
                            stage, uid, node, kind, f.category, f.cause, f.text, attempt, most
                        )
                    )
            # a cut-off reply is one bad answer; otherwise each failing unit counts
            self.dialogue.stats.errors += 1 if cut else len(bad)
            if attempt == self.dialogue.max_repairs:
                details = bounded_list(
                    [f"{uid}: {clip(f.cause, MAX_CAUSE_CHARS)}" for uid, (_, f) in bad.items()],
                    item_chars=MAX_CAUSE_CHARS + 40,
                    separator="; ",
                    noun="failing units",
                )
                raise RepairFailed(
                    f"{stage}: code still failing after {plural(attempt, 'repair')}: {details}"
                )
            self.dialogue.stats.repairs += 1
            if cut:
                feedback = self.dialogue.prompts.render(
                    "repair",
                    errors=f"{CUT_OFF}. The units still needed: {', '.join(bad)}.",
                )
            else:
                feedback = bounded_list(
                    [self._repair_text(uid, src, f.text) for uid, (src, f) in bad.items()],
                    item_chars=MAX_UNIT_CHARS,
                    separator="\n\n",
                    noun="failing units (fix the ones above first)",
                )
            answer = text if cut else _kept_context(blocks, good, bad, single)
            history += [Message("assistant", answer), Message("user", feedback)]
        raise Lan2cbError("unreachable")


ACCEPTED_NOTE = "# (the other units of this answer were accepted; they are not repeated here)"
"""The end of a repair's shortened copy of the model's answer."""


def _kept_context(
    blocks: list[Block], good: dict[str, Unit], bad: dict[str, Any], single: int | None
) -> str:
    """What a repair request repeats of the model's answer: the accepted units of the nodes that
    still have a failing unit (their context: what execute stores, what finished reads), not the
    whole answer; the failing units themselves are in the repair text, with their causes."""
    failing = {_node_of(uid) for uid in bad}
    kept = []
    for block in blocks:
        node = None if block.kind == "mission_finished" else block.node
        node = single if node is None and block.kind != "mission_finished" else node
        if node in failing and unit_id(node, block.kind) in good:  # type: ignore[arg-type]
            kept.append(block)
    return join_blocks(kept) + ACCEPTED_NOTE if kept else ACCEPTED_NOTE


def _node_of(uid: str) -> int | None:
    """The node idx of a unit id (``node3.execute`` -> 3; the mission unit -> None)."""
    head, _, kind = uid.partition(".")
    return int(head.removeprefix("node")) if kind else None
