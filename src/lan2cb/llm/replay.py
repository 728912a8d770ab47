"""Recording LLM exchanges in the session log, and replaying them without any LLM.

One LLM exchange is one session-log event ``{"event": "llm", **exchange_record(request,
response)}``::

    {"event": "llm", "stage": "tree",
     "request": {"messages": [{"role": "system", "content": "..."}, ...], "meta": {"node": 3},
                 "schema_name": "tree"},            # schema_name only when a schema was sent
     "response": {"text": "...", "usage": {"input_tokens": 812, "output_tokens": 240,
                  "cached_input_tokens": 0, "estimated": false},
                  "latency_s": 2.41, "model": "openai/gpt-4.1", "finish_reason": "stop"}}

:func:`exchange_record` builds that dict (minus ``event``) with every secret redacted;
:class:`ReplayProvider` reads the ``llm`` events back and serves them in order, returning the
recorded usage (so a replay reproduces token counts and cost).
"""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

from ..errors import LLMError, Problem, ReplayMismatch, ValidationError
from .base import Message, Request, Response, Usage
from .redact import known_secrets, redact_data

LLM_EVENT = "llm"
"""The session-log event kind of an LLM exchange."""

__all__ = ["LLM_EVENT", "ReplayProvider", "exchange_from_record", "exchange_record"]


def exchange_record(request: Request, response: Response) -> dict[str, Any]:
    """The session-log record of one LLM exchange (without the ``event`` key), secrets redacted.

    Args:
        request: the request sent.
        response: the response received.

    Returns:
        ``{"stage", "request": {"messages", "meta"[, "schema_name"]}, "response": {"text",
        "usage", "latency_s", "model", "finish_reason"}}`` (JSON-able when ``meta`` is).

    Example:
        log.write("llm", **exchange_record(request, response))
    """
    req: dict[str, Any] = {
        "messages": [m.to_dict() for m in request.messages],
        "meta": dict(request.meta),
    }
    if request.json_schema is not None:
        req["schema_name"] = request.schema_name
    record = {
        "stage": request.stage,
        "request": req,
        "response": {
            "text": response.text,
            "usage": response.usage.to_dict(),
            "latency_s": round(float(response.latency_s), 4),
            "model": response.model,
            "finish_reason": response.finish_reason,
        },
    }
    return redact_data(record, known_secrets())


def exchange_from_record(record: dict[str, Any]) -> tuple[Request, Response]:
    """The request and response of a record written by :func:`exchange_record`.

    Args:
        record: the record (with or without the ``event`` key).

    Returns:
        ``(request, response)``; the request has no schema (only its name was logged).

    Raises:
        KeyError, TypeError, ValueError: the record is malformed (callers turn these into
            clear errors).

    Example:
        request, response = exchange_from_record(event)
    """
    stage = str(record["stage"])
    req = record.get("request") or {}
    messages = tuple(Message(str(m["role"]), str(m["content"])) for m in req.get("messages", ()))  # type: ignore[arg-type]
    request = Request(
        stage,
        messages,
        schema_name=str(req.get("schema_name", "reply")),
        meta=dict(req.get("meta") or {}),
    )
    resp = record["response"]
    response = Response(
        text=str(resp["text"]),
        usage=Usage.from_dict(resp.get("usage") or {}),
        latency_s=float(resp.get("latency_s", 0.0)),
        model=str(resp.get("model", "unknown")),
        stage=stage,
        finish_reason=resp.get("finish_reason"),
    )
    return request, response


def read_exchanges(path: str | Path) -> list[tuple[Request, Response]]:
    """The (request, response) pairs of the ``llm`` events of a session log, in order.

    Args:
        path: a ``session.jsonl`` (a torn last line, from a killed run, is skipped).

    Returns:
        The exchanges, in call order.

    Raises:
        ValidationError: the file cannot be read, or a line or an ``llm`` event is malformed.

    Example:
        requests = [q for q, _ in read_exchanges(run_dir / "session.jsonl")]
    """
    file = str(path)
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except OSError as exc:
        raise ValidationError(
            [Problem("", f"cannot read the session log: {exc.strerror}", file)]
        ) from None
    out: list[tuple[Request, Response]] = []
    for n, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            event = json.loads(line)
        except (ValueError, RecursionError):  # not JSON, a number past 4300 digits, too deep
            if n == len(lines):  # a torn last line (a run killed mid-write)
                break
            raise ValidationError([Problem(f"line {n}", "not valid JSON", file)]) from None
        if not isinstance(event, dict) or event.get("event") != LLM_EVENT:
            continue
        try:
            out.append(exchange_from_record(event))
        except (KeyError, TypeError, ValueError, LLMError) as exc:
            raise ValidationError(
                [Problem(f"line {n}", f"malformed 'llm' event ({type(exc).__name__}: {exc})", file)]
            ) from None
    return out


class ReplayProvider:
    """A provider serving the LLM exchanges of a recorded session, in order (thread-safe).

    Attributes:
        model: ``"replay/<recorded model>"`` (the first exchange's model).
        recorded_model: the model of the first recorded exchange (``"none"`` if there is none).
        served: how many exchanges were served so far.

    Example:
        provider = ReplayProvider("runs/A01/session.jsonl")
    """

    def __init__(self, path: str | Path) -> None:
        """Read the ``llm`` events of a session log.

        Args:
            path: a ``session.jsonl`` (a torn last line is skipped).

        Raises:
            ValidationError: the file is missing or an ``llm`` event is malformed.

        Example:
            provider = ReplayProvider(run_dir / "session.jsonl")
        """
        self.path = Path(path)
        self._exchanges = [r for _, r in read_exchanges(self.path)]
        self.recorded_model = self._exchanges[0].model if self._exchanges else "none"
        self.model = f"replay/{self.recorded_model}"
        self.served = 0
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return f"ReplayProvider(path={str(self.path)!r}, exchanges={len(self._exchanges)}, served={self.served})"

    @property
    def remaining(self) -> int:
        """Recorded exchanges not served yet.

        Example:
            assert provider.remaining == 0  # the replay used the whole session
        """
        return len(self._exchanges) - self.served

    def complete(self, request: Request) -> Response:
        """Serve the next recorded response, checking that its stage is the one asked for.

        Args:
            request: the request (only its stage is checked).

        Returns:
            The recorded response (recorded text, usage, latency and model).

        Raises:
            ReplayMismatch: the session has no more exchanges, or the next one is of another
                stage.

        Example:
            text = provider.complete(Request("tree", messages)).text
        """
        with self._lock:
            i = self.served
            if i >= len(self._exchanges):
                raise ReplayMismatch(
                    f"{self.model}: the session has no more LLM exchanges (served {i}); "
                    f"the pipeline asked for a {request.stage!r} response",
                    model=self.model,
                    stage=request.stage,
                )
            response = self._exchanges[i]
            if response.stage != request.stage:
                raise ReplayMismatch(
                    f"{self.model}: exchange {i + 1} of the session is a {response.stage!r} "
                    f"response, but the pipeline asked for {request.stage!r}",
                    model=self.model,
                    stage=request.stage,
                )
            self.served = i + 1
        return response
