"""``make_provider``: one model spec in, a ready provider out; ``check_base_url``: a server URL
checked before any call (scheme http or https, a host, IPv6 addresses in brackets, a port in
1..65535, no spaces or control characters)."""

from __future__ import annotations

import ipaddress
import os
import random
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from urllib.parse import urlsplit

from ..errors import LLMConfigError
from .base import Provider
from .manual import ManualProvider
from .models import (
    AZURE_ENDPOINT_ENV,
    BASE_URL_ENV,
    MANUAL,
    ModelSpec,
    configured_model,
    parse_model_spec,
    resolve_api_key,
)
from .openai_compat import OpenAICompatProvider
from .replay import ReplayProvider
from .retry import DEFAULT_TOTAL_TIMEOUT_S, Backoff
from .scripted import ScriptedProvider

__all__ = ["check_base_url", "make_provider"]

_EXAMPLE = "e.g. http://127.0.0.1:8000/v1 or http://[::1]:8000/v1"


def check_base_url(url: str, source: str = "--base-url") -> None:
    """Refuse a server URL no HTTP client can call, with one line naming ``source``.

    Args:
        url: the base URL (``--base-url``, ``LAN2CB_BASE_URL``, an Azure endpoint).
        source: where it came from, named in the message.

    Raises:
        LLMConfigError: no http/https scheme, no host, an IPv6 address without its brackets or
            with a broken one, a port that is not a number in 1..65535, a space or control
            character.

    Example:
        check_base_url("http://[::1:1/v1")  # LLMConfigError: ... the IPv6 address has no closing ']'
    """
    shown = repr(url) if len(url) <= 120 else repr(url[:117] + "...")
    where = f"{source} {shown}"
    if not url.strip():
        raise LLMConfigError(f"{source} is empty: give the server's URL, {_EXAMPLE}")
    if any(ch.isspace() or not ch.isprintable() for ch in url):
        raise LLMConfigError(f"{where}: a URL has no spaces or control characters")
    scheme, sep, _ = url.partition("://")
    if not sep:
        raise LLMConfigError(f"{where}: no scheme: write it with http:// or https://, {_EXAMPLE}")
    if scheme.lower() not in ("http", "https"):
        raise LLMConfigError(f"{where}: the scheme must be http or https, not {scheme!r}")
    reason = _netloc_problem(url)
    if reason is not None:
        raise LLMConfigError(f"{where}: {reason} ({_EXAMPLE})")


def _netloc_problem(url: str) -> str | None:
    """Why the host and port of an http(s) URL are not valid, or None."""
    netloc = url.partition("://")[2].split("/", 1)[0].split("?", 1)[0].split("#", 1)[0]
    host_port = netloc.rpartition("@")[2]
    if host_port.startswith("["):
        address, closed, rest = host_port[1:].partition("]")
        if not closed:
            return "the IPv6 address has no closing ']'"
        try:
            ipaddress.IPv6Address(address.split("%", 1)[0])
        except ValueError:
            return f"[{address}] is not an IPv6 address"
        if rest and not rest.startswith(":"):
            return f"{rest!r} after the IPv6 address is not a port (write ]:PORT)"
        port = rest[1:] if rest else None
    elif "]" in host_port:
        return "a ']' without its '[' (an IPv6 address is written in brackets: [::1])"
    else:
        host, colon, port_text = host_port.partition(":")
        if ":" in port_text:
            return "an IPv6 address must be in brackets: http://[::1]:PORT/v1"
        if not host:
            return "no host"
        port = port_text if colon else None
    if port is not None and not (port.isascii() and port.isdigit() and 0 < int(port) < 65536):
        return f"the port {port!r} is not a number from 1 to 65535"
    try:
        parts = urlsplit(url)
        _ = parts.port
    except ValueError as exc:  # anything the checks above missed
        return str(exc)
    if not parts.hostname:
        return "no host"
    return None


def _url_source(spec: ModelSpec, base_url: str | None, env: Mapping[str, str]) -> str:
    """Where ``spec.base_url`` came from, for the message of :func:`check_base_url`."""
    if base_url:
        return "--base-url"
    if spec.provider == "azure":
        return AZURE_ENDPOINT_ENV
    return BASE_URL_ENV if env.get(BASE_URL_ENV) else f"the {spec.provider} preset's base URL"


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
        notify: for ``"manual"``: called with one line per request saying where it waits; for
            OpenAI-compatible servers: called once if the server's usage counts are refused.
        total_timeout_s: for OpenAI-compatible servers: longest time of one call, every attempt
            and wait included (``--llm-timeout``; default 300), seconds; None: no total limit.
            Ignored by ``"manual"`` (it waits ``manual_timeout_s``), scripted and replay specs.

    Returns:
        An :class:`~lan2cb.llm.openai_compat.OpenAICompatProvider`, a
        :class:`~lan2cb.llm.scripted.ScriptedProvider`, a
        :class:`~lan2cb.llm.replay.ReplayProvider` or a
        :class:`~lan2cb.llm.manual.ManualProvider`.

    Raises:
        LLMConfigError: no model configured, a bad spec, a missing key/endpoint variable, a
            base URL no client can call (:func:`check_base_url`), or ``"manual"`` without
            ``manual_dir``.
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
    if base_url is not None and not base_url.strip():
        check_base_url(base_url)  # an empty --base-url is refused, never the preset's used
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
    if spec.base_url is not None:
        check_base_url(
            spec.base_url, _url_source(spec, base_url, os.environ if env is None else env)
        )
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
        notify=notify,
    )
