"""Counts in messages: ``1 robot``, ``2 robots``, ``2 robots and 3 objects``.

Every message of lan2cb that puts a number before a noun goes through :func:`plural`, so that
one of a thing is never "1 robots"; :func:`counts` joins several counts and leaves out those
that are 0 ("the first pose of 2 robots", not "of 2 robots and objects").
"""

from __future__ import annotations

from collections.abc import Iterable


def plural(count: int, noun: str, many: str | None = None) -> str:
    """``count`` and ``noun``, the noun plural unless ``count`` is 1.

    Args:
        count: how many.
        noun: the singular (``"robot"``, ``"shield intervention"``: the last word is made plural).
        many: the plural when it is not the singular plus ``s`` (``es`` after s, x, ch, sh), e.g. ``"entries"``.

    Example:
        plural(1, "obstacle")  # "1 obstacle"
        plural(0, "object")  # "0 objects"
    """
    if count == 1:
        return f"{count} {noun}"
    if many is None:
        head, _, last = noun.rpartition(" ")
        word = last + "es" if last.endswith(("s", "x", "ch", "sh")) else last + "s"
        many = f"{head} {word}" if head else word
    return f"{count} {many}"


def counts(items: Iterable[tuple[int, str]], *, empty: str = "none") -> str:
    """Several counts joined with commas and "and", those of 0 left out (``empty`` if all are).

    Example:
        counts([(2, "robot"), (0, "object")])  # "2 robots"
        counts([(1, "robot"), (3, "object")])  # "1 robot and 3 objects"
    """
    parts = [plural(n, noun) for n, noun in items if n]
    if not parts:
        return empty
    return parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
