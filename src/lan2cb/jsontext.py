"""JSON objects inside LLM text: fenced blocks, prose around the object, precise errors; and the
pieces every reply model shares: integer ids (:func:`integer_id`) and readable problems of a pydantic
error (:func:`reply_problems`).

Every JSON value a model sends is decoded by :func:`decode_bounded`, which refuses, as one
readable problem and never as an exception, what no reply schema needs: a reply over
:data:`MAX_REPLY_CHARS`, nesting deeper than :data:`MAX_DEPTH`, an integer of more than
:data:`MAX_INT_DIGITS` digits, a number that is not finite, a string over
:data:`MAX_STRING_CHARS`. Ids and node idx must also lie within 0.. :data:`MAX_ID`
(:func:`integer_id`). Secrets are redacted from every decoded string (a key the server wrote
JSON-escaped is in clear only once decoded)."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from typing import Any

import pydantic
from pydantic_core import PydanticCustomError

from .errors import Problem, ValidationError
from .llm.redact import known_secrets, redact_data
from .world.io import problems_from_pydantic

MAX_REPLY_CHARS = 2_000_000
"""Longest model reply searched for JSON, characters."""
MAX_DEPTH = 100
"""Deepest nesting of arrays and objects in a model's JSON (a tree of 300 nodes needs far less)."""
MAX_INT_DIGITS = 18
"""Most digits of an integer in a model's JSON."""
MAX_STRING_CHARS = 200_000
"""Longest string (or object key) in a model's JSON, characters."""
MAX_ID = 10**9
"""Largest id or node idx a reply may name (the smallest is 0)."""


class _Refused(Exception):
    """A value :func:`decode_bounded` refuses (its message is the reason)."""


def _bounded_int(text: str) -> int:
    digits = len(text) - (text[0] == "-")
    if digits > MAX_INT_DIGITS:
        raise _Refused(f"a number of {digits} digits ({text[:12]}...): numbers in a reply have at "
                       f"most {MAX_INT_DIGITS} digits")  # fmt: skip
    return int(text)


def _finite_float(text: str) -> float:
    value = float(text)
    if value - value != 0.0:
        raise _Refused(f"the number {text[:24]} is too large (not a finite number)")
    return value


def _constant(name: str) -> Any:
    raise _Refused(f"{name} is not a JSON number")


def _check_shape(value: Any) -> None:
    """Refuse nesting deeper than MAX_DEPTH and strings longer than MAX_STRING_CHARS."""
    stack = [(value, 1)]
    while stack:
        item, depth = stack.pop()
        if isinstance(item, str):
            if len(item) > MAX_STRING_CHARS:
                raise _Refused(f"a string of {len(item)} characters (at most {MAX_STRING_CHARS})")
            continue
        if not isinstance(item, dict | list):
            continue
        if depth > MAX_DEPTH:
            raise _Refused(f"the JSON is nested more than {MAX_DEPTH} levels deep")
        if isinstance(item, dict):
            stack.extend((k, depth) for k in item)
            stack.extend((v, depth + 1) for v in item.values())
        else:
            stack.extend((v, depth + 1) for v in item)


def decode_bounded(text: str) -> Any:
    """A JSON value of a model's reply, within the limits of this module, secrets redacted.

    Args:
        text: the JSON text.

    Returns:
        The value (its strings redacted of the known secrets).

    Raises:
        json.JSONDecodeError: the text is not JSON.
        ValidationError: a value beyond the limits (one problem naming it), or nesting too deep
            for the decoder.

    Example:
        decode_bounded('{"idx": 1}')  # -> {"idx": 1}
    """
    try:
        value = json.loads(text, parse_int=_bounded_int, parse_float=_finite_float,
                           parse_constant=_constant)  # fmt: skip
        _check_shape(value)
    except _Refused as exc:
        raise ValidationError([Problem("", str(exc))]) from None
    except RecursionError:
        raise ValidationError(
            [Problem("", f"the JSON is nested more than {MAX_DEPTH} levels deep")]
        ) from None
    return redact_data(value, known_secrets())


_FENCE = re.compile(r"```[ \t]*([A-Za-z0-9_-]*)[ \t]*\r?\n(.*?)(?:```|\Z)", re.DOTALL)


def _line_col(text: str, pos: int) -> tuple[int, int]:
    """1-based (line, column) of offset ``pos`` in ``text``."""
    line = text.count("\n", 0, pos) + 1
    col = pos - (text.rfind("\n", 0, pos) + 1) + 1
    return line, col


def _excerpt(text: str, pos: int, width: int = 24) -> str:
    """A short one-line piece of ``text`` around ``pos``."""
    piece = text[max(0, pos - width) : pos + width]
    return " ".join(piece.split())


def _balanced_end(text: str, start: int, stop: int) -> int | None:
    """Offset just past the bracket closing the one at ``start`` (searching up to ``stop``).

    Brackets inside JSON strings (with backslash escapes) are ignored. None if it is never closed.
    """
    opener = text[start]
    closer = "}" if opener == "{" else "]"
    depth = 0
    in_string = False
    escaped = False
    for i in range(start, stop):
        ch = text[i]
        if in_string:
            if escaped:
                escaped = False
            elif ch == "\\":
                escaped = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch == opener:
            depth += 1
        elif ch == closer:
            depth -= 1
            if depth == 0:
                return i + 1
    return None


def json_error(text: str, offset: int, err: json.JSONDecodeError) -> Problem:
    """A JSON syntax error as a Problem naming the line and column in ``text``."""
    line, col = _line_col(text, offset + err.pos)
    near = _excerpt(text, offset + err.pos)
    return Problem(f"line {line}, column {col}", f"invalid JSON: {err.msg}, near {near!r}")


def _spans(text: str, opener: str, lo: int, hi: int) -> list[tuple[int, int | None]]:
    """Top-level ``opener`` spans of ``text[lo:hi]`` as (start, end); end None if never closed."""
    spans: list[tuple[int, int | None]] = []
    i = text.find(opener, lo, hi)
    while i != -1:
        end = _balanced_end(text, i, hi)
        spans.append((i, end))
        if end is None:
            break
        i = text.find(opener, end, hi)
    return spans


def _not_in_array(text: str, lo: int, pos: int, what: str) -> Problem | None:
    """A problem if the object at ``pos`` is an element of a JSON array that starts before it."""
    for s, e in _spans(text, "[", lo, pos):
        if e is not None:
            continue
        end = _balanced_end(text, s, len(text))
        try:
            value = decode_bounded(text[s:end]) if end is not None else None
        except (json.JSONDecodeError, ValidationError):
            value = None
        if isinstance(value, list):
            return Problem("", f"expected one JSON object ({what}), got a JSON array")
    return None


def _first_object(
    text: str, lo: int, hi: int, prefer: Callable[[dict[str, Any]], bool], what: str
) -> dict[str, Any] | Problem | None:
    """The first top-level object in ``text[lo:hi]`` that parses as JSON and that ``prefer``
    accepts (else the first that parses at all).

    If none parses, the problem of the largest candidate (most likely the intended tree); None when
    there is no ``{`` at all. Line and column numbers are relative to the whole ``text``.
    """
    best: tuple[int, Problem] | None = None
    first: tuple[dict[str, Any], int] | None = None
    for s, e in _spans(text, "{", lo, hi):
        if e is None:
            line, col = _line_col(text, s)
            reason = "the JSON object opened here is never closed (is the response truncated?)"
            problem, size = Problem(f"line {line}, column {col}", reason), hi - s
        else:
            try:
                value = decode_bounded(text[s:e])
            except json.JSONDecodeError as err:
                problem, size = json_error(text, s, err), e - s
            except ValidationError as err:
                line, col = _line_col(text, s)
                reason = err.problems[0].reason
                problem, size = Problem(f"line {line}, column {col}", reason), e - s
            else:
                if isinstance(value, dict):
                    if prefer(value):
                        return _not_in_array(text, lo, s, what) or value
                    first = first or (value, s)
                continue
        if best is None or size > best[0]:
            best = (size, problem)
    if first is not None:
        return _not_in_array(text, lo, first[1], what) or first[0]
    return None if best is None else best[1]


def extract_object(
    text: str,
    prefer: Callable[[dict[str, Any]], bool] = lambda _value: True,
    what: str = "the answer",
) -> dict[str, Any]:
    """The JSON object an LLM response carries.

    A ```json fenced block is tried first, then other fences, then the whole text; in each, the
    first top-level object that parses and that ``prefer`` accepts wins (else the first that
    parses). Braces inside JSON strings are handled.

    Args:
        text: the response text.
        prefer: which parsed objects look like the expected answer.
        what: what the object is, for messages ("the root node").

    Returns:
        The parsed object.

    Raises:
        ValidationError: no object, an array instead of an object, or invalid JSON (with line,
            column and a short excerpt of ``text``).
    """
    if len(text) > MAX_REPLY_CHARS:
        raise ValidationError([Problem("", f"the response is {len(text)} characters long, more "
                                           f"than the {MAX_REPLY_CHARS} searched for an answer")])  # fmt: skip
    fences = list(_FENCE.finditer(text))
    fences.sort(key=lambda m: m.group(1).lower() != "json")
    regions = [(m.start(2), m.end(2)) for m in fences] + [(0, len(text))]
    for lo, hi in regions:
        found = _first_object(text, lo, hi, prefer, what)
        if isinstance(found, dict):
            return found
        if isinstance(found, Problem):
            raise ValidationError([found])
    raise ValidationError([Problem("", "no JSON object found in the response")])


# ---------------------------------------------------------------- ids and problems of replies

ID_ERROR = "lan2cb_id"
"""The pydantic error type of a value that is not an id (its message is shown verbatim)."""

VERBATIM_ERRORS: frozenset[str] = frozenset({ID_ERROR, "lan2cb_reply"})
"""Pydantic error types whose message already names the offending value."""

_DIGITS = re.compile(rf"\s*-?\d{{1,{MAX_INT_DIGITS}}}\s*")


def shown(value: Any, width: int = 60) -> str:
    """``value`` as short JSON text for a message (``true``, ``[1, 2]``, ``{"id": 1}``).

    Args:
        value: any parsed JSON value.
        width: longest text returned, characters (longer text ends with ``...``).

    Returns:
        The JSON text, cut to ``width``.

    Example:
        shown({"id": 1})  # -> '{"id": 1}'
    """
    try:
        text = json.dumps(value, default=str, ensure_ascii=False)
    except (TypeError, ValueError, RecursionError):
        text = repr(value)
    return text if len(text) <= width else text[: width - 3] + "..."


def reply_error(reason: str) -> PydanticCustomError:
    """A pydantic error whose message is ``reason`` as is (braces in it are not a template).

    Args:
        reason: the complete message, naming the offending value if useful.

    Returns:
        The error, to raise from a validator.

    Example:
        raise reply_error("must be a list of task ids, got 1")
    """
    return PydanticCustomError("lan2cb_reply", "{reason}", {"reason": reason})


def integer_id(value: Any, message: str = "must be an integer id") -> int:
    """``value`` as an integer id, with the one leniency the planner allows.

    Accepted: a JSON integer, or a string of decimal digits (``"2"``: LLMs sometimes quote
    numbers, and JSON object keys are always strings). Rejected: booleans (``true`` is not 1),
    floats (even ``2.0``), ``null``, lists and objects.

    Args:
        value: the parsed JSON value.
        message: the start of the message when it is rejected ("task ids must be integers").

    Returns:
        The id.

    Raises:
        PydanticCustomError: ``"<message>, got <value as JSON>"`` (type :data:`ID_ERROR`), for
            use in pydantic validators.

    Example:
        integer_id("3")  # -> 3 ; integer_id(True) raises "must be an integer id, got true"
    """
    number: int | None = None
    if isinstance(value, int) and not isinstance(value, bool):
        number = value
    elif isinstance(value, str) and _DIGITS.fullmatch(value):
        number = int(value)
    if number is not None and 0 <= number <= MAX_ID:
        return number
    why = f"{message}, got {shown(value)}"
    if number is not None or (isinstance(value, str) and value.strip().lstrip("-").isdigit()):
        why += f" (ids and node idx are whole numbers from 0 to {MAX_ID:,})"
    raise PydanticCustomError(ID_ERROR, "{reason}", {"reason": why})


def reply_problems(err: pydantic.ValidationError, prefix: str = "") -> list[Problem]:
    """Problems of a pydantic error on a reply: as :func:`~lan2cb.world.io.problems_from_pydantic`,
    but the messages of lan2cb's own validators (which already show the value) are kept as is.

    Args:
        err: the pydantic error.
        prefix: a field path put before every path.

    Returns:
        One problem per error, each naming the field path and the reason.

    Example:
        except pydantic.ValidationError as err: raise ValidationError(reply_problems(err))
    """
    problems = problems_from_pydantic(err, prefix)
    details = err.errors(include_url=False)
    if len(details) != len(problems):  # not one problem per error: keep them as they are
        return problems
    return [
        Problem(p.path, d["msg"], p.file) if d["type"] in VERBATIM_ERRORS else p
        for d, p in zip(details, problems, strict=True)
    ]
