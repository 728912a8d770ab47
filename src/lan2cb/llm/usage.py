"""Token usage and cost: the price table, ``cost_usd``, usage estimates and the ``UsageMeter``.

Prices are USD per million tokens, from the package's ``prices.yaml`` (OpenAI list prices),
extended or overridden by a YAML file of the same shape named by ``LAN2CB_PRICES`` or passed to
:func:`load_prices`::

    free_providers: [ollama, vllm, lmstudio, llamacpp, scripted]
    models:
      gpt-4.1: {input: 2.00, cached_input: 0.50, output: 8.00}
      azure/my-deployment: {input: 2.50, output: 10.00}   # cached_input defaults to input

Models of the free providers cost 0; a model not in the table costs None ("unknown"), never 0.
"""

from __future__ import annotations

import functools
import importlib.resources
import json
import os
import re
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import yaml

from ..errors import Problem, ValidationError
from .base import Request, Response, Usage
from .tokens import count_message_tokens, count_tokens, split_model

PRICES_ENV = "LAN2CB_PRICES"
"""Environment variable naming a user price file."""

_DATE_SUFFIX = re.compile(r"-\d{4}-\d{2}-\d{2}$")

__all__ = [
    "Price",
    "PriceTable",
    "UsageMeter",
    "cost_usd",
    "count_tokens",
    "estimate_usage",
    "load_prices",
]


@dataclass(frozen=True)
class Price:
    """Prices of one model, USD per million tokens.

    Attributes:
        input: per million uncached prompt tokens, USD.
        cached_input: per million prompt tokens served from the prompt cache, USD.
        output: per million completion tokens, USD.

    Example:
        p = Price(input=2.0, cached_input=0.5, output=8.0)  # gpt-4.1
    """

    input: float
    cached_input: float
    output: float

    def cost(self, usage: Usage) -> float:
        """Cost of ``usage`` at these prices.

        Args:
            usage: token counts (``cached_input_tokens`` is part of ``input_tokens``).

        Returns:
            The cost, USD.

        Example:
            usd = Price(2.0, 0.5, 8.0).cost(Usage(48_700, 12_330, False))  # 0.19604
        """
        cached = min(max(usage.cached_input_tokens, 0), usage.input_tokens)
        fresh = usage.input_tokens - cached
        return (
            fresh * self.input + cached * self.cached_input + usage.output_tokens * self.output
        ) / 1e6


FREE = Price(0.0, 0.0, 0.0)


@dataclass(frozen=True)
class PriceTable:
    """Model prices and the providers that cost nothing.

    Attributes:
        models: price per lower-cased model key (a bare name or a full label).
        free_providers: lower-cased provider prefixes whose models cost 0.

    Example:
        price = load_prices().price_for("openai/gpt-4.1")
    """

    models: Mapping[str, Price]
    free_providers: frozenset[str]

    def price_for(self, model: str) -> Price | None:
        """The price of a model label, or None when it is unknown.

        Args:
            model: ``"openai/gpt-4.1"``, ``"gpt-4.1-2025-04-14"``, ``"ollama/llama3.1"``,
                ``"azure/my-deployment"`` ...

        Returns:
            The full label's entry, else :data:`FREE` for a free provider, else the bare name's
            entry (a dated snapshot uses its base name), else None.

        Example:
            table.price_for("ollama/qwen2.5")  # Price(0.0, 0.0, 0.0)
        """
        key = model.strip().lower()
        if key in self.models:
            return self.models[key]
        provider, name = split_model(key)
        if provider == "replay":
            return self.price_for(name)
        if provider is not None and provider in self.free_providers:
            return FREE
        for candidate in (name, _DATE_SUFFIX.sub("", name)):
            if candidate in self.models:
                return self.models[candidate]
        return None


def _number(value: Any, where: str, problems: list[Problem], file: str) -> float | None:
    if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
        problems.append(
            Problem(
                where,
                f"must be a non-negative number (USD per million tokens), got {value!r}",
                file,
            )
        )
        return None
    return float(value)


def _parse_table(data: Any, file: str) -> tuple[dict[str, Price], set[str]]:
    problems: list[Problem] = []
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ValidationError([Problem("", "a price file must be a mapping with 'models'", file)])
    unknown = set(data) - {"models", "free_providers"}
    for k in sorted(map(str, unknown)):
        problems.append(Problem(k, "unknown key (expected 'models' and 'free_providers')", file))
    free = data.get("free_providers") or []
    if not isinstance(free, list) or not all(isinstance(p, str) for p in free):
        problems.append(Problem("free_providers", "must be a list of provider names", file))
        free = []
    models: dict[str, Price] = {}
    raw_models = data.get("models") or {}
    if not isinstance(raw_models, dict):
        problems.append(
            Problem("models", "must map model names to {input, cached_input, output}", file)
        )
        raw_models = {}
    for name, entry in raw_models.items():
        where = f"models.{name}"
        if not isinstance(entry, dict) or not {"input", "output"} <= set(entry):
            problems.append(
                Problem(
                    where,
                    "must be a mapping with 'input' and 'output' (and optionally 'cached_input')",
                    file,
                )
            )
            continue
        extra = set(entry) - {"input", "cached_input", "output"}
        if extra:
            problems.append(Problem(where, f"unknown keys {sorted(map(str, extra))}", file))
        inp = _number(entry["input"], f"{where}.input", problems, file)
        out = _number(entry["output"], f"{where}.output", problems, file)
        cached = (
            _number(entry["cached_input"], f"{where}.cached_input", problems, file)
            if "cached_input" in entry
            else inp
        )
        if inp is not None and out is not None and cached is not None:
            models[str(name).lower()] = Price(inp, cached, out)
    if problems:
        raise ValidationError(problems)
    return models, {p.lower() for p in free}


@functools.lru_cache(maxsize=1)
def _package_table() -> tuple[tuple[tuple[str, Price], ...], frozenset[str]]:
    text = (importlib.resources.files("lan2cb.llm") / "prices.yaml").read_text(encoding="utf-8")
    models, free = _parse_table(yaml.safe_load(text), "lan2cb/llm/prices.yaml")
    return tuple(models.items()), frozenset(free)


def load_prices(
    path: str | Path | None = None, *, env: Mapping[str, str] | None = None
) -> PriceTable:
    """The package price table, extended and overridden by a user price file.

    Args:
        path: a YAML price file (see the module docstring); when None, the file named by the
            ``LAN2CB_PRICES`` environment variable, if set.
        env: the environment to read ``LAN2CB_PRICES`` from; ``os.environ`` when None.

    Returns:
        The merged :class:`PriceTable` (user entries win; free providers are the union).

    Raises:
        ValidationError: the user file is missing, not YAML, or malformed (one problem per field).

    Example:
        prices = load_prices("my_prices.yaml")
    """
    base_models, base_free = _package_table()
    models = dict(base_models)
    free = set(base_free)
    if path is None:
        path = (os.environ if env is None else env).get(PRICES_ENV) or None
    if path is not None:
        file = str(path)
        try:
            data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
        except OSError as exc:
            raise ValidationError(
                [Problem("", f"cannot read the price file: {exc.strerror}", file)]
            ) from None
        except yaml.YAMLError as exc:
            raise ValidationError([Problem("", f"not valid YAML: {exc}", file)]) from None
        user_models, user_free = _parse_table(data, file)
        models.update(user_models)
        free |= user_free
    return PriceTable(MappingProxyType(models), frozenset(free))


def cost_usd(model: str, usage: Usage, prices: PriceTable | None = None) -> float | None:
    """Cost of one call's usage, or None when the model's price is unknown.

    Args:
        model: the model label (``Response.model``), e.g. ``"openai/gpt-4.1"``.
        usage: the call's token usage.
        prices: the price table; :func:`load_prices` (package + ``LAN2CB_PRICES``) when None.

    Returns:
        The cost, USD; 0.0 for free providers; None for unknown models.

    Example:
        usd = cost_usd("openai/gpt-4.1", Usage(48_700, 12_330, False))  # 0.19604
    """
    price = (prices or load_prices()).price_for(model)
    return None if price is None else price.cost(usage)


def estimate_usage(request: Request, text: str, model: str) -> Usage:
    """Usage counted by lan2cb for a call whose server reported none.

    Args:
        request: the request (its messages, and its JSON Schema, count as input).
        text: the reply text (counts as output).
        model: the model label (chooses the tokenizer).

    Returns:
        A :class:`Usage` with ``estimated=True``.

    Example:
        usage = estimate_usage(request, reply_text, "ollama/llama3.1")
    """
    schema = json.dumps(request.json_schema) if request.json_schema is not None else ""
    n_in, _ = count_message_tokens(request.messages, model, extra_text=schema)
    n_out, _ = count_tokens(text, model)
    return Usage(input_tokens=n_in, output_tokens=n_out, estimated=True)


@dataclass
class _Tally:
    calls: int = 0
    errors: int = 0
    input_tokens: int = 0
    output_tokens: int = 0
    cached_input_tokens: int = 0
    cost_usd: float | None = 0.0
    estimated: bool = False
    latency_s: float = 0.0

    def add(self, usage: Usage, cost: float | None, latency_s: float) -> None:
        self.calls += 1
        self.input_tokens += usage.input_tokens
        self.output_tokens += usage.output_tokens
        self.cached_input_tokens += usage.cached_input_tokens
        self.cost_usd = None if cost is None or self.cost_usd is None else self.cost_usd + cost
        self.estimated = self.estimated or usage.estimated
        self.latency_s += latency_s

    def as_dict(self) -> dict[str, Any]:
        return {
            "calls": self.calls,
            "errors": self.errors,
            "input_tokens": self.input_tokens,
            "output_tokens": self.output_tokens,
            "cached_input_tokens": self.cached_input_tokens,
            "cost_usd": None if self.cost_usd is None else round(self.cost_usd, 6),
            "estimated": self.estimated,
            "latency_s": round(self.latency_s, 3),
        }


@dataclass
class UsageMeter:
    """Accumulates the usage and cost of every response, in total and per stage (thread-safe).

    A cost is None ("unknown") as soon as one counted response had a model of unknown price.

    Attributes:
        prices: the price table costs are computed with (:func:`load_prices` when None).

    Example:
        meter = UsageMeter(); meter.add(response); meter.summary()["cost_usd"]
    """

    prices: PriceTable | None = None
    _total: _Tally = field(default_factory=_Tally, init=False, repr=False)
    _stages: dict[str, _Tally] = field(default_factory=dict, init=False, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.prices is None:
            self.prices = load_prices()

    def add(self, response: Response) -> float | None:
        """Count one response.

        Args:
            response: a provider's response (its ``model`` chooses the price).

        Returns:
            The cost of this call, USD (None when unknown).

        Example:
            usd = meter.add(provider.complete(request))
        """
        cost = cost_usd(response.model, response.usage, self.prices)
        with self._lock:
            self._total.add(response.usage, cost, response.latency_s)
            self._stages.setdefault(response.stage, _Tally()).add(
                response.usage, cost, response.latency_s
            )
        return cost

    def add_error(self, stage: str) -> None:
        """Count one call of ``stage`` that failed for good (it used no counted tokens).

        Args:
            stage: the stage of the failed request.

        Example:
            meter.add_error("code")
        """
        with self._lock:
            self._total.errors += 1
            self._stages.setdefault(stage, _Tally()).errors += 1

    @property
    def calls(self) -> int:
        """Number of responses counted so far.

        Example:
            if meter.calls >= 40: ...
        """
        return self._total.calls

    @property
    def cost_usd(self) -> float | None:
        """Total cost so far, USD (None when some model's price is unknown).

        Example:
            spent = meter.cost_usd or 0.0
        """
        return self._total.cost_usd

    def summary(self) -> dict[str, Any]:
        """Totals and per-stage figures as a JSON-able dict (``result.json``'s ``llm`` block).

        Returns:
            ``{"calls", "errors", "input_tokens", "output_tokens", "cached_input_tokens",
            "cost_usd" (USD, None if unknown), "estimated" (any count estimated), "latency_s"
            (summed, s), "by_stage": {stage: {the same keys}}}``.

        Example:
            result["llm"] = meter.summary()
        """
        with self._lock:
            out = self._total.as_dict()
            out["by_stage"] = {s: t.as_dict() for s, t in self._stages.items()}
        return out
