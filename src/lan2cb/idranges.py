"""Id ranges: ``"0-999"`` or ``"0-9, 12, 20-29"`` for long lists of robot (or object, region) ids.

Prompts and replies name teams of hundreds of robots; spelling out every id costs thousands of
tokens and invites mistakes. Every reply format accepts, wherever a list of ids goes, either the
list (ids may be integers or digit strings, as elsewhere), a range text, or a list mixing ids and
range texts; prompts render long lists as range texts (:func:`format_ids`).

Example:
    parse_ids("0-3, 7")  # -> [0, 1, 2, 3, 7]
    format_ids([0, 1, 2, 3, 7])  # -> "0-3, 7"
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from typing import Any

__all__ = ["MAX_RANGE_IDS", "IdRangeError", "format_ids", "parse_ids"]

MAX_RANGE_IDS = 100_000
"""Most ids one range text may stand for (``"0-99999999"`` is refused, not expanded)."""
MAX_ID_DIGITS = 10
"""Most digits of an id in a range text (ids are at most 10^9)."""
_PART = re.compile(r"\s*(\d+)\s*(?:(?:-|–|\.\.)\s*(\d+)\s*)?")


class IdRangeError(ValueError):
    """A text that is not an id range, or one that stands for too many ids (a ``ValueError``)."""


def _parse_text(text: str) -> list[int]:
    ids: list[int] = []
    parts = text.split(",")
    if not text.strip():
        raise IdRangeError("an empty id range text")
    for part in parts:
        m = _PART.fullmatch(part)
        if m is None:
            raise IdRangeError(
                f'{text!r} is not an id range: write ids and ranges like "0-9, 12, 20-29"'
            )
        long = next((g for g in m.groups() if g is not None and len(g) > MAX_ID_DIGITS), None)
        if long is not None:
            raise IdRangeError(f"{long[:12]}... in an id range is not an id (ids have at most "
                               f"{MAX_ID_DIGITS} digits)")  # fmt: skip
        lo = int(m.group(1))
        hi = int(m.group(2)) if m.group(2) is not None else lo
        if hi < lo:
            raise IdRangeError(f"{part.strip()!r} in {text!r} runs backwards (write {hi}-{lo})")
        if hi - lo + 1 + len(ids) > MAX_RANGE_IDS:
            raise IdRangeError(f"{text!r} stands for more than {MAX_RANGE_IDS} ids")
        ids.extend(range(lo, hi + 1))
    return ids


def parse_ids(value: Any) -> list[int] | None:
    """The ids a range text, or a list mixing ids and range texts, stands for (duplicates kept, in
    order; other items of a list kept as they are); None when ``value`` holds no range text (the
    caller validates it as a plain list).

    Raises:
        IdRangeError: a text that is not a range (the message shows the accepted form), or ranges
            standing for more than :data:`MAX_RANGE_IDS` ids in all.
    """
    if isinstance(value, str):
        return None if value.strip().isdigit() else _parse_text(value)
    if isinstance(value, list) and any(
        isinstance(v, str) and not v.strip().isdigit() for v in value
    ):
        out: list[Any] = []
        for v in value:  # one text at a time, so many long ranges stop at the limit
            if isinstance(v, str) and not v.strip().isdigit():
                out.extend(_parse_text(v))
                if len(out) > MAX_RANGE_IDS:
                    raise IdRangeError(f"the ranges stand for more than {MAX_RANGE_IDS} ids")
            else:
                out.append(v)
        return out
    return None


def format_ids(ids: Iterable[int], *, min_run: int = 3, dash: str = "-") -> str:
    """Ids as a compact text: runs of ``min_run`` or more consecutive ids as ``a-b`` (``dash``
    between them), in the given order (``[0, 1, 2, 3, 7]`` -> ``"0-3, 7"``; ``[]`` -> ``""``)."""
    items = list(ids)
    parts: list[str] = []
    i = 0
    while i < len(items):
        j = i
        while j + 1 < len(items) and items[j + 1] == items[j] + 1:
            j += 1
        if j - i + 1 >= min_run:
            parts.append(f"{items[i]}{dash}{items[j]}")
        else:
            parts.extend(str(x) for x in items[i : j + 1])
        i = j + 1
    return ", ".join(parts)
