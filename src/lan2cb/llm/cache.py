"""Estimating prompt-cache hits offline: how many input tokens a prefix-caching server would bill
at the cached rate.

Servers with prefix caching (OpenAI, vLLM, llama.cpp) reuse the part of a prompt that repeats the
beginning of an earlier prompt. The estimate, per request of one run: the tokens of the longest
prefix it shares with any earlier request of the run, compared in whole messages (same role and
content) and then, inside the first differing message of the same role, in characters; counted
with :func:`~lan2cb.llm.tokens.count_tokens` plus the chat format's per-message overhead, and only
when the prefix is at least :data:`MIN_CACHED_TOKENS` tokens (OpenAI's rule; below it nothing is
cached). Only the messages are compared: a JSON Schema sent as structured output is not (the
session log records its name, not the schema). It is an upper bound of sorts: real caches evict
entries after minutes of inactivity and OpenAI caches in 128-token steps.

Server-reported counts (``Usage.cached_input_tokens`` from the OpenAI-compatible provider) need
no estimate; this is for scripted and manual runs, whose usage is counted by lan2cb.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from .base import Message, Request
from .replay import read_exchanges
from .tokens import TOKENS_PER_MESSAGE, count_tokens

MIN_CACHED_TOKENS = 1024
"""Shortest prefix a server caches, tokens (OpenAI's documented minimum)."""

__all__ = [
    "MIN_CACHED_TOKENS",
    "estimate_cached_tokens",
    "requests_from_session",
    "shared_prefix",
]


def _common_chars(a: str, b: str) -> int:
    """Length of the longest common prefix of two strings (binary search on C-level compares)."""
    lo, hi = 0, min(len(a), len(b))
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if a[:mid] == b[:mid]:
            lo = mid
        else:
            hi = mid - 1
    return lo


def shared_prefix(a: Sequence[Message], b: Sequence[Message]) -> tuple[int, int]:
    """The longest common prefix of two message lists: whole messages, then characters.

    Args:
        a: one request's messages.
        b: another request's messages.

    Returns:
        ``(k, chars)``: the first ``k`` messages are equal (role and content), and the
        ``k``-th messages (0-based), when both exist and have the same role, share their first
        ``chars`` characters (0 otherwise).

    Example:
        k, chars = shared_prefix(req2.messages, req1.messages)
    """
    k = 0
    for x, y in zip(a, b, strict=False):
        if x != y:
            break
        k += 1
    chars = 0
    if k < len(a) and k < len(b) and a[k].role == b[k].role:
        chars = _common_chars(a[k].content, b[k].content)
    return k, chars


def estimate_cached_tokens(
    requests: Sequence[Request] | Sequence[Sequence[Message]],
    model: str = "openai/gpt-4.1",
    *,
    min_tokens: int = MIN_CACHED_TOKENS,
) -> list[int]:
    """Estimated cached input tokens of each request of one run, in order.

    Args:
        requests: the run's requests in the order they were sent (``Request`` values or plain
            message lists).
        model: the model label choosing the tokenizer (o200k for unknown models).
        min_tokens: shortest prefix that counts as cached, tokens.

    Returns:
        One count per request, tokens: the tokens of the longest prefix shared with any earlier
        request (see the module docstring), or 0 when that prefix is shorter than ``min_tokens``.
        The first request is always 0.

    Example:
        cached = sum(estimate_cached_tokens(requests_from_session(run / "session.jsonl")))
    """
    counts: dict[str, int] = {}

    def tokens(text: str) -> int:
        if text not in counts:
            counts[text] = count_tokens(text, model)[0]
        return counts[text]

    lists = [tuple(r.messages) if isinstance(r, Request) else tuple(r) for r in requests]
    out: list[int] = []
    for i, messages in enumerate(lists):
        best = 0
        for earlier in lists[:i]:
            k, chars = shared_prefix(messages, earlier)
            n = sum(TOKENS_PER_MESSAGE + tokens(m.content) for m in messages[:k])
            if chars:
                n += TOKENS_PER_MESSAGE + tokens(messages[k].content[:chars])
            best = max(best, n)
        out.append(best if best >= min_tokens else 0)
    return out


def requests_from_session(path: str | Path) -> list[Request]:
    """The requests of the ``llm`` events of a session log, in order.

    Args:
        path: a ``session.jsonl`` (a torn last line, from a killed run, is skipped).

    Returns:
        The requests (their messages, stage, meta and schema name; no schema).

    Raises:
        ValidationError: the file cannot be read, or a line or an ``llm`` event is malformed.

    Example:
        requests = requests_from_session(run_dir / "session.jsonl")
    """
    return [request for request, _ in read_exchanges(path)]
