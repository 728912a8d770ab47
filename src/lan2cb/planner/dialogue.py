"""Talking to the LLM: requests built from the prompt book, repair rounds, error counting.

Every repair prompt is bounded, in one place (:func:`bounded_list`, :func:`clip`): at most
:data:`MAX_PROBLEMS` problems (then a line "... and K more problems"), each at most
:data:`MAX_PROBLEM_CHARS` characters, the whole at most :data:`MAX_REPAIR_CHARS`. A reply the
provider cut off at its output limit (``finish_reason`` "length") is never accepted: it becomes a
repair round asking for a shorter, complete answer (:data:`CUT_OFF`).

Every rejected answer and every rejected code unit is a :class:`Rejection`: counted in
:class:`PlannerStats` (``result.json``'s ``llm.rejected_units``, ``llm.rejected_by_cause`` and
``llm.rejected_replies``) and handed to the dialogue's ``on_reject`` (the pipeline writes it to
``session.jsonl`` as a ``rejected`` event; ``lan2cb run`` prints :func:`rejection_line` of it).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any, Literal, TypeVar

from ..errors import Lan2cbError, Problem, ValidationError
from ..llm import Message, Provider, Request, Response
from ..prompts import PromptBook
from ..wording import plural

T = TypeVar("T")

MAX_PROBLEMS = 30
"""Most problems one repair prompt lists; the rest are counted."""

MAX_PROBLEM_CHARS = 500
"""Longest text of one listed problem, characters."""

MAX_REPAIR_CHARS = 20_000
"""Longest problem text of one repair prompt (or give-up message), characters."""

TRUNCATED = frozenset({"length", "max_tokens"})
"""``finish_reason`` values of a reply cut off at the output limit."""

CUT_OFF = (
    "your reply was cut off at the output limit (finish_reason 'length') before it was "
    "complete, so none of it was used; reply again with a shorter, complete answer: no "
    "explanations, only what was asked"
)
"""The problem of a truncated reply."""


REJECTION_CAUSES = ("gate", "dry_run", "budget", "missing")
"""Why a code unit is rejected: the code gate refused it (or the sandbox could not load it), its
dry run on the current state raised or returned a bad value, its dry run ran out of a time budget
(``Timeout``, ``budget``), or the reply did not hold it."""

RejectionCause = Literal["gate", "dry_run", "budget", "missing", "invalid", "cut_off"]
"""A unit's cause (:data:`REJECTION_CAUSES`), or a whole reply's: ``invalid`` (it did not parse
or validate), ``cut_off`` (the provider stopped it at the output limit)."""


@dataclass
class PlannerStats:
    """Failures of LLM output (unparsable, invalid, rejected by the gate, failed dry run) and the
    repair requests sent for them: ``llm.errors`` and ``llm.repairs`` of result.json; the code
    units rejected, by cause (``llm.rejected_units`` is their sum, ``llm.rejected_by_cause``
    these), and the whole replies rejected (``llm.rejected_replies``)."""

    errors: int = 0
    repairs: int = 0
    rejected_by_cause: dict[str, int] = field(default_factory=dict)
    rejected_replies: int = 0

    @property
    def rejected_units(self) -> int:
        """Code units rejected, all causes."""
        return sum(self.rejected_by_cause.values())


@dataclass(frozen=True)
class Rejection:
    """One rejected code unit or reply: what, why, and what happens next.

    Attributes:
        stage: the LLM stage ("code", "tree", ...).
        unit: the unit id (``node2.execute``, ``mission_finished``); None for a whole reply.
        node: the unit's node (None for the mission unit and replies).
        kind: the unit's kind, or "reply".
        cause: the kind of problem (:data:`RejectionCause`).
        reason: the problem on one line.
        text: the problem as the repair prompt carries it.
        attempt: which answer of the stage was rejected (0: the first, 1: the first repair...).
        max_repairs: the repairs the stage may ask for.

    Example:
        print(rejection_line(rejection.to_data()))
    """

    stage: str
    unit: str | None
    node: int | None
    kind: str
    cause: RejectionCause
    reason: str
    text: str
    attempt: int
    max_repairs: int

    @property
    def repairing(self) -> bool:
        """True when a repair is asked for next (False: the stage gives up)."""
        return self.attempt < self.max_repairs

    def to_data(self) -> dict[str, Any]:
        """The fields of the session's ``rejected`` event (plus ``repair``: the repair round now
        asked for, or None when the stage gives up)."""
        data = asdict(self)
        data["repair"] = self.attempt + 1 if self.repairing else None
        return data


MAX_REASON_CHARS = 300
"""Longest reason on a rejection's console line, characters."""


def rejection_line(event: dict[str, Any]) -> str:
    """A ``rejected`` event as one console line.

    Example:
        rejection_line(e)  # "node 2 execute rejected: running it on the current state failed:
                           #  ZeroDivisionError: division by zero (line 3); asking the model to
                           #  repair (1 of 2)"
    """
    unit, node, kind = event.get("unit"), event.get("node"), str(event.get("kind", ""))
    if unit is None:
        who = f"{event.get('stage', 'LLM')} reply"
    elif node is None:
        who = str(unit)
    else:
        who = f"node {node} {kind}"
    reason = clip(" ".join(str(event.get("reason", "")).split()), MAX_REASON_CHARS)
    repair, most = event.get("repair"), event.get("max_repairs", 0)
    then = f"asking the model to repair ({repair} of {most})" if repair else "no repairs left"
    return f"{who} rejected: {reason}; {then}"


class RepairFailed(Lan2cbError):
    """The LLM's answer was still wrong after the allowed repairs."""


def clip(text: str, limit: int) -> str:
    """``text`` cut to about ``limit`` characters, saying how much was cut.

    Args:
        text: any text.
        limit: the longest text kept, characters.

    Returns:
        ``text`` itself when short enough, else its start and "... (N more characters)".

    Example:
        clip("x" * 1000, 100)  # -> 100 x's and " ... (900 more characters)"
    """
    if len(text) <= limit:
        return text
    return f"{text[:limit].rstrip()} ... ({len(text) - limit} more characters)"


def bounded_list(
    items: Sequence[str],
    *,
    max_items: int = MAX_PROBLEMS,
    item_chars: int = MAX_PROBLEM_CHARS,
    max_chars: int = MAX_REPAIR_CHARS,
    separator: str = "\n",
    noun: str = "problems",
) -> str:
    """Items joined into one bounded text: the first ``max_items`` (each clipped to
    ``item_chars``, fewer if the text would pass ``max_chars``), then "... and K more <noun>".

    Args:
        items: the texts (problems, failed code units).
        max_items: most items listed.
        item_chars: longest text of one item, characters.
        max_chars: longest text of the listed items together, characters.
        separator: what goes between items.
        noun: what the items are, for the last line.

    Returns:
        The text; it is at most about ``max_chars`` plus the last line long.

    Example:
        bounded_list([f"problem {i}" for i in range(100)])  # 30 lines + "... and 70 more problems"
    """
    out: list[str] = []
    size = 0
    for item in items[:max_items]:
        item = clip(item, item_chars)
        if out and size + len(item) > max_chars:
            break
        out.append(clip(item, max_chars))
        size += len(out[-1]) + len(separator)
    left = len(items) - len(out)
    if left:
        out.append(f"... and {left} more {noun}")
    return separator.join(out)


def problem_lines(error: Lan2cbError) -> list[str]:
    """The problems of an error, one text each (a ValidationError's problems, else its lines)."""
    if isinstance(error, ValidationError):
        return [str(p) for p in error.problems]
    return [line for line in str(error).splitlines() if line.strip()] or [str(error)]


def problem_text(error: Lan2cbError) -> str:
    """The problems of ``error`` as bounded repair text (see :func:`bounded_list`).

    Args:
        error: what :meth:`Dialogue.ask`'s ``accept`` raised.

    Returns:
        At most :data:`MAX_PROBLEMS` problem lines and "... and K more problems".

    Example:
        prompt = problem_text(ValidationError(problems))
    """
    return bounded_list(problem_lines(error))


def is_truncated(response: Response) -> bool:
    """True when the provider says it stopped at its output limit."""
    return (response.finish_reason or "").lower() in TRUNCATED


class Dialogue:
    """Sends stage requests; on a bad answer, sends the problem back for a bounded number of repairs.

    Args:
        llm: the provider (usually metered and logging).
        prompts: the templates.
        stats: where failures and repairs are counted.
        max_repairs: repair rounds per answer (the paper's bounded retries; default 2).
        on_reject: called with every :class:`Rejection` (of a reply here, of a code unit by the
            code generator), after it is counted.
    """

    def __init__(
        self,
        llm: Provider,
        prompts: PromptBook,
        stats: PlannerStats,
        max_repairs: int = 2,
        on_reject: Callable[[Rejection], None] | None = None,
    ) -> None:
        self.llm = llm
        self.prompts = prompts
        self.stats = stats
        self.max_repairs = max_repairs
        self.on_reject = on_reject

    def reject(self, rejection: Rejection) -> None:
        """Count a rejected unit or reply (not as an error: callers count those) and report it."""
        if rejection.unit is None:
            self.stats.rejected_replies += 1
        else:
            counts = self.stats.rejected_by_cause
            counts[rejection.cause] = counts.get(rejection.cause, 0) + 1
        if self.on_reject is not None:
            self.on_reject(rejection)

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

        ``accept`` raises a :class:`Lan2cbError` describing what is wrong; that text, bounded by
        :func:`problem_text` (or what ``repair`` makes of it, clipped to
        :data:`MAX_REPAIR_CHARS`), goes back to the LLM as the next user message. A reply cut
        off at the output limit is not given to ``accept``: its problem is :data:`CUT_OFF`.
        Each bad reply counts as an error, each repair request as a repair.

        Raises:
            RepairFailed: still wrong after ``max_repairs`` repairs (the last problems, bounded).
        """
        history = list(messages)
        for attempt in range(self.max_repairs + 1):
            request = Request(
                stage if attempt == 0 else f"repair_{stage}",
                tuple(history),
                json_schema=schema,
                meta={**(meta or {}), "attempt": attempt},
            )
            response = self.llm.complete(request)
            text = response.text
            try:
                if is_truncated(response):
                    raise ValidationError([Problem("", CUT_OFF)])
                return accept(text)
            except Lan2cbError as problem:
                self.stats.errors += 1
                problems = problem_text(problem)
                repairing = attempt < self.max_repairs
                told = clip(repair(text, problem), MAX_REPAIR_CHARS) if repair and repairing else ""
                lines = problem_lines(problem)
                more = f" (and {plural(len(lines) - 1, 'more problem')})" if len(lines) > 1 else ""
                cause: RejectionCause = "cut_off" if is_truncated(response) else "invalid"
                self.reject(Rejection(
                    stage, None, None, "reply", cause, f"{lines[0] if lines else problem}{more}",
                    told or problems, attempt, self.max_repairs,
                ))  # fmt: skip
                if not repairing:
                    raise RepairFailed(
                        f"{stage}: still wrong after {plural(self.max_repairs, 'repair')}: {problems}"
                    ) from None
                self.stats.repairs += 1
                feedback = told or self.prompts.render("repair", errors=problems)
                history += [Message("assistant", text), Message("user", feedback)]
        raise AssertionError("unreachable")
