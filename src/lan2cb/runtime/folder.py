"""Run folders on disk: where their files are, and claiming one for a run.

A run writes into a folder it has claimed: :func:`claim_run_folder` takes the folder's lock
(``.lock``, an exclusive ``flock`` held until the run ends; a second run into the same folder is
refused with the first one's process id) and makes sure the folder is empty, so that two runs
never mix their files. With ``force`` an earlier run's files are removed first, but only when the
folder holds nothing but what a run writes (it has ``session.jsonl`` or ``result.json`` and no
other file) and is not ``/``, the home folder, the current folder or a folder holding one of
those: ``--force`` never deletes a file lan2cb did not write (a mission folder, with its
``oracle.py`` or a hand-written ``plan/`` and no session, is refused too).

Before anything is made, :func:`check_out_path` refuses, with one line naming the path and the
reason, an output path the file system cannot take (a name or the whole path too long, a file
where a folder must be, a folder that cannot be written, a NUL character), and
:func:`make_folder` creates a folder with its missing parents and removes the parents it made if
it fails, so a refused ``--out`` leaves nothing half-made behind.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import shutil
import stat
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
     "report.html", "manual", "replay", ".partial.replay.gif", "demo.png", LOCK_NAME}
)  # fmt: skip
"""Every name a run writes into its folder (``manual/``: the manual provider's requests,
``replay/``: ``lan2cb replay``'s default output; ``demo.png``: ``lan2cb demo``'s picture, beside
its ``trajectory.npz`` and ``result.json``)."""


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


ROOM_BYTES = 200
"""Bytes of path a run folder keeps free for the files and folders a run writes inside it."""


def _shown(path: str, width: int = 120) -> str:
    """``path`` for a message: in full when short, else its start and end."""
    if len(path) <= width:
        return path
    return f"{path[: width // 2]}...{path[-width // 4 :]} ({len(path)} characters)"


def _conf(path: Path, name: str, default: int) -> int:
    try:
        value = os.pathconf(path, name)
    except (OSError, ValueError):
        return default
    return value if value > 0 else default


def check_out_path(path: str | Path, *, kind: str = "folder") -> None:
    """Refuse early, before anything is made, a path where the folder (or file) cannot be made.

    Args:
        path: the output folder (``kind="folder"``, e.g. ``--out``) or file (``kind="file"``,
            e.g. ``--mcap``); it may exist (a folder, resp. a file) or not.
        kind: ``"folder"`` or ``"file"``.

    Raises:
        RunFolderError: one line with the path and the reason: a name longer than the file
            system allows, a path too long (a folder keeps :data:`ROOM_BYTES` for what a run
            writes inside it), a file where a folder must be (or a folder where a file is
            wanted), a parent folder that cannot be written, a NUL character.

    Example:
        check_out_path(out)  # before planning; then make_folder(out) or claim_run_folder(out)
    """
    text = os.fspath(path)
    what = f"{_shown(text)}: cannot create the {kind}"
    if not text or "\x00" in text:
        raise RunFolderError(f"{_shown(text)!r}: cannot create the {kind}: not a path")
    absolute = Path(os.path.abspath(text))
    try:
        size = len(os.fsencode(absolute))
    except UnicodeError:
        raise RunFolderError(f"{what}: the path cannot be written as a file name") from None
    limit = _conf(Path(absolute.anchor), "PC_PATH_MAX", 4096) - 1
    room = ROOM_BYTES if kind == "folder" else 0
    if size + room > limit:
        extra = f" and keeps {room} for the files made inside it" if room else ""
        raise RunFolderError(f"{what}: {_TOO_LONG}: the path is {size} bytes; the file system "
                             f"allows {limit}{extra}")  # fmt: skip
    current, names = Path(absolute.anchor), absolute.parts[1:]
    for i, name in enumerate(names):
        most = _conf(current, "PC_NAME_MAX", 255)
        for later in names[i:]:  # names made inside ``current`` (its file system's limit)
            if len(os.fsencode(later)) > most:
                raise RunFolderError(f"{what}: {_TOO_LONG}: the name {_shown(later, 40)!r} is "
                                     f"{len(os.fsencode(later))} bytes; the file system allows "
                                     f"{most}")  # fmt: skip
        step, last = current / name, i == len(names) - 1
        try:
            mode = os.stat(step).st_mode
        except FileNotFoundError:
            _check_writable(current, what)
            return
        except OSError as exc:
            raise RunFolderError(f"{what}: {exc.strerror or exc}") from None
        if not stat.S_ISDIR(mode) and not (last and kind == "file"):
            raise RunFolderError(f"{what}: {_shown(str(step))} is a file, not a folder")
        if stat.S_ISDIR(mode) and last and kind == "file":
            raise RunFolderError(f"{what}: it is a folder; give a file name")
        current = step
    if kind == "file":
        _check_writable(current.parent, what)


_TOO_LONG = os.strerror(errno.ENAMETOOLONG)


def _check_writable(folder: Path, what: str) -> None:
    if not os.access(folder, os.W_OK | os.X_OK):
        raise RunFolderError(f"{what}: {_shown(str(folder))}: {os.strerror(errno.EACCES)}")


def make_folder(path: str | Path) -> list[Path]:
    """Create ``path`` and its missing parents; if that fails, remove the ones it made.

    Args:
        path: the folder.

    Returns:
        The folders it created, outermost first (empty when ``path`` existed).

    Raises:
        RunFolderError: a folder could not be made (the path and the OS reason); nothing made
            is left behind.

    Example:
        made = make_folder(out)
    """
    folder = Path(path)
    missing: list[Path] = []
    step = folder
    while not os.path.isdir(step) and step != step.parent:
        missing.append(step)
        step = step.parent
    made: list[Path] = []
    for step in reversed(missing):
        try:
            step.mkdir()
        except FileExistsError:
            if os.path.isdir(step):
                continue
            remove_made(made)
            raise RunFolderError(f"{_shown(str(folder))}: cannot create the folder: "
                                 f"{_shown(str(step))} is a file, not a folder") from None  # fmt: skip
        except OSError as exc:
            remove_made(made)
            raise RunFolderError(f"{_shown(str(folder))}: cannot create the folder: "
                                 f"{exc.strerror or exc}") from None  # fmt: skip
        made.append(step)
    return made


def remove_made(made: list[Path]) -> None:
    """Remove the (empty) folders :func:`make_folder` made, innermost first; errors ignored."""
    for step in reversed(made):
        with contextlib.suppress(OSError):
            step.rmdir()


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
        holds it, :class:`RunFolderError` (and leave nothing made) if it cannot be made."""
        check_out_path(self.folder)
        made = make_folder(self.folder)
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
            except OSError as exc:
                remove_made(made)
                raise RunFolderError(
                    f"{_shown(str(self.path))}: cannot open the lock: {exc.strerror or exc}"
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
        RunFolderError: the folder cannot be made (:func:`check_out_path`), is not empty and
            ``force`` is off, or it is not safe to replace.
    """
    check_out_path(out)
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
    check_out_path(folder)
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
