"""The host side of the sandbox: :class:`Sandbox` starts the worker, loads units, runs ticks.

Generated code never runs in this process: it is gated here (:func:`.gate.check_unit`), then sent
as text to the hardened worker, which gates it again, compiles and runs it. Results come back as
JSON and are checked here (:mod:`.results`): the host trusts nothing the worker sends. A unit that
fails in any way is disabled and recorded as a :class:`.results.Fault`; later calls answer
"disabled" without running it.

Time limits count the worker's CPU time, as the host reads it from ``/proc``
(:class:`.process.CpuClock`; never a figure the worker reports), so a busy machine slows units
down without making them late. Each limit has a wall-clock backstop
:data:`~.protocol.WALL_BACKSTOP` times as long, for a call that waits instead of computing:

- each call has a soft budget inside the worker (``call_budget_s``, interrupts Python loops);
  a unit's first call (its trial run, :meth:`Sandbox.dry_run`, and its first tick) has the
  setup budget ``setup_budget_s`` instead, for work done once (an allocation over the whole team,
  paths), and its time is not held against the tick budget's rules below;
- the calls of one tick share a budget (``tick_budget_s``): call ``i`` of ``n`` may run its
  fair share ``tick_budget_s / n``, or what earlier calls left of the budget if that is more (never
  more than ``call_budget_s``); a call stopped for lack of it fails with error "budget". A unit
  whose calls take more than their share :data:`BUDGET_STRIKES` ticks in a row, or more than
  ``tick_budget_s *`` :data:`SUSTAINED_SHARE` per call on average (a bank of at most
  ``tick_budget_s`` absorbs bursts), is disabled with a "budget" fault. The host measures each
  tick's CPU time; the worker's per-call times only split that measurement between the units
  (:meth:`Sandbox.unit_times`);
- the hard deadline: one call may run ``tick_deadline_s`` (a first call ``setup_budget_s +
  tick_deadline_s``) without the progress board moving, and a whole tick at most
  ``tick_deadline_s + 2.5 * tick_budget_s`` (plus that for each first call) whatever the board
  says; past it the worker is killed and a new one started. The unit that was running is disabled (a
  "Timeout"); the other units are reloaded with their memory as of their last call (each tick's
  reply reports the memories its calls changed, and the host keeps them) and the rest of the tick
  is run again.

Sizes are per unit: a unit's result and its memory may each be about 1 MB; when the results and
changed memories of one tick would pass what one reply may hold, the worker refuses only the calls
over their fair share of it (:func:`.worker.fit_reply`), never a unit within it.

A reply that breaks the protocol (not JSON, wrong shape, too long, a second line, a line while a
call is running) is a fault of the worker too ("protocol"): it is killed and restarted, and the
unit that was running is blamed (or, when the board shows none, every unit of the batch).
"""

from __future__ import annotations

import json
import logging
import time
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..behaviors.packs import Pack, pack_specs
from ..world import World, world_to_data
from .gate import PARAMETERS, GateError, GateProblem, check_unit
from .limits import RunLimits
from .process import SandboxError, WorkerInterrupted, WorkerProcess, WorkerStalled
from .protocol import WALL_BACKSTOP, encode
from .results import (
    MAX_REPORTED_CHARS,
    CallResult,
    ChannelError,
    Fault,
    ResultError,
    check_commands,
    check_condition,
    check_dry_reply,
    check_load_reply,
    check_memory_reply,
    check_ok_reply,
    check_tick_memory,
    check_tick_reply,
)

BUDGET_STRIKES = 3
"""A unit whose calls take more than their share of the tick budget this many ticks in a row is
disabled."""
SUSTAINED_SHARE = 1 / 20
"""A unit may take on average at most this fraction of the tick budget per call (25 ms of the
default 0.5 s), with bursts absorbed by a bank of one tick budget."""
MAX_RESTARTS_PER_TICK = 3
"""After this many worker restarts in one tick, the tick's remaining calls are not run this tick
(status "skipped"): the units that killed the worker are disabled, the others run next tick."""
MAX_RESTARTS = 20
"""After this many worker restarts in a run, the sandbox gives up (:class:`SandboxError`): units
that keep killing the worker cannot make a run last for ever."""
BATCH_DEADLINE_BUDGETS = 2.5
"""A tick's hard deadline is ``tick_deadline_s`` plus this many tick budgets (a cooperative
worker ends a tick within about two budgets, see :meth:`.worker.Worker.tick`)."""


@dataclass
class _Record:
    kind: str
    source: str
    robots: frozenset[int]
    skip_gate: bool
    group: str = ""
    memory: dict[str, Any] = field(default_factory=dict)
    disabled: bool = False
    commands: dict[Any, tuple[Any, Any]] = field(default_factory=dict)
    loaded: bool = False  # compiled in the current worker
    strikes: int = 0  # ticks in a row over its share of the tick budget
    bank: float = 0.0  # seconds it may still take beyond its sustained share
    fresh: bool = True  # its first tick in the current worker is still to come (setup budget)
    ran: bool = False  # ticked since the host last fetched its memory


class Sandbox:
    """Runs generated code units in a hardened worker process; use it as a context manager.

    Args:
        world: the scene; its static part is sent to the worker once.
        call_budget_s: soft budget of one call, CPU seconds (raises inside the unit).
        tick_budget_s: budget of all calls of one tick together, CPU seconds (shared fairly,
            see the module docstring; units that keep exceeding their share are disabled).
        tick_deadline_s: hard deadline: longest a single call may run before the worker is killed
            and restarted, CPU seconds (a whole tick: this plus 2.5 tick budgets).
        setup_budget_s: soft budget of a unit's first call (its dry run and its first tick), CPU
            seconds (default: ``call_budget_s``; at least that).
        memory_limit_mb: the worker's address-space limit, MiB.
        python: interpreter for the worker (default: the current one).
        namespaces: also start the worker in fresh namespaces with bubblewrap where it works here
            (no network, private IPC and PID); without bwrap the other layers still apply.
        packs: behavior packs (:func:`lan2cb.behaviors.packs.resolve_packs`): each is imported
            again in the worker from its file and appears to units as ``lib.<name>``.

    Attributes:
        hardening: what protects the worker (a layer that could not be applied is also logged
            once as a warning on the "lan2cb.sandbox" logger): {"seccomp": bool, "no_new_privs": bool,
            "landlock": bool, "rlimits": {...}, "uid": int, "warnings": [...],
            "lib_errors": {sub-library: import error}}.
        faults: every unit disabled so far, in order (``error`` "budget" for the tick budget,
            "Timeout", "crash" or "protocol" for a worker that had to be killed).
        clock: what the time limits count: "schedstat" or "stat" (the worker's CPU time from
            /proc), or "wall" where /proc cannot be read.
        restarts: how many times the worker was killed and restarted.
        ticks: number of :meth:`tick` calls so far.
        packs: the behavior packs ``lib`` offers, as given.

    Raises:
        PackError: a pack with a reserved or repeated name, or a member that is not the pack's
            own (checked here before the worker starts).
        SandboxError: bad budgets, or the worker failed to start (also when it could not
            import a pack: the message names it).

    Example:
        with Sandbox(world) as sb: sb.load("t1", "trigger", code); sb.tick(dynamic, ["t1"])
    """

    def __init__(self, world: World, *, call_budget_s: float = 0.05, tick_budget_s: float = 0.5,
                 tick_deadline_s: float = 1.0, memory_limit_mb: int = 1024,
                 python: str | None = None, namespaces: bool = False,
                 packs: Sequence[Pack] = (), setup_budget_s: float | None = None) -> None:  # fmt: skip
        setup = call_budget_s if setup_budget_s is None else setup_budget_s
        budgets = (call_budget_s, tick_budget_s, tick_deadline_s, setup)
        if not (all(0 < b < float("inf") for b in budgets) and memory_limit_mb >= 128):
            raise SandboxError("budgets must be > 0 s and the memory limit at least 128 MiB")
        if setup < call_budget_s:
            raise SandboxError(
                f"the setup budget ({setup:g} s) must be at least the call budget "
                f"({call_budget_s:g} s)"
            )
        self.call_budget_s = float(call_budget_s)
        self.tick_budget_s = float(tick_budget_s)
        self.tick_deadline_s = float(tick_deadline_s)
        self.setup_budget_s = float(setup)
        self.setup_deadline_s = self.setup_budget_s + self.tick_deadline_s
        self.batch_deadline_s = self.tick_deadline_s + BATCH_DEADLINE_BUDGETS * self.tick_budget_s
        self.memory_limit_mb = int(memory_limit_mb)
        self.packs = tuple(packs)
        if self.packs:
            from .packlib import pack_namespaces  # the same checks the worker makes

            pack_namespaces(self.packs)
        self.faults: list[Fault] = []
        self.restarts = 0
        self._dead = False  # killed: a new worker is started when the sandbox is used again
        self._tick_stop: Callable[[], bool] | None = None  # the stop of the tick in progress
        self.ticks = 0
        self._robot_ids = frozenset(r.id for r in world.robots)
        self._init = {"op": "init", "world": world_to_data(world),
                      "call_budget_s": self.call_budget_s, "tick_budget_s": self.tick_budget_s,
                      "setup_budget_s": self.setup_budget_s,
                      "memory_limit_mb": int(memory_limit_mb),
                      "packs": pack_specs(self.packs)}  # fmt: skip
        self._python = python
        self._units: dict[str, _Record] = {}
        self._kept: dict[str, dict[str, Any]] = {}  # memory of groups without units (finished)
        self._points: dict[str, Any] = {}  # the node points the worker has (state.node(i).points)
        self._rows: Any = None  # the node rows of the last state sent, and their wire form
        self._rows_wire: list[Any] | None = None
        self._times: dict[str, float] = {}
        self._namespaces = bool(namespaces)
        self._proc: WorkerProcess | None = _start(self._init, python, self._namespaces)
        self._finalizer = weakref.finalize(self, _kill, self._proc)
        self.hardening: dict[str, Any] = dict(self._proc.report)
        self.clock = self._proc.cpu.kind
        if self._proc.startup_stderr.strip():  # the worker's loud warnings, relayed once
            _LOG.warning("sandbox worker: %s", self._proc.startup_stderr.strip())

    def __enter__(self) -> Sandbox:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def limits(self) -> RunLimits:
        """This sandbox's time and memory limits (what the code prompt states)."""
        return RunLimits(self.call_budget_s, self.setup_budget_s, self.tick_budget_s,
                         self.tick_deadline_s, self.memory_limit_mb)  # fmt: skip

    @property
    def pid(self) -> int | None:
        """Process id of the current worker (None once closed)."""
        return self._proc.pid if self._proc is not None else None

    def is_disabled(self, unit_id: str) -> bool:
        """True if the unit faulted and is no longer run."""
        return self._record(unit_id).disabled

    def load(self, unit_id: str, kind: str, source: str, robot_ids: list[int] | None = None, *,
             memory_group: str | None = None,
             unsafe_skip_gate_for_tests: bool = False) -> None:  # fmt: skip
        """Gate, send and compile one unit (replacing any unit with the same id).

        Units of one memory group share one ``memory`` dict (a node's execute, trigger and
        finished); a group's memory starts empty when its first unit is loaded and is dropped
        when its last unit is unloaded. A unit alone in its group starts from empty memory.

        Args:
            unit_id: a name for the unit, unique in this sandbox.
            kind: "execute", "trigger", "finished" or "mission_finished".
            source: the unit's Python source.
            robot_ids: the robots an execute unit may command (required for execute).
            memory_group: the units sharing this unit's memory (default: the unit alone).
            unsafe_skip_gate_for_tests: skip both gates (tests of the second line of defence
                only; never with generated code).

        Raises:
            GateError: the code failed the gate (also recorded in :attr:`faults`).
            SandboxError: unknown kind, missing or unknown robot ids.

        Example:
            sb.load("visit.execute", "execute", code, robot_ids=[0, 1])
        """
        if kind not in PARAMETERS:
            raise SandboxError(f"unknown unit kind {kind!r}; use one of {sorted(PARAMETERS)}")
        robots = frozenset(robot_ids or ())
        if kind == "execute" and robot_ids is None:
            raise SandboxError(f"execute unit {unit_id!r} needs robot_ids")
        if robots - self._robot_ids:
            raise SandboxError(
                f"unit {unit_id!r}: unknown robot ids {sorted(robots - self._robot_ids)}"
            )
        if not unsafe_skip_gate_for_tests:
            try:
                check_unit(source, kind)
            except GateError as err:
                self._fault(unit_id, kind, "gate", str(err), err.line, "", tick=self.ticks)
                raise
        self._units.pop(unit_id, None)
        group = memory_group or unit_id
        shared = next((r.memory for r in self._units.values() if r.group == group), None)
        first = shared is None
        shared = {} if shared is None else shared
        record = _Record(kind, source, robots, unsafe_skip_gate_for_tests, group, shared)
        record.bank = self.tick_budget_s
        proc = self._worker()
        try:
            problems = self._load_in_worker(proc, unit_id, record)
        except WorkerStalled as stop:
            problems = [(0, _hard_message(stop, self.tick_deadline_s))]
            self._fault(unit_id, kind, "gate", problems[0][1], None, "", tick=self.ticks)
            self._respawn()
            raise _gate_error(problems) from None
        if problems:
            err = _gate_error(problems)
            self._fault(unit_id, kind, "gate", str(err), err.line, "", tick=self.ticks)
            raise err
        record.loaded = True
        self._units[unit_id] = record
        if first:
            self._kept.pop(group, None)

    def unload(self, unit_id: str) -> None:
        """Forget a unit (no error if it does not exist).

        Args:
            unit_id: the unit.

        Example:
            sb.unload("visit.execute")
        """
        record = self._units.get(unit_id)
        if record is None:
            return
        if not any(r.group == record.group for u, r in self._units.items() if u != unit_id):
            # its group's last unit: the worker keeps the memory for state.node(idx).memory,
            # and so does the host (for a restarted worker)
            if record.ran and not self._dead:
                self.memory(unit_id)
            self._kept[record.group] = record.memory
        record = self._units.pop(unit_id, None)
        if record is None or not record.loaded or self._dead:
            return  # (a killed worker has nothing to unload; its successor never loads it)
        stop = self._ok_request({"op": "unload", "id": unit_id})
        if stop is not None:
            message = _hard_message(stop, self.tick_deadline_s)
            self.faults.append(Fault(unit_id, record.kind, message, None, self.ticks, stop.reason))
            self._respawn()

    def tick(self, dynamic_state: dict[str, Any], calls: list[str], *,
             until: float | None = None,
             stop: Callable[[], bool] | None = None) -> dict[str, CallResult]:  # fmt: skip
        """Run a batch of units on this tick's state, in order.

        A unit that kills the worker is disabled and the rest of the tick is run in a new worker,
        at most :data:`MAX_RESTARTS_PER_TICK` times, and not once ``until`` (a
        ``time.monotonic()`` deadline: a run's ``--max-wall``) has passed or ``stop()`` is true
        (a stop signal): the calls left then have status "skipped" (not run, not a fault). A new
        worker is started only when the sandbox is used again.

        Args:
            dynamic_state: {"time": s, "robots": [{"id", "position", "velocity", "heading"}],
                "objects": [{"id", "position", "velocity"}], "coverage": {region_id: fraction}},
                or its compact form with ``"robots"`` and ``"objects"`` as columns of flat lists
                (:func:`lan2cb.runtime.snapshot.dynamic_state` with ``compact=True``).
            calls: ids of loaded units to run (each at most once).
            until: stop restarting the worker for this tick after this ``time.monotonic()``.
            stop: stop restarting the worker for this tick once this returns True.

        Returns:
            {unit_id: CallResult} in the order of ``calls``; failed units are now disabled.

        Raises:
            SandboxError: an unknown or repeated unit id, a worker failure outside any unit, or
                more than :data:`MAX_RESTARTS` restarts in all.

        Example:
            results = sb.tick(state, ["n1.execute", "n1.finished"])
        """
        units = self._units
        if self._proc is None:
            raise SandboxError("the sandbox is closed")
        if len(set(calls)) != len(calls):
            raise SandboxError("a unit may be called only once per tick")
        pending: list[str] = []
        results: dict[str, CallResult] = {}
        for unit_id in calls:
            record = units.get(unit_id)
            if record is None:
                raise SandboxError(f"no unit {unit_id!r} is loaded")
            if record.disabled:
                results[unit_id] = CallResult(unit_id, "disabled", message="disabled after a fault")
            else:
                pending.append(unit_id)
                record.ran = True
        self.ticks += 1
        self._tick_stop = stop  # also ends a new worker's start and reloads (WorkerInterrupted)
        try:
            self._run_pending(dynamic_state, pending, results, until, stop)
        except WorkerInterrupted:
            why = "not run: the run is stopping (a stop signal)"
            for unit_id in pending:
                results.setdefault(unit_id, CallResult(unit_id, "skipped", message=why))
            self._dead = True
        finally:
            self._tick_stop = None
        return {unit_id: results[unit_id] for unit_id in calls}

    def _run_pending(self, dynamic_state: dict[str, Any], pending: list[str],
                     results: dict[str, CallResult], until: float | None,
                     stop: Callable[[], bool] | None) -> None:  # fmt: skip
        """The attempts of a tick: its calls in the worker, again in a new one after a kill."""
        units = self._units
        state = self._wire_state(dynamic_state)
        proc = self._worker()  # (a new one if the points' message had to restart it)
        restarts = 0
        while pending:
            data = b'{"op":"tick","state":' + state + b',"calls":' + encode(pending)[:-1] + b"}\n"
            fresh = [unit_id for unit_id in pending if units[unit_id].fresh]
            deadline, stall = self.batch_deadline_s, self.tick_deadline_s
            if fresh:  # first calls: each may use the setup budget
                deadline += len(fresh) * self.setup_deadline_s
                stall = self.setup_deadline_s
            cpu = proc.cpu  # the request reads it as it starts (proc.started_cpu)
            proc.abort = stop
            try:
                reply = proc.request(data, deadline, stall)
                entries, times = check_tick_reply(reply, len(pending))
                memory = check_tick_memory(reply, {units[u].group for u in pending})
            except (WorkerStalled, ChannelError) as exc:
                if isinstance(exc, WorkerStalled) and exc.reason == "interrupted":
                    self._dead = True  # killed for the stop, nobody's fault; replaced if used
                    why = "not run: the run is stopping (a stop signal)"
                    for unit_id in pending:
                        results[unit_id] = CallResult(unit_id, "skipped", message=why)
                    break
                confirm = not _cut_short(0, until, stop)  # no time for it once the run is ending
                self._stopped(exc, pending, results, cpu.read() - proc.started_cpu,
                              state if confirm else None)  # fmt: skip
                restarts += 1
                why = _cut_short(restarts, until, stop)
                if why and pending:
                    for unit_id in pending:
                        results[unit_id] = CallResult(unit_id, "skipped", message=why)
                    break
                if pending:  # (else a new worker is started when the sandbox is used again)
                    proc = self._worker()
                continue
            finally:
                proc.abort = None
            spent = cpu.read() - proc.started_cpu
            self._keep_memory(pending, memory)
            self._account(pending, entries, times, spent, results, set(fresh), state)
            break

    def unit_times(self) -> dict[str, float]:
        """CPU seconds each unit has spent in ticks so far (also after it was disabled or unloaded).

        The host reads the worker's CPU time for each tick itself; the worker's per-call times only
        split that time between the calls (never more than the host measured). A tick the worker had to be killed in is
        charged to the units blamed for it. Dry runs are not counted.

        Returns:
            {unit_id: seconds}, in the order the units first ran.

        Example:
            slowest = max(sb.unit_times().items(), key=lambda kv: kv[1])
        """
        return dict(self._times)

    def dry_run(self, unit_id: str, dynamic_state: dict[str, Any]) -> CallResult:
        """Run a unit once on a copy of its memory, without disabling it on failure.

        Args:
            unit_id: the unit.
            dynamic_state: the state to run on (as for :meth:`tick`).

        Returns:
            The CallResult (with error, line and traceback if it failed); memory is unchanged.

        Example:
            result = sb.dry_run("n1.execute", state); ok = result.ok
        """
        record = self._record(unit_id)
        self._worker()  # (a new one, with every unit reloaded, if the last one was killed)
        if not record.loaded:
            return CallResult(unit_id, "disabled", message="not loaded after a sandbox restart")
        state = self._wire_state(dynamic_state)
        if not record.loaded:  # the points' message restarted the worker
            return CallResult(unit_id, "disabled", message="not loaded after a sandbox restart")
        proc = self._worker()
        deadline = self.setup_deadline_s  # a trial is a first call
        try:
            entry = check_dry_reply(proc.request(_dry_message(unit_id, state), deadline, deadline))
        except (WorkerStalled, ChannelError) as exc:
            stop = exc if isinstance(exc, WorkerStalled) else proc.fault(str(exc))
            self._respawn()
            message = _hard_message(stop, deadline)
            return CallResult(unit_id, "error", error=stop.reason, message=message)
        return self._finish(unit_id, entry, record_fault=False)

    def memory(self, unit_id: str) -> dict[str, Any]:
        """The unit's memory as JSON data (tuples become lists, dict keys become strings).

        The host keeps this copy: if the worker has to be restarted, the unit resumes from it.

        Args:
            unit_id: the unit.

        Returns:
            A fresh dict.

        Example:
            log["memory"] = sb.memory("n1.execute")
        """
        record = self._record(unit_id)
        if record.loaded and not self._dead:  # (a killed worker: the host's copy is current)
            proc = self._worker()
            try:
                memory = check_memory_reply(
                    proc.request(encode({"op": "memory", "id": unit_id}), self.tick_deadline_s)
                )
            except (WorkerStalled, ChannelError) as exc:
                stop = exc if isinstance(exc, WorkerStalled) else proc.fault(str(exc))
                self._hard_fault(unit_id, stop)
                self._respawn()
            else:
                for other in self._units.values():
                    if other.group == record.group:
                        other.memory = memory
                        other.ran = False
        return json.loads(json.dumps(record.memory))

    def close(self, *, wait: bool = True) -> None:
        """Stop the worker and remove its files (idempotent; leaves no child process).

        Args:
            wait: let the worker exit by itself first (up to 2 s); False kills it at once (a run
                that was interrupted: nothing in the worker is needed any more).
        """
        if self._proc is not None:
            self._proc.close(timeout_s=2.0 if wait else 0.0)
            self._proc = None
        self._finalizer.detach()

    # -- internals --------------------------------------------------------------------------

    def _wire_state(self, dynamic_state: dict[str, Any]) -> bytes:
        """The JSON of a dynamic state as a tick sends it (without the closing brace's newline).

        Node rows may carry the node's points as an eighth item (:meth:`.NodeClock.rows`); they
        go to the worker once, by a ``nodes`` message when they change, and the rows are sent
        without them. New rows (another list than the last state's) are looked at again."""
        rows = dynamic_state.get("nodes")
        if rows is not self._rows:
            self._rows = rows
            wire = None
            points: dict[str, Any] = {}
            if rows and any(len(r) > 7 for r in rows):
                points = {str(r[0]): r[7] for r in rows if len(r) > 7 and r[7]}
                wire = [r[:7] for r in rows]
            self._rows_wire = wire
            if points != self._points:
                self._send_points(points)
        if self._rows_wire is not None:
            dynamic_state = {**dynamic_state, "nodes": self._rows_wire}
        return encode(dynamic_state)[:-1]

    def _send_points(self, points: dict[str, Any]) -> None:
        """Tell the worker the node points (a restarted worker gets them with its init)."""
        self._points = points
        stop = self._ok_request({"op": "nodes", "points": points})
        if stop is not None:
            _LOG.warning("sandbox worker: restarted after the node points message (%s)",
                         stop.reason)  # fmt: skip
            self._respawn()

    def _ok_request(self, msg: dict[str, Any]) -> WorkerStalled | None:
        """Send a message answered by ``{"ok": true}``; None, or why the worker had to be killed
        (the caller restarts it)."""
        proc = self._worker()
        try:
            check_ok_reply(proc.request(encode(msg), self.tick_deadline_s, self.tick_deadline_s))
        except (WorkerStalled, ChannelError) as exc:
            return exc if isinstance(exc, WorkerStalled) else proc.fault(str(exc))
        return None

    def _record(self, unit_id: str) -> _Record:
        try:
            return self._units[unit_id]
        except KeyError:
            raise SandboxError(f"no unit {unit_id!r} is loaded") from None

    def _worker(self) -> WorkerProcess:
        if self._proc is None:
            raise SandboxError("the sandbox is closed")
        if self._dead:
            self._respawn()
        return self._proc

    def _load_in_worker(
        self, proc: WorkerProcess, unit_id: str, record: _Record
    ) -> list[tuple[int, str]]:
        """Load a unit into ``proc``: [] when it compiled, else its problems (line, reason).

        Raises:
            WorkerStalled: the worker had to be killed (it has been).
        """
        msg = {"op": "load", "id": unit_id, "kind": record.kind, "source": record.source,
               "memory": record.memory, "group": record.group,
               "skip_gate": record.skip_gate}  # fmt: skip
        try:
            data = encode(msg)
        except (TypeError, ValueError) as exc:  # e.g. a lone surrogate in the source text
            return [(0, f"the unit cannot be sent to the sandbox ({exc})")]
        reply = proc.request(data, self.tick_deadline_s, self.tick_deadline_s)
        try:
            return check_load_reply(reply)
        except ChannelError as exc:
            raise proc.fault(str(exc)) from None

    def _respawn(self) -> None:
        """A fresh worker with every enabled unit reloaded; a unit whose reload fails or kills
        the new worker too is disabled (and another worker started without it)."""
        while True:
            self._dead = False
            self.restarts += 1
            if self.restarts > MAX_RESTARTS:
                self._proc.kill()  # type: ignore[union-attr]
                raise SandboxError(
                    f"the sandbox worker had to be restarted more than {MAX_RESTARTS} times in "
                    "this run: units keep killing it (see the faults); the run stops"
                )
            self._finalizer.detach()
            dead = self._proc
            if self._proc is not None:
                self._proc.kill()  # normally already dead; never leave one behind
                self._proc = None
            for record in self._units.values():
                record.loaded = False
                record.fresh = True  # reloaded from its saved memory: a first call again
            init = {**self._init, "node_points": self._points, "kept": self._kept}
            try:
                proc = _start(init, self._python, self._namespaces, self._tick_stop)
            except WorkerInterrupted:
                self._proc = dead  # the run is stopping: started again if it is used again
                self._dead = True
                raise
            self._proc = proc
            self._finalizer = weakref.finalize(self, _kill, proc)
            current = ""
            proc.abort = self._tick_stop  # a stop ends the reloads too
            try:
                for unit_id, record in list(self._units.items()):
                    if record.disabled:
                        continue
                    current = unit_id
                    problems = self._load_in_worker(proc, unit_id, record)
                    if problems:
                        err = _gate_error(problems)
                        self._fault(unit_id, record.kind, "reload", str(err), err.line, "",
                                    self.ticks)  # fmt: skip
                    else:
                        record.loaded = True
                return
            except WorkerStalled as stop:
                if stop.reason == "interrupted":  # the run is stopping: nobody's fault
                    self._dead = True
                    raise WorkerInterrupted("the sandbox worker's restart was stopped") from None
                record = self._units[current]
                message = _hard_message(stop, self.tick_deadline_s)
                self._fault(current, record.kind, "reload", message, None, "", self.ticks)
            finally:
                proc.abort = None

    def _stopped(self, exc: WorkerStalled | ChannelError, pending: list[str],
                 results: dict[str, CallResult], spent: float,
                 state: bytes | None = None) -> None:  # fmt: skip
        """After a tick attempt the worker had to be killed for: blame the running unit (or the
        malformed entries' units of a confirmed reply; or, when the board shows none, every unit
        of the attempt), drop the blamed units from ``pending``; a new worker is started when
        next needed.

        The progress board is the worker's word, which a unit past the gate could forge (name
        another unit or none, then hang; or forge a reply, which its confirmation gives away
        with the board showing no call). So with ``state`` (the attempt's), a unit the board names
        for a hang, a crash or a protocol fault among others is first tried alone in a new worker
        (a trial on a copy of its memory, with the same deadline): it is blamed only if it kills
        that worker too; if it runs, or the board named no unit, the others of the attempt are
        tried alone the same way, and the first that kills its worker is blamed (none: nobody is,
        and the attempt is run again)."""
        proc = self._worker()
        if isinstance(exc, ChannelError):
            stop = proc.fault(str(exc))
            indices = [i for i in exc.indices if 0 <= i < len(pending)]
        else:
            stop = exc
            indices = []
        if not indices:
            indices = [stop.index] if 0 <= stop.index < len(pending) else list(range(len(pending)))
        blamed = [pending[i] for i in indices]
        if state is not None and isinstance(exc, WorkerStalled) and len(pending) > 1:
            proc.kill()  # (already dead: killed for the stall)
            self._dead = True
            accused = blamed[0] if len(blamed) == 1 else None  # None: the board named nobody
            if accused is None or not self._kills_alone(accused, state):
                culprit = next((u for u in pending if u != accused and self._kills_alone(u, state)),
                               None)  # fmt: skip
                blamed = [culprit] if culprit is not None else []
        for unit_id in blamed:
            self._times[unit_id] = self._times.get(unit_id, 0.0) + spent / len(blamed)
            results[unit_id] = self._hard_fault(unit_id, stop)
        pending[:] = [u for u in pending if u not in results]
        self._proc.kill()  # a new worker when the sandbox is used again (see _worker)
        self._dead = True

    def _kills_alone(self, unit_id: str, state: bytes) -> bool:
        """True if a trial of ``unit_id`` alone (on a copy of its memory, in a new worker, with
        its tick's deadline) kills the worker: then the blame is surely its own. Not tried (False)
        once the run is stopping; the worker is replaced only after a trial that killed it."""
        if self._tick_stop is not None and self._tick_stop():
            return False
        try:
            proc = self._worker()
        except WorkerInterrupted:  # a stop while the new worker started
            return False
        record = self._units[unit_id]
        if not record.loaded:
            return False
        deadline = self.setup_deadline_s if record.fresh else self.tick_deadline_s
        outcome, _ = self._trial_alone(proc, unit_id, state, deadline + self.tick_budget_s,
                                       deadline, self._tick_stop)  # fmt: skip
        return outcome == "killed"

    def _trial_alone(self, proc: WorkerProcess, unit_id: str, state: bytes, deadline_s: float,
                     stall_s: float, abort: Callable[[], bool] | None = None,
                     ) -> tuple[str, float]:  # fmt: skip
        """A trial of ``unit_id`` alone in ``proc`` (on a copy of its memory): its outcome
        ("ok", "error", "killed", or "interrupted" by ``abort``) and the CPU seconds the host
        read for it. A worker the trial stopped is killed and replaced when next needed."""
        proc.abort = abort
        try:
            entry = check_dry_reply(proc.request(_dry_message(unit_id, state), deadline_s, stall_s))
        except (WorkerStalled, ChannelError) as exc:
            proc.kill()
            self._dead = True
            interrupted = isinstance(exc, WorkerStalled) and exc.reason == "interrupted"
            return ("interrupted" if interrupted else "killed"), float("inf")
        finally:
            proc.abort = None
        return ("ok" if "ok" in entry else "error"), proc.cpu.read() - proc.started_cpu

    def _keep_memory(self, pending: list[str], memory: dict[str, dict[str, Any]]) -> None:
        """Keep the memories a tick changed (its reply reports them): a restarted worker gets
        every unit's memory as of its last call, so a crash costs the guilty unit only."""
        units = self._units
        if memory:  # every unit of a changed group (not all of them were called)
            for record in units.values():
                changed = memory.get(record.group)
                if changed is not None:
                    record.memory = changed
        for unit_id in pending:
            units[unit_id].ran = False  # the host's copy is current

    def _account(self, pending: list[str], entries: list[Any], times: list[float],
                 spent: float, results: dict[str, CallResult],
                 fresh: set[str], state: bytes | None = None) -> None:  # fmt: skip
        """Results of a completed tick attempt, with its CPU time split between the calls (the
        worker's times, scaled down to what the host measured) plus the host's own CPU time
        checking each call's result (a long path changed every tick costs the unit, not the
        run), and the budget rules applied to all but the first calls (``fresh``: they had the
        setup budget). The split is the worker's word, which a unit past the gate could forge
        (claim its time was another's): with ``state``, a unit about to be disabled for its time
        is first measured alone (a trial, timed by the host), and cleared when that is within
        what it may use."""
        n = len(pending)
        total = sum(times)
        if total <= 0.0:
            used_times = [spent / n] * n
        elif total > spent:
            scale = spent / total
            used_times = [t * scale for t in times]
        else:
            used_times = times
        budget = self.tick_budget_s
        share = budget / n
        rate = budget * SUSTAINED_SHARE
        spent_by = self._times
        units = self._units
        finish = self._finish
        clock = time.process_time
        for unit_id, raw, used in zip(pending, entries, used_times, strict=True):
            before = clock()
            result = finish(unit_id, raw, True)
            used += clock() - before  # the host's checking of what it returned is its time too
            spent_by[unit_id] = spent_by.get(unit_id, 0.0) + used
            record = units[unit_id]
            if unit_id in fresh:
                record.fresh = False
            elif result.status == "ok":
                if used <= rate and record.strikes == 0 and record.bank >= budget:
                    results[unit_id] = result  # the usual case: nothing to account
                    continue
                record.strikes = record.strikes + 1 if used > share else 0
                bank = record.bank + rate - used
                record.bank = bank if bank < budget else budget
                if record.strikes >= BUDGET_STRIKES or bank < 0.0:
                    limit = share if record.strikes >= BUDGET_STRIKES else rate
                    if state is not None and self._time_alone(unit_id, state) <= limit:
                        record.strikes, record.bank = 0, budget  # the split was not its own
                    else:
                        result = self._budget_fault(unit_id, record, used, share)
            results[unit_id] = result

    def _time_alone(self, unit_id: str, state: bytes) -> float:
        """CPU seconds a trial of ``unit_id`` alone takes, read by the host (infinite when the
        trial fails or stalls)."""
        outcome, cpu = self._trial_alone(self._worker(), unit_id, state, self.tick_deadline_s,
                                         self.tick_deadline_s)  # fmt: skip
        return cpu if outcome == "ok" else float("inf")

    def _budget_fault(self, unit_id: str, record: _Record, used: float,
                      share: float) -> CallResult:  # fmt: skip
        budget = self.tick_budget_s
        if record.strikes >= BUDGET_STRIKES:
            why = (f"its calls took more than their share of the tick's CPU time budget "
                   f"({share:.3g} s of {budget:g} s for all units) {record.strikes} ticks in a row "
                   f"(last {used:.3g} s)")  # fmt: skip
        else:
            why = (f"its calls took {budget * SUSTAINED_SHARE:.3g} s of CPU time or more on "
                   f"average, more than a unit may use each tick for long (last call "
                   f"{used:.3g} s)")  # fmt: skip
        message = f"disabled for using too much time: {why}; do less work per call"
        self._fault(unit_id, record.kind, "budget", message, None, "", self.ticks)
        return CallResult(unit_id, "error", error="budget", message=message)

    def _hard_fault(self, unit_id: str, stop: WorkerStalled) -> CallResult:
        record = self._units[unit_id]
        deadline = self.setup_deadline_s if record.fresh else self.tick_deadline_s
        message = _hard_message(stop, deadline)
        self._fault(unit_id, record.kind, stop.reason, message, None, "", self.ticks)
        return CallResult(unit_id, "error", error=stop.reason, message=message)

    def _finish(self, unit_id: str, raw: dict[str, Any], record_fault: bool) -> CallResult:
        """The CallResult of one entry (whose shape :func:`.results.entry_ok` checked)."""
        record = self._units[unit_id]
        if "ok" in raw:
            value: Any = raw["ok"]
            try:
                if record.kind == "execute":
                    cache = record.commands if record_fault else None
                    value = check_commands(value, record.robots, cache)
                elif type(value) is not bool:
                    check_condition(record.kind, value)
                return CallResult(unit_id, "ok", value)
            except ResultError as exc:
                message = str(exc)
            except Exception as exc:  # e.g. a RecursionError on absurd data: still its fault
                message = f"the return value could not be checked ({type(exc).__name__})"
            error, line, tb = "bad_return", None, ""
        else:
            error, line = raw["error"], raw["line"]
            message = raw["message"][:MAX_REPORTED_CHARS]
            tb = raw["traceback"][:MAX_REPORTED_CHARS]
        if record_fault:
            self._fault(unit_id, record.kind, error, message, line, tb, self.ticks)
        return CallResult(unit_id, "error", error=error, message=message, line=line, traceback=tb)

    def _fault(self, unit_id: str, kind: str, error: str, reason: str, line: int | None,
               tb: str, tick: int) -> None:  # fmt: skip
        record = self._units.get(unit_id)
        if record is not None:
            record.disabled = True
        self.faults.append(Fault(unit_id, kind, reason, line, tick, error, tb))


_LOG = logging.getLogger("lan2cb.sandbox")


def _dry_message(unit_id: str, state: bytes) -> bytes:
    """The message of a trial call of ``unit_id`` on ``state`` (a tick's wire state)."""
    return b'{"op":"dry","id":' + encode(unit_id)[:-1] + b',"state":' + state + b"}\n"


def _cut_short(restarts: int, until: float | None, stop: Callable[[], bool] | None) -> str:
    """Why a tick's remaining calls are not run after ``restarts`` worker restarts ("": run
    them)."""
    if stop is not None and stop():
        return "not run: the run is stopping (a stop signal)"
    if until is not None and time.monotonic() >= until:
        return "not run: the run's wall-clock limit was reached while the worker restarted"
    if restarts >= MAX_RESTARTS_PER_TICK:
        return (f"not run this tick: the sandbox worker was restarted {restarts} times in it "
                "(the units that killed it are disabled)")  # fmt: skip
    return ""


def _kill(proc: WorkerProcess) -> None:
    proc.kill()


def _start(init: dict[str, Any], python: str | None, namespaces: bool,
           abort: Callable[[], bool] | None = None) -> WorkerProcess:  # fmt: skip
    """A started worker; :class:`SandboxError` naming the pack when it could not import one
    (its ``ready`` report then holds only ``pack_error``, see :func:`.worker.main`);
    :class:`~.process.WorkerInterrupted` when ``abort()`` became true while it started."""
    proc = WorkerProcess(init, python, namespaces, abort)
    problem = proc.report.get("pack_error")
    if problem is not None:
        proc.kill()
        raise SandboxError(
            f"the sandbox worker could not load a behavior pack: {str(problem)[:MAX_REPORTED_CHARS]}"
        )
    return proc


def _hard_message(stop: WorkerStalled, deadline_s: float) -> str:
    if stop.reason == "Timeout":
        if "wall-clock" in stop.detail:
            return (f"still running after {stop.elapsed_s:.3g} s of wall-clock time "
                    f"({stop.cpu_s:.3g} s of CPU time), past the hard deadline's backstop (a call "
                    f"may last {WALL_BACKSTOP:g} times its {deadline_s:g} s of CPU time); the "
                    "sandbox was restarted")  # fmt: skip
        return (f"still running after {stop.cpu_s:.3g} s of CPU time ({stop.elapsed_s:.3g} s "
                f"wall), past the hard deadline (one call may use {deadline_s:g} s of CPU time; a "
                "long computation the time budget could not interrupt); the sandbox was "
                "restarted")  # fmt: skip
    if stop.reason == "protocol":
        return (f"the sandbox worker broke the protocol while running this unit ({stop.detail}); "
                "it was restarted")  # fmt: skip
    return "the sandbox worker crashed while running this unit; it was restarted"


def _gate_error(problems: list[tuple[int, str]]) -> GateError:
    return GateError([GateProblem(line, reason) for line, reason in problems])
