"""The sandbox worker process: ``python -I -m lan2cb.sandbox.worker --progress-fd N``.

Started by :class:`lan2cb.sandbox.client.Sandbox` with an empty environment, a fresh temporary
working directory and only its pipes (plus the progress board) open. In order, it:

1. imports everything it will need (json, numpy, shapely, pydantic, the behavior library);
2. moves its protocol pipes to private descriptors (stdout then goes to stderr, so a stray print
   can never corrupt the protocol) and reads the ``init`` message with the trusted world;
3. imports the behavior packs the message names (:func:`lan2cb.behaviors.packs.import_pack_file`),
   builds the static scene and ``lib`` (with ``lib.<pack>`` for each), warms up lazy caches;
4. moves everything built so far out of the garbage collector's sight (``gc.freeze``), hardens
   itself (:func:`lan2cb.sandbox.harden.harden`) and answers ``ready`` with the report;
5. only then compiles and runs generated code, one JSON message at a time, until stdin closes.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import mmap
import os
import sys
import time
import warnings
from typing import Any

import numpy  # noqa: F401  (imported before hardening)
import shapely  # noqa: F401

from ..behaviors.packs import PackError, import_pack_file
from ..world import world_from_data
from .gate import GateError
from .harden import harden
from .library import build_lib
from .packlib import pack_namespaces  # noqa: F401  (imported before hardening)
from .protocol import (
    MAX_MESSAGE_BYTES,
    PROGRESS_SIZE,
    clean_text,
    decode,
    encode,
    encode_strict,
    exception_text,
    stamped,
)
from .snapshot import NodeData, Scene, StateView, node_group, node_points
from .units import (
    MAX_MESSAGE_CHARS,
    BudgetExceeded,
    Memory,
    Timer,
    Unit,
    UnitFault,
    encode_error,
)
from .views import freeze_json

with contextlib.suppress(ImportError, RuntimeError, OSError):
    # the seccomp binding must be imported (it runs ldconfig) before the worker is hardened
    import pyseccomp  # noqa: F401


class Progress:
    """The worker's side of the progress board (see :mod:`.protocol`).

    Args:
        fd: the board's file descriptor (-1: a private buffer, for in-process use).

    Example:
        progress.mark(3)  # call 3 is starting
    """

    def __init__(self, fd: int) -> None:
        self.map = mmap.mmap(fd, PROGRESS_SIZE) if fd >= 0 else bytearray(PROGRESS_SIZE)
        self.cells = memoryview(self.map).cast("q")
        self.seq = 0

    def mark(self, index: int) -> None:
        self.seq += 1
        self.cells[1] = index
        self.cells[0] = self.seq


class Worker:
    """The worker's state: scene, ``lib``, units; :meth:`handle` answers one message.

    Args:
        init: the ``init`` message (world, budgets, packs: ``[{"name", "origin", "package"}]``).
        progress: the progress board.

    Raises:
        PackError: a pack cannot be imported or offers a member that is not its own.

    Example:
        reply = Worker(init, Progress(-1)).handle({"op": "memory", "id": "t1"})
    """

    def __init__(self, init: dict[str, Any], progress: Progress) -> None:
        self.progress = progress
        self.world = world_from_data(init["world"], checked=True)  # the host checked it
        self.scene = Scene(self.world)
        packs = [(str(spec["name"]), import_pack_file(str(spec["name"]), str(spec["origin"]),
                                                      bool(spec["package"])))
                 for spec in init.get("packs") or ()]  # fmt: skip
        self.lib, self.lib_errors = build_lib(packs)
        self.call_budget_s = float(init.get("call_budget_s", 0.05))
        self.tick_budget_s = float(init.get("tick_budget_s", 0.5))
        self.setup_budget_s = float(init.get("setup_budget_s") or self.call_budget_s)
        self.timer = Timer(self.call_budget_s, self.tick_budget_s, self.setup_budget_s)
        self.units: dict[str, Unit] = {}
        self.memories: dict[str, Memory] = {}
        self.scratch: dict[str, dict[str, Any]] = {}
        self.kept: dict[str, bytes] = {
            str(g): encode_strict(m) for g, m in (init.get("kept") or {}).items()
        }  # the last memory of groups no unit uses any more (a finished node's)
        self.frozen: dict[str, tuple[bytes, dict[str, Any]]] = {}  # group: (saved, read-only)
        self.sent: dict[str, bytes] = {}  # group: the saved memory the host has
        self.nodes = NodeData(node_points(init.get("node_points")), self.node_memory)
        _warm_up(self.scene)

    def handle(self, msg: dict[str, Any]) -> bytes:
        op = msg.get("op")
        if op == "tick":
            return self.tick(msg)
        if op == "load":
            return self.load(msg)
        if op == "dry":
            return self.dry(msg)
        if op == "memory":
            unit = self.units[msg["id"]]
            return b'{"ok":' + unit.memory.saved + b"}\n"
        if op == "unload":
            unit = self.units.pop(msg["id"], None)
            if unit is not None:
                self.forget(unit.group)
            return b'{"ok":true}\n'
        if op == "sync":  # the host confirms the last reply (see WorkerProcess.request)
            return b'{"ok":true}\n'
        if op == "nodes":
            self.nodes.points = node_points(msg["points"])
            return b'{"ok":true}\n'
        return encode({"error": {"error": "protocol", "message": f"unknown op {op!r}"}})

    def forget(self, group: str, keep: bool = True) -> None:
        """Drop a memory group once no unit uses it; with ``keep`` its last saved state stays
        readable as its node's memory (``state.node(idx).memory``)."""
        if not any(u.group == group for u in self.units.values()):
            memory = self.memories.pop(group, None)
            self.scratch.pop(group, None)
            if keep and memory is not None:
                self.kept[group] = memory.saved

    def node_memory(self, idx: int) -> dict[str, Any]:
        """The read-only contents of node ``idx``'s memory as last saved ({} if it has none);
        made once per saved state and shared (nothing in it can be changed)."""
        group = node_group(idx)
        memory = self.memories.get(group)
        saved = memory.saved if memory is not None else self.kept.get(group, b"{}")
        hit = self.frozen.get(group)
        if hit is not None and (hit[0] is saved or hit[0] == saved):
            return hit[1]
        data = decode(saved)
        frozen = {str(k): freeze_json(v) for k, v in data.items()} if type(data) is dict else {}
        self.frozen[group] = (saved, frozen)
        return frozen

    def dry(self, msg: dict[str, Any]) -> bytes:
        """A trial call on a copy of the group's memory; the real memory never changes. An
        execute trial starts from the real memory and leaves its copy for the condition trials of
        its group until the next tick (a finished unit tried after its execute sees what execute
        stored); a condition trial starts from that copy and keeps nothing."""
        unit = self.units[msg["id"]]
        state = StateView(self.scene, msg["state"], self.nodes)
        base = None if unit.kind == "execute" else self.scratch.get(unit.group)
        memory = decode(unit.memory.saved if base is None else encode_strict(base))
        self.progress.mark(0)
        self.timer.begin_batch()
        try:  # a trial is a first call: it has the setup budget
            text = unit.call(state, self.lib, self.timer, memory=memory, limit=self.timer.setup_s)
        finally:
            self.timer.end_batch()
            self.progress.mark(-1)
        if unit.kind == "execute" and text.startswith(b'{"ok":'):
            self.scratch[unit.group] = memory
        return b'{"result":' + text + b"}\n"

    def tick(self, msg: dict[str, Any]) -> bytes:
        """Run a batch of calls; the reply holds each call's entry and the CPU seconds it took.

        The tick's budget ``B`` (``tick_budget_s``, CPU time) is shared by its ``n`` calls: call
        ``i`` may run ``min(call budget, max(B / n, B - elapsed))`` where ``elapsed`` is the CPU
        time the batch has taken before it. So a call always gets its fair share ``B / n`` and may
        use what earlier calls left, and a batch takes at most about ``2 B`` (``B``, then at most
        a share per remaining call); a call stopped by this limit fails with error "budget". A
        unit's first call has the setup budget instead, whatever the tick has used."""
        self.scratch.clear()
        state = StateView(self.scene, msg["state"], self.nodes)
        calls = msg["calls"]
        budget = self.tick_budget_s
        share = budget / max(len(calls), 1)
        parts: list[bytes] = []
        times: list[float] = []
        clock = time.process_time
        call_budget = self.call_budget_s
        setup = self.timer.setup_s
        units = self.units
        self.timer.begin_batch(min(call_budget, share) / 4)
        start = now = clock()
        try:
            for index, unit_id in enumerate(calls):
                began = now
                unit = units.get(unit_id)
                if unit is None:
                    parts.append(encode_error({"error": "unknown", "message": f"no unit {unit_id!r}",
                                               "line": None, "traceback": ""}))  # fmt: skip
                else:
                    limit = budget - (began - start)  # what is left of the tick's budget
                    if limit < share:
                        limit = share
                    if limit > call_budget:
                        limit = call_budget
                    if unit.fresh:
                        limit = setup
                        unit.fresh = False
                    self.progress.mark(index)
                    parts.append(unit.call(state, self.lib, self.timer, limit=limit))
                now = clock()
                times.append(now - began)
        finally:
            self.timer.end_batch()
            self.progress.mark(-1)
        memory = self._changed_memory(calls)
        for group in fit_reply(parts, memory, [units.get(u) for u in calls]):
            self.sent.pop(group, None)  # not sent after all: sent again once it fits
        tail = b""
        if memory:
            tail = b',"memory":{' + b",".join(
                encode_strict(g) + b":" + saved for g, saved in memory.items()) + b"}"  # fmt: skip
        return (b'{"results":[' + b",".join(parts) + b'],"times":' + encode_strict(times) + tail
                + b"}\n")  # fmt: skip

    def _changed_memory(self, calls: list[str]) -> dict[str, bytes]:
        """The saved memory of each group a call of this tick changed (what the host keeps, so
        a restarted worker resumes every unit from its last call), in call order."""
        changed: dict[str, bytes] = {}
        sent = self.sent
        for unit_id in calls:
            unit = self.units.get(unit_id)
            if unit is None or unit.group in changed:
                continue
            saved = unit.memory.saved
            last = sent.get(unit.group)
            if last is not saved and last != saved:
                changed[unit.group] = saved
                sent[unit.group] = saved
        return changed

    def load(self, msg: dict[str, Any]) -> bytes:
        unit_id, kind = str(msg["id"]), str(msg["kind"])
        group = str(msg.get("group") or unit_id)
        old = self.units.pop(unit_id, None)
        if old is not None:
            self.forget(old.group)
        created = group not in self.memories
        if created:
            self.memories[group] = Memory(dict(msg.get("memory") or {}))
            self.sent[group] = self.memories[group].saved
        self.progress.mark(0)
        try:
            unit = Unit(unit_id, kind, str(msg["source"]), self.memories[group], self.timer,
                        group=group, skip_gate=bool(msg.get("skip_gate", False)))  # fmt: skip
            self.units[unit_id] = unit
        except GateError as exc:
            problems = [{"line": p.line, "reason": p.reason} for p in exc.problems]
            return encode({"error": {"error": "gate", "problems": problems}})
        except (SyntaxError, ValueError, TypeError, UnitFault) as exc:
            return encode(
                {"error": {"error": "gate", "message": exception_text(exc, MAX_MESSAGE_CHARS)}}
            )
        except (BudgetExceeded, MemoryError, RecursionError) as exc:
            return encode({"error": {"error": "load", "message": type(exc).__name__}})
        finally:
            self.progress.mark(-1)
            if unit_id not in self.units:
                self.forget(group, keep=not created)
        if created:
            self.kept.pop(group, None)  # the node runs again: its old memory is gone
        return b'{"ok":true}\n'


REPLY_BYTES = MAX_MESSAGE_BYTES - 1024 * 1024
"""Most bytes the results and memories of one tick may take together (the host refuses a longer
line; the margin holds the times and the framing)."""


def fit_reply(parts: list[bytes], memory: dict[str, bytes], units: list[Unit | None]) -> list[str]:
    """Keep a tick's reply within :data:`REPLY_BYTES`, blaming only the units that pushed it
    over: when the results and changed memories of the ``n`` calls pass it, every call whose
    result plus its group's changed memory is over ``REPLY_BYTES / n`` gets an error entry
    instead (and its memory is not sent), so a unit within its fair share is never refused.

    Args:
        parts: each call's entry (JSON bytes), replaced in place.
        memory: each changed group's saved memory, entries dropped in place.
        units: the unit of each call (None: unknown).

    Returns:
        The groups whose memory was dropped from the reply.
    """
    owner: dict[str, int] = {}  # a changed memory counts against the group's last call
    for i, unit in enumerate(units):
        if unit is not None and unit.group in memory:
            owner[unit.group] = i
    cost = [len(p) for p in parts]
    for group, i in owner.items():
        cost[i] += len(memory[group])
    dropped: list[str] = []
    if sum(cost) <= REPLY_BYTES:
        return dropped
    fair = REPLY_BYTES // max(len(parts), 1)
    for i, unit in enumerate(units):
        if cost[i] <= fair:
            continue
        parts[i] = encode_error({
            "error": "bad_return", "line": None, "traceback": "",
            "message": f"this tick's results passed {REPLY_BYTES} bytes in all, and this call's "
                       f"result and memory took {cost[i]} bytes, more than its share of "
                       f"{fair} bytes (all units' results of one tick must fit in one reply)",
        })  # fmt: skip
        if unit is not None and owner.get(unit.group) == i:
            memory.pop(unit.group, None)
            dropped.append(unit.group)
    return dropped


def _warm_up(scene: Scene) -> None:
    """Compute lazy geometry caches while files can still be read."""
    for view in scene.regions + scene.obstacles:
        view.contains(view.centroid)
        view.distance((scene.arena.xmin, scene.arena.ymin))
        view.boundary_points(4)


def _protocol_error(exc: BaseException) -> bytes:
    message = f"{type(exc).__name__}: {exception_text(exc, MAX_MESSAGE_CHARS)}"[:MAX_MESSAGE_CHARS]
    return encode({"error": {"error": "protocol", "message": clean_text(message)}})


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def main(argv: list[str] | None = None) -> int:
    """Run the worker until its input closes.

    Args:
        argv: command-line arguments (``--progress-fd N``); default ``sys.argv[1:]``.

    Returns:
        The exit status (0 on a clean end of input).

    Example:
        sys.exit(main())
    """
    parser = argparse.ArgumentParser(prog="lan2cb.sandbox.worker")
    parser.add_argument("--progress-fd", type=int, default=-1)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    sys.dont_write_bytecode = True
    in_fd, out_fd = os.dup(0), os.dup(1)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    reader = os.fdopen(in_fd, "rb")
    progress = Progress(args.progress_fd)
    init = decode(reader.readline())
    seq = init.pop("seq", 0)
    try:
        worker = Worker(init, progress)
    except PackError as exc:  # reported in place of the hardening report: the host stops
        pack_error = encode({"ready": {"pack_error": clean_text(str(exc))[:2000]}})
        _write_all(out_fd, stamped(pack_error, seq))
        return 3
    # Everything built so far (modules, the scene, lib) lives as long as the worker: the cyclic
    # garbage collector stops scanning it, so a collection while a unit runs costs in proportion
    # to what the units made, not to the whole heap (a full one was ~0.15 s with the libraries).
    gc.collect()
    gc.freeze()
    report = harden(int(init.get("memory_limit_mb", 1024)))
    report["lib_errors"] = worker.lib_errors
    _write_all(out_fd, stamped(encode({"ready": report}), seq))
    while True:
        line = reader.readline()
        if not line:
            return 0
        seq = None
        try:
            msg = decode(line)
            if type(msg) is not dict:
                raise TypeError("a message must be a JSON object")
            seq = msg.pop("seq", None)  # a local of this loop: no unit is handed it
            reply = worker.handle(msg)
        except (Exception, BudgetExceeded) as exc:  # one line answers every message
            reply = _protocol_error(exc)
        _write_all(out_fd, reply if seq is None else stamped(reply, seq))


if __name__ == "__main__":
    sys.exit(main())
