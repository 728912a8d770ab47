"""The wire format between the host and the sandbox worker: one JSON object per line, never pickle.

Host -> worker messages carry an ``op``:

- ``init``: ``world`` (``world_to_data``), ``call_budget_s``, ``tick_budget_s``,
  ``setup_budget_s``, ``memory_limit_mb`` (first message).
- ``load``: ``id``, ``kind``, ``source``, ``memory`` (dict to start from), ``skip_gate`` (tests only).
- ``unload``: ``id``.
- ``tick``: ``state`` (the dynamic state) and ``calls`` (unit ids, run in order).
- ``dry``: ``id``, ``state``: run once on a copy of the unit's memory.
- ``memory``: ``id``: the unit's memory.
- ``sync``: answered ``{"ok": true}``; sent after every reply but the first, which it confirms
  (a reply that a unit forged while it ran is followed by the real one, so the next line is not
  this answer).
- ``nodes``: ``points`` ({idx: [[x, y], ...]}): the behavior tree's node points, sent when they
  change (``state.node(idx).points``; the init message carries them, and the memories of node
  groups no unit uses any more, ``kept``, to a restarted worker).

Both sides use orjson when it is installed (the standard library otherwise); messages are strict
JSON: no NaN, no integers beyond 64 bits, no lone surrogates, at most 1024 levels deep
(:func:`decode` refuses anything else with a :class:`DecodeError` and never raises anything else).
Every message carries a ``seq`` (a random number) that its reply repeats. The worker answers every message with exactly one line: ``{"ok": ...}`` or ``{"error": {...}}``;
a tick answers ``{"results": [...], "times": [...]}`` with one entry per call, each ``{"ok":
value}`` or ``{"error": type, "message": text, "line": n or null, "traceback": text}``, and the
CPU seconds each call took as the worker measured them (used by the host only to attribute the time
it measured itself). The host checks every reply's shape (:mod:`.results`) and treats anything
unexpected (undecodable, wrong shape, longer than :data:`MAX_MESSAGE_BYTES`, a second line, a
line while a call is running) as a fault of the worker: it is killed and restarted.

Progress board: a 16-byte shared memory page (a memfd the host passes to the worker) holding
(call sequence number, index of the call running or -1). The worker updates it before every call
with a plain memory store. The host only reads it to know which unit was running when the worker
had to be killed, and to kill a worker whose call makes no progress sooner; it never extends a
deadline (its deadlines are timed on the host alone).
"""

from __future__ import annotations

import json
import struct
from collections.abc import Mapping
from typing import Any

import numpy as np

try:  # orjson is 4-5x faster than the standard library on these small messages
    import orjson
except ImportError:  # pragma: no cover - the standard library fallback
    orjson = None  # type: ignore[assignment]

PROGRESS_FORMAT = "=qq"
"""struct format of the progress board: (sequence number, running call index or -1)."""
PROGRESS_SIZE = struct.calcsize(PROGRESS_FORMAT)

WALL_BACKSTOP = 10.0
"""Time limits count CPU time; a limit of ``d`` CPU seconds also ends after ``WALL_BACKSTOP * d``
wall-clock seconds (the backstop for a call that waits, or is starved of the CPU that long). Used
by both sides: the worker's soft budget and the host's hard deadlines."""

MAX_MESSAGE_BYTES = 64 * 1024 * 1024
"""Longest line either side accepts; a longer one is a protocol error."""

FAST_JSON = orjson is not None
"""True when orjson is used for the wire format (else the standard library's json)."""


def _default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    raise TypeError(f"{type(value).__name__} is not JSON-able")


def _strict_default(value: Any) -> Any:
    if isinstance(value, tuple):  # named tuples such as state.robot(i)
        return list(value)
    if isinstance(value, Mapping):  # read-only dicts such as state.node(i).memory
        return dict(value)
    raise TypeError(f"a {type(value).__name__} is not JSON-able")


if orjson is not None:
    _OPTIONS = orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY

    def _dumps(value: Any, strict: bool) -> bytes:
        default = _strict_default if strict else _default
        return orjson.dumps(value, default=default, option=_OPTIONS)

    _loads = orjson.loads

else:  # pragma: no cover
    _HOST = json.JSONEncoder(separators=(",", ":"), allow_nan=False, default=_default)
    _STRICT = json.JSONEncoder(separators=(",", ":"), allow_nan=False, default=_strict_default)

    def _small_int(text: str) -> int:
        if len(text) > 20:
            raise ValueError("an integer beyond 64 bits")
        value = int(text)
        if not -(2**63) <= value < 2**64:
            raise ValueError("an integer beyond 64 bits")
        return value

    def _no_constant(name: str) -> Any:
        raise ValueError(f"{name} is not JSON")

    def _loads(data: bytes | str) -> Any:
        return json.loads(data, parse_int=_small_int, parse_constant=_no_constant)

    def _dumps(value: Any, strict: bool) -> bytes:
        text = (_STRICT if strict else _HOST).encode(value).encode("utf-8")
        if strict:
            try:  # what the other side could not read back is refused here, as orjson does
                _loads(text)
            except Exception as exc:
                raise TypeError(str(exc)) from None
        return text


def encode(message: Any) -> bytes:
    """One message as a JSON line (numpy values, tuples and sets converted).

    Args:
        message: a JSON-able value (dicts, lists, numbers, strings; numpy arrays allowed).

    Returns:
        UTF-8 bytes ending with a newline.

    Raises:
        TypeError: for values that are not JSON-able.

    Example:
        line = encode({"op": "memory", "id": "visit_1"})
    """
    return _dumps(message, strict=False) + b"\n"


def encode_strict(value: Any) -> bytes:
    """JSON of a value generated code produced: plain data only (named tuples become lists).

    Args:
        value: the value (a unit's return value or memory).

    Returns:
        The JSON bytes (with orjson, NaN and infinity become null).

    Raises:
        TypeError: if something in it is not JSON-able (an int beyond 64 bits, a string with a
            lone surrogate, nesting deeper than 255 levels with orjson).
        ValueError: on circular references or NaN (standard library).

    Example:
        text = encode_strict({"visited": [1, 2]})
    """
    return _dumps(value, strict=True)


_FINITE = json.JSONEncoder(separators=(",", ":"), allow_nan=False, default=_strict_default)


def encode_finite(value: Any) -> bytes:
    """JSON of plain data from generated code, refusing NaN and infinity (standard library, C speed).

    Args:
        value: the value (e.g. a command dict a unit built itself).

    Returns:
        The JSON bytes.

    Raises:
        ValueError: for NaN or infinite numbers, or circular references.
        TypeError: if something in it is not JSON-able (an int beyond 64 bits, a lone surrogate,
            too deep).

    Example:
        data = encode_finite({"type": "hold"})
    """
    if orjson is not None:
        orjson.dumps(value, default=_strict_default)  # refuses what orjson cannot read back
        return _FINITE.encode(value).encode("utf-8")
    text = _FINITE.encode(value).encode("utf-8")  # pragma: no cover
    try:  # pragma: no cover
        _loads(text)
    except Exception as exc:  # pragma: no cover
        raise TypeError(str(exc)) from None
    return text  # pragma: no cover


class DecodeError(ValueError):
    """A message that is not strict JSON (or is too deep, or holds a huge integer).

    Example:
        except DecodeError: treat_as_a_protocol_fault()
    """


def decode(line: bytes | str) -> Any:
    """Parse one JSON line, strictly: no fallback parser, nothing but :class:`DecodeError` raised.

    Args:
        line: the bytes (or text) of one message, newline optional.

    Returns:
        The decoded value (integers within 64 bits, finite floats, valid strings).

    Raises:
        DecodeError: the text is not strict JSON, is nested too deeply or holds something
            out of range (e.g. an integer of thousands of digits).

    Example:
        msg = decode(b'{"ok": true}\\n')
    """
    try:
        return _loads(line)
    except Exception as exc:  # orjson.JSONDecodeError, RecursionError, MemoryError...
        raise DecodeError(f"{type(exc).__name__}: {str(exc)[:200]}") from None


def clean_text(text: str) -> str:
    """``text`` made encodable as UTF-8: lone surrogates become their backslash form.

    Args:
        text: any string (e.g. an error message generated code produced).

    Returns:
        The same string when it is valid, else its ``backslashreplace`` form.

    Example:
        assert clean_text(chr(0xD800)) == "\\\\ud800"
    """
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return text.encode("utf-8", "backslashreplace").decode("utf-8")
    return text


def exception_text(exc: BaseException, limit: int) -> str:
    """An exception's message, encodable (:func:`clean_text`) and at most ``limit`` characters; its
    class name when the message is empty or ``str()`` fails. Never raises.

    Args:
        exc: any exception (generated code may raise anything, with any message).
        limit: the most characters kept.

    Returns:
        The message.

    Example:
        message = exception_text(ValueError(chr(0xD800)), 2000)  # -> "\\ud800"
    """
    try:
        text = str(exc)
    except Exception:
        text = ""
    return clean_text(text or type(exc).__name__)[:limit]


def stamped(data: bytes, seq: int) -> bytes:
    """An encoded JSON object (``b"{...}"``, with or without its newline) with ``"seq": seq`` as
    its first member: how a message, and the reply to it, say which exchange they belong to."""
    head = b'{"seq":' + str(int(seq)).encode()
    return head + (b"" if data[1:2] == b"}" else b",") + data[1:]
