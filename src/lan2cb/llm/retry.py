"""Which failures of a chat call are retried, and how long to wait before the next attempt.

Retried: HTTP 408, 409, 429 and 5xx, timeouts, dropped or refused connections, and malformed
(truncated, non-JSON, choice-less) responses. Not retried: 401/403 (check the key), 404 (check the
model name and base URL) and other 4xx. A 429 or 503 with ``Retry-After`` (or OpenAI's
``retry-after-ms``) waits what the server asked, capped; every other retry waits
``min(cap, base * 2**(attempt-1))`` scaled by a random factor in ``[1 - jitter, 1]``.

A call may also have a total time budget (``--llm-timeout``, :data:`DEFAULT_TOTAL_TIMEOUT_S` by
default): :meth:`Backoff.delay_within` returns None when the wait (or the server's
``Retry-After``, uncapped) would reach the end of the budget, and the caller then fails at once
instead of sleeping past it.
"""

from __future__ import annotations

import json
import random
from collections.abc import Mapping
from dataclasses import dataclass
from datetime import UTC
from email.utils import parsedate_to_datetime
from typing import Any

RETRYABLE_STATUS = frozenset({408, 409, 429, 500, 502, 503, 504})
_MAX_CAUSE = 300
DEFAULT_TOTAL_TIMEOUT_S = 300.0
"""Default total time of one LLM call, retries and waits included (``--llm-timeout``), seconds."""

__all__ = ["DEFAULT_TOTAL_TIMEOUT_S", "Backoff", "Failure", "classify", "parse_retry_after"]


@dataclass(frozen=True)
class Backoff:
    """Exponential backoff with jitter.

    Attributes:
        base_s: delay before the first retry (before jitter), seconds.
        cap_s: largest delay between attempts, seconds.
        retry_after_cap_s: largest wait honoured for a server's ``Retry-After``, seconds.
        jitter: fraction of the delay that is randomised (0: none; 0.5: delay in [d/2, d]).

    Example:
        wait = Backoff().delay(2, random.Random(0))  # between 1 and 2 seconds
    """

    base_s: float = 1.0
    cap_s: float = 30.0
    retry_after_cap_s: float = 60.0
    jitter: float = 0.5

    def delay(self, attempt: int, rng: random.Random, retry_after: float | None = None) -> float:
        """Seconds to wait after failed attempt number ``attempt`` (1-based).

        Args:
            attempt: how many attempts have failed so far (1 for the first).
            rng: the random source of the jitter.
            retry_after: the server's requested wait, seconds, or None.

        Returns:
            ``min(retry_after, retry_after_cap_s)`` when the server asked, else the jittered
            exponential delay, seconds.

        Example:
            time.sleep(backoff.delay(attempt, rng, failure.retry_after))
        """
        if retry_after is not None:
            return min(max(retry_after, 0.0), self.retry_after_cap_s)
        d = min(self.cap_s, self.base_s * 2.0 ** max(attempt - 1, 0))
        return d * (1.0 - self.jitter * rng.random())

    def delay_within(
        self,
        attempt: int,
        rng: random.Random,
        retry_after: float | None,
        left_s: float,
    ) -> float | None:
        """The wait after failed attempt ``attempt`` if another attempt can start in time.

        Args:
            attempt: how many attempts have failed so far (1 for the first).
            rng: the random source of the jitter.
            retry_after: the server's requested wait, seconds, or None.
            left_s: time left of the call's total budget, seconds (``math.inf``: no budget).

        Returns:
            :meth:`delay`, or None when the server's ``Retry-After`` (before the cap) or the
            delay itself is not shorter than ``left_s``: no attempt could start before the
            deadline, so the caller fails now rather than sleeping past it.

        Example:
            wait = backoff.delay_within(attempt, rng, failure.retry_after, deadline - now)
        """
        if left_s <= 0 or (retry_after is not None and retry_after >= left_s):
            return None
        wait = self.delay(attempt, rng, retry_after)
        return wait if wait < left_s else None


@dataclass(frozen=True)
class Failure:
    """A classified failure of one attempt.

    Attributes:
        kind: ``"rate_limit"``, ``"server"``, ``"timeout"``, ``"connection"``, ``"malformed"``,
            ``"auth"``, ``"forbidden"``, ``"not_found"``, ``"response_format"``,
            ``"bad_request"`` or ``"other"``.
        retryable: whether another attempt may succeed.
        cause: one line for the user (unredacted: callers redact it).
        status: the HTTP status, if any.
        retry_after: the wait the server asked for, seconds, if any.

    Example:
        failure = classify(exc); failure.retryable
    """

    kind: str
    retryable: bool
    cause: str
    status: int | None = None
    retry_after: float | None = None


def parse_retry_after(headers: Mapping[str, str] | None) -> float | None:
    """The wait a server asked for in ``retry-after-ms`` or ``Retry-After`` (seconds or a date).

    Args:
        headers: response headers (case-insensitive mapping, or a plain dict).

    Returns:
        The wait, seconds (>= 0), or None when absent or unreadable.

    Example:
        parse_retry_after({"retry-after": "3"})  # 3.0
    """
    if not headers:
        return None
    lower = {str(k).lower(): str(v) for k, v in headers.items()}
    if "retry-after-ms" in lower:
        try:
            return max(float(lower["retry-after-ms"]) / 1000.0, 0.0)
        except ValueError:
            pass
    value = lower.get("retry-after")
    if value is None:
        return None
    try:
        return max(float(value), 0.0)
    except ValueError:
        pass
    try:
        from datetime import datetime

        when = parsedate_to_datetime(value)
        return max((when - datetime.now(UTC)).total_seconds(), 0.0)
    except (TypeError, ValueError, IndexError):
        return None


def _server_message(exc: Any) -> str:
    body = getattr(exc, "body", None)
    if isinstance(body, dict):
        inner = body.get("error", body)
        if isinstance(inner, dict) and isinstance(inner.get("message"), str):
            return inner["message"]
        if isinstance(inner, str):
            return inner
        if isinstance(body.get("message"), str):
            return body["message"]
    message = getattr(exc, "message", None) or str(exc)
    return str(message)


def _short(text: str) -> str:
    text = " ".join(text.split())
    return text if len(text) <= _MAX_CAUSE else text[: _MAX_CAUSE - 3] + "..."


def _mentions_response_format(text: str) -> bool:
    low = text.lower()
    return any(k in low for k in ("response_format", "json_schema", "structured output"))


def classify(exc: BaseException) -> Failure:
    """Classify an exception raised by an ``openai`` SDK call.

    Args:
        exc: the exception (``openai.APIStatusError``, ``APITimeoutError``,
            ``APIConnectionError``, a JSON decoding error, ...).

    Returns:
        The :class:`Failure`: its kind, whether to retry, a one-line cause, the HTTP status and
        the server's ``Retry-After``.

    Example:
        failure = classify(exc)  # Failure("rate_limit", True, "HTTP 429: ...", 429, 3.0)
    """
    import openai

    if isinstance(exc, openai.APIStatusError):
        status = int(exc.status_code)
        message = _short(_server_message(exc))
        headers = getattr(getattr(exc, "response", None), "headers", None)
        cause = f"HTTP {status}: {message}"
        if status in (401, 403):
            kind = "auth" if status == 401 else "forbidden"
            return Failure(kind, False, cause, status)
        if status == 404:
            return Failure("not_found", False, cause, status)
        if status == 400 and _mentions_response_format(message):
            return Failure("response_format", False, cause, status)
        if status in RETRYABLE_STATUS or status >= 500:
            kind = "rate_limit" if status == 429 else "server"
            return Failure(kind, True, cause, status, parse_retry_after(headers))
        return Failure("bad_request" if status in (400, 422) else "other", False, cause, status)
    if isinstance(exc, openai.APITimeoutError):
        return Failure("timeout", True, "the request timed out")
    if isinstance(exc, openai.APIConnectionError):
        reason = exc.__cause__ or exc.__context__
        detail = f": {_short(str(reason))}" if reason is not None and str(reason) else ""
        return Failure("connection", True, f"connection failed{detail}")
    if isinstance(exc, json.JSONDecodeError | openai.APIResponseValidationError | ValueError):
        return Failure("malformed", True, f"malformed response from the server: {_short(str(exc))}")
    return Failure("other", False, f"{type(exc).__name__}: {_short(str(exc))}")
