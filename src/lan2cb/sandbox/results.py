"""Host-side checks of what units return, and the records the sandbox reports.

Conditions (``trigger``, ``finished``, ``mission_finished``) must return exactly ``bool``: on the
wire JSON ``true``/``false``; an int, None or anything else is a fault. ``execute`` returns
``{robot_id: command}``: robot ids are ints (or strings holding ints, as JSON object keys are),
only the unit's own robots, and every command validates against
:data:`lan2cb.behaviors.commands.COMMAND_ADAPTER` with finite numbers.

On the wire an execute result is ``[[robot_id, command], ...]`` where each command is its JSON text
as a JSON string, so that the host can recognise a command unchanged since the unit's last call by
exactly equal text, without parsing it again (generated code returns the same long path every
step). Only text that was validated for the same unit and robot is recognised this way; any other
text is parsed and validated in full.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import pydantic

from ..behaviors.commands import COMMAND_ADAPTER, FollowPath, GoTo, Hold, Velocity
from .protocol import decode, finite_json

Command = GoTo | FollowPath | Velocity | Hold
_INT_KEY = re.compile(r"-?\d{1,18}")


class ResultError(ValueError):
    """A return value broke the contract; the message says how, in plain words.

    Example:
        except ResultError as exc: reason = str(exc)
    """


class CallResult(NamedTuple):
    """The outcome of one call of a unit.

    Attributes:
        unit_id: the unit.
        status: "ok", "error" (the unit failed now) or "disabled" (it failed earlier, not run).
        value: for "ok": the bool of a condition, or ``{robot_id: command}`` (pydantic commands)
            of an execute unit.
        error: the error type, e.g. "ZeroDivisionError", "Timeout", "bad_return".
        message: what went wrong, in plain words.
        line: the unit's source line where it went wrong, if known.
        traceback: the traceback limited to the unit's own frames.

    Example:
        commands = result.value if result.ok else {}
    """

    unit_id: str
    status: Literal["ok", "error", "disabled"]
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
    shown = f"{type(value).__name__} {value!r:.40}"
    raise ResultError(f"{kind} must return True or False, got {shown}")


def check_commands(
    pairs: Any,
    allowed: frozenset[int],
    cache: dict[int, tuple[Any, Command]] | None = None,
) -> dict[int, Command]:
    """Validate an execute result: ``[[robot_id, command], ...]`` from the worker.

    Args:
        pairs: the decoded wire value: [key, command] pairs, each command its JSON text (a str)
            or, equally accepted, the decoded command dict.
        allowed: the robot ids this unit controls.
        cache: per-unit {robot_id: (wire command, validated command)} of the unit's last
            validated commands (updated in place): a command whose text is exactly the text last
            validated for that robot (or, for a dict, equal to it) is the same command object,
            without being parsed or validated again. Everything else is validated in full.

    Returns:
        {robot_id: validated command}.

    Raises:
        ResultError: naming the robot and the problem (unknown or foreign robot id, a command
            that is not valid, NaN or infinite numbers).

    Example:
        commands = check_commands([[0, '{"type":"hold"}']], frozenset({0}))
    """
    if not isinstance(pairs, list):
        raise ResultError("execute must return a dict {robot_id: command}")
    out: dict[int, Command] = {}
    for pair in pairs:
        if not (isinstance(pair, list) and len(pair) == 2):
            raise ResultError("execute must return a dict {robot_id: command}")
        key, data = pair
        rid = _robot_id(key)
        if rid not in allowed:
            raise ResultError(f"robot {rid} is not one of this action's robots {sorted(allowed)}")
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
    return out


def _parse(rid: int, text: str) -> Any:
    try:
        return decode(text)
    except (ValueError, RecursionError):
        raise ResultError(f"the command for robot {rid} is not valid JSON: {text!r:.200}") from None


def _robot_id(key: Any) -> int:
    if type(key) is int:
        return key
    if type(key) is str and _INT_KEY.fullmatch(key.strip()):
        return int(key)
    raise ResultError(f"robot ids must be ints, got {type(key).__name__} {key!r:.40}")


def _command(rid: int, data: Any) -> Command:
    if not isinstance(data, dict):
        raise ResultError(f"the command for robot {rid} must be a lib.commands command")
    if not finite_json(data):
        raise ResultError(f"the command for robot {rid} contains NaN or infinity: {data!r:.200}")
    try:
        return COMMAND_ADAPTER.validate_python(data)
    except pydantic.ValidationError as exc:
        problems = "; ".join(
            f"{'.'.join(str(p) for p in e['loc']) or 'command'}: {e['msg']}"
            for e in exc.errors(include_url=False)[:5]
        )
        raise ResultError(f"the command for robot {rid} is not valid ({problems})") from None
