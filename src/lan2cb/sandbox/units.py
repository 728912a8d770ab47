"""Compiled units inside the worker: loading, calling under the soft budget, turning results and
errors into wire data. Runs only in the sandbox worker process."""

from __future__ import annotations

import signal
import time
import weakref
from types import FunctionType, TracebackType
from typing import Any

from pydantic import BaseModel

from ..behaviors.commands import GoToEach, HoldEach
from .allowed import make_builtins
from .gate import check_unit
from .library import CALLER, LibCaches, LibObject, Namespace, math_namespace
from .protocol import (
    WALL_BACKSTOP,
    clean_text,
    decode,
    encode_finite,
    encode_strict,
    exception_text,
)

MAX_RESULT_CHARS = 1_000_000
"""Longest JSON text of one return value."""
MAX_MEMORY_CHARS = 1_000_000
"""Longest JSON text of one unit's memory."""
MAX_MESSAGE_CHARS = 2_000
"""Longest error message passed back (the rest is cut)."""


class BudgetExceeded(BaseException):
    """Raised inside a unit by the soft-budget timer; derives from BaseException so that
    ``except Exception`` in generated code cannot swallow it.

    Example:
        except BudgetExceeded: reply = timeout_error
    """


class UnitFault(Exception):
    """A unit broke the contract (bad return value, memory not JSON-able...).

    Args:
        kind: the error type reported ("bad_return", "bad_memory", "gate").
        message: what is wrong, in plain words.

    Example:
        raise UnitFault("bad_return", "trigger must return True or False")
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class Timer:
    """The soft per-call budget in CPU time, checked by a periodic ``SIGALRM`` during a batch of
    calls.

    While a batch runs, the interval timer fires every ``period`` (a quarter of the shortest limit
    a call of the batch can get); the handler raises :class:`BudgetExceeded` in the running unit
    once its call has used its ``limit`` of CPU time (the call budget; the setup budget for a
    unit's first call; less when the tick's budget is used up, see
    :meth:`lan2cb.sandbox.worker.Worker.tick`), or once it has lasted :data:`WALL_BACKSTOP` times
    its limit on the wall clock (a call that waits instead of computing). Arming a call costs one
    clock read. Pure-Python loops are interrupted; a long C-level call is not (the host's hard
    deadline is). The host does not rely on these figures: it reads the worker's CPU time itself.

    Args:
        budget_s: the budget of one call, CPU seconds.
        tick_budget_s: the budget of all calls of one tick together, CPU seconds (for messages).
        setup_s: the budget of a unit's first call (its trial run, its first tick), CPU seconds
            (default: ``budget_s``).

    Example:
        timer.begin_batch(); timer.arm(); fn(); timer.disarm(); timer.end_batch()
    """

    def __init__(self, budget_s: float, tick_budget_s: float | None = None,
                 setup_s: float | None = None) -> None:  # fmt: skip
        self.budget_s = float(budget_s)
        self.tick_budget_s = float(tick_budget_s or budget_s)
        self.setup_s = max(float(setup_s or budget_s), self.budget_s)
        self.limit = self.budget_s
        self.started = 0.0
        self.started_cpu = 0.0
        self.by_wall = False
        self.fired = 0.0  # when the armed call was last stopped (monotonic)
        self.grace = self.budget_s / 4  # the timer's period: no second stop within it
        signal.signal(signal.SIGALRM, self._fire)

    def _fire(self, signum: int, frame: object) -> None:
        # after a stop, the next signal of the period is ignored: it cannot hit the code that
        # reports the stop (or the disarm the stop may have pre-empted), while a call that caught
        # the stop and went on is stopped again one period later
        if not self.started:
            return
        now = time.monotonic()
        if now - self.fired < self.grace:
            return
        if time.process_time() - self.started_cpu >= self.limit:
            self.fired = now
            raise BudgetExceeded
        if now - self.started >= WALL_BACKSTOP * self.limit:
            self.by_wall = True
            self.fired = now
            raise BudgetExceeded

    def begin_batch(self, period: float | None = None) -> None:
        period = self.budget_s / 4 if period is None else max(float(period), 0.001)
        self.grace = period
        signal.setitimer(signal.ITIMER_REAL, period, period)

    def end_batch(self) -> None:
        self.started = 0.0
        signal.setitimer(signal.ITIMER_REAL, 0.0)

    def arm(self, limit: float | None = None) -> None:
        """Start timing a call that may use ``limit`` CPU seconds (default: the call budget)."""
        self.limit = self.budget_s if limit is None else limit
        self.by_wall = False
        self.fired = 0.0
        self.started_cpu = time.process_time()
        self.started = time.monotonic()

    @property
    def tick_limited(self) -> bool:
        """True when the armed limit was cut below the call budget by the tick's budget."""
        return self.limit < self.budget_s

    def used(self) -> float:
        """CPU seconds the armed (or last) call has used so far."""
        return time.process_time() - self.started_cpu

    def disarm(self) -> None:
        self.started = 0.0


class Memory:
    """The ``memory`` of a group of units (a node's execute, trigger and finished share one):
    the live dict and the JSON of its last good state.

    Args:
        data: the memory to start from.

    Example:
        box = Memory({}); Unit("n1.execute", "execute", code, box, timer)
    """

    __slots__ = ("caches", "data", "saved")

    def __init__(self, data: dict[str, Any]) -> None:
        self.data = data
        self.saved = encode_strict(data)
        self.caches = LibCaches()  # the group's own library caches (no other group's results)

    def restore(self) -> None:
        """Back to the last good state (after a unit left it unserialisable)."""
        self.data = decode(self.saved)


class Unit:
    """One compiled unit: its function, kind and memory (inside the worker only).

    Args:
        unit_id: the unit's id.
        kind: its kind.
        source: its source (gated again here unless ``skip_gate``).
        memory: its Memory (shared with the other units of its group).
        timer: the worker's budget timer (the ``def`` runs under it).
        group: the memory group (default: the unit alone).
        skip_gate: compile without the gate (tests of the hardening only).

    Example:
        unit = Unit("t1", "trigger", code, {}, timer); reply = unit.call(state, lib, timer)
    """

    __slots__ = ("fn", "fresh", "group", "id", "kind", "lines", "memory", "source_name")

    def __init__(self, unit_id: str, kind: str, source: str, memory: Memory,
                 timer: Timer, group: str = "", skip_gate: bool = False) -> None:  # fmt: skip
        self.id = unit_id
        self.group = group or unit_id
        self.kind = kind
        self.lines = source.splitlines()
        self.source_name = f"<unit {unit_id}>"
        self.memory = memory
        self.fresh = True  # its first tick call has the setup budget
        code = compile(source if skip_gate else check_unit(source, kind).tree,
                       self.source_name, "exec", dont_inherit=True)  # fmt: skip
        namespace: dict[str, Any] = {"__builtins__": make_builtins(), "math": math_namespace()}
        namespace["__name__"] = "unit"
        timer.begin_batch()
        timer.arm()
        try:
            exec(code, namespace)
        finally:
            timer.end_batch()
        fn = namespace.get(kind)
        if not isinstance(fn, FunctionType):
            raise UnitFault("gate", f"the unit does not define '{kind}'")
        self.fn = fn

    def call(self, state: Any, lib: Namespace, timer: Timer,
             memory: dict[str, Any] | None = None, limit: float | None = None) -> bytes:  # fmt: skip
        """Run the unit once; the JSON of ``{"ok": value}`` or of its error. ``memory`` replaces
        the unit's own for a trial call (its real memory is then left alone); ``limit`` is the
        call's time limit (default: the call budget).

        Never raises: whatever goes wrong, also while encoding the result or the error, becomes
        this call's error (values that cannot be encoded, lone surrogates in a message...)."""
        try:
            outcome = self.run(state, lib, timer, memory, limit)
            if isinstance(outcome, bytes):
                return outcome
            return encode_error(outcome)
        except BaseException as exc:  # nothing may escape a call
            return _failure(exc)

    def run(self, state: Any, lib: Namespace, timer: Timer,
            scratch: dict[str, Any] | None = None,
            limit: float | None = None) -> bytes | dict[str, Any]:  # fmt: skip
        """Run the unit once: the JSON of the success reply, or the error dict."""
        dry = scratch is not None
        memory = scratch if dry else self.memory.data
        try:
            CALLER.caches = self.memory.caches  # the library's caches are the group's own
            timer.arm(limit)
            try:
                if self.kind == "execute":
                    value = self.fn(state, lib, memory)
                else:
                    value = self.fn(state, memory)
            finally:
                timer.disarm()
                CALLER.caches = CALLER.outside
            result = self.wire_value(value)
            saved = check_memory(memory)
            if not dry:
                self.memory.saved = saved
            return b'{"ok":' + result + b"}"
        except BudgetExceeded as exc:
            return self.error(exc, *budget_message(timer))
        except UnitFault as exc:
            if exc.kind == "bad_memory" and not dry:
                self.memory.restore()
            return {"error": exc.kind, "message": _message(exc), "line": None,
                    "traceback": ""}  # fmt: skip
        except MemoryError as exc:
            return self.error(exc, "MemoryError", "out of memory (the sandbox memory limit)")
        except RecursionError as exc:
            return self.error(exc, "RecursionError", "maximum recursion depth exceeded")
        except BaseException as exc:  # everything generated code can raise is reported
            return self.error(exc, type(exc).__name__, _message(exc))

    def wire_value(self, value: Any) -> bytes:
        """The JSON of a return value (the host checks types and commands again).

        An execute result goes as ``[[robot_id, command text], ...]``; a team command
        (``lib.commands.go_to_each``...) as one ``["*", command text]`` entry, its ids and
        coordinates flat lists inside its text; a list of results as all their entries."""
        if self.kind != "execute":
            if type(value) is bool:
                return b"true" if value else b"false"
            raise UnitFault("bad_return", f"{self.kind} must return True or False, "
                            f"got {_describe(value)}")  # fmt: skip
        parts: list[bytes] = []
        if type(value) is list or type(value) is tuple:
            for item in value:
                if not (isinstance(item, dict) or _team(item)):
                    raise UnitFault("bad_return", f"{_RETURNS}; the list holds {_describe(item)}")
                _wire_part(item, parts)
        elif isinstance(value, dict) or _team(value):
            _wire_part(value, parts)
        else:
            raise UnitFault("bad_return", f"{_RETURNS}, got {_describe(value)}")
        text = b"[" + b",".join(parts) + b"]"
        if len(text) > MAX_RESULT_CHARS:
            raise UnitFault("bad_return", f"execute returned too much data ({len(text)} bytes)")
        return text

    def error(self, exc: BaseException, kind: str, message: str) -> dict[str, Any]:
        """Error wire form with the line and a traceback limited to the unit's own frames."""
        frames = _unit_frames(exc.__traceback__, self.source_name)
        line = frames[-1][0] if frames else None
        text = ["Traceback (generated code only):"]
        shown = frames if len(frames) <= 8 else [*frames[:3], None, *frames[-3:]]
        for frame in shown:
            if frame is None:
                text.append(f"  ... {len(frames) - 6} more calls ...")
                continue
            lineno, name = frame
            text.append(f"  line {lineno}, in {name}")
            if 0 < lineno <= len(self.lines):
                text.append("    " + self.lines[lineno - 1].strip())
        text.append(f"{kind}: {message}")
        return {"error": kind, "message": clean_text(message)[:MAX_MESSAGE_CHARS], "line": line,
                "traceback": clean_text("\n".join(text))[: 4 * MAX_MESSAGE_CHARS]}  # fmt: skip


def budget_message(timer: Timer) -> tuple[str, str]:
    """The error type and message of a call the timer stopped: ("budget", ...) when the tick's
    budget cut it short, else ("Timeout", ...)."""
    limit = timer.limit
    if timer.by_wall:
        return ("Timeout", f"still running after {WALL_BACKSTOP * limit:g} s of wall-clock time "
                f"({timer.used():.3g} s of CPU time): a call may wait at most {WALL_BACKSTOP:g} "
                f"times its CPU budget of {limit:g} s")  # fmt: skip
    if timer.tick_limited:
        return ("budget", f"stopped after {limit:.3g} s of CPU time: the time budget of one tick "
                f"({timer.tick_budget_s:g} s of CPU time for all units together) was used up and "
                "this call had had its share; do less work per call")  # fmt: skip
    which = ("the budget of a unit's first call, for setup work" if limit > timer.budget_s
             else "the time budget of one call")  # fmt: skip
    return ("Timeout", f"still running after {limit:g} s of CPU time ({which}); avoid endless "
            "loops and do less work per call")  # fmt: skip


def encode_error(error: dict[str, Any]) -> bytes:
    """The JSON of an error entry, its texts made encodable first (never raises).

    Args:
        error: {"error", "message", "line", "traceback"}.

    Returns:
        The JSON bytes.

    Example:
        data = encode_error({"error": "ValueError", "message": chr(0xD800), "line": 2, "traceback": ""})
    """
    try:
        line = error.get("line")
        return encode_strict({
            "error": clean_text(str(error.get("error") or "error"))[:100],
            "message": clean_text(str(error.get("message", "")))[:MAX_MESSAGE_CHARS],
            "line": line if type(line) is int and 0 <= line < 2**31 else None,
            "traceback": clean_text(str(error.get("traceback", "")))[: 4 * MAX_MESSAGE_CHARS],
        })  # fmt: skip
    except BaseException as exc:
        return _failure(exc)


_FAILURE = (b'{"error":"error","message":"the result of this call could not be reported",'
            b'"line":null,"traceback":""}')  # fmt: skip


def _failure(exc: BaseException) -> bytes:
    """The error entry of a call that failed while its own result or error was being reported."""
    try:
        name = clean_text(type(exc).__name__)[:100]
        return encode_strict({"error": name, "message": "the result of this call could not be "
                              f"reported ({name})", "line": None, "traceback": ""})  # fmt: skip
    except BaseException:
        return _FAILURE


def check_memory(memory: Any) -> bytes:
    """The memory's JSON; a fault if it stopped being a JSON-able dict or grew too large.

    Args:
        memory: the unit's memory after a call.

    Returns:
        Its JSON bytes.

    Raises:
        UnitFault: ("bad_memory", reason).

    Example:
        saved = check_memory({"visited": [1, 2]})
    """
    if not isinstance(memory, dict):
        raise UnitFault("bad_memory", "memory must stay a dict")
    if not memory:
        return b"{}"
    try:
        text = encode_strict(memory)
    except (TypeError, ValueError, RecursionError) as exc:
        raise UnitFault("bad_memory", f"memory must hold only JSON-able values (numbers, strings, "
                        f"lists, dicts): {_message(exc)}") from None  # fmt: skip
    if len(text) > MAX_MEMORY_CHARS:
        raise UnitFault("bad_memory", f"memory is too large ({len(text)} characters as JSON; "
                        f"at most {MAX_MEMORY_CHARS})")  # fmt: skip
    return text


_RETURNS = (
    "execute must return a dict {robot_id: command}, a team command "
    "(lib.commands.go_to_each, hold_each) or a list of them"
)


def _team(value: Any) -> bool:
    """Whether ``value`` is a team command from ``lib.commands``."""
    return isinstance(value, LibObject) and isinstance(value._obj, GoToEach | HoldEach)


def _wire_part(value: Any, parts: list[bytes]) -> None:
    """Append the wire entries of a dict ``{robot_id: command}`` or of a team command."""
    if not isinstance(value, dict):
        parts.append(b'["*",' + _model_json(value._obj) + b"]")
        return
    for key, cmd in value.items():
        if type(key) is int and -(2**62) < key < 2**62:
            key_json = str(key).encode()
        elif isinstance(key, int) and not isinstance(key, bool):
            raise UnitFault("bad_return", f"robot id {_describe(key)} is not a robot id")
        elif isinstance(key, bool | int | str) and key != "*":
            try:
                key_json = encode_strict(key if isinstance(key, str | bool) else int(key))
            except (TypeError, ValueError):
                raise UnitFault(
                    "bad_return", f"robot id {_describe(key)} is not a robot id"
                ) from None
        else:
            raise UnitFault("bad_return", f"robot ids must be ints, got {_describe(key)}")
        if _team(cmd):
            raise UnitFault("bad_return", f"the command for robot {key!r:.40} is a team command "
                            f"({cmd._obj.type}); return it on its own or in a list, not as "
                            "one robot's command")  # fmt: skip
        parts.append(b"[" + key_json + b"," + _command_json(key, cmd) + b"]")


def _command_json(key: Any, cmd: Any) -> bytes:
    """Wire form of one command: its JSON text as a JSON string (a lib.commands command, or a
    plain dict checked on the host).

    The host recognises a command unchanged since the last step by exactly equal text, without
    parsing it (:func:`.results.check_commands`); any other text is parsed and validated there.
    The text of a long command object is kept per object (:func:`_model_json`): commands are
    frozen, and ``lib.commands.follow_path`` hands back the same object for equal arguments
    (:class:`.library.LibCommand`), so a long path returned again every step is serialised once.
    """
    if isinstance(cmd, LibObject):
        obj = cmd._obj
        if isinstance(obj, BaseModel):
            return _model_json(obj)
        raise UnitFault("bad_return", f"the command for robot {key} is a "
                        f"{type(obj).__name__}, not a command (use lib.commands.*)")  # fmt: skip
    if isinstance(cmd, dict):
        try:
            return _as_string(encode_finite(cmd))
        except ValueError as exc:
            reason = "contains NaN or infinity" if "Out of range" in str(exc) else _message(exc)
            raise UnitFault("bad_return", f"the command for robot {key} {reason}") from None
        except (TypeError, RecursionError) as exc:
            raise UnitFault("bad_return", f"the command for robot {key} is not plain data "
                            f"({_message(exc)})") from None  # fmt: skip
    raise UnitFault("bad_return", f"the command for robot {key!r:.40} must come from "
                    f"lib.commands (go_to, follow_path, velocity, hold), got {_describe(cmd)}")  # fmt: skip


_JSON_BY_OBJECT: dict[int, tuple[weakref.ref[BaseModel], bytes]] = {}
"""{id(command): (weak reference to it, its wire form)} of the long commands alive; an entry is
dropped when its command is freed, so an id is never mistaken for a later object's."""
JSON_CACHE_MIN_CHARS = 256
"""Shorter command texts (a go_to, a hold) are cheaper to make again than to keep."""


def _model_json(obj: BaseModel) -> bytes:
    """The wire form of a (frozen) command object, serialised once per long command."""
    key = id(obj)
    hit = _JSON_BY_OBJECT.get(key)
    if hit is not None and hit[0]() is obj:
        return hit[1]
    text = _as_string(type(obj).__pydantic_serializer__.to_json(obj))
    if len(text) >= JSON_CACHE_MIN_CHARS:
        _JSON_BY_OBJECT[key] = (weakref.ref(obj, lambda ref: _forget_json(key, ref)), text)
    return text


def _forget_json(key: int, ref: weakref.ref[BaseModel]) -> None:
    entry = _JSON_BY_OBJECT.get(key)
    if entry is not None and entry[0] is ref:
        del _JSON_BY_OBJECT[key]


def _as_string(text: bytes) -> bytes:
    """JSON text wrapped as a JSON string literal."""
    return encode_strict(text.decode("utf-8"))


def _describe(value: Any) -> str:
    name = type(value).__name__
    if isinstance(value, int) and value.bit_length() > 64:
        return f"an int of {value.bit_length()} bits"
    if isinstance(value, bool | int | float | str | None):
        return f"{name} {value!r:.40}"
    return f"a {name}"


def _message(exc: BaseException) -> str:
    return exception_text(exc, MAX_MESSAGE_CHARS)


def _unit_frames(tb: TracebackType | None, filename: str) -> list[tuple[int, str]]:
    frames = []
    while tb is not None:
        code = tb.tb_frame.f_code
        if code.co_filename == filename:
            frames.append((tb.tb_lineno, code.co_name))
        tb = tb.tb_next
    return frames
