"""One sandbox worker process seen from the host: start, exchange JSON lines under a deadline, kill.

The worker is started with an empty environment (only thread-count settings for the numerical
libraries, nothing secret), in isolated mode (``-I``), in a fresh temporary directory, in its own
session, with only its pipes and the progress board open.
"""

from __future__ import annotations

import contextlib
import mmap
import os
import select
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from typing import Any

from ..errors import Lan2cbError
from .protocol import MAX_MESSAGE_BYTES, PROGRESS_FORMAT, PROGRESS_SIZE, decode, encode

WORKER_ENV: dict[str, str] = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
"""The worker's whole environment: no secrets, no PATH, no HOME."""

STARTUP_TIMEOUT_S = 60.0
"""How long the worker may take to import, build the scene and harden itself."""


class SandboxError(Lan2cbError):
    """The sandbox worker could not be started, was misused, or failed outside any unit.

    Example:
        except SandboxError as exc: print(f"sandbox problem: {exc}")
    """


class WorkerStalled(Exception):
    """The worker died or made no progress within the deadline and was killed.

    Attributes:
        index: index of the call that was running (from the progress board), or -1.
        reason: "Timeout" (no progress in time) or "crash" (the process ended).

    Example:
        except WorkerStalled as stop: blamed = calls[stop.index]
    """

    def __init__(self, index: int, reason: str) -> None:
        super().__init__(f"worker {reason} during call {index}")
        self.index = index
        self.reason = reason


class WorkerProcess:
    """A running worker: :meth:`request` sends one message and returns the decoded reply.

    Args:
        init: the ``init`` message (world, budget, memory limit).
        python: interpreter to run (default: this one).

    Example:
        proc = WorkerProcess({"op": "init", "world": world_to_data(world)})
    """

    def __init__(self, init: dict[str, Any], python: str | None = None) -> None:
        self.tmpdir = tempfile.mkdtemp(prefix="lan2cb-sandbox-")
        self.board_fd = _board_fd(self.tmpdir)
        os.ftruncate(self.board_fd, PROGRESS_SIZE)
        self.board = mmap.mmap(self.board_fd, PROGRESS_SIZE)
        cmd = [python or sys.executable, "-I", "-B", "-m", "lan2cb.sandbox.worker",
               "--progress-fd", str(self.board_fd)]  # fmt: skip
        self.proc = subprocess.Popen(
            cmd,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            env=dict(WORKER_ENV),
            cwd=self.tmpdir,
            close_fds=True,
            pass_fds=(self.board_fd,),
            start_new_session=True,
        )
        assert self.proc.stdin and self.proc.stdout and self.proc.stderr
        self.in_fd = self.proc.stdin.fileno()
        self.out_fd = self.proc.stdout.fileno()
        self.err_fd = self.proc.stderr.fileno()
        os.set_blocking(self.in_fd, False)
        os.set_blocking(self.err_fd, False)
        self.buffer = bytearray()
        try:
            reply = self.request(encode(init), STARTUP_TIMEOUT_S)
        except WorkerStalled:
            text = self.read_stderr()
            self.kill()
            raise SandboxError(f"the sandbox worker failed to start: {text[-2000:]}") from None
        if "ready" not in reply:
            self.kill()
            raise SandboxError(f"the sandbox worker failed to start: {reply!r:.300}")
        self.report: dict[str, Any] = reply["ready"]
        self.startup_stderr = self.read_stderr()

    @property
    def pid(self) -> int:
        """The worker's process id."""
        return self.proc.pid

    def progress(self) -> tuple[int, int]:
        """(sequence number, running call index or -1) from the progress board."""
        return struct.unpack_from(PROGRESS_FORMAT, self.board, 0)

    def request(self, data: bytes, deadline_s: float) -> dict[str, Any]:
        """Send one encoded message and wait for the one-line reply.

        Args:
            data: the encoded message (one JSON line).
            deadline_s: longest time without progress on the board before the worker is killed.

        Returns:
            The decoded reply.

        Raises:
            WorkerStalled: the worker died or stalled (it has been killed).

        Example:
            reply = proc.request(encode({"op": "memory", "id": "u1"}), 1.0)
        """
        watch = _Watch(self, deadline_s)
        view = memoryview(data)
        while view:
            try:
                n = os.write(self.in_fd, view)
                view = view[n:]
            except BlockingIOError:
                watch.wait(self.in_fd, select.POLLOUT)
            except (BrokenPipeError, OSError):
                raise self.stalled("crash") from None
        while True:
            end = self.buffer.find(b"\n")
            if end >= 0:
                line = bytes(self.buffer[:end])
                del self.buffer[: end + 1]
                return decode(line)
            if len(self.buffer) > MAX_MESSAGE_BYTES:
                raise self.stalled("crash")
            watch.wait(self.out_fd, select.POLLIN)
            chunk = os.read(self.out_fd, 1 << 20)
            if not chunk:
                raise self.stalled("crash")
            self.buffer += chunk

    def read_stderr(self) -> str:
        """Whatever the worker wrote to its stderr pipe so far (never blocks).

        Its stderr is a pipe, never the host's own stream: with ``RLIMIT_FSIZE`` 0 the worker
        could not write to a host stderr that is a regular file (a log), and it must not block.
        """
        chunks = []
        while True:
            try:
                chunk = os.read(self.err_fd, 65536)
            except (BlockingIOError, OSError, ValueError):
                break
            if not chunk:
                break
            chunks.append(chunk)
        return b"".join(chunks).decode("utf-8", "replace")

    def stalled(self, reason: str) -> WorkerStalled:
        """Kill the worker and describe which call it was running."""
        _seq, index = self.progress()
        self.kill()
        return WorkerStalled(index, reason)

    def kill(self) -> None:
        """Stop the worker at once and release its resources (idempotent)."""
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                self.proc.kill()
        self.proc.wait()
        self.close_files()

    def close(self, timeout_s: float = 2.0) -> None:
        """End the worker cleanly (close its input), killing it if it does not exit in time."""
        if self.proc.poll() is None:
            with contextlib.suppress(OSError):
                self.proc.stdin.close()  # type: ignore[union-attr]
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.proc.wait(timeout=timeout_s)
        self.kill()

    def close_files(self) -> None:
        for stream in (self.proc.stdin, self.proc.stdout, self.proc.stderr):
            with contextlib.suppress(OSError, ValueError):
                if stream is not None:
                    stream.close()
        with contextlib.suppress(ValueError, BufferError):
            self.board.close()
        with contextlib.suppress(OSError):
            os.close(self.board_fd)
        self.board_fd = -1
        shutil.rmtree(self.tmpdir, ignore_errors=True)


class _Watch:
    """Waits on a pipe, killing the worker once its progress board stops moving for too long."""

    def __init__(self, proc: WorkerProcess, deadline_s: float) -> None:
        self.proc = proc
        self.deadline_s = float(deadline_s)
        self.slice_ms = max(1, int(self.deadline_s * 1000 / 4))
        self.seq = proc.progress()[0]
        self.since = time.monotonic()

    def wait(self, fd: int, event: int) -> None:
        self.poller = select.poll()
        self.poller.register(fd, event | select.POLLHUP | select.POLLERR)
        while True:
            if self.poller.poll(self.slice_ms):
                return
            seq = self.proc.progress()[0]
            now = time.monotonic()
            if seq != self.seq:
                self.seq, self.since = seq, now
            elif now - self.since > self.deadline_s:
                raise self.proc.stalled("Timeout")
            if self.proc.proc.poll() is not None:
                raise self.proc.stalled("crash")


def _board_fd(tmpdir: str) -> int:
    create = getattr(os, "memfd_create", None)
    if create is not None:
        return create("lan2cb-progress", os.MFD_CLOEXEC)
    fd, path = tempfile.mkstemp(dir=tmpdir)
    os.unlink(path)
    return fd
