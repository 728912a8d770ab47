"""Reading input files with errors a user can act on (file, reason), never a traceback."""

from __future__ import annotations

from pathlib import Path

from .errors import Problem, ValidationError


def read_text(path: str | Path) -> str:
    """The UTF-8 text of ``path``; a missing or unreadable file is a :class:`ValidationError`."""
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ValidationError([Problem("", "file not found", str(p))]) from None
    except (IsADirectoryError, PermissionError, UnicodeDecodeError) as exc:
        raise ValidationError([Problem("", f"cannot read: {exc}", str(p))]) from None
