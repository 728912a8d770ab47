"""LLM budgets and the metering wrapper every pipeline call goes through.

:class:`MeteredProvider` wraps any provider: before each call it checks the :class:`Budget`
(raising :class:`~lan2cb.errors.BudgetExceeded` without calling), after it records the response in
a :class:`~lan2cb.llm.usage.UsageMeter` and calls ``on_exchange(request, response)`` (where the
executive writes the session log).

When the budget is checked: before every call, against the calls and the cost of the calls made
so far (the cost of the call about to be made is not known yet). A call is refused once
``calls >= max_calls`` or ``cost so far >= max_cost``, so ``--max-cost 0`` refuses the first call
and a run may end above ``max_cost`` by the cost of its last call. The cost is the one the run's
``result.json`` shows (``llm.cost_usd``, the sum of ``llm.by_stage``), at the same prices: reference
responses (scripted, or a replay of them) are priced as
:data:`~lan2cb.llm.usage.REFERENCE_MODEL`, so a reference replay is budgeted as that model's run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from ..errors import BudgetExceeded, LLMConfigError, LLMError
from ..wording import plural
from .base import Provider, Request, Response, Usage
from .usage import REFERENCE_MODEL, UsageMeter, cost_usd, is_reference

__all__ = ["Budget", "MeteredProvider"]


@dataclass(frozen=True)
class Budget:
    """Limits on the LLM calls of one run.

    Attributes:
        max_calls: most successful calls allowed (None: no limit).
        max_cost: most money spent, USD (None: no limit).

    Example:
        budget = Budget(max_calls=12, max_cost=0.50)
    """

    max_calls: int | None = None
    max_cost: float | None = None

    def __post_init__(self) -> None:
        if self.max_calls is not None and (isinstance(self.max_calls, bool) or self.max_calls < 0):
            raise LLMConfigError(
                f"--max-calls must be a non-negative integer, got {self.max_calls!r}"
            )
        if self.max_cost is not None:
            cost = _usd(self.max_cost)
            if cost is None or not cost >= 0:
                shown = repr(self.max_cost)
                shown = shown if len(shown) <= 24 else f"{shown[:20]}... ({len(shown)} characters)"
                raise LLMConfigError(
                    f"--max-cost must be a non-negative number of USD, got {shown}"
                )
            object.__setattr__(self, "max_cost", cost)  # a float: a huge int compares and prints

    def check(self, meter: UsageMeter) -> None:
        """Raise if the budget is spent; called before each call, with the usage so far.

        Args:
            meter: the usage so far (its cost at the prices the result shows).

        Raises:
            BudgetExceeded: ``meter.calls >= max_calls`` or the known cost so far ``>= max_cost``.

        Example:
            budget.check(meter)  # before calling the provider
        """
        if self.max_calls is not None and meter.calls >= self.max_calls:
            raise BudgetExceeded(
                f"budget reached: {plural(meter.calls, 'call')} (--max-calls {self.max_calls})"
            )
        spent = meter.cost_usd  # finite: the meter clamps every count (usage.MAX_TOKENS)
        if self.max_cost is not None and spent is not None and spent >= self.max_cost:
            raise BudgetExceeded(
                f"budget reached: ${spent:.4f} spent (--max-cost {self.max_cost:g})"
            )


def _usd(value: object) -> float | None:
    """``value`` as a float amount of USD (an int too large for a float is infinite), else None."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return None
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


class MeteredProvider:
    """Wraps a provider with a budget check, a usage meter and an exchange hook.

    Attributes:
        model: the wrapped provider's model label.
        inner: the wrapped provider.
        meter: the usage meter (shared, if one was given).
        budget: the limits.
        priced_as: the model whose prices its responses are metered (and budgeted) at; None for
            the model's own. Reference responses: :data:`~lan2cb.llm.usage.REFERENCE_MODEL`.

    Example:
        llm = MeteredProvider(make_provider(None), budget=Budget(max_calls=40), on_exchange=log_it)
    """

    def __init__(
        self,
        inner: Provider,
        *,
        meter: UsageMeter | None = None,
        budget: Budget | None = None,
        on_exchange: Callable[[Request, Response], None] | None = None,
        on_error: Callable[[Request, LLMError], None] | None = None,
        reference_prices: str | None = REFERENCE_MODEL,
    ) -> None:
        """Wrap ``inner``.

        Args:
            inner: the provider to call.
            meter: where usage is accumulated (a new :class:`UsageMeter` when None).
            budget: the limits (none when None).
            on_exchange: called with every successful request and its response.
            on_error: called with every request that failed with an ``LLMError`` (not for
                budget refusals), before the error is re-raised.
            reference_prices: the model whose prices reference (scripted) responses are metered
                and budgeted at (None: the price table's, where scripted is free).

        Raises:
            LLMConfigError: a cost limit is set but the model's price is unknown (add it to a
                price file named by ``LAN2CB_PRICES``).

        Example:
            llm = MeteredProvider(provider, meter=meter, on_exchange=lambda q, r: None)
        """
        self.inner = inner
        self.model = inner.model
        self.meter = meter if meter is not None else UsageMeter()
        self.budget = budget or Budget()
        self.on_exchange = on_exchange
        self.on_error = on_error
        self.priced_as = reference_prices if is_reference(self.model) else None
        if (
            self.budget.max_cost is not None
            and cost_usd(self.priced_as or self.model, Usage(1, 1, True), self.meter.prices) is None
        ):
            raise LLMConfigError(
                f"--max-cost needs the price of {self.model}, which is unknown: add it to a "
                "price file named by LAN2CB_PRICES"
            )

    def __repr__(self) -> str:
        return f"MeteredProvider({self.inner!r}, budget={self.budget!r})"

    def complete(self, request: Request) -> Response:
        """Check the budget, call the wrapped provider, meter the response, call the hook.

        Args:
            request: the request.

        Returns:
            The wrapped provider's response.

        Raises:
            BudgetExceeded: the budget is spent (the wrapped provider is not called).
            LLMError: the wrapped provider failed (counted as an error in the meter).

        Example:
            response = llm.complete(request)
        """
        self.budget.check(self.meter)
        try:
            response = self.inner.complete(request)
        except LLMError as exc:
            self.meter.add_error(request.stage)
            if self.on_error is not None:
                self.on_error(request, exc)
            raise
        self.meter.add(response, priced_as=self.priced_as)
        if self.on_exchange is not None:
            self.on_exchange(request, response)
        return response
