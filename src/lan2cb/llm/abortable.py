"""Blocking HTTP calls with a hard deadline: run in a daemon worker thread, abandoned on time.

httpx's read timeout restarts with every byte received, so a server that sends its headers and
then trickles bytes (or trickles the headers) can hold a call for as long as it likes; a timeout
on the socket cannot bound the whole call. :class:`CallRunner` runs the call in a daemon worker
thread and stops waiting at the deadline. To make the worker end too, the HTTP client carries the
runner's :meth:`~CallRunner.event_hooks`: they register every network stream a call opens (the
httpcore ``trace`` of a new connection) or reuses (the response's ``network_stream``), and
abandoning a call shuts those sockets down, so the worker's blocked read returns at once. The
caller then closes that HTTP client and uses a fresh one (``on_abandon``), which ends any read
the hooks could not see.

Example::

    runner = CallRunner()
    http_client = openai.DefaultHttpxClient(event_hooks=runner.event_hooks())
    ...
    completion = runner.run(lambda: client.chat.completions.create(**kw), 30.0, replace_client)
"""

from __future__ import annotations

import contextlib
import math
import socket
import threading
from collections.abc import Callable
from typing import Any

__all__ = ["CallRunner", "DeadlineReached"]

WORKER_NAME = "lan2cb-llm-call"
"""The name of the worker threads (tests look for leftovers by it)."""


class DeadlineReached(Exception):
    """The call was still running when its time ran out; it has been abandoned."""


def _shutdown(stream: Any) -> None:
    """Shut down the socket under an httpcore network stream, waking any thread blocked on it."""
    get = getattr(stream, "get_extra_info", None)
    sock = get("socket") if callable(get) else None
    if isinstance(sock, socket.socket):
        with contextlib.suppress(OSError):
            # the plain socket's shutdown, also under TLS: it leaves the SSL object to the reader
            socket.socket.shutdown(sock, socket.SHUT_RDWR)


class _Attempt:
    """One call running in a worker thread: its result or exception, and its network streams."""

    def __init__(self, call: Callable[[], Any]) -> None:
        self.done = threading.Event()
        self.value: Any = None
        self.error: BaseException | None = None
        self._call = call
        self._lock = threading.Lock()
        self._streams: list[Any] = []
        self._aborted = False

    def run(self, local: threading.local) -> None:
        """The worker thread's body: run the call, keep its result or exception, signal done."""
        local.attempt = self
        try:
            self.value = self._call()
        except BaseException as exc:  # handed to the waiting caller
            self.error = exc
        finally:
            local.attempt = None
            self.done.set()

    def watch(self, stream: Any) -> None:
        """Remember a network stream of this call (shut down at once if already aborted)."""
        with self._lock:
            if not self._aborted:
                self._streams.append(stream)
                return
        _shutdown(stream)

    def abort(self) -> None:
        """Shut down every socket of this call; later ones are shut down as they appear."""
        with self._lock:
            self._aborted = True
            streams, self._streams = self._streams, []
        for stream in streams:
            _shutdown(stream)


class CallRunner:
    """Runs blocking calls with a hard deadline; see the module docstring.

    One runner per HTTP client owner (a provider); calls from several threads are fine, each
    worker thread knows its own call.

    Example:
        value = runner.run(call, left_s=12.5, on_abandon=provider_replaces_its_client)
    """

    def __init__(self) -> None:
        self._local = threading.local()  # the _Attempt a worker thread runs, for the hooks

    def event_hooks(self) -> dict[str, list[Callable[[Any], None]]]:
        """The httpx ``event_hooks`` that report each call's network streams to the runner.

        Returns:
            ``{"request": [...], "response": [...]}`` for ``httpx.Client(event_hooks=...)``.

        Example:
            openai.DefaultHttpxClient(event_hooks=runner.event_hooks())
        """
        return {"request": [self._on_request], "response": [self._on_response]}

    def _on_request(self, request: Any) -> None:
        """Request hook: trace the connection of a call made by a worker thread."""
        if getattr(self._local, "attempt", None) is not None:
            request.extensions["trace"] = self._on_trace

    def _on_trace(self, event: str, info: dict[str, Any]) -> None:
        """httpcore trace: a new connection's stream (plain, then TLS) belongs to the call."""
        if event in ("connection.connect_tcp.complete", "connection.start_tls.complete"):
            self._watch(info.get("return_value"))

    def _on_response(self, response: Any) -> None:
        """Response hook (headers received): the stream of a reused connection, too."""
        self._watch(response.extensions.get("network_stream"))

    def _watch(self, stream: Any) -> None:
        attempt = getattr(self._local, "attempt", None)
        if attempt is not None and stream is not None:
            attempt.watch(stream)

    def run(
        self,
        call: Callable[[], Any],
        left_s: float,
        on_abandon: Callable[[], None] | None = None,
    ) -> Any:
        """Run ``call`` and return its value, or give up on it after ``left_s`` seconds.

        Args:
            call: the blocking call (made with an HTTP client carrying :meth:`event_hooks`).
            left_s: the time it may take, seconds; ``math.inf``: run it in this thread, no limit.
            on_abandon: called after the call's sockets are shut down when it is abandoned (at the
                deadline, or on Ctrl-C while waiting); the provider closes the call's HTTP
                client there and makes a fresh one.

        Returns:
            What ``call`` returned.

        Raises:
            DeadlineReached: ``call`` did not finish within ``left_s``.
            BaseException: whatever ``call`` raised.

        Example:
            completion = runner.run(lambda: client.chat.completions.create(**kw), 30.0)
        """
        if math.isinf(left_s):
            return call()
        attempt = _Attempt(call)
        worker = threading.Thread(
            target=attempt.run, args=(self._local,), name=WORKER_NAME, daemon=True
        )
        worker.start()
        try:
            finished = attempt.done.wait(max(left_s, 0.0))
        except BaseException:  # Ctrl-C while waiting: stop the call, then let it propagate
            self._abandon(attempt, on_abandon)
            raise
        if not finished:
            self._abandon(attempt, on_abandon)
            raise DeadlineReached
        if attempt.error is not None:
            raise attempt.error
        return attempt.value

    @staticmethod
    def _abandon(attempt: _Attempt, on_abandon: Callable[[], None] | None) -> None:
        attempt.abort()
        if on_abandon is not None:
            on_abandon()
