"""Keeping secrets out of messages, logs and exceptions.

API keys reach lan2cb only through environment variables. Before any text that came from a server
(an error message may echo the ``Authorization`` header) or from the environment is put into an
exception, a log record or the session log, it goes through :func:`redact`, which replaces the
known secret values and anything shaped like a bearer token or an OpenAI key with ``[REDACTED]``.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Mapping
from typing import Any

REDACTED = "[REDACTED]"
"""What a secret is replaced with."""

SECRET_NAME_HINTS: tuple[str, ...] = ("KEY", "TOKEN", "SECRET", "PASSWORD", "PASSWD")
"""An environment variable whose name contains one of these holds a secret."""

MIN_SECRET_LENGTH = 8
"""Shorter values are not treated as secrets (redacting "abc" everywhere would garble text)."""

_PATTERNS: tuple[re.Pattern[str], ...] = (
    re.compile(r"(?i)\b(bearer)\s+[A-Za-z0-9._~+/=-]{8,}"),
    re.compile(r"\bsk-[A-Za-z0-9_*-]{6,}"),
)

__all__ = ["REDACTED", "known_secrets", "redact", "redact_data"]


def known_secrets(env: Mapping[str, str] | None = None) -> tuple[str, ...]:
    """The values of the secret-looking environment variables (API keys, tokens, passwords).

    Args:
        env: the environment to read; ``os.environ`` when None.

    Returns:
        The distinct values of at least ``MIN_SECRET_LENGTH`` characters of every variable whose
        name contains ``KEY``, ``TOKEN``, ``SECRET`` or ``PASSWORD``, longest first.

    Example:
        secrets = known_secrets()  # e.g. the value of OPENAI_API_KEY
    """
    source = os.environ if env is None else env
    values = {
        v
        for k, v in source.items()
        if any(h in k.upper() for h in SECRET_NAME_HINTS) and len(v) >= MIN_SECRET_LENGTH
    }
    return tuple(sorted(values, key=len, reverse=True))


def redact(text: str, secrets: Iterable[str] = ()) -> str:
    """``text`` with every secret value, bearer token and ``sk-...`` key replaced by ``[REDACTED]``.

    Args:
        text: any text (an error message, a log line, a reply).
        secrets: exact secret values to remove (values shorter than 8 characters are ignored).

    Returns:
        The redacted text (unchanged when it holds no secret).

    Example:
        safe = redact(str(exc), known_secrets())
    """
    for s in sorted(
        {s for s in secrets if s and len(s) >= MIN_SECRET_LENGTH}, key=len, reverse=True
    ):
        text = text.replace(s, REDACTED)
    text = _PATTERNS[0].sub(lambda m: f"{m.group(1)} {REDACTED}", text)
    return _PATTERNS[1].sub(REDACTED, text)


def redact_data(data: Any, secrets: Iterable[str] = ()) -> Any:
    """A copy of JSON-like ``data`` with :func:`redact` applied to every string in it.

    Args:
        data: nested dicts, lists, tuples, strings and scalars.
        secrets: exact secret values to remove.

    Returns:
        The same structure (tuples become lists) with redacted strings.

    Example:
        record = redact_data(record, known_secrets())
    """
    secrets = tuple(secrets)
    if isinstance(data, str):
        return redact(data, secrets)
    if isinstance(data, dict):
        return {k: redact_data(v, secrets) for k, v in data.items()}
    if isinstance(data, list | tuple):
        return [redact_data(v, secrets) for v in data]
    return data
