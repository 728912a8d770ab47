"""Talking to the LLM: requests built from the prompt book, repair rounds, error counting."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

from ..errors import Lan2cbError
from ..llm import Message, Provider, Request
from ..prompts import PromptBook

T = TypeVar("T")


@dataclass
class PlannerStats:
    """Failures of LLM output (unparsable, invalid, rejected by the gate, failed dry run) and the
    repair requests sent for them: ``llm.errors`` and ``llm.repairs`` of result.json."""

    errors: int = 0
    repairs: int = 0


class RepairFailed(Lan2cbError):
    """The LLM's answer was still wrong after the allowed repairs."""


class Dialogue:
    """Sends stage requests; on a bad answer, sends the problem back for a bounded number of repairs.

    Args:
        llm: the provider (usually metered and logging).
        prompts: the templates.
        stats: where failures and repairs are counted.
        max_repairs: repair rounds per answer (the paper's bounded retries; default 2).
    """

    def __init__(
        self, llm: Provider, prompts: PromptBook, stats: PlannerStats, max_repairs: int = 2
    ) -> None:
        self.llm = llm
        self.prompts = prompts
        self.stats = stats
        self.max_repairs = max_repairs

    def messages(self, system: str, user: str) -> list[Message]:
        """A system message (static: cacheable by providers) and the stage's user message."""
        return [Message("system", system), Message("user", user)]

    def ask(
        self,
        stage: str,
        messages: list[Message],
        accept: Callable[[str], T],
        *,
        schema: dict[str, Any] | None = None,
        meta: dict[str, Any] | None = None,
        repair: Callable[[str, Lan2cbError], str] | None = None,
    ) -> T:
        """Ask, and repair until ``accept(text)`` returns a value instead of raising.

        ``accept`` raises a :class:`Lan2cbError` describing what is wrong; that text (or what
        ``repair`` makes of it) goes back to the LLM as the next user message.
        """
        history = list(messages)
        for attempt in range(self.max_repairs + 1):
            request = Request(
                stage if attempt == 0 else f"repair_{stage}",
                tuple(history),
                json_schema=schema,
                meta={**(meta or {}), "attempt": attempt},
            )
            text = self.llm.complete(request).text
            try:
                return accept(text)
            except Lan2cbError as problem:
                self.stats.errors += 1
                if attempt == self.max_repairs:
                    raise RepairFailed(
                        f"{stage}: still wrong after {self.max_repairs} repairs: {problem}"
                    ) from None
                self.stats.repairs += 1
                feedback = (
                    repair(text, problem)
                    if repair
                    else self.prompts.render("repair", errors=str(problem))
                )
                history += [Message("assistant", text), Message("user", feedback)]
        raise AssertionError("unreachable")
