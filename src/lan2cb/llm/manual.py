"""The manual provider: a person (or a chat UI, or another agent) answers the model's requests.

Each request is written to the provider's folder (``<run folder>/manual/`` with
``lan2cb run MISSION --model manual``), numbered from 001::

    manual/001.request.md     the request, readable: stage, the reply file, the messages verbatim
    manual/001.request.json   the same as JSON: {"n", "stage", "reply_file", "messages": [{"role",
                              "content"}], "meta", "schema_name", "json_schema"}
    manual/001.reply.txt      written by whoever answers: the reply text, used verbatim

The provider then waits until ``NNN.reply.txt`` exists, polling every ``poll_s`` (0.2 s). An empty
(or whitespace-only) file is ignored until it has content, and a file is accepted only once its
size and modification time are the same in two consecutive polls, so a reply saved in place
is read whole; writing ``NNN.reply.txt.tmp`` and renaming it into place is safe as well (and
needed when a writer may pause mid-write for longer than ``poll_s``). The text is read as UTF-8
(a byte-order mark is dropped). Request files are themselves written under a temporary name and
renamed, so a watcher never sees half a request.

Usage is counted offline as for the other providers (:func:`~lan2cb.llm.usage.estimate_usage`,
``estimated=True``); the model label is ``manual``; latency is the time spent waiting.
Ctrl-C while waiting raises :class:`ManualInterrupted` (an :class:`~lan2cb.errors.LLMError`, so the
run stops cleanly with a one-line reason); every later request then fails at once. A ``timeout_s``
bounds each wait (:class:`ManualTimeout`); None waits forever.
"""

from __future__ import annotations

import json
import os
import re
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import Interrupted, LLMError
from .base import Request, Response
from .usage import estimate_usage

MANUAL_MODEL = "manual"
"""The model label of manual answers."""

POLL_S = 0.2
"""Seconds between two looks at the reply file."""

_NUMBERED = re.compile(r"^\d{3,}\.(request\.md|request\.json|reply\.txt)(\.tmp)?$")

__all__ = ["MANUAL_MODEL", "ManualInterrupted", "ManualProvider", "ManualTimeout"]


class ManualInterrupted(LLMError, Interrupted):
    """The person answering pressed Ctrl-C while the run waited for a manual reply."""


class ManualTimeout(LLMError):
    """No manual reply arrived within the provider's timeout."""


def _fence(text: str) -> str:
    """A backtick fence longer than any backtick run in ``text`` (so the text stays verbatim)."""
    longest = max((len(m) for m in re.findall(r"`+", text)), default=0)
    return "`" * max(3, longest + 1)


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


class ManualProvider:
    """A provider whose replies are files written by a person or another program.

    Attributes:
        model: ``"manual"``.
        folder: where requests are written and replies read.
        timeout_s: longest wait for one reply, seconds (None: forever).
        served: replies received so far.

    Example:
        provider = ManualProvider(run_dir / "manual", notify=print)
    """

    def __init__(
        self,
        folder: str | Path,
        *,
        timeout_s: float | None = None,
        poll_s: float = POLL_S,
        notify: Callable[[str], None] | None = None,
        sleep: Callable[[float], None] = time.sleep,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        """Set up the provider (nothing is written until the first request).

        Args:
            folder: the folder of the request and reply files (created at the first request;
                request and reply files left there by an earlier run are removed then).
            timeout_s: longest wait for one reply, seconds; None waits forever.
            poll_s: seconds between two looks at the reply file.
            notify: called with one line per request saying where it waits (the CLI prints
                it), and with the reason when a wait is interrupted.
            sleep: waits between polls, seconds (inject a fake in tests).
            clock: monotonic clock for the timeout and the latency, seconds.

        Raises:
            LLMError: ``timeout_s`` or ``poll_s`` is not positive.

        Example:
            provider = ManualProvider(tmp_path / "manual", timeout_s=10)
        """
        if timeout_s is not None and timeout_s <= 0:
            raise LLMError(f"manual: the timeout must be positive, got {timeout_s!r}")
        if poll_s <= 0:
            raise LLMError(f"manual: the poll interval must be positive, got {poll_s!r}")
        self.model = MANUAL_MODEL
        self.folder = Path(folder)
        self.timeout_s = timeout_s
        self.poll_s = float(poll_s)
        self.served = 0
        self._notify = notify
        self._sleep = sleep
        self._clock = clock
        self._count = 0
        self._started = False
        self._interrupted: str | None = None
        self._lock = threading.Lock()

    def __repr__(self) -> str:
        return f"ManualProvider(folder={str(self.folder)!r}, served={self.served})"

    def request_path(self, n: int, suffix: str = "request.md") -> Path:
        """The path of request ``n``'s file (``request.md``, ``request.json`` or ``reply.txt``).

        Args:
            n: the request number, from 1.
            suffix: ``"request.md"``, ``"request.json"`` or ``"reply.txt"``.

        Returns:
            E.g. ``<folder>/003.reply.txt``.

        Example:
            reply = provider.request_path(1, "reply.txt")
        """
        return self.folder / f"{n:03d}.{suffix}"

    def _start(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        for stale in self.folder.iterdir():
            if stale.is_file() and _NUMBERED.match(stale.name):
                stale.unlink(missing_ok=True)
        self._started = True

    def _write_request(self, n: int, request: Request) -> tuple[Path, Path]:
        md_path = self.request_path(n, "request.md")
        reply = self.request_path(n, "reply.txt")
        reply.unlink(missing_ok=True)
        data: dict[str, Any] = {
            "n": n,
            "stage": request.stage,
            "reply_file": str(reply),
            "messages": [m.to_dict() for m in request.messages],
            "meta": dict(request.meta),
            "schema_name": request.schema_name if request.json_schema is not None else None,
            "json_schema": request.json_schema,
        }
        _write_atomic(
            self.request_path(n, "request.json"),
            json.dumps(data, indent=2, ensure_ascii=False, default=str) + "\n",
        )
        lines = [
            f"# Request {n:03d}: stage `{request.stage}`",
            "",
            f"Write the reply to: {reply}",
            "",
            "The reply is the assistant's answer only, used verbatim. The file is read once its "
            "size stays the same for two polls (0.2 s apart); to be safe, write it under another "
            f"name (e.g. {reply.name}.tmp) and rename it into place.",
        ]
        if request.json_schema is not None:
            lines += [
                "",
                f"The reply must be JSON following the schema `{request.schema_name}` "
                "(at the end of this file).",
            ]
        if request.meta:
            lines += ["", f"Meta: {json.dumps(dict(request.meta), default=str)}"]
        for i, m in enumerate(request.messages, start=1):
            fence = _fence(m.content)
            lines += ["", f"## {i}. {m.role}", "", f"{fence}text", m.content, fence]
        if request.json_schema is not None:
            schema = json.dumps(request.json_schema, indent=2)
            fence = _fence(schema)
            lines += [
                "",
                f"## Reply schema `{request.schema_name}`",
                "",
                f"{fence}json",
                schema,
                fence,
            ]
        _write_atomic(md_path, "\n".join(lines) + "\n")
        return md_path, reply

    def _read_reply(self, reply: Path, deadline: float | None, stage: str) -> str:
        last: tuple[int, int] | None = None
        while True:
            try:
                st = reply.stat()
                sig: tuple[int, int] | None = (st.st_size, st.st_mtime_ns)
                if st.st_size > 0 and sig == last:
                    text = reply.read_bytes().decode("utf-8-sig", errors="replace")
                    if text.strip():
                        return text
            except FileNotFoundError:
                sig = None
            except OSError as exc:
                raise LLMError(
                    f"manual: cannot read {reply}: {exc.strerror or exc}",
                    model=self.model,
                    stage=stage,
                ) from None
            last = sig
            if deadline is not None and self._clock() >= deadline:
                raise ManualTimeout(
                    f"manual: no reply in {reply} after {self.timeout_s:g} s",
                    model=self.model,
                    stage=stage,
                )
            self._sleep(self.poll_s)

    def complete(self, request: Request) -> Response:
        """Write the request files, wait for the reply file, and return its text.

        Args:
            request: the request.

        Returns:
            The response (the reply text verbatim, estimated usage, latency = the wait).

        Raises:
            ManualInterrupted: Ctrl-C while waiting (or an earlier request was interrupted).
            ManualTimeout: no reply within ``timeout_s``.
            LLMError: the request files cannot be written.

        Example:
            text = provider.complete(Request("tree", messages)).text
        """
        with self._lock:
            if self._interrupted is not None:
                raise ManualInterrupted(self._interrupted, model=self.model, stage=request.stage)
            self._count += 1
            n = self._count
            try:
                try:
                    if not self._started:
                        self._start()
                    md_path, reply = self._write_request(n, request)
                except OSError as exc:
                    raise LLMError(
                        f"manual: cannot write request {n:03d} in {self.folder}: "
                        f"{exc.strerror or exc}",
                        model=self.model,
                        stage=request.stage,
                    ) from None
                if self._notify is not None:
                    self._notify(
                        f"manual: request {n:03d} ({request.stage}) in {md_path}; "
                        f"waiting for {reply}"
                    )
                t0 = self._clock()
                deadline = None if self.timeout_s is None else t0 + self.timeout_s
                text = self._read_reply(reply, deadline, request.stage)
                latency = self._clock() - t0
            except KeyboardInterrupt:
                self._interrupted = (
                    f"manual: interrupted (Ctrl-C) while waiting for request {n:03d}"
                )
                if self._notify is not None:
                    self._notify(self._interrupted)
                raise ManualInterrupted(
                    self._interrupted, model=self.model, stage=request.stage
                ) from None
            self.served += 1
        return Response(
            text=text,
            usage=estimate_usage(request, text, self.model),
            latency_s=latency,
            model=self.model,
            stage=request.stage,
            finish_reason="stop",
        )
