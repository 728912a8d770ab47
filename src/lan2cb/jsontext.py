"""JSON objects inside LLM text: fenced blocks, prose around the object, precise errors; and the
pieces every reply model shares: integer ids (:func:`integer_id`) and readable problems of a pydantic
error (:func:`reply_problems`)."""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from typing import Any

import pydantic
from pydantic_core import PydanticCustomError

from .errors import Problem, ValidationError
from .world.io import problems_from_pydantic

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
            value = json.loads(text[s:end]) if end is not None else None
        except (json.JSONDecodeError, RecursionError):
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
                value = json.loads(text[s:e])
            except json.JSONDecodeError as err:
                problem, size = json_error(text, s, err), e - s
            except RecursionError:
                problem, size = Problem("", "the JSON is nested too deeply"), e - s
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

_DIGITS = re.compile(r"\s*-?\d+\s*")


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
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    if isinstance(value, str) and _DIGITS.fullmatch(value):
        return int(value)
    raise PydanticCustomError(ID_ERROR, "{reason}", {"reason": f"{message}, got {shown(value)}"})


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
