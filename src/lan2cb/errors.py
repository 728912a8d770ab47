"""Every error lan2cb raises on purpose, in one place (as Gymnasium's ``error.py``).

A *user* mistake (a bad file, an impossible request) is a :class:`Lan2cbError`; the CLI prints it as
one clear line per problem and exits with status 2, never with a traceback.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Iterable
from dataclasses import dataclass


class Lan2cbError(Exception):
    """Base class of all errors lan2cb raises deliberately."""


@dataclass(frozen=True)
class Problem:
    """One problem in an input: where (file and field path) and why."""

    path: str
    reason: str
    file: str = ""

    def __str__(self) -> str:
        where = f"{self.file}: " if self.file else ""
        field = f"{self.path}: " if self.path else ""
        return f"{where}{field}{self.reason}"


class ValidationError(Lan2cbError):
    """An input file or object failed validation; ``problems`` lists every problem found."""

    def __init__(self, problems: list[Problem]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    def with_file(self, file: str) -> ValidationError:
        """The same problems, each naming ``file``."""
        return ValidationError([Problem(p.path, p.reason, file) for p in self.problems])


class NoPathError(Lan2cbError):
    """No collision-free path exists between two points (motion planning)."""


class AllocationError(Lan2cbError):
    """Goal allocation was asked something impossible (bad shapes, NaN positions)."""


class CommandError(Lan2cbError, ValueError):
    """A velocity command has the wrong shape or type (also a ``ValueError``)."""


class UnknownIdError(Lan2cbError, KeyError):
    """No robot, object or region has the requested id (also a ``KeyError``)."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class CoverageDisabledError(Lan2cbError, RuntimeError):
    """Coverage was asked of a simulator built with ``coverage=False``."""


class SimulatorSetupError(Lan2cbError, ValueError):
    """The simulator was built with an invalid option (e.g. ``record_every < 1``)."""


class Interrupted(Lan2cbError):
    """The person running lan2cb interrupted the run (Ctrl-C); the run ends cleanly with the stop
    reason ``interrupted``."""


class RunFolderError(Lan2cbError):
    """A run folder cannot be used: it is not empty (and ``--force`` was not given), it is not
    safe to replace, or another run is using it (:class:`RunFolderBusy`)."""


class RunFolderBusy(RunFolderError):
    """Another lan2cb process holds the run folder's lock."""


class FleetError(Lan2cbError):
    """A ROS 2 fleet cannot be reached or used: DDS would not start, or a robot or object sent no
    pose within the start timeout (the message says which topic, on which domain)."""


class LLMError(Lan2cbError):
    """An LLM call failed for good (after retries), or a provider was misused.

    ``model`` is the provider's model label, ``stage`` the pipeline stage of the call (when known),
    ``status`` the last HTTP status (when there was one). The message never contains a secret.
    """

    def __init__(
        self,
        message: str,
        *,
        model: str | None = None,
        stage: str | None = None,
        status: int | None = None,
    ) -> None:
        super().__init__(message)
        self.model = model
        self.stage = stage
        self.status = status


class LLMConfigError(LLMError):
    """The LLM is configured wrongly: a bad model spec, a missing API key or endpoint variable."""


class ScriptExhausted(LLMError):
    """A scripted provider has no more responses for the requested stage."""


class ReplayMismatch(LLMError):
    """A replayed session does not match the calls the pipeline makes (stage or count)."""


class BudgetExceeded(LLMError):
    """The LLM budget (calls or cost) is spent; raised before the call that would exceed it."""


def with_field_hints(problems: list[Problem], fields: Iterable[str]) -> list[Problem]:
    """Add "did you mean ..." to unknown-field problems whose name is close to one of ``fields``.

    Args:
        problems: problems as :func:`lan2cb.world.io.problems_from_pydantic` gives them.
        fields: the field names the data may use.

    Returns:
        The problems, unknown-field ones with a suggestion where one is close.

    Example:
        problems = with_field_hints(problems, Node.model_fields)
    """
    names = sorted(fields)
    out = []
    for p in problems:
        if p.reason == "unknown field":
            name = re.split(r"[.\]]", p.path)[-1]
            close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
            if close:
                p = Problem(p.path, f"unknown field (did you mean {close[0]!r}?)", p.file)
        out.append(p)
    return out
