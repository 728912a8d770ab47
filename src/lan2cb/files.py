"""Reading input files with errors a user can act on (file, reason), never a traceback."""

from __future__ import annotations

from pathlib import Path

from .errors import Problem, ValidationError

MAX_TEXT_BYTES = 16 * 2**20
"""Largest text file read whole (a mission text, a plan's bt.json): 16 MB."""


def read_text(path: str | Path, limit: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of ``path`` (a byte order mark dropped); a missing, unreadable, non-UTF-8
    or over-long file (more than ``limit`` bytes) is a :class:`ValidationError` of one line."""
    p = Path(path)
    try:
        with p.open("rb") as f:
            data = f.read(limit + 1)
    except FileNotFoundError:
        raise ValidationError([Problem("", "file not found", str(p))]) from None
    except IsADirectoryError:
        raise ValidationError(
            [Problem("", "cannot read: is a folder, not a file", str(p))]
        ) from None
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ValidationError([Problem("", f"cannot read: {reason}", str(p))]) from None
    if len(data) > limit:
        raise ValidationError([Problem("", f"larger than {limit:,} bytes (the limit)", str(p))])
    try:
        return data.removeprefix(b"\xef\xbb\xbf").decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        byte = data[exc.start : exc.start + 1].hex()
        raise ValidationError(
            [Problem(f"line {line}", f"not UTF-8 text (byte 0x{byte})", str(p))]
        ) from None
