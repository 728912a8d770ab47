"""``make_provider``: one model spec in, a ready provider out."""

from __future__ import annotations

import random
import time
from collections.abc import Callable, Mapping
from pathlib import Path

from ..errors import LLMConfigError
from .base import Provider
from .manual import ManualProvider
from .models import MANUAL, configured_model, parse_model_spec, resolve_api_key
from .openai_compat import OpenAICompatProvider
from .replay import ReplayProvider
from .retry import DEFAULT_TOTAL_TIMEOUT_S, Backoff
from .scripted import ScriptedProvider

__all__ = ["make_provider"]


def make_provider(
    model: str | None,
    *,
    base_url: str | None = None,
    api_key_env: str | None = None,
    timeout_s: float = 120.0,
    max_retries: int = 4,
    structured: bool | None = None,
    temperature: float | None = None,
    backoff: Backoff | None = None,
    sleep: Callable[[float], None] = time.sleep,
    rng: random.Random | None = None,
    env: Mapping[str, str] | None = None,
    manual_dir: str | Path | None = None,
    manual_timeout_s: float | None = None,
    notify: Callable[[str], None] | None = None,
    total_timeout_s: float | None = DEFAULT_TOTAL_TIMEOUT_S,
) -> Provider:
    """The provider for a model spec (see :mod:`lan2cb.llm.models` for the specs and presets).

    Args:
        model: ``"openai/gpt-4.1"``, ``"ollama/llama3.1"``, a bare name, ``"scripted/<yaml>"``,
            ``"replay/<session.jsonl>"``, ``"manual"``; None: ``LAN2CB_MODEL``, else ``openai/gpt-4.1`` when
            ``OPENAI_API_KEY`` is set.
        base_url: the server's base URL (overrides the preset; ``LAN2CB_BASE_URL`` when None).
        api_key_env: NAME of the environment variable holding the key (never the key itself).
        timeout_s: per-attempt timeout, seconds.
        max_retries: retries after the first attempt of a call.
        structured: request JSON-Schema structured output; None keeps the preset's default.
        temperature: sampling temperature; None sends none.
        backoff: retry delays; the defaults of :class:`~lan2cb.llm.retry.Backoff` when None.
        sleep: waits between attempts, seconds (inject a recorder in tests).
        rng: random source of the backoff jitter.
        env: the environment; ``os.environ`` when None.
        manual_dir: for ``"manual"``: the folder of the request and reply files (the CLI uses
            ``<run folder>/manual``); ignored by the other specs.
        manual_timeout_s: for ``"manual"``: longest wait for one reply, seconds (None: forever).
        notify: for ``"manual"``: called with one line per request saying where it waits.
        total_timeout_s: for OpenAI-compatible servers: longest time of one call, every attempt
            and wait included (``--llm-timeout``; default 300), seconds; None: no total limit.
            Ignored by ``"manual"`` (it waits ``manual_timeout_s``), scripted and replay specs.

    Returns:
        An :class:`~lan2cb.llm.openai_compat.OpenAICompatProvider`, a
        :class:`~lan2cb.llm.scripted.ScriptedProvider`, a
        :class:`~lan2cb.llm.replay.ReplayProvider` or a
        :class:`~lan2cb.llm.manual.ManualProvider`.

    Raises:
        LLMConfigError: no model configured, a bad spec, a missing key/endpoint variable, or
            ``"manual"`` without ``manual_dir``.
        ValidationError: a scripted/replay file is malformed.

    Example:
        provider = make_provider("ollama/qwen2.5-coder:7b", timeout_s=300)
    """
    spec_text = model if model is not None else configured_model(env)
    if spec_text is None:
        raise LLMConfigError(
            "no model configured: pass --model (e.g. openai/gpt-4.1, ollama/llama3.1) "
            "or set LAN2CB_MODEL (or OPENAI_API_KEY for openai/gpt-4.1)"
        )
    spec = parse_model_spec(
        spec_text, base_url=base_url, api_key_env=api_key_env, structured=structured, env=env
    )
    if spec.provider == "scripted":
        return ScriptedProvider(spec.name)
    if spec.provider == "replay":
        return ReplayProvider(spec.name)
    if spec.provider == MANUAL:
        if manual_dir is None:
            raise LLMConfigError(
                "--model manual needs a folder for its request and reply files: "
                "use it with 'lan2cb run MISSION --model manual'"
            )
        return ManualProvider(manual_dir, timeout_s=manual_timeout_s, notify=notify)
    return OpenAICompatProvider(
        spec,
        api_key=resolve_api_key(spec, env),
        timeout_s=timeout_s,
        max_retries=max_retries,
        temperature=temperature,
        backoff=backoff,
        sleep=sleep,
        rng=rng,
        total_timeout_s=total_timeout_s,
    )
