"""Text that is safe to show on a terminal: untrusted text (a unit's exception message, an LLM's
reply, a file name) cannot clear the screen, move the cursor, ring the bell or reorder what is
shown.

:func:`terminal_safe` writes every control character except newline and tab as a visible escape
(``\\x1b``, ``\\x07``, ``\\u202e``, as Python's ``repr`` writes them): C0 and C1 controls, DEL,
bidirectional overrides and isolates, other invisible format characters, line and paragraph
separators and lone surrogates. Everything else, backslashes included, is kept as it is.
"""

from __future__ import annotations

import re
import unicodedata

__all__ = ["terminal_safe"]

_UNSAFE_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Zl", "Zp"})
_KEPT = frozenset("\n\t\u200c\u200d")  # newline, tab; ZWNJ and ZWJ (joined emoji, Indic scripts)
_CANDIDATE = re.compile(r"[^\t\n\x20-\x7e]")  # printable ASCII is always safe


def _escape(match: re.Match[str]) -> str:
    ch = match.group()
    if ch in _KEPT or unicodedata.category(ch) not in _UNSAFE_CATEGORIES:
        return ch
    code = ord(ch)
    if code <= 0xFF:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"


def terminal_safe(text: str) -> str:
    """``text`` with every control character but ``\\n`` and ``\\t`` written as an escape.

    Args:
        text: any text, possibly from untrusted code.

    Returns:
        The text with e.g. ESC as ``\\x1b``, BEL as ``\\x07``, U+202E as ``\\u202e``, U+E0041
        (a tag character) as ``\\U000e0041``; printable text (any script, emoji) unchanged.

    Example:
        terminal_safe("\\x1b[2Jboom\\u202e")  # -> '\\\\x1b[2Jboom\\\\u202e'
    """
    if text.isascii() and text.isprintable():  # the common case: nothing to look at
        return text
    return _CANDIDATE.sub(_escape, text)
