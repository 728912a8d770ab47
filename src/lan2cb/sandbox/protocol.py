"""The wire format between the host and the sandbox worker: one JSON object per line, never pickle.

Host -> worker messages carry an ``op``:

- ``init``: ``world`` (``world_to_data``), ``call_budget_s``, ``memory_limit_mb`` (first message).
- ``load``: ``id``, ``kind``, ``source``, ``memory`` (dict to start from), ``skip_gate`` (tests only).
- ``unload``: ``id``.
- ``tick``: ``state`` (the dynamic state) and ``calls`` (unit ids, run in order).
- ``dry``: ``id``, ``state``: run once on a copy of the unit's memory.
- ``memory``: ``id``: the unit's memory.

Both sides use orjson when it is installed (the standard library otherwise); messages are strict
JSON (the worker refuses NaN in values generated code returns). The worker answers every message
with one line: ``{"ok": ...}`` or ``{"error": {...}}``; a tick
answers ``{"results": [...]}`` with one entry per call, each ``{"ok": value}`` or ``{"error": type,
"message": text, "line": n, "traceback": text}``.

Progress board: a 16-byte shared memory page (a memfd the host passes to the worker) holding
(call sequence number, index of the call running or -1). The worker updates it before every call
with a plain memory store; the host reads it to enforce its hard deadline and to know which unit
was running when the worker had to be killed.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any

import numpy as np

try:  # orjson is 4-5x faster than the standard library on these small messages
    import orjson
except ImportError:  # pragma: no cover - the standard library fallback
    orjson = None  # type: ignore[assignment]

PROGRESS_FORMAT = "=qq"
"""struct format of the progress board: (sequence number, running call index or -1)."""
PROGRESS_SIZE = struct.calcsize(PROGRESS_FORMAT)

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
    raise TypeError(f"a {type(value).__name__} is not JSON-able")


if orjson is not None:
    _OPTIONS = orjson.OPT_NON_STR_KEYS | orjson.OPT_SERIALIZE_NUMPY

    def _dumps(value: Any, strict: bool) -> bytes:
        default = _strict_default if strict else _default
        return orjson.dumps(value, default=default, option=_OPTIONS)

    def _loads(data: bytes | str) -> Any:
        try:
            return orjson.loads(data)
        except orjson.JSONDecodeError:  # e.g. integers beyond 64 bits: the slow, lenient parser
            return json.loads(data)

else:  # pragma: no cover
    _HOST = json.JSONEncoder(separators=(",", ":"), allow_nan=False, default=_default)
    _STRICT = json.JSONEncoder(separators=(",", ":"), allow_nan=False, default=_strict_default)

    def _dumps(value: Any, strict: bool) -> bytes:
        return (_STRICT if strict else _HOST).encode(value).encode("utf-8")

    def _loads(data: bytes | str) -> Any:
        return json.loads(data)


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
        TypeError: if something in it is not JSON-able (or an int beyond 64 bits, with orjson).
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
        TypeError: if something in it is not JSON-able (or an int beyond 64 bits, with orjson).

    Example:
        data = encode_finite({"type": "hold"})
    """
    if orjson is not None:
        orjson.dumps(value, default=_strict_default)  # refuses what orjson cannot read back
    return _FINITE.encode(value).encode("utf-8")


def decode(line: bytes | str) -> Any:
    """Parse one JSON line.

    Args:
        line: the bytes (or text) of one message, newline optional.

    Returns:
        The decoded value.

    Example:
        msg = decode(b'{"ok": true}\\n')
    """
    return _loads(line)


def finite_json(value: Any) -> bool:
    """True if every number inside ``value`` is finite (no NaN or infinity).

    Args:
        value: decoded JSON data.

    Returns:
        Whether all floats are finite.

    Example:
        assert not finite_json({"x": float("nan")})
    """
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, float):
            if not math.isfinite(v):
                return False
        elif isinstance(v, dict):
            stack.extend(v.values())
        elif isinstance(v, list):
            stack.extend(v)
    return True
