"""The provider for OpenAI and every OpenAI-compatible server, on the official ``openai`` SDK.

The SDK's own retries are switched off (``max_retries=0``): lan2cb retries itself (see
:mod:`lan2cb.llm.retry`), so waits are visible, testable (``sleep`` is injected) and honour
``Retry-After``. Each call:

1. sends the messages, with ``response_format={"type": "json_schema", ...}`` when the request has
   a schema and structured output is on (openai/azure presets by default);
2. if the server rejects ``response_format`` (HTTP 400 naming it), resends once without it and
   keeps it off for the rest of the session (the caller then parses JSON from the text);
3. retries rate limits, 5xx, timeouts, dropped connections and malformed bodies up to
   ``max_retries`` times; then raises ``LLMError("<model>: gave up after N attempts: <cause>")``;
4. never retries 401/403/404; their ``LLMError`` says what to check (the key variable, the model
   name, the base URL).

Usage comes from the response's ``usage``; without it, it is estimated (``estimated=True``).
Error texts go through :func:`lan2cb.llm.redact.redact`: the API key never appears in them.
"""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from typing import Any

from ..errors import LLMConfigError, LLMError
from .base import Request, Response, Usage
from .models import ModelSpec
from .redact import known_secrets, redact
from .retry import Backoff, Failure, classify
from .usage import estimate_usage

__all__ = ["OpenAICompatProvider"]


def _import_openai() -> Any:
    try:
        import openai
    except ImportError:
        raise LLMConfigError(
            "the 'openai' package is not installed: pip install 'lan2cb[llm]' (or pip install openai)"
        ) from None
    return openai


class OpenAICompatProvider:
    """A :class:`~lan2cb.llm.base.Provider` talking to an OpenAI-compatible chat-completions API.

    Attributes:
        model: the label, e.g. ``"openai/gpt-4.1"`` (``spec.label``).
        spec: the parsed model spec.
        structured: whether structured output is (still) requested; turned off for the session
            when the server rejects it.

    Example:
        provider = OpenAICompatProvider(parse_model_spec("ollama/llama3.1"), api_key="not-needed")
    """

    def __init__(
        self,
        spec: ModelSpec,
        *,
        api_key: str,
        timeout_s: float = 120.0,
        max_retries: int = 4,
        structured: bool | None = None,
        temperature: float | None = None,
        backoff: Backoff | None = None,
        sleep: Callable[[float], None] = time.sleep,
        clock: Callable[[], float] = time.monotonic,
        rng: random.Random | None = None,
    ) -> None:
        """Build the SDK client (no network traffic until the first call).

        Args:
            spec: the model spec (from :func:`lan2cb.llm.models.parse_model_spec`).
            api_key: the key (from the environment); never stored outside the SDK client and the
                redaction list.
            timeout_s: per-attempt timeout (connect, read, write), seconds.
            max_retries: retries after the first attempt (4: at most 5 attempts).
            structured: request JSON-Schema structured output; None keeps ``spec.structured``.
            temperature: sampling temperature sent with every call; None sends none.
            backoff: the retry delays (:class:`~lan2cb.llm.retry.Backoff` defaults when None).
            sleep: waits between attempts (inject a recorder in tests), seconds.
            clock: monotonic clock measuring latency, seconds.
            rng: random source of the backoff jitter.

        Example:
            p = OpenAICompatProvider(spec, api_key=key, timeout_s=30, sleep=fake_sleep)
        """
        if spec.provider in ("scripted", "replay") or not spec.base_url:
            raise LLMConfigError(f"{spec.label}: not an OpenAI-compatible server spec")
        if max_retries < 0 or timeout_s <= 0:
            raise LLMConfigError("max_retries must be >= 0 and timeout_s > 0")
        openai = _import_openai()
        self.spec = spec
        self.model = spec.label
        self.structured = spec.structured if structured is None else structured
        self.temperature = temperature
        self.timeout_s = float(timeout_s)
        self.max_retries = int(max_retries)
        self.backoff = backoff or Backoff()
        self._sleep = sleep
        self._clock = clock
        self._rng = rng or random.Random()
        self._secrets = (api_key,)
        if spec.provider == "azure":
            self._client = openai.AzureOpenAI(
                azure_endpoint=spec.base_url,
                api_key=api_key,
                api_version=spec.api_version,
                timeout=self.timeout_s,
                max_retries=0,
            )
        else:
            self._client = openai.OpenAI(
                base_url=spec.base_url, api_key=api_key, timeout=self.timeout_s, max_retries=0
            )

    def __repr__(self) -> str:
        return f"OpenAICompatProvider(model={self.model!r}, base_url={self.spec.base_url!r})"

    def _redact(self, text: str) -> str:
        return redact(text, (*self._secrets, *known_secrets()))

    def _kwargs(self, request: Request, structured: bool) -> dict[str, Any]:
        kwargs: dict[str, Any] = {
            "model": self.spec.name,
            "messages": [m.to_dict() for m in request.messages],
        }
        if self.temperature is not None:
            kwargs["temperature"] = self.temperature
        if structured and request.json_schema is not None:
            kwargs["response_format"] = {
                "type": "json_schema",
                "json_schema": {
                    "name": request.schema_name,
                    "schema": request.json_schema,
                    "strict": True,
                },
            }
        return kwargs

    def _hint(self, failure: Failure) -> str:
        key_env = self.spec.key_env or "LAN2CB_API_KEY"
        if failure.kind == "auth":
            return f"check the API key in {key_env}"
        if failure.kind == "forbidden":
            return f"check that the key in {key_env} may use model {self.spec.name!r}"
        if failure.kind == "not_found":
            hint = f"check the model name {self.spec.name!r} and the base URL {self.spec.base_url}"
            if self.spec.provider == "ollama":
                hint += f" (ollama: run `ollama pull {self.spec.name}`)"
            if self.spec.provider == "azure":
                hint = f"check the deployment name {self.spec.name!r}, the endpoint and OPENAI_API_VERSION"
            return hint
        return ""

    def _error(self, failure: Failure, attempts: int, request: Request) -> LLMError:
        if failure.retryable:
            text = f"{self.model}: gave up after {attempts} attempts: {failure.cause}"
        else:
            hint = self._hint(failure)
            text = f"{self.model}: {failure.cause}" + (f"; {hint}" if hint else "")
        if failure.kind == "timeout":
            text += f" (timeout {self.timeout_s:g} s per attempt)"
        if failure.kind == "connection":
            text += f" (is the server at {self.spec.base_url} running?)"
        cls = LLMConfigError if failure.kind in ("auth", "forbidden", "not_found") else LLMError
        return cls(self._redact(text), model=self.model, stage=request.stage, status=failure.status)

    def _response(self, completion: Any, request: Request, latency_s: float) -> Response | Failure:
        choices = getattr(completion, "choices", None)
        if not choices:
            return Failure("malformed", True, "malformed response from the server: no choices")
        choice = choices[0]
        message = getattr(choice, "message", None)
        text = getattr(message, "content", None)
        finish_reason = getattr(choice, "finish_reason", None)
        if text is None:
            refusal = getattr(message, "refusal", None)
            if refusal:
                return Failure("refusal", False, f"the model refused: {refusal}")
            text = ""
        usage = self._usage(getattr(completion, "usage", None), request, text)
        return Response(
            text=text,
            usage=usage,
            latency_s=latency_s,
            model=self.model,
            stage=request.stage,
            finish_reason=finish_reason,
        )

    def _usage(self, raw: Any, request: Request, text: str) -> Usage:
        prompt = _count(getattr(raw, "prompt_tokens", None))
        completion = _count(getattr(raw, "completion_tokens", None))
        if (
            raw is None
            or prompt is None
            or completion is None
            or (prompt == completion == 0 and text)
        ):
            # no, malformed (e.g. "many") or all-zero counts: counted offline, marked estimated
            return estimate_usage(request, text, self.model)
        details = getattr(raw, "prompt_tokens_details", None)
        cached = _count(getattr(details, "cached_tokens", None)) or 0
        return Usage(prompt, completion, estimated=False, cached_input_tokens=min(cached, prompt))

    def complete(self, request: Request) -> Response:
        """Send one request, retrying transient failures; see the module docstring.

        Args:
            request: the request.

        Returns:
            The :class:`~lan2cb.llm.base.Response` (``latency_s``: the successful attempt's wall
            time, seconds).

        Raises:
            LLMError: the call failed for good (``LLMConfigError`` for 401/403/404); the message
                names the model and the cause, never the key.

        Example:
            reply = provider.complete(Request("tree", messages, json_schema=TREE_SCHEMA))
        """
        attempts = 0
        fell_back = False
        while True:
            attempts += 1
            kwargs = self._kwargs(request, self.structured)
            t0 = self._clock()
            outcome: Response | Failure
            try:
                completion = self._client.chat.completions.create(**kwargs)
            except Exception as exc:  # classified below; never leaks as a traceback
                outcome = classify(exc)
            else:
                outcome = self._response(completion, request, self._clock() - t0)
            if isinstance(outcome, Response):
                return outcome
            failure = outcome
            if failure.kind == "response_format" and "response_format" in kwargs and not fell_back:
                self.structured = False
                fell_back = True
                attempts -= 1
                continue
            if not failure.retryable or attempts > self.max_retries:
                raise self._error(failure, attempts, request)
            self._sleep(self.backoff.delay(attempts, self._rng, failure.retry_after))


def _count(value: Any) -> int | None:
    """A token count from a server's usage field: a non-negative whole number, else None."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value if value >= 0 else None
    if isinstance(value, float) and value.is_integer() and value >= 0:
        return int(value)
    if isinstance(value, str) and value.strip().isdigit():
        return int(value.strip())
    return None
