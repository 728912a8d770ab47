"""LLM providers: the protocol, OpenAI-compatible servers, scripts, replays, usage, cost, budgets.

Every pipeline stage calls ``provider.complete(Request(stage, messages, json_schema))`` and gets a
``Response`` (text, usage, latency, model). ``make_provider(spec)`` builds the provider of a model
spec (``openai/gpt-4.1``, ``azure/<deployment>``, ``ollama/<m>``, ``vllm/<m>``, ``lmstudio/<m>``,
``llamacpp/<m>``, a bare name with a base URL, ``scripted/<reference.yaml>``,
``replay/<session.jsonl>``, ``manual`` (replies written by hand as files));
``MeteredProvider`` adds budgets, metering and logging; ``estimate_cached_tokens`` estimates
prompt-cache hits offline.
"""

from __future__ import annotations

from ..errors import BudgetExceeded, LLMConfigError, LLMError, ReplayMismatch, ScriptExhausted
from .base import Message, Provider, Request, Response, Usage
from .budget import Budget, MeteredProvider
from .cache import estimate_cached_tokens, requests_from_session
from .factory import make_provider
from .manual import ManualInterrupted, ManualProvider, ManualTimeout
from .models import ModelSpec, configured_model, parse_model_spec, resolve_api_key
from .openai_compat import OpenAICompatProvider
from .redact import redact
from .replay import LLM_EVENT, ReplayProvider, exchange_from_record, exchange_record
from .retry import Backoff
from .scripted import ScriptedProvider
from .tokens import count_message_tokens, count_tokens
from .usage import Price, PriceTable, UsageMeter, cost_usd, estimate_usage, load_prices

__all__ = [
    "LLM_EVENT",
    "Backoff",
    "Budget",
    "BudgetExceeded",
    "LLMConfigError",
    "LLMError",
    "ManualInterrupted",
    "ManualProvider",
    "ManualTimeout",
    "Message",
    "MeteredProvider",
    "ModelSpec",
    "OpenAICompatProvider",
    "Price",
    "PriceTable",
    "Provider",
    "ReplayMismatch",
    "ReplayProvider",
    "Request",
    "Response",
    "ScriptExhausted",
    "ScriptedProvider",
    "Usage",
    "UsageMeter",
    "configured_model",
    "cost_usd",
    "count_message_tokens",
    "count_tokens",
    "estimate_cached_tokens",
    "estimate_usage",
    "exchange_from_record",
    "exchange_record",
    "load_prices",
    "make_provider",
    "parse_model_spec",
    "redact",
    "requests_from_session",
    "resolve_api_key",
]
