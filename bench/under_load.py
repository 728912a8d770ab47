"""Run a command on a busy machine: N busy-loop processes per core beside it.

Usage::

    .venv/bin/python bench/under_load.py [--per-core N] -- COMMAND [ARG ...]

Starts ``N * os.cpu_count()`` pure-Python busy loops (``while True: pass``, default N = 2, the
load of a laptop that is also compiling), runs COMMAND, stops the loops and exits with COMMAND's
exit status (128 + the signal number when COMMAND was killed by a signal, 127 when it cannot be
started). Prints one line when it starts (``under_load: 4 busy loops beside: pytest ...``) and one
with the load average when it ends, both on stderr.

The loops are stopped on every way out: COMMAND ending or failing, Ctrl-C, SIGTERM or SIGHUP to
this script (forwarded to COMMAND, which is waited for), and even this script being killed (each
loop has ``PR_SET_PDEATHSIG``, so the kernel stops it when its parent dies). The loops run in a
session of their own, so a terminal's Ctrl-C reaches COMMAND (as it would without this script) and
not the loops, which this script stops itself.

Example: ``.venv/bin/python bench/under_load.py -- .venv/bin/python -m pytest
tests/test_sandbox_channel.py -q``.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import os
import shlex
import signal
import subprocess
import sys
import time

BUSY_LOOP = "while True: pass"
FORWARDED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
"""Signals this script forwards to COMMAND (and then stops the loops, once COMMAND has ended)."""
SI_KERNEL = 0x80
"""``si_code`` of a signal the kernel sends, e.g. the terminal's Ctrl-C to the foreground group."""
PR_SET_PDEATHSIG = 1


def _unblock() -> None:
    """In a child before exec: take back the signals this script blocks (the mask is inherited)."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, FORWARDED)


def _loop_child() -> None:
    """In a busy loop before exec: die with this script, whatever way it ends."""
    _unblock()
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):  # not Linux: the finally clause still stops the loops
        pass


def start_loops(count: int) -> list[subprocess.Popen[bytes]]:
    """``count`` busy-loop processes, each in a session of its own."""
    loops = []
    for _ in range(count):
        loop = subprocess.Popen(
            [sys.executable, "-c", BUSY_LOOP], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL, start_new_session=True, preexec_fn=_loop_child,
        )  # fmt: skip
        loops.append(loop)
    return loops


def stop_loops(loops: list[subprocess.Popen[bytes]]) -> None:
    """Kill and reap every loop (the ones already gone included)."""
    for loop in loops:
        if loop.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                loop.kill()
    for loop in loops:
        loop.wait()


def wait_forwarding(command: subprocess.Popen[bytes]) -> int:
    """Wait for ``command``, forwarding SIGINT, SIGTERM and SIGHUP to it; its return code.

    The signals are blocked and taken with ``sigtimedwait``, which says who sent each one: a
    SIGINT from the terminal (Ctrl-C) already reached ``command``, which is in the same foreground
    process group, so only a SIGINT sent to this script (``kill -INT``) is forwarded."""
    while True:
        code = command.poll()
        if code is not None:
            return code
        info = signal.sigtimedwait(FORWARDED, 0.1)
        if info is None:
            continue
        if info.si_signo == signal.SIGINT and info.si_code == SI_KERNEL:
            continue
        with contextlib.suppress(ProcessLookupError):
            command.send_signal(info.si_signo)


def exit_status(code: int) -> int:
    """A return code as a shell shows it: 128 + N for a command killed by signal N."""
    return 128 - code if code < 0 else code


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="under_load.py",
        description="Run COMMAND with N busy-loop processes per core beside it.",
        usage="%(prog)s [--per-core N] -- COMMAND [ARG ...]",
    )
    parser.add_argument(
        "--per-core", type=int, default=2, metavar="N", help="busy loops per core (default 2)"
    )
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the command to run")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command given (put it after --)")
    if args.per_core < 0:
        parser.error("--per-core must be 0 or more")
    count = args.per_core * (os.cpu_count() or 1)
    print(f"under_load: {count} busy loops beside: {shlex.join(command)}", file=sys.stderr)
    sys.stderr.flush()
    signal.pthread_sigmask(signal.SIG_BLOCK, FORWARDED)
    loops: list[subprocess.Popen[bytes]] = []
    started = time.monotonic()
    try:
        loops = start_loops(count)
        try:
            proc = subprocess.Popen(command, preexec_fn=_unblock)
        except OSError as exc:
            print(f"under_load: cannot start {command[0]}: {exc}", file=sys.stderr)
            code = 127
        else:
            code = exit_status(wait_forwarding(proc))
    finally:
        stop_loops(loops)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, FORWARDED)
    one, five, fifteen = os.getloadavg()
    print(
        f"under_load: exit {code} after {time.monotonic() - started:.1f} s; load average "
        f"{one:.2f} {five:.2f} {fifteen:.2f} (1, 5, 15 min)",
        file=sys.stderr,
    )
    return code


if __name__ == "__main__":
    sys.exit(main())
