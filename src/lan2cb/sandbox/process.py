"""One sandbox worker process seen from the host: start, exchange JSON lines under a deadline, kill.

The worker is started with an empty environment (only thread-count settings for the numerical
libraries, nothing secret), in isolated mode (``-I``), in a fresh temporary directory, in its own
session, with only its pipes and the progress board open.

The host trusts nothing on the channel. Every deadline is timed on the host alone (the progress
board can make the host kill a stalled call sooner, never later), in the worker's CPU time as the
host reads it from ``/proc`` (:class:`CpuClock`), with a wall-clock backstop
:data:`WALL_BACKSTOP` times as long: a busy machine slows a call down but does not make it late,
and a call that waits instead of computing is still stopped. A request reads at most
:data:`~.protocol.MAX_MESSAGE_BYTES` for its reply, and the worker is killed (a
:class:`WorkerStalled` with reason "protocol") when the reply is too long or not JSON, when a
second line follows it, when output arrives while the board says a call is running (the worker
writes only between calls), when output is waiting before a request is even sent, or when the
reply is not confirmed (:meth:`WorkerProcess.request`: a reply some unit forged is followed by the
real one). Sequence numbers are random, so no unit can foresee one.
"""

from __future__ import annotations

import contextlib
import math
import mmap
import os
import secrets
import select
import shutil
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ..errors import Lan2cbError
from .harden import bwrap_prefix
from .protocol import (
    MAX_MESSAGE_BYTES,
    PROGRESS_FORMAT,
    PROGRESS_SIZE,
    WALL_BACKSTOP,
    DecodeError,
    decode,
    encode,
    stamped,
)
from .results import ChannelError, check_ready_reply

WORKER_ENV: dict[str, str] = {
    "OPENBLAS_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}
"""The worker's whole environment: no secrets, no PATH, no HOME."""

SYNC = b'{"op":"sync"}\n'
"""The message that confirms a reply (see :meth:`WorkerProcess.request`)."""

STARTUP_TIMEOUT_S = 60.0
"""CPU seconds the worker may use to import, build the scene and harden itself."""
STARTUP_WALL_S = 180.0
"""Wall-clock seconds the worker's start may take at most, whatever its CPU time."""

MAX_STDERR_BYTES = 1 << 20
"""Most bytes of the worker's stderr read at a time."""


class WorkerInterrupted(Exception):
    """A worker's start was ended by a stop (:attr:`WorkerProcess.abort`)."""


class SandboxError(Lan2cbError):
    """The sandbox worker could not be started, was misused, or failed outside any unit.

    Example:
        except SandboxError as exc: print(f"sandbox problem: {exc}")
    """


class WorkerStalled(Exception):
    """The worker died, missed its deadline or broke the protocol, and was killed.

    Attributes:
        index: index of the call that was running (from the progress board), or -1.
        reason: "Timeout" (past the deadline), "crash" (the process ended) or "protocol" (an
            unexpected reply: see the module docstring).
        detail: what exactly happened, in plain words.
        elapsed_s: wall-clock seconds since the request was sent (host clock).
        cpu_s: CPU seconds the worker used since the request was sent (read by the host).

    Example:
        except WorkerStalled as stop: blamed = calls[stop.index]
    """

    def __init__(self, index: int, reason: str, detail: str = "", elapsed_s: float = 0.0,
                 cpu_s: float = 0.0) -> None:  # fmt: skip
        super().__init__(f"worker {reason} during call {index}" + (f": {detail}" if detail else ""))
        self.index = index
        self.reason = reason
        self.detail = detail
        self.elapsed_s = elapsed_s
        self.cpu_s = cpu_s


class CpuClock:
    """The CPU time of a process (user + system, seconds) as this process reads it from ``/proc``.

    Read from ``/proc/<pid>/schedstat`` (nanoseconds) or, where that file is missing,
    ``/proc/<pid>/stat`` (clock ticks); where neither can be read (not Linux), the host's
    monotonic clock stands in (``kind`` "wall"), so deadlines fall back to wall-clock time. The
    figure comes from the kernel, never from the process measured. Once the process is gone the
    last value read is returned.

    Args:
        pid: the process.

    Example:
        clock = CpuClock(proc.pid); used = clock.read() - before
    """

    def __init__(self, pid: int) -> None:
        self.kind = "wall"
        self.fd = -1
        self.last = 0.0
        for name, kind in (("schedstat", "schedstat"), ("stat", "stat")):
            try:
                fd = os.open(f"/proc/{pid}/{name}", os.O_RDONLY | os.O_CLOEXEC)
            except OSError:
                continue
            self.fd, self.kind = fd, kind
            if self._parse(os.pread(fd, 1024, 0)) is not None:
                break
            os.close(fd)
            self.fd, self.kind = -1, "wall"
        self.last = self.read()

    def _parse(self, data: bytes) -> float | None:
        try:
            if self.kind == "schedstat":
                return int(data.split(None, 1)[0]) / 1e9
            fields = data[data.rindex(b")") + 2 :].split()
            return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS
        except (ValueError, IndexError):
            return None

    def read(self) -> float:
        """Seconds of CPU time so far (monotonic; the host's clock where /proc is unreadable)."""
        if self.kind == "wall":
            return time.monotonic()
        if self.fd < 0:  # closed with its worker
            return self.last
        try:
            value = self._parse(os.pread(self.fd, 1024, 0))
        except OSError:  # the process is gone (ESRCH) or the descriptor was closed
            value = None
        if value is not None and value >= self.last:
            self.last = value
        return self.last

    def close(self) -> None:
        if self.fd >= 0:
            self.last = self.read()
            with contextlib.suppress(OSError):
                os.close(self.fd)
            self.fd = -1


_CLOCK_TICKS = float(os.sysconf("SC_CLK_TCK")) if hasattr(os, "sysconf") else 100.0


def leaf_pid(pid: int) -> int:
    """The process at the end of ``pid``'s chain of only children (the worker itself when it was
    started through bubblewrap, which forks it), else ``pid``."""
    for _ in range(8):
        try:
            text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
        except OSError:
            return pid
        kids = text.split()
        if len(kids) != 1:
            return pid
        pid = int(kids[0])
    return pid


class WorkerProcess:
    """A running worker: :meth:`request` sends one message and returns the decoded reply.

    Args:
        init: the ``init`` message (world, budget, memory limit).
        python: interpreter to run (default: this one).

    Example:
        proc = WorkerProcess({"op": "init", "world": world_to_data(world)})
    """

    def __init__(
        self, init: dict[str, Any], python: str | None = None, namespaces: bool = False,
        abort: Callable[[], bool] | None = None,
    ) -> None:  # fmt: skip
        self.tmpdir = tempfile.mkdtemp(prefix="lan2cb-sandbox-")
        self.board_fd = _board_fd(self.tmpdir)
        os.ftruncate(self.board_fd, PROGRESS_SIZE)
        self.board = mmap.mmap(self.board_fd, PROGRESS_SIZE)
        struct.pack_into(PROGRESS_FORMAT, self.board, 0, 0, -1)  # no call running
        cmd = [python or sys.executable, "-I", "-B", "-m", "lan2cb.sandbox.worker",
               "--progress-fd", str(self.board_fd)]  # fmt: skip
        # where bubblewrap works: fresh namespaces (no network, private IPC and PID)
        prefix = bwrap_prefix() if namespaces else None
        if prefix is not None:
            cmd = prefix + cmd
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
        for fd in (self.in_fd, self.out_fd, self.err_fd):
            os.set_blocking(fd, False)
        self.readable = select.poll()
        self.readable.register(self.out_fd, select.POLLIN | select.POLLHUP | select.POLLERR)
        self.writable = select.poll()
        self.writable.register(self.in_fd, select.POLLOUT | select.POLLHUP | select.POLLERR)
        self.buffer = bytearray()
        self.abort: Callable[[], bool] | None = None
        """While set and true, a request in progress kills the worker (reason "interrupted")."""
        self.started = self.started_cpu = 0.0
        self.cpu = CpuClock(self.proc.pid)
        self.abort = abort  # a stop while it starts ends the start (reason "interrupted")
        try:
            self.report: dict[str, Any] = check_ready_reply(
                self.request(
                    encode(init), STARTUP_TIMEOUT_S, wall_s=STARTUP_WALL_S, confirm=False
                )  # (no unit has run yet)
            )
        except (WorkerStalled, ChannelError) as exc:
            if isinstance(exc, WorkerStalled) and exc.reason == "interrupted":
                self.kill()
                raise WorkerInterrupted("the sandbox worker's start was stopped") from None
            text = self.read_stderr()
            self.kill()
            raise SandboxError(
                f"the sandbox worker failed to start ({exc}): {text[-2000:]}"
            ) from None
        self.abort = None
        self.startup_stderr = self.read_stderr()
        worker = leaf_pid(self.proc.pid)
        if worker != self.proc.pid:  # through bubblewrap: the clock of the worker itself
            self.cpu.close()
            self.cpu = CpuClock(worker)

    @property
    def pid(self) -> int:
        """The worker's process id."""
        return self.proc.pid

    def progress(self) -> tuple[int, int]:
        """(sequence number, running call index or -1) from the progress board."""
        return struct.unpack_from(PROGRESS_FORMAT, self.board, 0)

    def request(self, data: bytes, deadline_s: float, stall_s: float | None = None,
                wall_s: float | None = None, *, confirm: bool = True) -> Any:  # fmt: skip
        """Send one encoded message and wait for the one-line reply.

        Each message carries a sequence number (``"seq"``, random) the worker's reply must
        repeat: a line that is not the reply to this message (a stale or forged one) is a protocol
        fault. With ``confirm``, the reply is then confirmed: a ``sync`` message follows it, and
        the next line must be the answer to that. The worker reads a message only after it has
        answered the last, so a reply that a unit past the gate wrote while it ran (with the
        number read from the worker's memory) is found out here, by the real reply that follows
        it, before the caller sees any of it. (A unit that also reads the host's messages in the
        worker's place is beyond what a channel can tell from the worker: the gate keeps such
        code out.)

        Args:
            data: the encoded message (one JSON line).
            deadline_s: the hard deadline, CPU seconds the worker may use from now (read by the
                host, :class:`CpuClock`): past it the worker is killed, whatever its progress
                board says.
            stall_s: also kill it sooner when the board shows the same call running for this
                many CPU seconds (None: no such check).
            wall_s: the wall-clock backstop, seconds from now (default :data:`WALL_BACKSTOP`
                times ``deadline_s``; a stall likewise ends after that many times ``stall_s``).
            confirm: confirm the reply (off only for the first message, before any unit ran).

        Returns:
            The decoded reply (its shape is the caller's to check, see :mod:`.results`).

        Raises:
            WorkerStalled: the worker died, missed the deadline or broke the protocol (it has
                been killed).

        Example:
            reply = proc.request(encode({"op": "memory", "id": "u1"}), 1.0)
        """
        if self.abort is not None and self.abort():  # a stop: no new request is begun
            raise self.stalled("interrupted", "the run is stopping")
        seq = self._nonce()
        watch = _Watch(self, deadline_s, stall_s, wall_s)
        self.started = watch.start
        self.started_cpu = watch.cpu0
        if self.buffer or self._output_waiting():
            raise self.fault("the worker wrote output nobody asked for")
        self._send(stamped(data, seq), watch)
        line = self._read_line(watch)
        if confirm:
            sync = self._nonce()
            self._send(stamped(SYNC, sync), watch)
            if self._read_line(watch) != b'{"seq":' + str(sync).encode() + b',"ok":true}':
                raise self.fault("a second reply to one message (one written while a unit ran): "
                                 "none of it is believed")  # fmt: skip
        try:
            reply = decode(line)
        except DecodeError as exc:
            raise self.fault(f"a reply that is not valid JSON ({exc})") from None
        if type(reply) is not dict or reply.pop("seq", None) != seq:
            raise self.fault("a line that is not the reply to this message (its sequence "
                             "number is missing or another)")  # fmt: skip
        return reply

    def _nonce(self) -> int:
        """A fresh sequence number nobody can foresee (the worker learns it with its message)."""
        return secrets.randbits(62)

    def _send(self, data: bytes, watch: _Watch) -> None:
        view = memoryview(data)
        while view:
            try:
                n = os.write(self.in_fd, view)
                view = view[n:]
            except BlockingIOError:
                watch.wait(self.writable)
            except OSError:  # BrokenPipeError: it is gone
                raise self.stalled("crash") from None

    def _read_line(self, watch: _Watch) -> bytes:
        """The worker's next line (without its newline); a second line read with it, output
        while a call runs, or a line over the size limit is a protocol fault."""
        buffer = self.buffer
        searched = 0
        while True:
            end = buffer.find(b"\n", searched)
            if end >= 0:
                break
            searched = len(buffer)
            room = MAX_MESSAGE_BYTES + 1 - searched
            if room <= 0:
                raise self.fault(f"a reply longer than {MAX_MESSAGE_BYTES} bytes")
            watch.wait(self.readable)
            try:
                chunk = os.read(self.out_fd, min(1 << 20, room))
            except BlockingIOError:
                continue
            except OSError:
                raise self.stalled("crash") from None
            if not chunk:
                raise self.stalled("crash")
            if self.progress()[1] != -1:  # the worker itself writes only between calls
                raise self.fault("output while the progress board shows a call running")
            buffer += chunk
        extra = len(buffer) > end + 1
        line = bytes(buffer[:end])
        buffer.clear()
        if extra:
            raise self.fault("more than one line in answer to one message")
        return line

    def _output_waiting(self) -> bool:
        """True if the worker wrote something since its last reply (read into the buffer)."""
        if not self.readable.poll(0):
            return False
        try:
            chunk = os.read(self.out_fd, 65536)
        except (BlockingIOError, OSError):
            return False
        self.buffer += chunk
        return bool(chunk)

    def read_stderr(self) -> str:
        """Whatever the worker wrote to its stderr pipe so far (never blocks).

        Its stderr is a pipe, never the host's own stream: with ``RLIMIT_FSIZE`` 0 the worker
        could not write to a host stderr that is a regular file (a log), and it must not block.
        """
        chunks = []
        size = 0
        while size < MAX_STDERR_BYTES:
            try:
                chunk = os.read(self.err_fd, 65536)
            except (BlockingIOError, OSError, ValueError):
                break
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        return b"".join(chunks).decode("utf-8", "replace")

    def stalled(self, reason: str, detail: str = "") -> WorkerStalled:
        """Kill the worker and describe which call it was running."""
        _seq, index = self.progress()
        cpu = self.cpu.read() - self.started_cpu
        self.kill()
        return WorkerStalled(index, reason, detail, time.monotonic() - self.started, cpu)

    def fault(self, detail: str) -> WorkerStalled:
        """Kill the worker for breaking the protocol (reason "protocol")."""
        return self.stalled("protocol", detail)

    def kill(self) -> None:
        """Stop the worker at once and release its resources (idempotent)."""
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                self.proc.kill()
        self.proc.wait()
        self.close_files()

    def close(self, timeout_s: float = 2.0) -> None:
        """End the worker cleanly (close its input), killing it if it does not exit within
        ``timeout_s`` seconds (0: kill it at once)."""
        if self.proc.poll() is None and timeout_s > 0:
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
        self.cpu.close()
        shutil.rmtree(self.tmpdir, ignore_errors=True)


class _Watch:
    """Waits on a pipe until the deadline, killing the worker once it is past: once it has used
    ``deadline_s`` of CPU time (read by the host) or ``wall_s`` of wall-clock time since the
    request, or once the progress board shows the same call for longer than ``stall_s`` of CPU
    time (or :data:`WALL_BACKSTOP` times that of wall-clock time). The board only ever makes the
    kill sooner.

    Each wait polls for at most a slice (a quarter of ``stall_s``, or of the deadline) and checks
    the clocks, the board and the process between slices, and after every wait but the first (so
    a worker that keeps trickling bytes cannot outlive the deadline either)."""

    __slots__ = ("cpu0", "deadline_s", "proc", "seq", "since", "since_cpu", "slice_s", "stall_s",
                 "start", "timeout_ms", "wait_end", "waits")  # fmt: skip

    def __init__(self, proc: WorkerProcess, deadline_s: float, stall_s: float | None,
                 wall_s: float | None = None) -> None:  # fmt: skip
        self.proc = proc
        self.start = time.monotonic()
        self.cpu0 = proc.cpu.read()
        self.deadline_s = float(deadline_s)
        self.wait_end = self.start + (WALL_BACKSTOP * self.deadline_s if wall_s is None else wall_s)
        self.stall_s = stall_s
        self.slice_s = max(0.001, min(stall_s or deadline_s, deadline_s, 0.4) / 4)
        self.timeout_ms = math.ceil(self.slice_s * 1000)
        self.seq = proc.progress()[0]
        self.since = self.start
        self.since_cpu = self.cpu0
        self.waits = 0

    def wait(self, poller: select.poll) -> None:
        self.waits += 1
        if self.waits > 1:
            self.check()
        while not poller.poll(self.timeout_ms):
            self.check()
            if self.proc.proc.poll() is not None:
                raise self.proc.stalled("crash")

    def check(self) -> None:
        """Kill the worker if it is past its deadline, stalled on one call, or the request was
        aborted (a stop signal: reason "interrupted")."""
        abort = self.proc.abort
        if abort is not None and abort():
            raise self.proc.stalled("interrupted", "the run is stopping")
        now = time.monotonic()
        cpu = self.proc.cpu.read()
        if cpu - self.cpu0 >= self.deadline_s:
            raise self.proc.stalled("Timeout", "past the hard deadline")
        left = self.wait_end - now
        if left <= 0:
            raise self.proc.stalled("Timeout", "past the wall-clock backstop of the hard deadline")
        if self.stall_s is not None:
            seq = self.proc.progress()[0]
            if seq != self.seq:
                self.seq, self.since, self.since_cpu = seq, now, cpu
            elif cpu - self.since_cpu > self.stall_s:
                raise self.proc.stalled("Timeout", "one call made no progress")
            elif now - self.since > WALL_BACKSTOP * self.stall_s:
                raise self.proc.stalled(
                    "Timeout", "one call made no progress (the wall-clock backstop)"
                )
        self.timeout_ms = max(1, math.ceil(min(left, self.slice_s) * 1000))


def _board_fd(tmpdir: str) -> int:
    create = getattr(os, "memfd_create", None)
    if create is not None:
        return create("lan2cb-progress", os.MFD_CLOEXEC)
    fd, path = tempfile.mkstemp(dir=tmpdir)
    os.unlink(path)
    return fd
