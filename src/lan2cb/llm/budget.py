"""LLM budgets and the metering wrapper every pipeline call goes through.

:class:`MeteredProvider` wraps any provider: before each call it checks the :class:`Budget`
(raising :class:`~lan2cb.errors.BudgetExceeded` without calling), after it records the response in
a :class:`~lan2cb.llm.usage.UsageMeter` and calls ``on_exchange(request, response)`` (where the
executive writes the session log). The cost limit refuses a call once the cost spent so far
reaches it, so the last call may end slightly above the limit.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..errors import BudgetExceeded, LLMConfigError, LLMError
from .base import Provider, Request, Response, Usage
from .usage import UsageMeter, cost_usd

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
        if self.max_cost is not None and not self.max_cost >= 0:
            raise LLMConfigError(
                f"--max-cost must be a non-negative number of USD, got {self.max_cost!r}"
            )

    def check(self, meter: UsageMeter) -> None:
        """Raise if the next call would go over the budget.

        Args:
            meter: the usage so far.

        Raises:
            BudgetExceeded: ``meter.calls >= max_calls`` or the known cost ``>= max_cost``.

        Example:
            budget.check(meter)  # before calling the provider
        """
        if self.max_calls is not None and meter.calls >= self.max_calls:
            raise BudgetExceeded(
                f"budget reached: {meter.calls} calls (--max-calls {self.max_calls})"
            )
        spent = meter.cost_usd
        if self.max_cost is not None and spent is not None and spent >= self.max_cost:
            raise BudgetExceeded(
                f"budget reached: ${spent:.4f} spent (--max-cost {self.max_cost:g})"
            )


class MeteredProvider:
    """Wraps a provider with a budget check, a usage meter and an exchange hook.

    Attributes:
        model: the wrapped provider's model label.
        inner: the wrapped provider.
        meter: the usage meter (shared, if one was given).
        budget: the limits.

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
    ) -> None:
        """Wrap ``inner``.

        Args:
            inner: the provider to call.
            meter: where usage is accumulated (a new :class:`UsageMeter` when None).
            budget: the limits (none when None).
            on_exchange: called with every successful request and its response.
            on_error: called with every request that failed with an ``LLMError`` (not for
                budget refusals), before the error is re-raised.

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
        if (
            self.budget.max_cost is not None
            and cost_usd(self.model, Usage(1, 1, True), self.meter.prices) is None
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
        self.meter.add(response)
        if self.on_exchange is not None:
            self.on_exchange(request, response)
        return response
