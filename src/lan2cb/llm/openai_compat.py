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
   name, the base URL);
5. ends within ``total_timeout_s`` (``--llm-timeout``), all attempts and waits included: each
   attempt's timeout is ``min(timeout_s, time left)``, a wait that would reach the deadline (or a
   ``Retry-After`` beyond it) fails at once, and an attempt still running at the deadline is
   abandoned (:mod:`lan2cb.llm.abortable`: the SDK call runs in a daemon worker thread whose
   sockets are shut down at the deadline), so a server that trickles bytes (httpx's read timeout
   restarts with every byte) or never answers cannot hold the call; the provider then uses a
   fresh HTTP client. The ``LLMError`` reads
   ``"<model>: no complete reply within T s (--llm-timeout; N attempts)"``.

The reply body is read by lan2cb, not by the SDK (``with_raw_response``), through
:func:`lan2cb.llm.reply_body.read_body`: decoded with bounds, every field lan2cb reads checked. A
body of another shape is a server fault, retried like a 5xx, whose cause names the field
(``"the server's reply has choices[0].message = 5, not an object"``). Usage comes from
``usage.prompt_tokens``, ``completion_tokens`` and ``prompt_tokens_details.cached_tokens``
(:func:`lan2cb.llm.usage.token_count`: whole numbers up to :data:`~lan2cb.llm.usage.MAX_TOKENS`);
without them, or when a count is no plausible count, usage is estimated (``estimated=True``), and
the first time a server's counts are refused the provider says so, once, through ``notify``.
Error texts go through :func:`lan2cb.llm.redact.redact`: the API key never appears in them.
"""

from __future__ import annotations

import contextlib
import math
import random
import time
from collections.abc import Callable
from typing import Any

from ..errors import LLMConfigError, LLMError
from .abortable import CallRunner, DeadlineReached
from .base import Request, Response, Usage
from .models import ModelSpec
from .redact import known_secrets, redact
from .reply_body import Malformed, clean, one_line, read_body, shown
from .retry import DEFAULT_TOTAL_TIMEOUT_S, Backoff, Failure, classify
from .usage import estimate_usage, token_count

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
        total_timeout_s: float | None = DEFAULT_TOTAL_TIMEOUT_S,
        notify: Callable[[str], None] | None = None,
    ) -> None:
        """Build the SDK client (no network traffic until the first call).

        Args:
            spec: the model spec (from :func:`lan2cb.llm.models.parse_model_spec`).
            api_key: the key (from the environment); never stored outside the SDK client and the
                redaction list.
            timeout_s: per-attempt timeout (connect, read, write), seconds; httpx restarts the
                read timeout with every byte received, see ``total_timeout_s``.
            max_retries: retries after the first attempt (4: at most 5 attempts).
            structured: request JSON-Schema structured output; None keeps ``spec.structured``.
            temperature: sampling temperature sent with every call; None sends none.
            backoff: the retry delays (:class:`~lan2cb.llm.retry.Backoff` defaults when None).
            sleep: waits between attempts (inject a recorder in tests), seconds.
            clock: monotonic clock measuring latency and the total time, seconds.
            rng: random source of the backoff jitter.
            total_timeout_s: longest time of one :meth:`complete` call, every attempt and wait
                included (``--llm-timeout``), seconds; None or ``math.inf``: no total limit.
            notify: called once with one line the first time the server's usage counts are
                refused (and estimated instead); None: not said.

        Raises:
            LLMConfigError: a bad setting, or a base URL the HTTP client refuses.

        Example:
            p = OpenAICompatProvider(spec, api_key=key, timeout_s=30, sleep=fake_sleep)
        """
        if spec.provider in ("scripted", "replay") or not spec.base_url:
            raise LLMConfigError(f"{spec.label}: not an OpenAI-compatible server spec")
        if max_retries < 0 or timeout_s <= 0:
            raise LLMConfigError("max_retries must be >= 0 and timeout_s > 0")
        if total_timeout_s is not None and not total_timeout_s > 0:
            raise LLMConfigError(f"the LLM call timeout must be > 0 s, got {total_timeout_s}")
        _import_openai()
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
        total = None if total_timeout_s is None else float(total_timeout_s)
        self.total_timeout_s = None if total is None or math.isinf(total) else total
        self._notify = notify
        self._usage_said = False
        self._runner = CallRunner()  # the worker threads of calls with a deadline
        try:
            self._client = self._new_client()
        except Exception as exc:  # e.g. httpx's InvalidURL: one line, never a traceback
            raise LLMConfigError(
                self._redact(f"{spec.label}: base URL {spec.base_url!r} is not valid: {exc}")
            ) from None

    def _new_client(self) -> Any:
        """A new SDK client on an HTTP client whose hooks report each call's network streams."""
        openai = _import_openai()
        http_client = openai.DefaultHttpxClient(
            timeout=self.timeout_s, event_hooks=self._runner.event_hooks()
        )
        if self.spec.provider == "azure":
            return openai.AzureOpenAI(
                azure_endpoint=self.spec.base_url,
                api_key=self._secrets[0],
                api_version=self.spec.api_version,
                timeout=self.timeout_s,
                max_retries=0,
                http_client=http_client,
            )
        return openai.OpenAI(
            base_url=self.spec.base_url,
            api_key=self._secrets[0],
            timeout=self.timeout_s,
            max_retries=0,
            http_client=http_client,
        )

    def _call(self, kwargs: dict[str, Any], left_s: float) -> Any:
        """One SDK call with the timeout ``min(timeout_s, left_s)``, abandoned (sockets shut
        down, client replaced) if still running after ``left_s`` seconds.

        Raises:
            DeadlineReached: the call did not finish within ``left_s``.
        """
        client = self._client
        timeout = min(self.timeout_s, left_s)
        create = client.chat.completions.with_raw_response.create
        return self._runner.run(
            lambda: create(**kwargs, timeout=timeout).content,  # the body, read by _response
            left_s,
            on_abandon=self._replace_client,
        )

    def _replace_client(self) -> None:
        """Close the current SDK client (ending its connections) and make a fresh one."""
        old, self._client = self._client, self._new_client()
        with contextlib.suppress(Exception):
            old.close()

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
            n = f"{attempts} attempt" + ("" if attempts == 1 else "s")
            text = f"{self.model}: gave up after {n}: {failure.cause}"
        else:
            hint = self._hint(failure)
            text = f"{self.model}: {failure.cause}" + (f"; {hint}" if hint else "")
        if failure.kind == "timeout":
            text += f" (timeout {self.timeout_s:g} s per attempt)"
        if failure.kind == "connection":
            text += f" (is the server at {self.spec.base_url} running?)"
        cls = LLMConfigError if failure.kind in ("auth", "forbidden", "not_found") else LLMError
        return cls(self._redact(text), model=self.model, stage=request.stage, status=failure.status)

    def _expired(self, attempts: int, request: Request, failure: Failure | None) -> LLMError:
        """The one-line error of a call whose total time ran out."""
        n = f"{attempts} attempt" + ("" if attempts == 1 else "s")
        within = f"{self.total_timeout_s:g} s (--llm-timeout; {n})"
        text = f"{self.model}: no complete reply within {within}"
        if failure is not None and failure.kind != "timeout":
            text += f"; last error: {failure.cause}"
            if failure.retry_after is not None:
                text += f" (the server asked to wait {failure.retry_after:g} s)"
        status = failure.status if failure is not None else None
        return LLMError(self._redact(text), model=self.model, stage=request.stage, status=status)

    def _response(self, body: Any, request: Request, latency_s: float) -> Response | Failure:
        """The :class:`Response` of a reply body (bytes), or the malformed failure naming the
        field of the wrong shape."""
        try:
            content, refusal, finish_reason, usage = read_body(body, self._redact)
        except Malformed as exc:
            return Failure("malformed", True, self._redact(str(exc)))
        if content is None:
            if refusal:
                said = one_line(clean(self._redact(refusal)))
                return Failure("refusal", False, f"the model refused: {said}")
            content = ""
        text = clean(content)
        return Response(
            text=text,
            usage=self._usage(usage, request, text),
            latency_s=latency_s,
            model=self.model,
            stage=request.stage,
            finish_reason=finish_reason,
        )

    def _usage(self, raw: Any, request: Request, text: str) -> Usage:
        """The server's usage counts, or estimated ones (said once when the server's are refused)."""
        if raw is None:
            return estimate_usage(request, text, self.model)
        refused: str | None = None
        if not isinstance(raw, dict):
            refused = f"usage = {shown(raw, self._redact)}, not an object"
            raw = {}
        counts: dict[str, int | None] = {}
        for name in ("prompt_tokens", "completion_tokens"):
            counts[name] = token_count(raw.get(name))
            if counts[name] is None and raw.get(name) is not None and refused is None:
                refused = f"usage.{name} = {shown(raw.get(name), self._redact)}, not a token count"
        prompt, completion = counts["prompt_tokens"], counts["completion_tokens"]
        if prompt is None or completion is None:
            self._say_usage(refused)
            return estimate_usage(request, text, self.model)
        if prompt == completion == 0 and text:  # all-zero counts of a reply: counted offline
            return estimate_usage(request, text, self.model)
        details = raw.get("prompt_tokens_details")
        cached_raw = details.get("cached_tokens") if isinstance(details, dict) else None
        cached = token_count(cached_raw)
        if cached is None and cached_raw is not None:
            self._say_usage(
                f"usage.prompt_tokens_details.cached_tokens = {shown(cached_raw, self._redact)}, "
                "not a token count (no cached tokens counted)"
            )
        return Usage(
            prompt, completion, estimated=False, cached_input_tokens=min(cached or 0, prompt)
        )

    def _say_usage(self, refused: str | None) -> None:
        """Say once per provider that the server's usage was refused (``refused``: why)."""
        if refused is None or self._usage_said:
            return
        self._usage_said = True
        if self._notify is not None:
            line = f"{self.model}: the server's reply has {refused}; token counts are estimated"
            self._notify(self._redact(line))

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
        deadline: float | None = None
        failure: Failure | None = None
        while True:
            t0 = self._clock()
            if deadline is None:
                deadline = t0 + (self.total_timeout_s or math.inf)
            if deadline - t0 <= 0:  # no attempt starts past the deadline
                raise self._expired(attempts, request, failure)
            attempts += 1
            kwargs = self._kwargs(request, self.structured)
            completion: Any = None
            error: Exception | None = None
            try:
                completion = self._call(kwargs, deadline - t0)
            except DeadlineReached:
                raise self._expired(attempts, request, None) from None
            except Exception as exc:  # classified below; never leaks as a traceback
                error = exc
            t1 = self._clock()
            outcome = classify(error) if error else self._response(completion, request, t1 - t0)
            if isinstance(outcome, Response):
                return outcome
            failure = outcome
            if failure.kind == "response_format" and "response_format" in kwargs and not fell_back:
                self.structured = False
                fell_back = True
                attempts -= 1
                continue
            if not failure.retryable:
                raise self._error(failure, attempts, request)
            left = deadline - t1
            if left <= 0:
                raise self._expired(attempts, request, failure)
            if attempts > self.max_retries:
                raise self._error(failure, attempts, request)
            wait = self.backoff.delay_within(attempts, self._rng, failure.retry_after, left)
            if wait is None:  # the server's Retry-After or the backoff reaches the deadline
                raise self._expired(attempts, request, failure)
            self._sleep(wait)
