"""A fake OpenAI-compatible chat-completions server for tests (stdlib only, loopback only).

Serves ``POST /v1/chat/completions`` and Azure's
``POST /openai/deployments/<deployment>/chat/completions`` from a queue of scripted replies, with
fault injection per reply, and records every request it received::

    with FakeOpenAI() as fake:
        fake.add_reply(text="hello", usage=(100, 20))
        fake.add_error(429, retry_after="3")
        fake.add_fault("hang", seconds=2.0)
        client = openai.OpenAI(base_url=fake.base_url, api_key="sk-x")
        ...
        assert fake.requests[0].body["model"] == "gpt-4.1"

Faults: ``hang`` (sleep ``seconds`` before answering; ends early when the server closes),
``drop`` (close the socket without any response), ``truncated`` (a 200 whose JSON body is cut in
half, with a matching Content-Length), ``trickle`` (send the status line and headers at once,
then the body one byte every ``interval`` seconds: ``seconds / interval`` leading spaces, then the
JSON completion, so a client patient enough gets a valid reply after ``seconds``) and ``silent``
(read the request, then never answer for ``seconds``, then close). ``trickle`` and ``silent`` stop
as soon as the client goes away or the server closes. A reply with ``usage=None`` has no
``usage`` field; ``content=`` sends any JSON value as ``choices[0].message.content`` (e.g. a list
of parts ``[{"type": "text", "text": "..."}]``) instead of ``text``. ``add_body(body)`` sends any
JSON value as the whole 200 body (a reply of the wrong shape: ``{"choices": [{"message": 5}]}``),
``add_body(raw=b"...")`` any bytes (JSON the stdlib cannot write, such as a 5,000-digit number, or
invalid UTF-8); :func:`completion_body` builds a good body to mutate. When the queue is empty the
server answers HTTP 500 "fake server: no reply scripted". Tests import the ``fake_openai``
fixture explicitly: ``from fake_openai import fake_openai``.
"""

from __future__ import annotations

import contextlib
import json
import math
import select
import socket
import threading
import time
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any
from urllib.parse import urlsplit

import pytest


@dataclass
class FakeReply:
    """One scripted reply: a completion, an HTTP error, or a fault."""

    text: str | None = "ok"
    usage: tuple[Any, ...] | None = (10, 5)  # (prompt, completion[, cached]); any JSON values
    status: int = 200
    headers: dict[str, str] = field(default_factory=dict)
    fault: str | None = None  # one of FAULTS
    seconds: float = 2.0
    interval: float = 0.2  # trickle: seconds between two bytes
    content: Any = None  # raw JSON for message.content (overrides text) when not None
    message: str | None = None
    echo_auth: bool = False
    finish_reason: str = "stop"
    model: str | None = None
    body: Any = None  # the whole 200 body (any JSON value) when not None
    raw: bytes | None = None  # the whole 200 body, these exact bytes, when not None


FAULTS = ("hang", "drop", "truncated", "trickle", "silent")


@dataclass(frozen=True)
class FakeRequest:
    """One request the server received: path, lower-cased headers and the decoded JSON body."""

    path: str
    headers: dict[str, str]
    body: dict[str, Any] | None


def _completion(reply: FakeReply, body: dict[str, Any] | None, n: int) -> dict[str, Any]:
    model = reply.model or (body or {}).get("model") or "fake-model"
    out: dict[str, Any] = {
        "id": f"chatcmpl-fake{n}",
        "object": "chat.completion",
        "created": 1_700_000_000 + n,
        "model": model,
        "choices": [
            {
                "index": 0,
                "message": {
                    "role": "assistant",
                    "content": reply.text if reply.content is None else reply.content,
                },
                "finish_reason": reply.finish_reason,
            }
        ],
    }
    if reply.usage is not None:
        prompt, completion = reply.usage[0], reply.usage[1]
        cached = reply.usage[2] if len(reply.usage) > 2 else 0
        out["usage"] = {
            "prompt_tokens": prompt,
            "completion_tokens": completion,
            # a malformed count (a string, None) is sent as it is, as a buggy server would
            "total_tokens": prompt + completion
            if isinstance(prompt, int) and isinstance(completion, int)
            else None,
            "prompt_tokens_details": {"cached_tokens": cached},
        }
    return out


def completion_body(text: Any = "ok", usage: Any = None, **choice: Any) -> dict[str, Any]:
    """A chat-completions body with ``text`` as ``choices[0].message.content``, ``usage`` (any
    JSON value; None: none) and ``choice`` fields set on ``choices[0]`` (``finish_reason``,
    ``message`` ...), for :meth:`FakeOpenAI.add_body`.

    Example:
        completion_body("hi", usage={"prompt_tokens": 10**400, "completion_tokens": 1})
    """
    first = {"index": 0, "message": {"role": "assistant", "content": text}, "finish_reason": "stop"}
    body: dict[str, Any] = {"id": "chatcmpl-fake", "object": "chat.completion", "created": 0,
                            "model": "fake-model", "choices": [{**first, **choice}]}  # fmt: skip
    if usage is not None:
        body["usage"] = usage
    return body


class _Handler(BaseHTTPRequestHandler):
    server: _Server
    protocol_version = "HTTP/1.1"

    def log_message(self, format: str, *args: Any) -> None:  # silence stderr
        pass

    def do_POST(self) -> None:
        length = int(self.headers.get("Content-Length") or 0)
        raw = self.rfile.read(length) if length else b""
        try:
            body = json.loads(raw) if raw else None
        except json.JSONDecodeError:
            body = None
        headers = {k.lower(): v for k, v in self.headers.items()}
        fake = self.server.fake
        reply, n = fake._record(FakeRequest(self.path, headers, body))
        route = urlsplit(self.path).path.rstrip("/")
        if not (
            route.endswith("/chat/completions")
            and (route.startswith("/v1/") or route.startswith("/openai/deployments/"))
        ):
            self._json(404, {"error": {"message": f"no route {self.path}", "type": "not_found"}})
            return
        if reply is None:
            self._json(500, {"error": {"message": "fake server: no reply scripted"}})
            return
        if reply.fault == "hang":
            fake._closing.wait(reply.seconds)
            self.close_connection = True
            with contextlib.suppress(OSError):
                self._json(200, _completion(reply, body, n))
            return
        if reply.fault == "drop":
            self.close_connection = True
            with contextlib.suppress(OSError):
                self.connection.shutdown(socket.SHUT_RDWR)
            return
        if reply.fault == "truncated":
            data = json.dumps(_completion(reply, body, n)).encode()
            self._raw(200, data[: len(data) // 2], reply.headers)
            return
        if reply.fault == "trickle":
            self._trickle(reply, json.dumps(_completion(reply, body, n)).encode())
            return
        if reply.fault == "silent":
            self.close_connection = True
            self._client_gone(reply.seconds)
            with contextlib.suppress(OSError):
                self.connection.shutdown(socket.SHUT_RDWR)
            return
        if reply.raw is not None:
            self._raw(200, reply.raw, reply.headers)
            return
        if reply.body is not None:
            self._json(200, reply.body, reply.headers)
            return
        if reply.status != 200:
            message = reply.message or f"fake error {reply.status}"
            if reply.echo_auth:
                auth = headers.get("authorization") or headers.get("api-key") or ""
                message = f"{message}; you sent Authorization: {auth}"
            err = {"error": {"message": message, "type": "fake_error", "code": str(reply.status)}}
            self._json(reply.status, err, reply.headers)
            return
        self._json(200, _completion(reply, body, n), reply.headers)

    def _client_gone(self, seconds: float) -> bool:
        """Wait up to ``seconds``; True as soon as the client has closed its end (or the server
        is closing)."""
        end = time.monotonic() + seconds
        closing = self.server.fake._closing
        while not closing.is_set():
            left = end - time.monotonic()
            if left <= 0:
                return False
            try:
                readable, _, _ = select.select([self.connection], [], [], min(left, 0.05))
                if readable and not self.connection.recv(1, socket.MSG_PEEK):
                    return True
            except OSError:
                return True
        return True

    def _trickle(self, reply: FakeReply, data: bytes) -> None:
        """Headers at once, then one byte per ``reply.interval`` seconds (see the module doc)."""
        self.close_connection = True
        pad = b" " * max(1, math.ceil(reply.seconds / reply.interval))
        body = pad + data
        try:
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.flush()
            for i in range(len(pad)):
                self.wfile.write(body[i : i + 1])
                self.wfile.flush()
                if self._client_gone(reply.interval):
                    return
            self.wfile.write(data)
            self.wfile.flush()
        except OSError:
            return

    def _json(self, status: int, data: Any, headers: dict[str, str] | None = None) -> None:
        self._raw(status, json.dumps(data).encode(), headers or {})

    def _raw(self, status: int, data: bytes, headers: dict[str, str]) -> None:
        self.send_response(status)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(data)))
        for k, v in headers.items():
            self.send_header(k, v)
        self.end_headers()
        self.wfile.write(data)
        self.wfile.flush()


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True
    fake: FakeOpenAI


class FakeOpenAI:
    """The fake server; use as a context manager (starts on enter, stops on exit).

    Attributes:
        requests: every request received, in order.
        base_url: ``http://127.0.0.1:<port>/v1`` (for ``openai.OpenAI(base_url=...)``).
        root_url: ``http://127.0.0.1:<port>`` (an Azure endpoint).
    """

    def __init__(self) -> None:
        self.requests: list[FakeRequest] = []
        self._queue: deque[FakeReply] = deque()
        # when set, chooses the reply to each request instead of the queue (None: HTTP 500)
        self.responder: Callable[[FakeRequest], FakeReply | None] | None = None
        self._lock = threading.Lock()
        self._closing = threading.Event()
        self._server: _Server | None = None
        self._thread: threading.Thread | None = None
        self.port = 0

    @property
    def root_url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def base_url(self) -> str:
        return f"{self.root_url}/v1"

    def add_reply(
        self, text: str = "ok", usage: tuple[int, ...] | None = (10, 5), **kw: Any
    ) -> None:
        """Queue a completion with ``text`` and ``usage`` (prompt, completion[, cached]) or None."""
        self._queue.append(FakeReply(text=text, usage=usage, **kw))

    def add_error(
        self,
        status: int,
        message: str | None = None,
        *,
        retry_after: str | None = None,
        echo_auth: bool = False,
        headers: dict[str, str] | None = None,
    ) -> None:
        """Queue an HTTP error reply (optionally with ``Retry-After`` and the echoed auth header)."""
        h = dict(headers or {})
        if retry_after is not None:
            h["Retry-After"] = retry_after
        self._queue.append(
            FakeReply(status=status, message=message, headers=h, echo_auth=echo_auth)
        )

    def add_fault(
        self, fault: str, *, seconds: float = 2.0, text: str = "late", interval: float = 0.2
    ) -> None:
        """Queue a fault: ``hang`` (for ``seconds``), ``drop``, ``truncated``, ``trickle`` (a byte
        every ``interval`` s for ``seconds``, then the reply) or ``silent`` (for ``seconds``)."""
        if fault not in FAULTS:
            raise ValueError(f"unknown fault {fault!r}")
        if interval <= 0:
            raise ValueError("interval must be > 0")
        self._queue.append(FakeReply(fault=fault, seconds=seconds, text=text, interval=interval))

    def add_body(self, body: Any = None, *, raw: bytes | None = None) -> None:
        """Queue a 200 reply whose whole body is ``body`` (any JSON value) or the bytes ``raw``."""
        if (body is None) == (raw is None):
            raise ValueError("give one of body and raw")
        self._queue.append(FakeReply(body=body, raw=raw))

    @property
    def pending(self) -> int:
        """Number of scripted replies not served yet."""
        return len(self._queue)

    def _record(self, request: FakeRequest) -> tuple[FakeReply | None, int]:
        with self._lock:
            self.requests.append(request)
            n = len(self.requests)
            if self.responder is not None:
                return self.responder(request), n
            return (self._queue.popleft() if self._queue else None), n

    def __enter__(self) -> FakeOpenAI:
        self._server = _Server(("127.0.0.1", 0), _Handler)
        self._server.fake = self
        self.port = self._server.server_address[1]
        self._thread = threading.Thread(
            target=self._server.serve_forever, kwargs={"poll_interval": 0.05}, daemon=True
        )
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._closing.set()
        if self._server is not None:
            self._server.shutdown()
            self._server.server_close()
        if self._thread is not None:
            self._thread.join(timeout=5)


@pytest.fixture
def fake_openai() -> Iterator[FakeOpenAI]:
    """A running :class:`FakeOpenAI` server, stopped after the test."""
    with FakeOpenAI() as fake:
        yield fake
