"""Host-side checks of what units return, and the records the sandbox reports.

Conditions (``trigger``, ``finished``, ``mission_finished``) must return exactly ``bool``: on the
wire JSON ``true``/``false``; an int, None or anything else is a fault. ``execute`` returns
``{robot_id: command}``: robot ids are ints (or strings holding ints, as JSON object keys are),
only the unit's own robots, and every command validates against
:data:`lan2cb.behaviors.commands.COMMAND_ADAPTER` with finite numbers and within the caps that
keep the host's controller cheap (:data:`MAX_WAYPOINTS`, :data:`MAX_TOLERANCE_M`); a command
beyond a cap is a ``bad_return`` fault.

On the wire an execute result is ``[[robot_id, command], ...]`` where each command is its JSON text
as a JSON string, so that the host can recognise a command unchanged since the unit's last call by
exactly equal text, without parsing it again (generated code returns the same long path every
step). Only text that was validated for the same unit and robot is recognised this way; any other
text is parsed and validated in full. A team command (``go_to_each``, ``hold_each``: many robots
at once) is one ``["*", command]`` entry whose text holds its robot ids and coordinates as flat
lists; its text is recognised the same way (per entry position), so a large team command returned
unchanged every step costs one string comparison. Every robot of a team command must be one of
the unit's, and a robot may get only one command in all.

The host trusts nothing the worker sends: the ``check_*_reply`` functions below write down the shape
of every reply and raise :class:`ChannelError` for anything else (the host then kills and restarts
the worker and blames the unit concerned), and every message built from a reply uses a bounded
``repr`` (:func:`short`) that cannot fail on deep or huge data.
"""

from __future__ import annotations

import re
import reprlib
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import pydantic

from ..behaviors.commands import (
    COMMAND_ADAPTER,
    TEAM_ADAPTER,
    TEAM_TYPES,
    FollowPath,
    GoTo,
    GoToEach,
    Hold,
    HoldEach,
    Velocity,
)
from ..idranges import format_ids
from .protocol import DecodeError, decode

Command = GoTo | FollowPath | Velocity | Hold
TeamCommand = GoToEach | HoldEach
_INT_KEY = re.compile(r"-?\d{1,18}")
_NON_FINITE = re.compile(r"\bNaN\b|\bInfinity\b")

MAX_WAYPOINTS = 2_000
"""Most waypoints one follow_path command may have (the controller may scan all of them in one
step; dataset paths have a few dozen)."""
MAX_TOLERANCE_M = 5.0
"""Largest ``tolerance`` of a go_to or follow_path command, metres (a larger one lets a looping path
skip every waypoint each step; dataset code uses at most 0.2 m)."""
MAX_ERROR_NAME_CHARS = 100
"""Longest error type name accepted in a reply."""
MAX_REPORTED_CHARS = 20_000
"""Longest message or traceback text kept from a reply (the rest is cut)."""

_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlist = _REPR.maxdict = _REPR.maxtuple = 6


def short(value: Any, limit: int = 200) -> str:
    """A short ``repr`` of decoded data, safe for any depth or size (never raises).

    Args:
        value: the value.
        limit: most characters returned.

    Returns:
        The abbreviated repr.

    Example:
        message = f"got {short(value)}"
    """
    try:
        text = _REPR.repr(value)
    except Exception:
        text = f"a {type(value).__name__}"
    return text[:limit]


class ChannelError(ValueError):
    """A reply from the worker does not have the shape the protocol promises: a fault of the worker
    (or of generated code that took it over), never of a unit's return value.

    Args:
        message: what is wrong.
        indices: for a tick, the calls whose entries are malformed (empty: the whole reply).

    Example:
        except ChannelError as exc: kill_and_restart(blame=exc.indices)
    """

    def __init__(self, message: str, indices: tuple[int, ...] = ()) -> None:
        super().__init__(message)
        self.indices = indices


_ERROR_KEYS = frozenset(("error", "message", "line", "traceback"))


def entry_ok(raw: Any) -> bool:
    """Whether one call's entry has the wire shape: ``{"ok": value}`` or ``{"error": str,
    "message": str, "line": int or None, "traceback": str}`` (the value itself is checked later).

    Example:
        assert entry_ok({"ok": True}) and not entry_ok({"ok": 1, "x": 2})
    """
    if type(raw) is not dict:
        return False
    if len(raw) == 1:
        return "ok" in raw
    if raw.keys() != _ERROR_KEYS:
        return False
    error, line = raw["error"], raw["line"]
    return (
        type(error) is str
        and 0 < len(error) <= MAX_ERROR_NAME_CHARS
        and type(raw["message"]) is str
        and type(raw["traceback"]) is str
        and (line is None or type(line) is int)
    )


def check_tick_reply(reply: Any, n: int) -> tuple[list[Any], list[float]]:
    """The entries and the worker's call times of a tick reply for ``n`` calls.

    Args:
        reply: the decoded reply.
        n: how many calls the tick asked for.

    Returns:
        (entries, seconds per call as the worker measured them, each >= 0).

    Raises:
        ChannelError: the reply is not ``{"results": [n entries], "times": [n numbers]}`` (with
            ``indices`` set when only some entries are malformed).

    Example:
        entries, times = check_tick_reply({"results": [{"ok": True}], "times": [1e-5]}, 1)
    """
    if type(reply) is not dict or len(reply) != (3 if "memory" in reply else 2):
        raise ChannelError(f"a tick reply must be {{results, times}}, got {short(reply, 100)}")
    entries, times = reply.get("results"), reply.get("times")
    if type(entries) is not list or type(times) is not list:
        raise ChannelError(f"a tick reply must be {{results, times}}, got {short(reply, 100)}")
    if len(entries) != n or len(times) != n:
        raise ChannelError(f"a tick reply must hold {n} results and times, "
                           f"got {len(entries)} and {len(times)}")  # fmt: skip
    negative = False
    for t in times:
        kind = type(t)
        if kind is not float and kind is not int:
            raise ChannelError(f"call times must be numbers, got {short(t, 60)}")
        negative = negative or t < 0.0
    if negative:
        times = [t if t > 0.0 else 0.0 for t in times]
    bad: list[int] = []
    for i, raw in enumerate(entries):
        if type(raw) is dict and len(raw) == 1 and "ok" in raw:
            continue  # the usual case, without a call
        if not entry_ok(raw):
            bad.append(i)
    if bad:
        raise ChannelError(f"malformed result {short(entries[bad[0]], 100)}", tuple(bad))
    return entries, times


def check_dry_reply(reply: Any) -> Any:
    """The entry of a dry-run reply ``{"result": entry}``.

    Raises:
        ChannelError: any other shape.

    Example:
        entry = check_dry_reply({"result": {"ok": False}})
    """
    if type(reply) is dict and len(reply) == 1 and entry_ok(reply.get("result")):
        return reply["result"]
    raise ChannelError(f"a dry-run reply must be {{result}}, got {short(reply, 100)}")


def check_ok_reply(reply: Any) -> None:
    """Check a plain acknowledgement ``{"ok": true}`` (an unload).

    Raises:
        ChannelError: any other reply.

    Example:
        check_ok_reply({"ok": True})
    """
    if not (type(reply) is dict and len(reply) == 1 and reply.get("ok") is True):
        raise ChannelError(f"expected {{ok: true}}, got {short(reply, 100)}")


def check_tick_memory(reply: dict[str, Any], groups: set[str]) -> dict[str, dict[str, Any]]:
    """The memories a tick reply reports (``"memory": {group: {...}}``, the groups whose memory
    a call of the tick changed), after :func:`check_tick_reply` accepted the reply.

    Args:
        reply: the decoded tick reply.
        groups: the memory groups of the tick's calls (no other group may be reported).

    Raises:
        ChannelError: memory that is not a mapping of the calls' groups to JSON objects.

    Example:
        memory = check_tick_memory({"results": [], "times": [], "memory": {"node1": {}}}, {"node1"})
    """
    memory = reply.get("memory")
    if memory is None:
        return {}
    if type(memory) is not dict:
        raise ChannelError(f"a tick reply's memory must be an object, got {short(memory, 100)}")
    for group, value in memory.items():
        if group not in groups or type(value) is not dict:
            raise ChannelError(f"a tick reply reports memory {short(group, 60)} of no call, or "
                               f"not an object: {short(value, 60)}")  # fmt: skip
    return memory


def check_memory_reply(reply: Any) -> dict[str, Any]:
    """The memory of a memory reply ``{"ok": {...}}``.

    Raises:
        ChannelError: any other shape.

    Example:
        memory = check_memory_reply({"ok": {"n": 1}})
    """
    if type(reply) is dict and len(reply) == 1 and type(reply.get("ok")) is dict:
        return reply["ok"]
    raise ChannelError(f"a memory reply must be {{ok: {{...}}}}, got {short(reply, 100)}")


def check_load_reply(reply: Any) -> list[tuple[int, str]]:
    """The problems of a load reply: empty when the unit was loaded (``{"ok": true}``), else
    (line, reason) pairs from ``{"error": {"problems": [{"line", "reason"}]}}`` or
    ``{"error": {"message": text}}``.

    Raises:
        ChannelError: any other shape.

    Example:
        assert check_load_reply({"ok": True}) == []
    """
    if type(reply) is not dict or len(reply) != 1:
        raise ChannelError(f"a load reply must be {{ok}} or {{error}}, got {short(reply, 100)}")
    if reply.get("ok") is True:
        return []
    error = reply.get("error")
    if type(error) is not dict:
        raise ChannelError(f"a load reply must be {{ok}} or {{error}}, got {short(reply, 100)}")
    problems = error.get("problems")
    if problems is None:
        message = error.get("message")
        if type(message) is not str:
            raise ChannelError(f"a load error needs a message, got {short(error, 100)}")
        return [(0, message[:MAX_REPORTED_CHARS] or "the unit could not be loaded")]
    if type(problems) is not list or not problems:
        raise ChannelError(f"load problems must be a list, got {short(problems, 100)}")
    out = []
    for p in problems[:100]:
        if not (type(p) is dict and type(p.get("reason")) is str
                and (p.get("line") is None or type(p.get("line")) is int)):  # fmt: skip
            raise ChannelError(f"a load problem must be {{line, reason}}, got {short(p, 100)}")
        out.append((int(p.get("line") or 0), p["reason"][:MAX_REPORTED_CHARS]))
    return out


def check_ready_reply(reply: Any) -> dict[str, Any]:
    """The hardening report of the worker's first reply ``{"ready": {...}}``.

    Raises:
        ChannelError: any other shape.

    Example:
        report = check_ready_reply({"ready": {"seccomp": True}})
    """
    if type(reply) is dict and len(reply) == 1 and type(reply.get("ready")) is dict:
        return reply["ready"]
    raise ChannelError(f"the worker's first reply must be {{ready}}, got {short(reply, 300)}")


class ResultError(ValueError):
    """A return value broke the contract; the message says how, in plain words.

    Example:
        except ResultError as exc: reason = str(exc)
    """


class CallResult(NamedTuple):
    """The outcome of one call of a unit.

    Attributes:
        unit_id: the unit.
        status: "ok", "error" (the unit failed now), "disabled" (it failed earlier, not run) or
            "skipped" (not run this tick, no fault: the tick was cut short after worker restarts).
        value: for "ok": the bool of a condition, or the :class:`Commands` of an execute unit
            (``{robot_id: command}``, pydantic commands, and its team commands in ``teams``).
        error: the error type, e.g. "ZeroDivisionError", "Timeout", "bad_return".
        message: what went wrong, in plain words.
        line: the unit's source line where it went wrong, if known.
        traceback: the traceback limited to the unit's own frames.

    Example:
        commands = result.value if result.ok else {}
    """

    unit_id: str
    status: Literal["ok", "error", "disabled", "skipped"]
    value: Any = None
    error: str = ""
    message: str = ""
    line: int | None = None
    traceback: str = ""

    @property
    def ok(self) -> bool:
        """True if the call succeeded."""
        return self.status == "ok"

    def describe(self) -> str:
        """The failure as text for a repair prompt (empty for a success).

        Returns:
            ``line N: Type: message`` and the unit-only traceback.

        Example:
            prompt_part = result.describe()
        """
        if self.ok:
            return ""
        where = f"line {self.line}: " if self.line else ""
        head = f"{where}{self.error}: {self.message}" if self.error else f"{where}{self.message}"
        return f"{head}\n{self.traceback}" if self.traceback else head


@dataclass(frozen=True)
class Fault:
    """A unit that was disabled: why, where and when.

    Attributes:
        unit_id: the unit.
        kind: its kind ("execute", "trigger", "finished", "mission_finished").
        reason: plain-words explanation (gate problems, error message, bad return value).
        line: source line, if known.
        tick: number of the sandbox tick at which it happened (0 = at load).
        error: the error type ("gate", "Timeout", "crash", "bad_return", "KeyError", ...).
        traceback: unit-only traceback text, if any.

    Example:
        log.append({"unit": fault.unit_id, "reason": fault.reason, "tick": fault.tick})
    """

    unit_id: str
    kind: str
    reason: str
    line: int | None
    tick: int
    error: str = ""
    traceback: str = ""


def check_condition(kind: str, value: Any) -> bool:
    """The value of a condition unit, which must be exactly a bool.

    Args:
        kind: the unit kind, for the message.
        value: the decoded wire value.

    Returns:
        The bool.

    Raises:
        ResultError: for anything but ``True``/``False``.

    Example:
        fired = check_condition("trigger", True)
    """
    if type(value) is bool:
        return value
    shown = f"{type(value).__name__} {short(value, 40)}"
    raise ResultError(f"{kind} must return True or False, got {shown}")


class Commands(dict):  # type: ignore[type-arg]
    """The validated result of an execute unit: ``{robot_id: command}`` for the robots commanded
    one by one, plus its team commands (:class:`~lan2cb.behaviors.commands.GoToEach`...) in
    :attr:`teams`, each kept whole (no robot appears twice in all).

    Example:
        for rid, cmd in value.items(): ctrl.set_command(rid, cmd)
        for team in value.teams: ctrl.set_team(team)
    """

    __slots__ = ("teams",)

    def __init__(self, *args: Any, teams: tuple[TeamCommand, ...] = ()) -> None:
        super().__init__(*args)
        self.teams = teams

    def __repr__(self) -> str:
        extra = f", teams={list(self.teams)!r:.200}" if self.teams else ""
        return f"Commands({dict.__repr__(self)}{extra})"


def check_commands(
    pairs: Any,
    allowed: frozenset[int],
    cache: dict[Any, tuple[Any, Any]] | None = None,
) -> Commands:
    """Validate an execute result: ``[[robot_id, command], ...]`` from the worker.

    Args:
        pairs: the decoded wire value: [key, command] pairs, each command its JSON text (a str)
            or, equally accepted, the decoded command dict; the key ``"*"`` marks a team command.
        allowed: the robot ids this unit controls.
        cache: per-unit {robot_id (or ("*", k) for the k-th team command): (wire command,
            validated command)} of the unit's last validated commands (updated in place): a
            command whose text is exactly the text last validated for that robot (or, for a dict,
            equal to it) is the same command object, without being parsed or validated again.
            Everything else is validated in full.

    Returns:
        {robot_id: validated command}, with the team commands in ``teams``.

    Raises:
        ResultError: naming the robot and the problem (unknown or foreign robot id, a command
            that is not valid, NaN or infinite numbers, a command beyond a cap, a robot with two
            commands).

    Example:
        commands = check_commands([[0, '{"type":"hold"}']], frozenset({0}))
    """
    if not isinstance(pairs, list):
        raise ResultError("execute must return a dict {robot_id: command}")
    out = Commands()
    teams: list[TeamCommand] = []
    for pair in pairs:
        if not (isinstance(pair, list) and len(pair) == 2):
            raise ResultError("execute must return a dict {robot_id: command}")
        key, data = pair
        if key == "*":
            slot = ("*", len(teams))
            hit = cache.get(slot) if cache is not None else None
            if hit is not None and type(data) is type(hit[0]) and hit[0] == data:
                teams.append(hit[1])
                continue
            team = _team(_parse_team(data) if type(data) is str else data, allowed)
            teams.append(team)
            if cache is not None:
                cache[slot] = (data, team)
            continue
        rid = _robot_id(key)
        if rid not in allowed:
            raise ResultError(f"robot {rid} is not one of this action's robots {_ids(allowed)}")
        if rid in out:
            raise ResultError(f"robot {rid} got two commands")
        if cache is not None:
            hit = cache.get(rid)
            if hit is not None and type(data) is type(hit[0]) and hit[0] == data:
                out[rid] = hit[1]
                continue
        out[rid] = _command(rid, _parse(rid, data) if type(data) is str else data)
        if cache is not None:
            cache[rid] = (data, out[rid])
    if teams:
        out.teams = tuple(teams)
        if len(teams) > 1 or out:
            _no_overlap(out, teams)
    return out


def _no_overlap(single: dict[int, Command], teams: list[TeamCommand]) -> None:
    """Refuse a robot commanded twice (by two team commands, or by one and its own command)."""
    seen = set(single)
    total = len(seen)
    for team in teams:
        seen.update(team.ids)
        total += len(team.ids)
        if len(seen) != total:
            counted: set[int] = set(single)
            for other in teams:
                for rid in other.ids:
                    if rid in counted:
                        raise ResultError(f"robot {rid} got two commands")
                    counted.add(rid)


def _ids(allowed: frozenset[int]) -> str:
    """The robots of a unit for a message: the list, or ranges (``[0-999, 2000]``) when long."""
    ordered = sorted(allowed)
    if len(ordered) <= 20:
        return str(ordered)
    text = format_ids(ordered, min_run=2)
    return f"[{text[:200]}{'...' if len(text) > 200 else ''}]"


def _parse_team(text: str) -> Any:
    try:
        return decode(text)
    except DecodeError:
        raise ResultError(f"a team command is not valid JSON: {text[:200]!r}") from None


def _team(data: Any, allowed: frozenset[int]) -> TeamCommand:
    """A validated team command whose robots are all the unit's, each once."""
    kind = data.get("type") if isinstance(data, dict) else None
    if kind not in TEAM_TYPES:
        raise ResultError(f"a team command must come from lib.commands (go_to_each, hold_each), "
                          f"got {short(data, 100)}")  # fmt: skip
    ids = data.get("ids")
    if isinstance(ids, list) and len(ids) > len(allowed):
        raise ResultError(f"the {kind} command names {len(ids)} robots; this action has "
                          f"{len(allowed)}")  # fmt: skip
    try:
        team = TEAM_ADAPTER.validate_python(data)
    except pydantic.ValidationError as exc:
        raise ResultError(f"the {kind} command is not valid ({_problems(exc)})") from None
    if not allowed.issuperset(team.ids):
        rid = next(r for r in team.ids if r not in allowed)
        raise ResultError(f"robot {rid} is not one of this action's robots {_ids(allowed)}")
    if len(set(team.ids)) != len(team.ids):
        seen: set[int] = set()
        for rid in team.ids:
            if rid in seen:
                raise ResultError(f"robot {rid} got two commands")
            seen.add(rid)
    if isinstance(team, GoToEach) and team.tolerance > MAX_TOLERANCE_M:
        raise ResultError(f"the go_to_each command has a tolerance of {float(team.tolerance)!r} m; "
                          f"at most {MAX_TOLERANCE_M:g} m is allowed")  # fmt: skip
    return team


def _problems(exc: pydantic.ValidationError) -> str:
    """The first five problems of a command's validation, one short clause each."""
    return "; ".join(
        f"{'.'.join(str(p) for p in e['loc'])[:80] or 'command'}: {e['msg'][:200]}"
        for e in exc.errors(include_url=False, include_input=False)[:5]
    )


def _parse(rid: int, text: str) -> Any:
    try:
        return decode(text)
    except DecodeError as exc:  # the only error decode raises
        if "infinity" in str(exc) or _NON_FINITE.search(text):
            raise ResultError(
                f"the command for robot {rid} contains NaN or infinity: {text[:200]!r}"
            ) from None
        raise ResultError(
            f"the command for robot {rid} is not valid JSON: {text[:200]!r}"
        ) from None


def _robot_id(key: Any) -> int:
    if type(key) is int:
        return key
    if type(key) is str and _INT_KEY.fullmatch(key.strip()):
        return int(key)
    raise ResultError(f"robot ids must be ints, got {type(key).__name__} {short(key, 40)}")


def _command(rid: int, data: Any) -> Command:
    if not isinstance(data, dict):
        raise ResultError(f"the command for robot {rid} must be a lib.commands command")
    waypoints = data.get("waypoints")
    if isinstance(waypoints, list) and len(waypoints) > MAX_WAYPOINTS:  # before the costly parts
        raise ResultError(_too_many(rid, len(waypoints)))
    # (decoded JSON holds no NaN or infinity, and the models refuse them in any other data:
    # no scan of every number here, which cost as much as the validation of a long path)
    try:
        command = COMMAND_ADAPTER.validate_python(data)
    except pydantic.ValidationError as exc:
        raise ResultError(f"the command for robot {rid} is not valid ({_problems(exc)})") from None
    check_caps(rid, command)
    return command


def check_caps(rid: int, command: Command) -> None:
    """Refuse a valid command beyond the caps that bound the host's work per step.

    Args:
        rid: the robot, for the message.
        command: the validated command.

    Raises:
        ResultError: more than :data:`MAX_WAYPOINTS` waypoints, or a tolerance above
            :data:`MAX_TOLERANCE_M` (speeds are already finite and positive).

    Example:
        check_caps(0, GoTo(x=1, y=2))
    """
    if isinstance(command, FollowPath) and len(command.waypoints) > MAX_WAYPOINTS:
        raise ResultError(_too_many(rid, len(command.waypoints)))
    if isinstance(command, GoTo | FollowPath) and command.tolerance > MAX_TOLERANCE_M:
        raise ResultError(f"the command for robot {rid} has a tolerance of {float(command.tolerance)!r} m; "
                          f"at most {MAX_TOLERANCE_M:g} m is allowed")  # fmt: skip


def _too_many(rid: int, count: int) -> str:
    return (f"the command for robot {rid} has {count} waypoints; at most {MAX_WAYPOINTS} are "
            "allowed (use fewer points, farther apart)")  # fmt: skip
