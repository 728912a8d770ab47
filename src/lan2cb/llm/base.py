"""The provider protocol and the data every LLM call carries: messages, request, usage, response.

A pipeline stage builds a :class:`Request` (its stage name, the chat messages and, when the reply
must be JSON, a JSON Schema) and hands it to a :class:`Provider`; the provider returns a
:class:`Response` with the reply text, the token usage, the latency and the model label.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, Protocol, runtime_checkable

from ..errors import LLMError

Role = Literal["system", "user", "assistant"]
ROLES: tuple[str, ...] = ("system", "user", "assistant")

__all__ = ["ROLES", "Message", "Provider", "Request", "Response", "Role", "Usage"]


@dataclass(frozen=True)
class Message:
    """One chat message.

    Attributes:
        role: ``"system"``, ``"user"`` or ``"assistant"``.
        content: the message text.

    Example:
        msg = Message("user", "Robots 0-2: form a circle around the pen.")
    """

    role: Role
    content: str

    def __post_init__(self) -> None:
        if self.role not in ROLES:
            raise LLMError(f"message role must be one of {', '.join(ROLES)}, got {self.role!r}")
        if not isinstance(self.content, str):
            raise LLMError(f"message content must be a string, got {type(self.content).__name__}")

    def to_dict(self) -> dict[str, str]:
        """The message as the chat API's ``{"role": ..., "content": ...}`` dict.

        Returns:
            A new dict with keys ``role`` and ``content``.

        Example:
            payload = [m.to_dict() for m in request.messages]
        """
        return {"role": self.role, "content": self.content}


@dataclass(frozen=True)
class Request:
    """One LLM call of a pipeline stage.

    Attributes:
        stage: the pipeline stage: ``"standardise"``, ``"dependencies"``, ``"tree"``, ``"code"``,
            ``"mission_code"``, ``"replan"``, ``"repair_tree"``, ``"repair_code"``, ``"ready"``,
            ``"status"`` ...; scripted and replayed providers serve responses by stage.
        messages: the chat messages, in order (a list is converted to a tuple).
        json_schema: JSON Schema the reply must follow (sent as structured output when the
            provider supports it; otherwise the caller parses JSON out of the text), or None.
        schema_name: name of the schema for structured output (letters, digits, ``_``, ``-``).
        meta: free-form JSON-able facts about the call (e.g. ``{"node": 3}``); logged, not sent.

    Example:
        req = Request("tree", (Message("system", rules), Message("user", mission)), schema)
    """

    stage: str
    messages: tuple[Message, ...]
    json_schema: dict[str, Any] | None = None
    schema_name: str = "reply"
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.stage, str) or not self.stage:
            raise LLMError(f"request stage must be a non-empty string, got {self.stage!r}")
        messages = tuple(self.messages)
        for m in messages:
            if not isinstance(m, Message):
                raise LLMError(f"request messages must be Message values, got {type(m).__name__}")
        object.__setattr__(self, "messages", messages)


@dataclass(frozen=True)
class Usage:
    """Token usage of one call.

    Attributes:
        input_tokens: prompt tokens (including cached ones), tokens.
        output_tokens: completion tokens, tokens.
        estimated: True when counted by lan2cb (no count from the server, or an approximate
            tokenizer), False when reported by the server.
        cached_input_tokens: the part of ``input_tokens`` served from the provider's prompt
            cache (billed at the cached price), tokens.

    Example:
        usage = Usage(input_tokens=1200, output_tokens=300, estimated=False)
    """

    input_tokens: int
    output_tokens: int
    estimated: bool
    cached_input_tokens: int = 0

    @property
    def total_tokens(self) -> int:
        """Input plus output tokens.

        Returns:
            ``input_tokens + output_tokens``, tokens.

        Example:
            n = response.usage.total_tokens
        """
        return self.input_tokens + self.output_tokens

    def to_dict(self) -> dict[str, Any]:
        """The usage as a JSON-able dict (the session log's ``usage`` record).

        Returns:
            ``{"input_tokens", "output_tokens", "cached_input_tokens", "estimated"}``.

        Example:
            record["usage"] = response.usage.to_dict()
        """
        return {
            "input_tokens": self.input_tokens,
            "output_tokens": self.output_tokens,
            "cached_input_tokens": self.cached_input_tokens,
            "estimated": self.estimated,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Usage:
        """The usage recorded by :meth:`to_dict` (missing counts are 0, missing flag is True; a
        count that is no whole number from 0 to 10^12, as in a damaged log, is 0 and the usage
        estimated).

        Args:
            data: a dict with ``input_tokens``, ``output_tokens`` and optionally
                ``cached_input_tokens`` and ``estimated``.

        Returns:
            The :class:`Usage`.

        Example:
            usage = Usage.from_dict(record["response"]["usage"])
        """
        names = ("input_tokens", "output_tokens", "cached_input_tokens")
        counts = {k: _recorded_count(data.get(k, 0)) for k in names}
        damaged = any(counts[k] is None for k in names)
        return cls(
            input_tokens=counts["input_tokens"] or 0,
            output_tokens=counts["output_tokens"] or 0,
            estimated=bool(data.get("estimated", True)) or damaged,
            cached_input_tokens=counts["cached_input_tokens"] or 0,
        )


MAX_RECORDED_TOKENS = 10**12
"""The largest token count a recorded usage may hold."""


def _recorded_count(value: Any) -> int | None:
    """A recorded token count; None when it is none (a string, a float, huge, negative)."""
    if isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= MAX_RECORDED_TOKENS:
        return value
    return None


@dataclass(frozen=True)
class Response:
    """The reply to one :class:`Request`.

    Attributes:
        text: the reply text (JSON text when the request had a schema).
        usage: token usage of the call.
        latency_s: wall time of the successful attempt, seconds (0 for scripted responses).
        model: label of the model that answered, e.g. ``"openai/gpt-4.1"`` (prices are looked
            up by it).
        stage: the stage of the request.
        finish_reason: why generation stopped (``"stop"``, ``"length"`` ...), None if unknown.

    Example:
        tree_json = provider.complete(req).text
    """

    text: str
    usage: Usage
    latency_s: float
    model: str
    stage: str
    finish_reason: str | None = None


@runtime_checkable
class Provider(Protocol):
    """Anything that answers requests: the OpenAI-compatible client, scripts, replays, wrappers.

    Attributes:
        model: label of the model, e.g. ``"openai/gpt-4.1"``, ``"scripted/reference"``.

    Example:
        reply = provider.complete(Request("standardise", (Message("user", text),)))
    """

    model: str

    def complete(self, request: Request) -> Response:
        """Answer one request.

        Args:
            request: the request.

        Returns:
            The response.

        Raises:
            LLMError: the request cannot be answered (never another exception type).

        Example:
            text = provider.complete(request).text
        """
        ...
