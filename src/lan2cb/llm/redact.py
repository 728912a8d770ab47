"""Keeping secrets out of messages, logs and exceptions.

API keys reach lan2cb only through environment variables. Before any text that came from a server
(an error message may echo the ``Authorization`` header) or from the environment is put into an
exception, a log record or the session log, it goes through :func:`redact`, which replaces the
known secret values and anything shaped like a bearer token or an OpenAI key with ``[REDACTED]``.

A known secret is found in clear and in escaped forms, character by character and in any mixture
(:func:`secret_pattern`): JSON and Python ``\\u0073`` / ``\\x73`` / ``\\U00000073`` / octal
``\\163`` / ``\\N{LATIN SMALL LETTER S}`` / JavaScript ``\\u{73}`` (with doubled backslashes
too, and ``\\"``-style escaped punctuation), URL ``%73`` (either hex case; ``%2573`` too; UTF-8
bytes for other characters), HTML ``&#115;`` / ``&#x73;`` (and ``&amp;``-style names). Not found:
a secret split by anything else (a line break, ``"sk-" + "..."`` in source code), base64 or other
encodings, a changed case. Shape-based matches (``Bearer ...``, ``sk-...``) are found in clear
only.

A server (or a proxy) may also echo the key inside an otherwise good reply. Every pipeline call
therefore goes through :class:`RedactingProvider`, which redacts the reply text before any stage
parses it, so nothing built from a reply (the tree, the code units, the report) can hold a secret;
the session log redacts every event it writes (:mod:`lan2cb.runtime.session`), and every other
writer of a run (``result.json``, ``report.html``, the plan files, the MCAP export, the console)
redacts what it writes, which also catches a key a code unit joins at run time.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import re
import unicodedata
from collections.abc import Iterable, Mapping
from types import MappingProxyType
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

_ESCAPE_HINTS = ("\\", "%", "&")
"""Every escaped form of a character starts with one of these: text holding none of them can
hold a secret only in clear (found by a substring scan)."""

_HTML_NAMES = MappingProxyType({"&": "amp", "<": "lt", ">": "gt", '"': "quot", "'": "apos"})
"""The named HTML entities of the characters an HTML escaper writes as names."""

__all__ = [
    "REDACTED",
    "RedactingProvider",
    "known_secrets",
    "may_hold_secret",
    "redact",
    "redact_data",
    "secret_pattern",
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


def _char_forms(ch: str) -> tuple[str, str, str, str]:
    """Regexes for one character in clear and in its escaped forms, by leading character: the
    character itself, a backslash, ``%`` and ``&`` (each regex starts just after it). Hex digits
    and escape letters match in either case (``(?i:...)``; ``\\X73`` matches too, harmlessly)."""
    code = ord(ch)
    slash = [f"u{code:04x}"] if code <= 0xFFFF else []
    if code > 0xFFFF:  # JSON writes it as a UTF-16 surrogate pair
        high, low = 0xD800 + ((code - 0x10000) >> 10), 0xDC00 + ((code - 0x10000) & 0x3FF)
        slash.append(f"u{high:04x}\\\\+u{low:04x}")
    slash += [f"u\\{{0*{code:x}\\}}", f"U{code:08x}"]  # JavaScript's \u{73}; Python's \U
    if code <= 0xFF:
        slash.append(f"x{code:02x}")
    if code <= 0o777:
        octal = f"{code:o}"
        slash.append(f"0{{0,{3 - len(octal)}}}{octal}" if len(octal) < 3 else octal)
    name = unicodedata.name(ch, "")
    if name:  # Python's \N{LATIN SMALL LETTER S}
        slash.append(f"N\\{{{re.escape(name)}\\}}")
    percent = "%".join(f"(?:25)*{b:02x}" for b in ch.encode("utf-8", "surrogatepass"))
    amp = [f"#0*{code};?", f"#x0*{code:x};?"]
    if ch in _HTML_NAMES:
        amp.append(f"{_HTML_NAMES[ch]};")
    escaped = "" if ch.isalnum() else re.escape(ch) + "|"  # \" \/ \- ...
    return (
        re.escape(ch),
        rf"\\*(?:{escaped}(?i:{'|'.join(slash)}))",  # after one backslash or more
        f"(?i:{percent})",
        f"(?i:{'|'.join(amp)})",
    )


_LEADS = ("", "\\", "%", "&")
"""What each of :func:`_char_forms`' regexes follows (the first is the character itself)."""

FORMS_PREFIX = 64
"""Of a longer secret, the first this many characters are searched in every form, and whatever
follows them up to a space, quote or angle bracket is redacted with them (a regex of every form
of a 1,000-character token would take seconds to compile)."""


def _secret_regexes(secret: str) -> list[str]:
    """The regexes of one secret, one per lead of its first character (see :func:`_forms_regex`)."""
    body = secret[1:FORMS_PREFIX]
    rest = "".join(f"(?:{c}|\\\\{b}|%{p}|&{a})" for c, b, p, a in map(_char_forms, body))
    rest += r"[^\s\"'<>]*" if len(secret) > FORMS_PREFIX else ""
    first = _char_forms(secret[0])
    return [re.escape(lead) + form + rest for lead, form in zip(_LEADS, first, strict=True)]


@functools.lru_cache(maxsize=64)
def _forms_regex(secrets: tuple[str, ...]) -> re.Pattern[str] | None:
    """One compiled regex finding any of ``secrets`` (longest first) in clear or escaped forms.

    Every top-level alternative starts with a literal character (a secret's first character, or
    the backslash, ``%`` or ``&`` that starts one of its escaped forms), so the regex engine skips
    every position holding none of them at C speed; the rest of the secret is written once per
    such alternative (four times; bounded by :data:`FORMS_PREFIX`)."""
    if not secrets:
        return None
    return re.compile("|".join(r for s in secrets for r in _secret_regexes(s)))


def secret_pattern(secrets: Iterable[str]) -> re.Pattern[str] | None:
    """The compiled regex :func:`redact` uses to find ``secrets`` in clear and escaped forms.

    Each character of a secret may be written in clear or escaped (JSON/Python ``\\u0073``,
    ``\\x73``, ``\\U00000073``, octal ``\\163``, ``\\N{...}``, ``\\u{73}``, backslashes doubled or
    not; URL
    ``%73`` in either hex case, ``%2573``; HTML ``&#115;``, ``&#x73;``, ``&amp;``), each
    character independently. Of a secret longer than :data:`FORMS_PREFIX` characters, the first
    ones are searched so, and what follows them up to a space, quote or angle bracket goes with
    them. The regex is built once per set of secrets (cached).

    Args:
        secrets: exact secret values (values shorter than 8 characters are ignored).

    Returns:
        The regex, or None when there is no usable secret.

    Example:
        secret_pattern(["sk-abcdefgh"]).search("\\\\u0073k-abcdefgh")  # a match
    """
    return _forms_regex(secret_values(secrets))


def may_hold_secret(text: str, secrets: Iterable[str] = (), *, json_text: bool = False) -> bool:
    """Whether :func:`redact` could change ``text`` (a cheap test: substring scans, and a regex
    search only where an escape could hide a secret or ``sk-`` occurs).

    Args:
        text: any text.
        secrets: secret values; found in clear and in escaped forms (so also inside JSON text).
        json_text: ``text`` is JSON, to be redacted string by string once decoded (a key may
            follow an escape such as ``\\n``).

    Returns:
        False when ``text`` certainly holds none of ``secrets``, no bearer token and no ``sk-``
        key; True when it may.

    Example:
        if may_hold_secret(line, secrets):
            line = redact(line, secrets)
    """
    values = secret_values(secrets)
    if any(s in text for s in values):
        return True
    if values and any(h in text for h in _ESCAPE_HINTS):
        pattern = _forms_regex(values)
        if pattern is not None and pattern.search(text) is not None:
            return True
    if "sk-" in text and (_SK_HINT_JSON if json_text else _SK_HINT).search(text) is not None:
        return True
    return "bearer" in text.lower()


def redact(text: str, secrets: Iterable[str] = ()) -> str:
    """``text`` with every secret value, bearer token and ``sk-...`` key replaced by ``[REDACTED]``.

    A known secret is found in clear and in escaped forms, and mixtures of them (see
    :func:`secret_pattern`); the whole occurrence is replaced. Text without a backslash, ``%`` or
    ``&`` is only scanned for the secrets in clear.

    Args:
        text: any text (an error message, a log line, a reply).
        secrets: exact secret values to remove (values shorter than 8 characters are ignored).

    Returns:
        The redacted text (unchanged when it holds no secret).

    Example:
        safe = redact(str(exc), known_secrets())
    """
    return _redact(text, secret_values(secrets))


def _redact(text: str, values: tuple[str, ...]) -> str:
    for s in values:
        if s in text:
            text = text.replace(s, REDACTED)
    if values and any(h in text for h in _ESCAPE_HINTS):
        pattern = _forms_regex(values)
        if pattern is not None:
            text = pattern.sub(REDACTED, text)
    if "bearer" in text.lower():
        text = _PATTERNS[0].sub(lambda m: f"{m.group(1)} {REDACTED}", text)
    return _PATTERNS[1].sub(REDACTED, text) if "sk-" in text else text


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
    return _redact_data(data, secret_values(secrets))


def _redact_data(data: Any, secrets: tuple[str, ...]) -> Any:
    if isinstance(data, str):
        return _redact(data, secrets)
    if isinstance(data, dict):
        return {
            (_redact(k, secrets) if isinstance(k, str) else k): _redact_data(v, secrets)
            for k, v in data.items()
        }
    if isinstance(data, list | tuple):
        return [_redact_data(v, secrets) for v in data]
    return data


class RedactingProvider:
    """Wraps a provider so that no request it sends, and no reply (or error) it returns, carries
    a secret.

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

        The request's messages are redacted first (a repair request quotes what a unit raised,
        which may be a key it joined at run time).
        """
        if any(may_hold_secret(m.content, self._secrets) for m in request.messages):
            # a repair quotes a unit's error, which may hold a key the unit joined at run time
            messages = tuple(dataclasses.replace(m, content=redact(m.content, self._secrets))
                             for m in request.messages)  # fmt: skip
            request = dataclasses.replace(request, messages=messages)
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
