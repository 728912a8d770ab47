"""The ``lan2cb`` command line (Typer): one module per group of commands, all registered on
:data:`~lan2cb.cli.common.app`.

Exit status: 0 success, 1 ran but failed (also when a unit fault decided the outcome: a node failed
because its unit faulted, or the mission-finish unit faulted), 2 bad input (one clear line per
problem, no traceback), 130 interrupted (SIGINT or SIGTERM: the run stops within a second or two
and its folder is still written, result.json and report.html included).
"""

from __future__ import annotations

import gc

# the help lists the commands in the order they are registered: run, bench, then the tools
from . import run  # noqa: F401

# isort: split
from . import bench  # noqa: F401

# isort: split
from . import tools  # noqa: F401

# isort: split
from . import export  # noqa: F401

# isort: split
from . import fleet  # noqa: F401

# isort: split
from . import packs  # noqa: F401
from .common import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    EXIT_OK,
    app,
    fail_bad_input,
    note_process_start,
)

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_OK",
    "app",
    "fail_bad_input",
    "main",
]


def main() -> None:
    """The ``lan2cb`` program: the command, then an exit that skips the interpreter's last
    garbage collection of everything the command built (about 0.8 s after a run on a busy
    machine; its files are written and its resources released by then), so a stopped run
    ends within a second or two. The first command is timed from the process's start (its
    closing line gives the whole wall time)."""
    note_process_start()
    try:
        app()
    finally:
        gc.freeze()
