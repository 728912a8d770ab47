"""Keeping secrets out of messages, logs and exceptions.

API keys reach lan2cb only through environment variables. Before any text that came from a server
(an error message may echo the ``Authorization`` header) or from the environment is put into an
exception, a log record or the session log, it goes through :func:`redact`, which replaces the
known secret values and anything shaped like a bearer token or an OpenAI key with ``[REDACTED]``.

A server (or a proxy) may also echo the key inside an otherwise good reply. Every pipeline call
therefore goes through :class:`RedactingProvider`, which redacts the reply text before any stage
parses it, so nothing built from a reply (the tree, the code units, the report) can hold a secret;
and the session log redacts every event it writes (:mod:`lan2cb.runtime.session`).
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Iterable, Mapping
from typing import Any

from ..errors import LLMError
from .base import Provider, Request, Response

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

_SK_HINT = re.compile(r"\bsk-")
"""Where an ``sk-`` key could start (searched only when the text holds ``sk-`` at all)."""
_SK_HINT_JSON = re.compile(r"(?:\b|\\(?:[bfnrt]|u[0-9a-fA-F]{4}))sk-")
"""The same inside JSON text, where the character before the key may be an escape (``\\n``)."""

__all__ = [
    "REDACTED",
    "RedactingProvider",
    "known_secrets",
    "may_hold_secret",
    "redact",
    "redact_data",
    "secret_values",
]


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


def secret_values(*groups: Iterable[Any]) -> tuple[str, ...]:
    """The distinct usable secrets of ``groups``, longest first (what :func:`redact` replaces).

    Args:
        groups: iterables of candidate values; non-strings and values shorter than
            ``MIN_SECRET_LENGTH`` are dropped.

    Returns:
        The values, longest first (so a secret containing another is replaced whole).

    Example:
        secrets = secret_values(known_secrets(), [api_key])
    """
    values = {
        s for group in groups for s in group if isinstance(s, str) and len(s) >= MIN_SECRET_LENGTH
    }
    return tuple(sorted(values, key=lambda s: (-len(s), s)))


def may_hold_secret(text: str, secrets: Iterable[str] = (), *, json_text: bool = False) -> bool:
    """Whether :func:`redact` could change ``text`` (a cheap test: substring scans, and a regex
    search only where ``sk-`` occurs).

    Args:
        text: any text.
        secrets: exact secret values, as they appear in ``text``.
        json_text: ``text`` is JSON, to be redacted string by string once decoded (a key may
            follow an escape such as ``\\n``).

    Returns:
        False when ``text`` certainly holds none of ``secrets``, no bearer token and no ``sk-``
        key; True when it may.

    Example:
        if may_hold_secret(line, secrets):
            line = redact(line, secrets)
    """
    if any(s in text for s in secrets):
        return True
    if "sk-" in text and (_SK_HINT_JSON if json_text else _SK_HINT).search(text) is not None:
        return True
    return "bearer" in text.lower()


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
        The same structure (tuples become lists) with redacted strings, dict keys included.

    Example:
        record = redact_data(record, known_secrets())
    """
    return _redact_data(data, tuple(secrets))


def _redact_data(data: Any, secrets: tuple[str, ...]) -> Any:
    if isinstance(data, str):
        return redact(data, secrets)
    if isinstance(data, dict):
        return {
            (redact(k, secrets) if isinstance(k, str) else k): _redact_data(v, secrets)
            for k, v in data.items()
        }
    if isinstance(data, list | tuple):
        return [_redact_data(v, secrets) for v in data]
    return data


class RedactingProvider:
    """Wraps a provider so that no reply (or error) it returns carries a secret.

    The reply text and finish reason go through :func:`redact` with the secrets of the
    environment (:func:`known_secrets`, read once, here) and the wrapped provider's own key when
    it keeps one (``OpenAICompatProvider`` does); so do the messages of the ``LLMError`` it
    raises. The pipeline wraps every provider in it before any stage sees a reply.

    Attributes:
        inner: the wrapped provider.
        model: the wrapped provider's model label.

    Example:
        llm = MeteredProvider(RedactingProvider(make_provider("openai/gpt-4.1")))
    """

    def __init__(self, inner: Provider, secrets: Iterable[str] | None = None) -> None:
        """Wrap ``inner``.

        Args:
            inner: the provider to call.
            secrets: the secret values to remove; :func:`known_secrets` when None. The wrapped
                provider's own key is added either way.

        Example:
            provider = RedactingProvider(provider, secrets=["my-s3cret-value"])
        """
        self.inner = inner
        self.model = inner.model
        own = getattr(inner, "_secrets", ())
        self._secrets = secret_values(
            known_secrets() if secrets is None else secrets,
            own if isinstance(own, list | tuple) else (),
        )

    def __repr__(self) -> str:
        return f"RedactingProvider({self.inner!r})"

    def complete(self, request: Request) -> Response:
        """Call the wrapped provider and return its response with every secret redacted.

        Args:
            request: the request.

        Returns:
            The response; the same object when it held no secret.

        Raises:
            LLMError: the wrapped provider's error, its message redacted.

        Example:
            text = RedactingProvider(provider).complete(request).text  # never holds the key
        """
        try:
            response = self.inner.complete(request)
        except LLMError as exc:
            message = str(exc)
            safe = redact(message, self._secrets)
            if safe != message:
                exc.args = (safe,)
            raise
        changes: dict[str, Any] = {}
        if isinstance(response.text, str) and may_hold_secret(response.text, self._secrets):
            changes["text"] = redact(response.text, self._secrets)
        finish = response.finish_reason
        if isinstance(finish, str) and may_hold_secret(finish, self._secrets):
            changes["finish_reason"] = redact(finish, self._secrets)
        return dataclasses.replace(response, **changes) if changes else response
