"""The session log: ``session.jsonl``, append-only, one JSON object per event, flushed per event.

A run killed mid-way leaves every event written so far readable. No event holds a secret: every
string of every event (the LLM exchanges, the analysis, the trees, the deployed code, the errors)
goes through :func:`lan2cb.llm.redact.redact` with the secrets known when the log was opened, so
a secret is found in clear and in escaped forms (``\\u0073k-...``, ``%73k-...``, ``&#115;k-...``).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, TextIO

from ..llm.redact import known_secrets, may_hold_secret, redact_data, secret_values


def _jsonable(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if hasattr(value, "model_dump"):
        return value.model_dump(mode="json")
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


class SessionLog:
    """Append-only JSONL event log.

    Every event has ``event`` (its kind), ``seq`` (its number), ``wall`` (Unix time) and, when given,
    ``tick`` and ``t`` (simulated seconds), plus its own fields. Secrets are redacted from every
    string (and key) of every event. An ``observer`` sees each event as written (redacted), after
    it is flushed: how a command line shows events as they happen without the library printing.

    Example:
        with SessionLog(run / "session.jsonl") as log:
            log.write("finish", tick=40, t=2.0, node=3)
    """

    def __init__(
        self,
        path: str | Path,
        *,
        secrets: Iterable[str] | None = None,
        observer: Callable[[dict[str, Any]], None] | None = None,
    ) -> None:
        """Open (append to) the log at ``path``.

        Args:
            path: the ``session.jsonl`` file (its folder is created).
            secrets: the secret values to redact; the environment's
                (:func:`~lan2cb.llm.redact.known_secrets`, read once, now) when None.
            observer: called with every event written (the redacted record, as in the file);
                it must not raise.

        Example:
            log = SessionLog(tmp / "session.jsonl", secrets=["my-s3cret-value"])
        """
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._secrets = secret_values(known_secrets() if secrets is None else secrets)
        self._file: TextIO | None = self.path.open("a", encoding="utf-8")
        self._seq = 0
        self.observer = observer

    def write(self, event: str, **fields: Any) -> None:
        """Append one event, its secrets redacted, and flush it to the OS.

        Args:
            event: the event kind.
            fields: its fields (JSON-able; non-finite floats are written as strings).

        Raises:
            ValueError: the log is closed.

        Example:
            log.write("error", message="the sandbox worker died")
        """
        if self._file is None:
            raise ValueError("the session log is closed")
        record = {"event": event, "seq": self._seq, "wall": round(time.time(), 3)}
        record.update(_jsonable(fields))
        line = json.dumps(record, separators=(",", ":"))
        # one scan of the whole line (the secrets in clear or escaped, JSON's escaping too):
        # most events hold no secret and are written at once
        if may_hold_secret(line, self._secrets, json_text=True):
            record = redact_data(record, self._secrets)
            line = json.dumps(record, separators=(",", ":"))
        self._file.write(line + "\n")
        self._file.flush()
        self._seq += 1
        if self.observer is not None:
            self.observer(record)

    @property
    def secrets(self) -> tuple[str, ...]:
        """The secret values this log redacts (the other writers of a run redact them too)."""
        return self._secrets

    def close(self) -> None:
        """Close the file (writing afterwards raises ValueError); closing twice is fine."""
        if self._file is not None:
            self._file.close()
            self._file = None

    def __enter__(self) -> SessionLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def read_session(path: str | Path) -> Iterator[dict[str, Any]]:
    """The events of a session log, in order; a torn last line (a killed run) is skipped."""
    with Path(path).open(encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                event = json.loads(line)
            except (ValueError, RecursionError):  # torn, a number past 4300 digits, too deep
                return
            yield event
