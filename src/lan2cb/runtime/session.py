"""The session log: ``session.jsonl``, append-only, one JSON object per event, flushed per event.

A run killed mid-way leaves every event written so far readable.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any, TextIO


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
    ``tick`` and ``t`` (simulated seconds), plus its own fields.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file: TextIO | None = self.path.open("a", encoding="utf-8")
        self._seq = 0

    def write(self, event: str, **fields: Any) -> None:
        """Append one event and flush it to the OS."""
        if self._file is None:
            raise ValueError("the session log is closed")
        record = {"event": event, "seq": self._seq, "wall": round(time.time(), 3)}
        record.update(_jsonable(fields))
        self._file.write(json.dumps(record, separators=(",", ":")) + "\n")
        self._file.flush()
        self._seq += 1

    def close(self) -> None:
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
                yield json.loads(line)
            except json.JSONDecodeError:
                return
