"""The host side of the sandbox: :class:`Sandbox` starts the worker, loads units, runs ticks.

Generated code never runs in this process: it is gated here (:func:`.gate.check_unit`), then sent
as text to the hardened worker, which gates it again, compiles and runs it. Results come back as
JSON and are checked here (:mod:`.results`). A unit that fails in any way is disabled and recorded
as a :class:`.results.Fault`; later calls answer "disabled" without running it.

Time limits: each call has a soft budget inside the worker (``call_budget_s``, interrupts Python
loops). The host's hard deadline (``tick_deadline_s``) bounds how long one call, or any single step
of the worker, may go on without progress: past it the worker is killed and a new one started. The
unit that was running is disabled (a "Timeout"); the other units are reloaded with the memory of
their last :meth:`Sandbox.memory` fetch (or empty memory: memory changed since is lost) and the
rest of the tick is run again.
"""

from __future__ import annotations

import json
import logging
import weakref
from dataclasses import dataclass, field
from typing import Any

from ..world import World, world_to_data
from .gate import PARAMETERS, GateError, GateProblem, check_unit
from .process import SandboxError, WorkerProcess, WorkerStalled
from .protocol import encode
from .results import CallResult, Command, Fault, ResultError, check_commands, check_condition


@dataclass
class _Record:
    kind: str
    source: str
    robots: frozenset[int]
    skip_gate: bool
    group: str = ""
    memory: dict[str, Any] = field(default_factory=dict)
    disabled: bool = False
    commands: dict[int, tuple[Any, Command]] = field(default_factory=dict)


class Sandbox:
    """Runs generated code units in a hardened worker process; use it as a context manager.

    Args:
        world: the scene; its static part is sent to the worker once.
        call_budget_s: soft time budget of one call, seconds (raises inside the unit).
        tick_deadline_s: hard deadline: longest a single call may run before the worker is killed
            and restarted, seconds.
        memory_limit_mb: the worker's address-space limit, MiB.
        python: interpreter for the worker (default: the current one).

    Attributes:
        hardening: what protects the worker (a layer that could not be applied is also logged
            once as a warning on the "lan2cb.sandbox" logger): {"seccomp": bool, "no_new_privs": bool,
            "landlock": bool, "rlimits": {...}, "uid": int, "warnings": [...],
            "lib_errors": {sub-library: import error}}.
        faults: every unit disabled so far, in order.
        restarts: how many times the worker was killed and restarted.
        ticks: number of :meth:`tick` calls so far.

    Example:
        with Sandbox(world) as sb: sb.load("t1", "trigger", code); sb.tick(dynamic, ["t1"])
    """

    def __init__(self, world: World, *, call_budget_s: float = 0.05, tick_deadline_s: float = 1.0,
                 memory_limit_mb: int = 1024, python: str | None = None) -> None:  # fmt: skip
        if not (call_budget_s > 0 and tick_deadline_s > 0 and memory_limit_mb >= 128):
            raise SandboxError("budgets must be > 0 s and the memory limit at least 128 MiB")
        self.call_budget_s = float(call_budget_s)
        self.tick_deadline_s = float(tick_deadline_s)
        self.memory_limit_mb = int(memory_limit_mb)
        self.faults: list[Fault] = []
        self.restarts = 0
        self.ticks = 0
        self._robot_ids = frozenset(r.id for r in world.robots)
        self._init = {"op": "init", "world": world_to_data(world), "call_budget_s": call_budget_s,
                      "memory_limit_mb": int(memory_limit_mb)}  # fmt: skip
        self._python = python
        self._units: dict[str, _Record] = {}
        self._proc: WorkerProcess | None = WorkerProcess(self._init, python)
        self._finalizer = weakref.finalize(self, _kill, self._proc)
        self.hardening: dict[str, Any] = dict(self._proc.report)
        if self._proc.startup_stderr.strip():  # the worker's loud warnings, relayed once
            _LOG.warning("sandbox worker: %s", self._proc.startup_stderr.strip())

    def __enter__(self) -> Sandbox:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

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
        shared = next((r.memory for r in self._units.values() if r.group == group), {})
        record = _Record(kind, source, robots, unsafe_skip_gate_for_tests, group, shared)
        reply = self._send_load(unit_id, record)
        if "error" in reply:
            err = _gate_error(reply["error"])
            self._fault(unit_id, kind, "gate", str(err), err.line, "", tick=self.ticks)
            raise err
        self._units[unit_id] = record

    def unload(self, unit_id: str) -> None:
        """Forget a unit (no error if it does not exist).

        Args:
            unit_id: the unit.

        Example:
            sb.unload("visit.execute")
        """
        if self._units.pop(unit_id, None) is not None:
            self._request({"op": "unload", "id": unit_id})

    def tick(self, dynamic_state: dict[str, Any], calls: list[str]) -> dict[str, CallResult]:
        """Run a batch of units on this tick's state, in order.

        Args:
            dynamic_state: {"time": s, "robots": [{"id", "position", "velocity", "heading"}],
                "objects": [{"id", "position", "velocity"}], "coverage": {region_id: fraction}}.
            calls: ids of loaded units to run (each at most once).

        Returns:
            {unit_id: CallResult} in the order of ``calls``; failed units are now disabled.

        Raises:
            SandboxError: an unknown or repeated unit id, or a worker failure outside any unit.

        Example:
            results = sb.tick(state, ["n1.execute", "n1.finished"])
        """
        units = self._units
        if self._proc is None:
            raise SandboxError("the sandbox is closed")
        if len(set(calls)) != len(calls):
            raise SandboxError("a unit may be called only once per tick")
        pending = []
        results: dict[str, CallResult] = {}
        for unit_id in calls:
            record = units.get(unit_id)
            if record is None:
                raise SandboxError(f"no unit {unit_id!r} is loaded")
            if record.disabled:
                results[unit_id] = CallResult(unit_id, "disabled", message="disabled after a fault")
            else:
                pending.append(unit_id)
        self.ticks += 1
        state = encode(dynamic_state)[:-1]
        while pending:
            data = b'{"op":"tick","state":' + state + b',"calls":' + encode(pending)[:-1] + b"}\n"
            try:
                reply = self._request_raw(data)
            except WorkerStalled as stop:
                if not 0 <= stop.index < len(pending):
                    raise SandboxError(
                        f"the sandbox worker {stop.reason} outside any unit"
                    ) from None
                blamed = pending.pop(stop.index)
                results[blamed] = self._hard_fault(blamed, stop.reason)
                continue
            for unit_id, raw in zip(pending, reply["results"], strict=True):
                results[unit_id] = self._finish(unit_id, raw, record_fault=True)
            break
        return {unit_id: results[unit_id] for unit_id in calls}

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
        self._record(unit_id)
        data = b'{"op":"dry","id":' + encode(unit_id)[:-1] + b',"state":' + encode(dynamic_state)
        try:
            reply = self._request_raw(data[:-1] + b"}\n")
        except WorkerStalled as stop:
            message = _hard_message(stop.reason, self.tick_deadline_s)
            return CallResult(unit_id, "error", error=stop.reason, message=message)
        return self._finish(unit_id, reply["result"], record_fault=False)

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
        reply = self._request({"op": "memory", "id": unit_id})
        if "ok" not in reply:
            raise SandboxError(f"cannot read the memory of {unit_id!r}: {reply!r:.200}")
        for other in self._units.values():
            if other.group == record.group:
                other.memory = reply["ok"]
        return json.loads(json.dumps(record.memory))

    def close(self) -> None:
        """Stop the worker and remove its files (idempotent; leaves no child process)."""
        if self._proc is not None:
            self._proc.close()
            self._proc = None
        self._finalizer.detach()

    # -- internals --------------------------------------------------------------------------

    def _record(self, unit_id: str) -> _Record:
        try:
            return self._units[unit_id]
        except KeyError:
            raise SandboxError(f"no unit {unit_id!r} is loaded") from None

    def _send_load(self, unit_id: str, record: _Record) -> dict[str, Any]:
        msg = {"op": "load", "id": unit_id, "kind": record.kind, "source": record.source,
               "memory": record.memory, "group": record.group,
               "skip_gate": record.skip_gate}  # fmt: skip
        try:
            return self._request(msg)
        except WorkerStalled as stop:
            return {
                "error": {
                    "error": "gate",
                    "message": _hard_message(stop.reason, self.tick_deadline_s),
                }
            }

    def _request(self, msg: dict[str, Any]) -> dict[str, Any]:
        return self._request_raw(encode(msg))

    def _request_raw(self, data: bytes) -> dict[str, Any]:
        if self._proc is None:
            raise SandboxError("the sandbox is closed")
        try:
            return self._proc.request(data, self.tick_deadline_s)
        except WorkerStalled:
            self._respawn()
            raise

    def _respawn(self) -> None:
        self.restarts += 1
        self._finalizer.detach()
        if self._proc is not None:
            self._proc.kill()  # normally already dead; never leave one behind
        self._proc = WorkerProcess(self._init, self._python)
        self._finalizer = weakref.finalize(self, _kill, self._proc)
        for unit_id, record in list(self._units.items()):
            if record.disabled:
                continue
            reply = self._send_load(unit_id, record)
            if "error" in reply:
                record.disabled = True
                err = _gate_error(reply["error"])
                self._fault(unit_id, record.kind, "reload", str(err), err.line, "", self.ticks)

    def _hard_fault(self, unit_id: str, reason: str) -> CallResult:
        message = _hard_message(reason, self.tick_deadline_s)
        record = self._units[unit_id]
        self._fault(unit_id, record.kind, reason, message, None, "", self.ticks)
        return CallResult(unit_id, "error", error=reason, message=message)

    def _finish(self, unit_id: str, raw: dict[str, Any], record_fault: bool) -> CallResult:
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
                raw = {"error": "bad_return", "message": str(exc), "line": None, "traceback": ""}
        error, message = str(raw.get("error", "error")), str(raw.get("message", ""))
        line, tb = raw.get("line"), str(raw.get("traceback", ""))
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


def _kill(proc: WorkerProcess) -> None:
    proc.kill()


def _hard_message(reason: str, deadline_s: float) -> str:
    if reason == "Timeout":
        return (f"still running after the hard deadline of {deadline_s:g} s (a long computation "
                "the time budget could not interrupt); the sandbox was restarted")  # fmt: skip
    return "the sandbox worker crashed while running this unit; it was restarted"


def _gate_error(error: dict[str, Any]) -> GateError:
    problems = [GateProblem(int(p.get("line") or 0), str(p.get("reason", "")))
                for p in error.get("problems", ())]  # fmt: skip
    if not problems:
        problems = [GateProblem(0, str(error.get("message", "the unit could not be loaded")))]
    return GateError(problems)
