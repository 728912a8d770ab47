"""Model specs: which server, which model, which key variable, structured output or not.

A model spec is ``<provider>/<model>`` or a bare model name:

==================  ==============================  ======================  ==========
spec                base URL (``--base-url`` wins)  API key variable        structured
==================  ==============================  ======================  ==========
openai/<model>      https://api.openai.com/v1       OPENAI_API_KEY          yes
azure/<deployment>  $AZURE_OPENAI_ENDPOINT          AZURE_OPENAI_API_KEY    yes
ollama/<model>      http://localhost:11434/v1       none needed             no
vllm/<model>        http://localhost:8000/v1        none needed             no
lmstudio/<model>    http://localhost:1234/v1        none needed             no
llamacpp/<model>    http://localhost:8080/v1        none needed             no
<model> + base URL  the base URL (any server)       none needed             no
<model> alone       as openai/<model>
scripted/<path>     a reference.yaml of scripted responses (no server)
replay/<path>       a session.jsonl to replay (no server)
manual              answered by hand: requests are files in the run folder's ``manual/``
==================  ==============================  ======================  ==========

Defaults come from the environment: ``LAN2CB_MODEL`` (the spec), ``LAN2CB_BASE_URL`` (the base
URL), ``LAN2CB_API_KEY`` (a key for any server, after the provider's own variable), and for Azure
``OPENAI_API_VERSION`` (default ``2024-10-21``). Keys are read from environment variables only.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from ..errors import LLMConfigError

MODEL_ENV = "LAN2CB_MODEL"
BASE_URL_ENV = "LAN2CB_BASE_URL"
API_KEY_ENV = "LAN2CB_API_KEY"
AZURE_ENDPOINT_ENV = "AZURE_OPENAI_ENDPOINT"
AZURE_VERSION_ENV = "OPENAI_API_VERSION"
DEFAULT_AZURE_API_VERSION = "2024-10-21"
DEFAULT_OPENAI_MODEL = "openai/gpt-4.1"
"""The model used when only ``OPENAI_API_KEY`` is configured."""
DUMMY_API_KEY = "not-needed"
"""Sent to servers that need no key (the SDK insists on one)."""


@dataclass(frozen=True)
class Preset:
    """Defaults of one provider prefix.

    Attributes:
        base_url: default base URL, or None (Azure: from ``AZURE_OPENAI_ENDPOINT``).
        key_env: environment variable holding the API key, or None when none is needed.
        structured: whether JSON-Schema structured output is requested by default.

    Example:
        PRESETS["ollama"].base_url  # "http://localhost:11434/v1"
    """

    base_url: str | None
    key_env: str | None
    structured: bool


PRESETS: Mapping[str, Preset] = MappingProxyType(
    {
        "openai": Preset("https://api.openai.com/v1", "OPENAI_API_KEY", True),
        "azure": Preset(None, "AZURE_OPENAI_API_KEY", True),
        "ollama": Preset("http://localhost:11434/v1", None, False),
        "vllm": Preset("http://localhost:8000/v1", None, False),
        "lmstudio": Preset("http://localhost:1234/v1", None, False),
        "llamacpp": Preset("http://localhost:8080/v1", None, False),
    }
)
"""Provider prefixes of OpenAI-compatible servers and their defaults."""

OFFLINE_PROVIDERS: tuple[str, ...] = ("scripted", "replay")
"""Prefixes that need no server: ``scripted/<reference.yaml>``, ``replay/<session.jsonl>``."""

MANUAL = "manual"
"""The spec of the manual provider (no server: a person or another program writes the replies)."""

_ENV_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class ModelSpec:
    """A parsed model spec.

    Attributes:
        provider: a :data:`PRESETS` key, ``"compat"`` (a bare name on a given base URL),
            ``"scripted"``, ``"replay"`` or ``"manual"``.
        name: the model (or Azure deployment) name sent to the server; a path for
            scripted/replay; ``"manual"`` for manual.
        base_url: the server's base URL (Azure: the endpoint), None for scripted/replay/manual.
        key_env: the environment variable the key is read from (None: no key needed).
        structured: whether to request JSON-Schema structured output.
        api_version: Azure API version, None elsewhere.

    Example:
        spec = parse_model_spec("ollama/llama3.1:8b")  # base_url http://localhost:11434/v1
    """

    provider: str
    name: str
    base_url: str | None
    key_env: str | None
    structured: bool
    api_version: str | None = None

    @property
    def label(self) -> str:
        """The model label used in logs and price look-ups: ``provider/name`` (bare for compat).

        Returns:
            E.g. ``"openai/gpt-4.1"``, ``"ollama/llama3.1"``, ``"manual"``, or ``"qwen2.5"`` on a
            generic server.

        Example:
            provider.model == spec.label
        """
        if self.provider == MANUAL:
            return MANUAL
        return self.name if self.provider == "compat" else f"{self.provider}/{self.name}"


def check_env_name(name: str) -> str:
    """``name`` if it is a valid environment variable name (keys must never be passed as values).

    Args:
        name: the name of an environment variable, e.g. ``"MY_SERVER_KEY"``.

    Returns:
        ``name`` unchanged.

    Raises:
        LLMConfigError: ``name`` is not an environment variable name (the value is not echoed,
            in case it is a key).

    Example:
        check_env_name("OPENAI_API_KEY")
    """
    if not isinstance(name, str) or not _ENV_NAME.match(name):
        raise LLMConfigError(
            "api_key_env must be the NAME of an environment variable holding the key "
            "(letters, digits, underscores), not the key itself"
        )
    return name


def parse_model_spec(
    spec: str,
    *,
    base_url: str | None = None,
    api_key_env: str | None = None,
    structured: bool | None = None,
    env: Mapping[str, str] | None = None,
) -> ModelSpec:
    """Parse a model spec with its presets (see the module docstring's table).

    Args:
        spec: ``"openai/gpt-4.1"``, ``"azure/<deployment>"``, ``"ollama/llama3.1"``,
            ``"vllm/<hf-repo/name>"``, ``"lmstudio/<m>"``, ``"llamacpp/<m>"``, a bare model name,
            ``"scripted/<path>"``, ``"replay/<path>"`` or ``"manual"``.
        base_url: overrides the preset's base URL; with a bare name it selects a generic
            OpenAI-compatible server; when None, ``LAN2CB_BASE_URL`` if set.
        api_key_env: the environment variable to read the key from (overrides the preset's).
        structured: request JSON-Schema structured output; None keeps the preset's default.
        env: the environment; ``os.environ`` when None.

    Returns:
        The :class:`ModelSpec`.

    Raises:
        LLMConfigError: an empty spec, an unknown provider prefix without a base URL, an Azure
            spec without endpoint, or a bad ``api_key_env``.

    Example:
        spec = parse_model_spec("qwen2.5-coder", base_url="http://gpu-box:8000/v1")
    """
    env = os.environ if env is None else env
    if not isinstance(spec, str) or not spec.strip():
        raise LLMConfigError("the model spec is empty: give e.g. --model openai/gpt-4.1")
    spec = spec.strip()
    if spec.lower() == MANUAL:
        return ModelSpec(MANUAL, MANUAL, None, None, False)
    if api_key_env is not None:
        check_env_name(api_key_env)
    base_url = base_url or env.get(BASE_URL_ENV) or None
    prefix, sep, rest = spec.partition("/")
    prefix = prefix.lower()
    if sep and prefix in OFFLINE_PROVIDERS:
        if not rest:
            raise LLMConfigError(f"model spec {spec!r} needs a path after '{prefix}/'")
        return ModelSpec(prefix, rest, None, None, False)
    if sep and not rest:
        raise LLMConfigError(f"model spec {spec!r} has no model name after '{prefix}/'")
    if sep and prefix in PRESETS:
        preset = PRESETS[prefix]
        url = base_url or preset.base_url
        version = None
        if prefix == "azure":
            url = base_url or env.get(AZURE_ENDPOINT_ENV) or None
            if not url:
                raise LLMConfigError(
                    f"{spec}: no Azure endpoint: set {AZURE_ENDPOINT_ENV} "
                    "(https://<resource>.openai.azure.com) or pass --base-url"
                )
            version = env.get(AZURE_VERSION_ENV) or DEFAULT_AZURE_API_VERSION
        return ModelSpec(
            prefix,
            rest,
            url,
            api_key_env or preset.key_env,
            preset.structured if structured is None else structured,
            version,
        )
    if base_url:
        return ModelSpec(
            "compat",
            spec,
            base_url,
            api_key_env,
            bool(structured) if structured is not None else False,
        )
    if sep:
        known = ", ".join(f"{p}/" for p in (*PRESETS, *OFFLINE_PROVIDERS))
        raise LLMConfigError(
            f"unknown provider {prefix!r} in model spec {spec!r}: use one of {known} or {MANUAL}, "
            "or pass --base-url for any OpenAI-compatible server"
        )
    return parse_model_spec(
        f"openai/{spec}", base_url=None, api_key_env=api_key_env, structured=structured, env={}
    )


def resolve_api_key(spec: ModelSpec, env: Mapping[str, str] | None = None) -> str:
    """The API key for ``spec``, read from the environment only.

    Args:
        spec: the parsed spec (its ``key_env`` is tried first, then ``LAN2CB_API_KEY``); a key
            is required for openai/azure and whenever ``key_env`` was named explicitly.
        env: the environment; ``os.environ`` when None.

    Returns:
        The key, or :data:`DUMMY_API_KEY` for servers that need none.

    Raises:
        LLMConfigError: the provider needs a key and none of its variables is set (the message
            names the variables to set).

    Example:
        key = resolve_api_key(parse_model_spec("openai/gpt-4.1"))
    """
    env = os.environ if env is None else env
    names = [n for n in (spec.key_env, API_KEY_ENV) if n]
    for name in names:
        value = env.get(name, "").strip()
        if value:
            return value
    if spec.provider in ("openai", "azure") or spec.key_env is not None:
        raise LLMConfigError(
            f"{spec.label}: no API key: set the environment variable {' or '.join(names)}"
        )
    return DUMMY_API_KEY


def configured_model(env: Mapping[str, str] | None = None) -> str | None:
    """The model spec configured by the environment, or None when none is.

    Args:
        env: the environment; ``os.environ`` when None.

    Returns:
        ``LAN2CB_MODEL`` if set, else :data:`DEFAULT_OPENAI_MODEL` when ``OPENAI_API_KEY`` is
        set, else None (the CLI then replays a mission's reference.yaml).

    Example:
        spec = cli_model or configured_model()
    """
    env = os.environ if env is None else env
    model = env.get(MODEL_ENV, "").strip()
    if model:
        return model
    if env.get("OPENAI_API_KEY", "").strip():
        return DEFAULT_OPENAI_MODEL
    return None
