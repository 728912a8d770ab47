"""bench/under_load.py: runs a command beside busy loops, passes its exit status through and
leaves no loop behind, however it ends."""

from __future__ import annotations

import contextlib
import fcntl
import os
import pty
import select
import signal
import subprocess
import sys
import termios
import time
from pathlib import Path

import pytest
from tests.conftest import alive

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "bench" / "under_load.py"
LOOPS = os.cpu_count() or 1
"""Loops started with ``--per-core 1``."""
LIST_LOOPS = """
import os, pathlib, time
def loops():
    found = []
    for entry in pathlib.Path('/proc').iterdir():
        try:
            stat = (entry / 'stat').read_text()
            cmdline = (entry / 'cmdline').read_bytes()
        except OSError:
            continue
        if int(stat.rsplit(')', 1)[1].split()[1]) == os.getppid() and cmdline.endswith(
            b'-c\\0while True: pass\\0'
        ):
            found.append(entry.name)
    return found
print(' '.join(loops()), flush=True)
"""
"""A command that prints the pids of its parent's busy loops."""


def under_load(code: str, *extra: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, str(SCRIPT), "--per-core", "1", *extra, "--", sys.executable, "-c", code],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip


def gone(pids: list[int], within_s: float = 30.0) -> bool:
    """True once none of ``pids`` runs (waits up to ``within_s``: generous, on a busy machine)."""
    end = time.monotonic() + within_s
    while any(alive(pid) for pid in pids):
        if time.monotonic() > end:
            return False
        time.sleep(0.05)
    return True


def loop_pids(line: str) -> list[int]:
    return [int(pid) for pid in line.split()]


def test_runs_the_command_beside_the_loops_and_stops_them() -> None:
    proc = under_load(LIST_LOOPS)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    pids = loop_pids(out)
    assert len(pids) == LOOPS, (out, err)
    assert gone(pids)
    first, *_, last = err.strip().splitlines()
    assert first.startswith(f"under_load: {LOOPS} busy loops beside: {sys.executable} -c ")
    assert last.startswith("under_load: exit 0 after ") and "load average" in last


@pytest.mark.parametrize(
    ("code", "status"),
    [
        ("raise SystemExit(3)", 3),
        ("import os, signal; os.kill(os.getpid(), signal.SIGKILL)", 128 + signal.SIGKILL),
    ],
)
def test_the_exit_status_passes_through(code: str, status: int) -> None:
    proc = under_load(LIST_LOOPS + code)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == status, err
    assert gone(loop_pids(out))


def test_a_command_that_cannot_start_exits_127() -> None:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--per-core", "1", "--", str(ROOT / "no-such-command")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 127 and "cannot start" in proc.stderr, proc.stderr


def test_no_command_is_a_usage_error() -> None:
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--"], capture_output=True, text=True, timeout=60
    )
    assert proc.returncode == 2 and "no command given" in proc.stderr


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_is_forwarded_and_the_loops_stop(signum: int) -> None:
    """``kill -TERM`` / ``kill -INT`` to the script: the command gets the signal, the script
    exits with the command's status and stops the loops."""
    proc = under_load(LIST_LOOPS + "time.sleep(120)")
    assert proc.stdout is not None
    pids = loop_pids(proc.stdout.readline())
    assert len(pids) == LOOPS
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum or (
        signum == signal.SIGINT and proc.returncode == 1 and "KeyboardInterrupt" in err
    ), (proc.returncode, err)
    assert gone(pids)


def _seen(fd: int, marker: str, timeout_s: float) -> bool:
    """True once ``marker`` is read from ``fd`` within ``timeout_s`` seconds."""
    text, end = "", time.monotonic() + timeout_s
    while marker not in text:
        left = end - time.monotonic()
        if left <= 0 or not select.select([fd], [], [], left)[0]:
            return False
        try:
            chunk = os.read(fd, 4096)
        except OSError:  # the terminal closed: everyone exited
            return False
        if not chunk:
            return False
        text += chunk.decode(errors="replace")
    return True


def test_ctrl_c_from_a_terminal_reaches_the_command_once() -> None:
    """Ctrl-C typed at a terminal (a pseudo-terminal here) goes to the foreground process group:
    the command gets it once (a second SIGINT would make it exit 5), the script does not forward
    it again, and the loops, in sessions of their own, are stopped by the script."""
    # The command blocks SIGINT from its first line on and takes each one with sigtimedwait, so
    # none is lost to a race: a Ctrl-C typed as soon as the loops are listed may come before a
    # ``try`` around a sleep is entered (an uncaught KeyboardInterrupt, exit 130, seen on a loaded
    # CI machine).
    code = (
        "import signal\nsignal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})\n"
        + LIST_LOOPS.replace("print(", "print('LOOP' + 'S:', ")
        + "if signal.sigtimedwait({signal.SIGINT}, 120) is None:\n    raise SystemExit(9)\n"
        "print('GOT' + '-SIGINT', flush=True)\n"
        "raise SystemExit(5 if signal.sigtimedwait({signal.SIGINT}, 2) else 7)\n"
    )
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, str(SCRIPT), "--per-core", "1", "--", sys.executable, "-c", code],
        stdin=slave, stdout=slave, stderr=slave, start_new_session=True,
        preexec_fn=lambda: fcntl.ioctl(0, termios.TIOCSCTTY, 0),
    )  # fmt: skip
    os.close(slave)
    try:
        text = ""
        while "LOOPS:" not in text or "\n" not in text.split("LOOPS:", 1)[1]:
            text += os.read(master, 4096).decode()
        pids = loop_pids(text.split("LOOPS:", 1)[1].splitlines()[0])
        assert len(pids) == LOOPS, text
        os.write(master, b"\x03")
        if not _seen(master, "GOT-SIGINT", 60):
            # the terminal dropped the first Ctrl-C (seen once on a loaded CI machine): the
            # command never got it, so a second one is its first
            os.write(master, b"\x03")
        code = proc.wait(timeout=180)  # (a loaded machine: the script then stops its loops)
        assert code == 7
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert gone(pids)


def test_the_loops_die_with_the_script_even_when_it_is_killed() -> None:
    proc = under_load(LIST_LOOPS + "time.sleep(120)")
    assert proc.stdout is not None
    pids = loop_pids(proc.stdout.readline())
    assert len(pids) == LOOPS
    proc.kill()
    proc.wait(timeout=60)
    assert gone(pids)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)  # the command, left in the script's group
