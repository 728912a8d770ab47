"""Reading the body of a chat-completions reply: bounded decoding and the shape of every field
lan2cb reads.

:func:`read_body` decodes the body (at most :data:`MAX_BODY_BYTES`; nesting the decoder cannot
take is malformed; an integer of more than 30 digits becomes a :class:`BigNumber`, never a huge
``int``) and checks what lan2cb reads of it: the body an object; ``choices`` a non-empty list;
``choices[0]`` and its ``message`` objects; ``message.content`` text, null or a list of parts
(read as its text parts joined; a list without any is malformed); ``message.refusal`` text or
null (read when there is no content); ``finish_reason`` text of at most 100 characters or null.
Anything else raises :class:`Malformed` with one line naming the field and the value, e.g.
``"the server's reply has choices[0].message = 5, not an object"``. ``usage`` is returned as it
is (the provider checks its counts); other fields (``model``, ``id``, extra junk) are not read.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from typing import Any

__all__ = ["MAX_BODY_BYTES", "BigNumber", "Malformed", "clean", "one_line", "read_body", "shown"]

MAX_BODY_BYTES = 64 * 2**20
"""Largest reply body read, bytes (a larger one is malformed)."""
_MAX_DIGITS = 30
"""Most digits of an integer kept as an ``int`` (a longer one is a :class:`BigNumber`)."""
_MAX_FINISH_CHARS = 100
_SURROGATE = re.compile("[\ud800-\udfff]")


class BigNumber:
    """An integer of a reply body too long to be any count or id (only its length is kept).

    Attributes:
        digits: how many digits it had.
    """

    __slots__ = ("digits",)

    def __init__(self, text: str) -> None:
        self.digits = len(text.lstrip("-"))

    def __repr__(self) -> str:
        return f"a {self.digits}-digit number"


class Malformed(Exception):
    """A reply body lan2cb cannot read; its message is one line: the field and the reason."""


def _int(text: str) -> int | BigNumber:
    return int(text) if len(text) <= _MAX_DIGITS else BigNumber(text)


def _decode(body: Any) -> Any:
    """The decoded JSON of a reply body (bytes or text), bounded; raises :class:`Malformed`."""
    if not isinstance(body, bytes | str):
        raise Malformed(f"malformed response from the server: a {type(body).__name__} body")
    if len(body) > MAX_BODY_BYTES:
        raise Malformed(
            f"malformed response from the server: a body of {len(body):,} bytes "
            f"(more than {MAX_BODY_BYTES:,})"
        )
    try:
        return json.loads(body, parse_int=_int)
    except RecursionError:
        raise Malformed("malformed response from the server: JSON nested too deeply") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError
        raise Malformed(f"malformed response from the server: {one_line(str(exc))}") from None


def _same(text: str) -> str:
    return text


def read_body(
    body: Any, scrub: Callable[[str], str] = _same
) -> tuple[str | None, str | None, str | None, Any]:
    """What lan2cb reads of a chat-completions reply body.

    Args:
        body: the body, bytes (or text).
        scrub: applied to every value shown in a message before it is cut short (the
            provider's redaction, so no part of a key is ever shown).

    Returns:
        ``(content, refusal, finish_reason, usage)``: the text (None when the message has
        none), the refusal (text or None), the finish reason (text or None) and the decoded
        ``usage`` value, unchecked (None when absent).

    Raises:
        Malformed: the body is not JSON, too large or too deep, or a field read is of the
            wrong shape (the message names it).

    Example:
        content, refusal, finish, usage = read_body(b'{"choices": [{"message": {...}}]}')
    """
    data = _decode(body)
    if not isinstance(data, dict):
        raise Malformed(f"the server's reply is {shown(data, scrub)}, not a JSON object")
    choices = data.get("choices")
    if not choices:
        error = data.get("error")
        if isinstance(error, dict):
            error = error.get("message", error)
        said = f" but an error: {one_line(scrub(error)) if isinstance(error, str) else shown(error, scrub)}"
        raise Malformed("the server's reply has no choices" + (said if error else ""))
    if not isinstance(choices, list):
        raise Malformed(_wrong("choices", choices, "a list", scrub))
    choice = _object(choices[0], "choices[0]", scrub)
    message = _object(choice.get("message"), "choices[0].message", scrub)
    finish = choice.get("finish_reason")
    if finish is not None and not (isinstance(finish, str) and len(finish) <= _MAX_FINISH_CHARS):
        raise Malformed(_wrong("choices[0].finish_reason", finish, "a short text or null", scrub))
    content, refusal = message.get("content"), message.get("refusal")
    if isinstance(content, list):
        content, refusal = _join_parts(content, refusal)
        if content is None and not refusal:
            raise Malformed(
                "the server's reply has no text in choices[0].message.content (a list of "
                f"{len(message['content'])} parts)"
            )
    elif content is not None and not isinstance(content, str):
        raise Malformed(
            _wrong("choices[0].message.content", content, "text, a list of parts or null", scrub)
        )
    if content is None and refusal is not None and not isinstance(refusal, str):
        raise Malformed(_wrong("choices[0].message.refusal", refusal, "text or null", scrub))
    return content, refusal, finish, data.get("usage")


def _object(value: Any, where: str, scrub: Callable[[str], str]) -> dict[str, Any]:
    if value is None:
        raise Malformed(f"the server's reply has no {where}")
    if not isinstance(value, dict):
        raise Malformed(_wrong(where, value, "an object", scrub))
    return value


def _wrong(where: str, value: Any, wanted: str, scrub: Callable[[str], str]) -> str:
    return f"the server's reply has {where} = {shown(value, scrub)}, not {wanted}"


def shown(value: Any, scrub: Callable[[str], str] = _same, width: int = 48) -> str:
    """A short, one-line, ASCII picture of a decoded JSON value for a message.

    Args:
        value: the value.
        scrub: applied to the whole JSON text before it is cut (redaction).
        width: most characters shown.

    Returns:
        Its JSON, cut to ``width``; ``"a 400-digit number"`` for a :class:`BigNumber`;
        ``"a list of 12 items"`` for a large list or object.

    Example:
        shown(5)  # "5"; shown("abc")  # '"abc"'
    """
    if isinstance(value, BigNumber):
        return repr(value)
    if isinstance(value, list | dict) and len(value) > 8:
        kind = "a list" if isinstance(value, list) else "an object"
        return f"{kind} of {len(value)} items"
    try:
        text = scrub(json.dumps(value, default=repr))
    except (RecursionError, ValueError, TypeError):
        return "a list" if isinstance(value, list) else "an object"
    return text if len(text) <= width else text[: width - 3] + "..."


def one_line(text: str, width: int = 200) -> str:
    """``text`` on one line (runs of white space made one space), cut to ``width`` characters."""
    text = " ".join(text.split())
    return text if len(text) <= width else text[: width - 3] + "..."


def clean(text: str) -> str:
    """``text`` with every lone surrogate replaced by U+FFFD."""
    return _SURROGATE.sub("\ufffd", text)  # a lone surrogate cannot be written or sent


def _join_parts(parts: list[Any], refusal: Any) -> tuple[str | None, Any]:
    """The text of a content given as a list of parts (strings, or objects with ``type`` and
    ``text``): the ``text`` parts joined (None when there are none), and the refusal (a
    ``refusal`` part's, else ``refusal``); parts of any other shape are skipped."""
    texts: list[str] = []
    for part in parts:
        if isinstance(part, str):
            texts.append(part)
            continue
        if not isinstance(part, dict):
            continue
        kind, text = part.get("type"), part.get("text")
        if kind in ("text", "output_text", None) and isinstance(text, str):
            texts.append(text)
        elif kind == "refusal" and isinstance(part.get("refusal"), str) and not refusal:
            refusal = part.get("refusal")
    return ("".join(texts) if texts else None), refusal
