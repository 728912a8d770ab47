"""Model prices: the price table (package ``prices.yaml`` plus a user file) and its lookup.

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
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from ..errors import Problem, ValidationError
from ..yamltext import parse_yaml, read_yaml
from .base import Usage
from .tokens import split_model

PRICES_ENV = "LAN2CB_PRICES"
"""Environment variable naming a user price file."""

_DATE_SUFFIX = re.compile(r"-\d{4}-\d{2}-\d{2}$")

__all__ = ["FREE", "PRICES_ENV", "Price", "PriceTable", "load_prices"]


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
    models, free = _parse_table(parse_yaml(text), "lan2cb/llm/prices.yaml")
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
        data = read_yaml(path, what="the price file", allow_empty=True)
        user_models, user_free = _parse_table(data, str(path))
        models.update(user_models)
        free |= user_free
    return PriceTable(MappingProxyType(models), frozenset(free))
