"""Run folders on disk: where their files are, and claiming one for a run.

A run writes into a folder it has claimed: :func:`claim_run_folder` takes the folder's lock
(``.lock``, an exclusive ``flock`` held until the run ends; a second run into the same folder is
refused with the first one's process id) and makes sure the folder is empty, so that two runs
never mix their files. With ``force`` an earlier run's files are removed first, but only when the
folder holds nothing but what a run writes (it has ``session.jsonl`` or ``result.json`` and no
other file) and is not ``/``, the home folder, the current folder or a folder holding one of
those: ``--force`` never deletes a file lan2cb did not write (a mission folder, with its
``oracle.py`` or a hand-written ``plan/`` and no session, is refused too).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType

from ..errors import RunFolderBusy, RunFolderError

LOCK_NAME = ".lock"
"""The lock file of a run folder (also of a benchmark's output folder)."""

RUN_ENTRIES = frozenset(
    {"mission.yaml", "session.jsonl", "result.json", "plan", "trajectory.npz", "replay.gif",
     "report.html", "manual", "replay", ".partial.replay.gif", LOCK_NAME}
)  # fmt: skip
"""Every name a run writes into its folder (``manual/``: the manual provider's requests,
``replay/``: ``lan2cb replay``'s default output)."""


@dataclass
class RunFiles:
    """Where a run folder's files are."""

    root: Path

    @property
    def session(self) -> Path:
        return self.root / "session.jsonl"

    @property
    def result(self) -> Path:
        return self.root / "result.json"

    @property
    def trajectory(self) -> Path:
        return self.root / "trajectory.npz"

    @property
    def gif(self) -> Path:
        return self.root / "replay.gif"

    @property
    def mission(self) -> Path:
        return self.root / "mission.yaml"

    @property
    def plan(self) -> Path:
        return self.root / "plan"

    @property
    def lock(self) -> Path:
        return self.root / LOCK_NAME


def is_run_folder(path: str | Path) -> bool:
    """True for a folder a run wrote: it has ``session.jsonl``, ``result.json`` and
    ``mission.yaml``."""
    files = RunFiles(Path(path))
    return all(p.is_file() for p in (files.session, files.result, files.mission))


class RunLock:
    """The exclusive lock of a run folder, held while one process writes it.

    The lock is an ``flock`` on ``<folder>/.lock`` (released by the kernel if the process dies);
    the file names its holder (process id, command, start time) for the refusal message and is
    removed on release.

    Example:
        with RunLock(out):
            ...  # write the run folder
    """

    def __init__(self, folder: str | Path, purpose: str = "run") -> None:
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self.purpose = purpose
        self._fd: int | None = None

    def acquire(self) -> None:
        """Take the lock (creating the folder); raise :class:`RunFolderBusy` if another process
        holds it."""
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise RunFolderError(
                f"{self.folder}: cannot create the folder: {exc.strerror or exc}"
            ) from None
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as exc:
                raise RunFolderError(
                    f"{self.path}: cannot open the lock: {exc.strerror or exc}"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _holder(fd)
                os.close(fd)
                raise RunFolderBusy(
                    f"{self.folder}: another lan2cb {holder} is using this folder; wait for it "
                    "to end or choose another --out"
                ) from None
            if _same_file(fd, self.path):
                break
            os.close(fd)  # the holder removed the file as it released it: lock the new one
        os.ftruncate(fd, 0)
        info = {"pid": os.getpid(), "purpose": self.purpose, "since": time.strftime("%H:%M:%S"),
                "command": _command()}  # fmt: skip
        os.write(fd, (json.dumps(info) + "\n").encode())
        self._fd = fd

    def release(self) -> None:
        """Remove the lock file and release the lock (idempotent)."""
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            if _same_file(self._fd, self.path):
                self.path.unlink()
        os.close(self._fd)
        self._fd = None

    @property
    def held(self) -> bool:
        """True while this object holds the lock."""
        return self._fd is not None

    def __enter__(self) -> RunLock:
        if not self.held:  # claim_run_folder returns a lock already held
            self.acquire()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.release()


def _command() -> str:
    """This process's command line, short (``lan2cb run data/missions/A01 ...``)."""
    program = Path(sys.argv[0]).name if sys.argv and sys.argv[0] else "python"
    if program == "__main__.py":  # python -m lan2cb.cli
        program = "lan2cb"
    text = " ".join([program, *sys.argv[1:]])
    return text if len(text) <= 160 else text[:159] + "…"


def _same_file(fd: int, path: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


def _holder(fd: int) -> str:
    """Who holds a lock, from its file: ``run (process 123: lan2cb run ..., since 12:00:03)``."""
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode("utf-8", "replace"))
        pid = int(info["pid"])
    except (OSError, ValueError, KeyError, TypeError):
        return "process"
    command = f": {info['command']}" if info.get("command") else ""
    since = f", since {info['since']}" if info.get("since") else ""
    return f"{info.get('purpose', 'run')} (process {pid}{command}{since})"


def check_run_folder(out: str | Path, *, force: bool = False) -> None:
    """Refuse early (before any planning) a run folder that :func:`claim_run_folder` would refuse
    for its contents; the lock itself is taken by the run.

    Args:
        out: the run folder (may not exist yet).
        force: an earlier run's files may be replaced.

    Raises:
        RunFolderError: the folder is not empty and ``force`` is off, or it is not safe to
            replace.
    """
    folder = Path(out)
    if not folder.is_dir():
        return
    entries = sorted(p for p in folder.iterdir() if p.name != LOCK_NAME)
    if entries and not force:
        raise RunFolderError(_NOT_EMPTY.format(folder=folder))
    if entries:
        refuse_unsafe(folder, entries)


_NOT_EMPTY = "{folder}: the run folder is not empty (use --force to replace it)"


def claim_run_folder(out: str | Path, *, force: bool = False, purpose: str = "run") -> RunLock:
    """Lock ``out`` for a run and make sure it is empty; returns the held lock.

    Args:
        out: the run folder (created if missing).
        force: remove an earlier run's files first (see the module docstring for what is
            refused).
        purpose: what the lock is for, named to a process that finds it taken.

    Raises:
        RunFolderBusy: another process holds the folder's lock.
        RunFolderError: the folder is not empty and ``force`` is off, or it is not safe to
            replace.
    """
    folder = Path(out)
    if force and folder.exists():
        refuse_unsafe(folder)
    lock = RunLock(folder, purpose)
    lock.acquire()
    try:
        entries = sorted(p for p in folder.iterdir() if p.name != LOCK_NAME)
        if entries and not force:
            raise RunFolderError(_NOT_EMPTY.format(folder=folder))
        if entries:
            refuse_unsafe(folder, entries)
            for entry in entries:
                if entry.is_dir() and not entry.is_symlink():
                    shutil.rmtree(entry)
                else:
                    entry.unlink()
    except OSError as exc:
        lock.release()
        raise RunFolderError(f"{folder}: cannot empty the folder: {exc.strerror or exc}") from None
    except BaseException:
        lock.release()
        raise
    return lock


def refuse_unsafe(folder: Path, entries: list[Path] | None = None) -> None:
    """Raise :class:`RunFolderError` unless ``--force`` may replace ``folder``'s contents."""
    real = folder.resolve()
    for name, special in (("the root folder", Path("/")), ("your home folder", Path.home()),
                          ("the current folder", Path.cwd())):  # fmt: skip
        special = special.resolve()
        if real == special or special.is_relative_to(real):
            holds = "" if real == special else f", which holds {name}"
            what = name if real == special else str(real)
            raise RunFolderError(
                f"{folder}: --force will not replace {what}{holds}; choose another --out"
            )
    if entries is None:
        return
    names = {p.name for p in entries}
    foreign = sorted(names - RUN_ENTRIES)
    if foreign:
        shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
        raise RunFolderError(
            f"{folder}: --force replaces only a run folder, and this one holds {shown}, which no "
            "run writes; remove it yourself or choose another --out"
        )
    if not names & {"session.jsonl", "result.json"}:
        raise RunFolderError(
            f"{folder}: --force replaces only a run folder, and this one has no session.jsonl "
            "or result.json (a mission or plan folder?); remove it yourself or choose another --out"
        )
