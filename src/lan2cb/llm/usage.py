"""Token usage and cost: ``cost_usd``, usage estimates and the ``UsageMeter``.

Prices come from :mod:`lan2cb.llm.pricing` (the package's ``prices.yaml``, extended or overridden
by a file named by ``LAN2CB_PRICES``); :class:`Price`, :class:`PriceTable` and :func:`load_prices`
are re-exported here. Models of the free providers cost 0; a model not in the table costs None
("unknown"), never 0.

Reference responses (the ``scripted`` provider, also when a run of it is replayed) cost nothing to
serve, but they stand for what a strong model writes: the pipeline prices them at
:data:`REFERENCE_MODEL`'s prices (``UsageMeter.add(response, priced_as=...)``, done by
:class:`~lan2cb.llm.budget.MeteredProvider`), so the total, every stage and the ``--max-cost``
budget all use the same prices, and ``summary()["priced_as"]`` says so.

No count beyond :data:`MAX_TOKENS` is believed: :func:`token_count` refuses it (the provider then
estimates the call's usage), and the meter and :func:`cost_usd` clamp any larger count they are
given (say from a replayed session log) to it, so a cost is always a finite float.
"""

from __future__ import annotations

import json
import threading
from dataclasses import dataclass, field, replace
from typing import Any

from .base import Request, Response, Usage
from .pricing import FREE, PRICES_ENV, Price, PriceTable, load_prices
from .tokens import count_message_tokens, count_tokens, split_model

MAX_TOKENS = 10**12
"""Largest token count believed from a server (more is no plausible count of one call)."""

REFERENCE_MODEL = "openai/gpt-4.1"
"""The model whose prices reference (scripted) responses are shown and budgeted at."""

__all__ = [
    "FREE",
    "MAX_TOKENS",
    "PRICES_ENV",
    "REFERENCE_MODEL",
    "Price",
    "PriceTable",
    "UsageMeter",
    "bounded_usage",
    "cost_usd",
    "count_tokens",
    "estimate_usage",
    "is_reference",
    "load_prices",
    "token_count",
]


def token_count(value: Any) -> int | None:
    """A token count from a server's usage field, or None when it is no plausible count.

    Args:
        value: the decoded JSON value (an int, an integral float or a string of digits count).

    Returns:
        The count, ``0 <= count <= MAX_TOKENS``; None for a negative, fractional, boolean,
        non-numeric, nested or larger value.

    Example:
        token_count(120)  # 120; token_count(10**400), token_count(True), token_count("many"): None
    """
    if isinstance(value, bool):
        return None
    if isinstance(value, float):
        value = int(value) if value.is_integer() else None  # inf and nan are not integral
    elif isinstance(value, str):
        text = value.strip()
        value = int(text) if text.isascii() and text.isdigit() and len(text) <= 13 else None
    if isinstance(value, int) and 0 <= value <= MAX_TOKENS:
        return value
    return None


def bounded_usage(usage: Usage) -> Usage:
    """``usage`` with every count within ``0..MAX_TOKENS`` (a clamped one marks it estimated).

    Args:
        usage: token counts from anywhere (a provider, a replayed session log).

    Returns:
        ``usage`` itself when its counts are in range, else a clamped copy with
        ``estimated=True``.

    Example:
        bounded_usage(Usage(10**400, 5, False)).input_tokens  # MAX_TOKENS
    """
    counts = (usage.input_tokens, usage.output_tokens, usage.cached_input_tokens)
    if all(isinstance(n, int) and 0 <= n <= MAX_TOKENS for n in counts):
        return usage
    a, b, c = (min(max(n, 0), MAX_TOKENS) if isinstance(n, int) else 0 for n in counts)
    return replace(usage, input_tokens=a, output_tokens=b, cached_input_tokens=c, estimated=True)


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
    return None if price is None else price.cost(bounded_usage(usage))


def is_reference(model: str) -> bool:
    """True for the reference responses' provider: ``scripted/...``, or ``replay/scripted/...``.

    Args:
        model: a model label (``Provider.model`` or ``Response.model``).

    Returns:
        Whether the label names scripted (reference) responses.

    Example:
        is_reference("scripted/reference")  # True
    """
    provider, name = split_model(model.strip().lower())
    if provider == "replay":
        return is_reference(name)
    return provider == "scripted"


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

    A cost is None ("unknown") as soon as one counted response had a model of unknown price. The
    total and each stage add the same per-call costs, so the stages' costs sum to the total (up to
    the rounding to 1e-6 USD of :meth:`summary`).

    Attributes:
        prices: the price table costs are computed with (:func:`load_prices` when None).

    Example:
        meter = UsageMeter(); meter.add(response); meter.summary()["cost_usd"]
    """

    prices: PriceTable | None = None
    _total: _Tally = field(default_factory=_Tally, init=False, repr=False)
    _stages: dict[str, _Tally] = field(default_factory=dict, init=False, repr=False)
    _priced_as: dict[str, str] = field(default_factory=dict, init=False, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.prices is None:
            self.prices = load_prices()

    def add(self, response: Response, *, priced_as: str | None = None) -> float | None:
        """Count one response.

        Args:
            response: a provider's response (its ``model`` chooses the price).
            priced_as: price it as this model instead (reference responses at
                :data:`REFERENCE_MODEL`); recorded in ``summary()["priced_as"]``.

        Returns:
            The cost of this call, USD (None when unknown).

        Example:
            usd = meter.add(provider.complete(request))
        """
        usage = bounded_usage(response.usage)
        cost = cost_usd(priced_as or response.model, usage, self.prices)
        with self._lock:
            if priced_as is not None:
                self._priced_as[response.model] = priced_as
            self._total.add(usage, cost, response.latency_s)
            self._stages.setdefault(response.stage, _Tally()).add(usage, cost, response.latency_s)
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
            (summed, s), "by_stage": {stage: {the same keys}}, "priced_as": {response model:
            the model it was priced as}}`` (``priced_as`` empty unless ``add`` was told one).

        Example:
            result["llm"] = meter.summary()
        """
        with self._lock:
            out = self._total.as_dict()
            out["by_stage"] = {s: t.as_dict() for s, t in self._stages.items()}
            out["priced_as"] = dict(self._priced_as)
        return out
