"""Hardening of the sandbox worker process, applied after its imports and before any untrusted code.

Layers, in the order :func:`harden` applies them, each reported in its result (the host exposes it
as ``Sandbox.hardening``):

1. rlimits: address space (memory), no file writes (``RLIMIT_FSIZE`` 0), no core dumps, few open
   files, no new processes or threads (``RLIMIT_NPROC`` 0, not enforced for root), no POSIX
   message queues.
2. ``PR_SET_NO_NEW_PRIVS``: no privilege gain through exec (also required by 3 and 5).
3. Landlock: read-only access to the Python installation only; no TCP; signals scoped.
4. uid drop: when the worker starts as root it becomes ``nobody`` (uid and gid 65534, no
   supplementary groups, no capabilities, not dumpable). Landlock is set up first: it opens the
   Python installation, which may live under a root-only directory such as ``/root``; after this
   point the worker opens no file (checked with strace over the sandbox and example-plan tests).
5. seccomp (through ``pyseccomp`` over libseccomp): EPERM for process and thread creation (fork,
   vfork, every clone; clone3 fails with ENOSYS so libc falls back to clone), execve, execveat,
   sockets, SysV IPC (shared memory, semaphores, message queues) and POSIX message queues, file
   writes and creation (open/openat for writing, creat, unlink, rename, mkdir, link, chmod,
   truncate, ...), signals to other processes, rlimit and identity changes, ptrace and the
   privileged system calls. System calls of another architecture (32-bit ``int 0x80``, x32) kill
   the process.

Outside the worker, :func:`bwrap_prefix` gives the bubblewrap command that starts it in fresh
namespaces (no network, private IPC, PID and UTS) where ``bwrap`` is installed and works.

A layer that cannot be applied is skipped with a loud warning on stderr, never silently.
"""

from __future__ import annotations

import ctypes
import errno
import functools
import os
import resource
import shutil
import signal
import sys

_PR_SET_NO_NEW_PRIVS = 38
_PR_SET_DUMPABLE = 4
_TIOCSTI = 0x5412
_TIOCLINUX = 0x541C
_WRITE_FLAGS = (os.O_WRONLY, os.O_RDWR, os.O_CREAT, os.O_TRUNC, os.O_APPEND)
_CAP_VERSION_3 = 0x20080522

DROP_UID = 65534
"""The uid a worker started as root runs as after hardening (``nobody``)."""
DROP_GID = 65534
"""The gid a worker started as root runs as after hardening (``nogroup``)."""

BWRAP_MARK = "LAN2CB_SANDBOX_BWRAP"
"""Environment variable :func:`bwrap_prefix` sets inside the namespaces (the worker reports it)."""

DENIED_SYSCALLS: tuple[str, ...] = (
    # processes and threads (every clone: a thread is refused as well as a process)
    "fork", "vfork", "clone", "execve", "execveat",
    # SysV IPC (and its multiplexer where the architecture has one) and POSIX message queues
    "ipc", "shmget", "shmat", "shmdt", "shmctl", "semget", "semop", "semtimedop", "semctl",
    "msgget", "msgsnd", "msgrcv", "msgctl", "mq_open", "mq_unlink", "mq_timedsend",
    "mq_timedreceive", "mq_notify", "mq_getsetattr",
    # sockets
    "socket", "socketpair", "connect", "bind", "listen", "accept", "accept4",
    # file creation, removal, metadata
    "creat", "openat2", "open_by_handle_at", "name_to_handle_at", "unlink", "unlinkat",
    "rename", "renameat", "renameat2", "mkdir", "mkdirat", "rmdir", "link", "linkat",
    "symlink", "symlinkat", "chmod", "fchmod", "fchmodat", "chown", "fchown", "lchown",
    "fchownat", "truncate", "ftruncate", "mknod", "mknodat", "utime", "utimes", "utimensat",
    "futimesat", "setxattr", "lsetxattr", "fsetxattr", "removexattr", "lremovexattr",
    "fremovexattr", "memfd_create", "io_uring_setup", "io_uring_enter", "io_uring_register",
    # limits, identity, scheduling
    "setrlimit", "setuid", "setgid", "setreuid", "setregid", "setresuid", "setresgid",
    "setfsuid", "setfsgid", "setgroups", "capset", "sched_setscheduler", "sched_setparam",
    "sched_setattr", "setpriority", "mlock", "mlock2", "mlockall", "personality",
    # other processes and the kernel
    "ptrace", "process_vm_readv", "process_vm_writev", "pidfd_open", "pidfd_getfd",
    "pidfd_send_signal", "kcmp", "mount", "umount2", "pivot_root", "chroot", "unshare", "setns",
    "move_mount", "open_tree", "fsopen", "fsconfig", "fsmount", "fspick", "mount_setattr",
    "init_module", "finit_module", "delete_module", "kexec_load", "kexec_file_load", "reboot",
    "settimeofday", "clock_settime", "clock_adjtime", "adjtimex", "sethostname",
    "setdomainname", "iopl", "ioperm", "swapon", "swapoff", "acct", "quotactl", "syslog",
    "vhangup", "bpf", "perf_event_open", "userfaultfd", "keyctl", "add_key", "request_key",
    "fanotify_init", "lookup_dcookie",
)  # fmt: skip
"""System calls the worker's seccomp filter refuses with EPERM unconditionally."""


def _warn(text: str) -> None:
    sys.stderr.write(f"\n*** lan2cb sandbox WARNING: {text} ***\n")
    sys.stderr.flush()


def set_rlimits(memory_limit_mb: int, max_open_files: int = 64) -> dict[str, int]:
    """Lower this process's resource limits (soft and hard).

    Args:
        memory_limit_mb: address-space limit, MiB.
        max_open_files: limit on open file descriptors (never below the highest one in use + 8).

    Returns:
        {limit name: value} for each limit set.

    Example:
        limits = set_rlimits(1024)
    """
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write over RLIMIT_FSIZE fails with EFBIG
    try:
        highest = max(int(fd) for fd in os.listdir("/proc/self/fd"))
    except (OSError, ValueError):
        highest = 16
    wanted = {
        "RLIMIT_AS": int(memory_limit_mb) * 1024 * 1024,
        "RLIMIT_FSIZE": 0,
        "RLIMIT_CORE": 0,
        "RLIMIT_NOFILE": max(int(max_open_files), highest + 8),
        "RLIMIT_NPROC": 0,
        "RLIMIT_MSGQUEUE": 0,
    }
    done: dict[str, int] = {}
    for name, value in wanted.items():
        which = getattr(resource, name, None)
        if which is None:
            continue
        try:
            resource.setrlimit(which, (value, value))
            done[name] = value
        except (OSError, ValueError) as exc:
            _warn(f"could not set {name}: {exc}")
    return done


def no_new_privs() -> bool:
    """Set ``PR_SET_NO_NEW_PRIVS`` on this process.

    Returns:
        True if it is set.

    Example:
        ok = no_new_privs()
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def install_seccomp() -> dict[str, object]:
    """Load the worker's seccomp filter (default allow, EPERM for the denied operations).

    Returns:
        {"denied": [syscall names refused], "skipped": [names this libseccomp does not know],
        "absent": [names with no system call on this architecture, e.g. ``ipc`` on x86_64]}.

    Raises:
        ImportError: if ``pyseccomp`` or libseccomp is missing.
        OSError: if the filter cannot be loaded.

    Example:
        report = install_seccomp()
    """
    import pyseccomp as sc

    f = sc.SyscallFilter(sc.ALLOW)
    # a system call of another ABI (i386 through int 0x80, x32) bypasses the native rules: kill
    f.set_attr(sc.Attr.ACT_BADARCH, sc.KILL_PROCESS)
    eperm = sc.ERRNO(errno.EPERM)
    denied: list[str] = []
    skipped: list[str] = []
    absent: list[str] = []

    def rule(action: int, name: str, *args: object) -> None:
        try:
            number = sc.resolve_syscall(sc.Arch.NATIVE, name)
        except (OSError, ValueError, RuntimeError):
            number = -1
        if number < 0:  # unknown, or a pseudo number: this architecture has no such call
            (absent if number < -1 else skipped).append(name)
            return
        try:
            f.add_rule(action, name, *args)
            denied.append(name)
        except (OSError, ValueError, RuntimeError):
            skipped.append(name)

    for name in DENIED_SYSCALLS:
        rule(eperm, name)
    for flag in _WRITE_FLAGS:
        rule(eperm, "open", sc.Arg(1, sc.MASKED_EQ, flag, flag))
        rule(eperm, "openat", sc.Arg(2, sc.MASKED_EQ, flag, flag))
    rule(sc.ERRNO(errno.ENOSYS), "clone3")  # libc falls back to clone, which is refused
    pid = os.getpid()
    rule(eperm, "kill", sc.Arg(0, sc.NE, pid))
    rule(eperm, "tkill", sc.Arg(0, sc.NE, pid))
    rule(eperm, "tgkill", sc.Arg(0, sc.NE, pid))
    rule(eperm, "prlimit64", sc.Arg(2, sc.NE, 0))
    rule(eperm, "ioctl", sc.Arg(1, sc.EQ, _TIOCSTI))
    rule(eperm, "ioctl", sc.Arg(1, sc.EQ, _TIOCLINUX))
    f.load()
    return {
        "denied": sorted(set(denied)),
        "skipped": sorted(set(skipped)),
        "absent": sorted(set(absent)),
    }


def effective_capabilities() -> int:
    """This process's effective capability set, as a bit mask (``capget``).

    Returns:
        The mask (0: no capability), or -1 if it cannot be read.

    Example:
        assert effective_capabilities() == 0
    """

    class Header(ctypes.Structure):
        _fields_ = [("version", ctypes.c_uint32), ("pid", ctypes.c_int)]

    class Data(ctypes.Structure):
        _fields_ = [("effective", ctypes.c_uint32), ("permitted", ctypes.c_uint32),
                    ("inheritable", ctypes.c_uint32)]  # fmt: skip

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        header, data = Header(_CAP_VERSION_3, 0), (Data * 2)()
        if libc.capget(ctypes.byref(header), data) != 0:
            return -1
    except (OSError, AttributeError):
        return -1
    return int(data[0].effective) | int(data[1].effective) << 32


def drop_privileges(uid: int = DROP_UID, gid: int = DROP_GID) -> dict[str, object]:
    """Become an unprivileged user if this process is root: no supplementary groups, then gid, then
    uid (real, effective and saved), so every capability goes; the process is made non-dumpable.

    Call after Landlock (its rules open the Python installation, which may be root-only) and
    before seccomp (which refuses the identity system calls). Open descriptors (the protocol
    pipes, the progress board) keep working.

    Args:
        uid: the user to become.
        gid: the group to become.

    Returns:
        {"dropped": bool, "uid": int, "gid": int, "capabilities": effective mask}; "dropped" is
        False when the process is not root (nothing to drop).

    Raises:
        OSError: the change failed or did not hold (the process may have been changed in part).

    Example:
        report = drop_privileges()
    """
    if os.geteuid() != 0:
        return {"dropped": False, "uid": os.getuid(), "gid": os.getgid(),
                "capabilities": effective_capabilities()}  # fmt: skip
    os.setgroups([])
    os.setresgid(gid, gid, gid)
    os.setresuid(uid, uid, uid)
    if os.getresuid() != (uid, uid, uid) or os.getresgid() != (gid, gid, gid) or os.getgroups():
        raise OSError(errno.EPERM, "the uid/gid change did not hold")
    try:
        os.setresuid(0, 0, 0)
    except PermissionError:
        pass
    else:  # pragma: no cover - the kernel would have to ignore the change
        raise OSError(errno.EPERM, "root could be regained after the uid drop")
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_DUMPABLE, 0, 0, 0, 0)
    caps = effective_capabilities()
    if caps not in (0, -1):
        raise OSError(errno.EPERM, f"capabilities left after the uid drop: {caps:#x}")
    return {"dropped": True, "uid": uid, "gid": gid, "capabilities": caps}


def network_isolated() -> bool | None:
    """Whether this process's network namespace has no interface but loopback.

    Read from ``/proc/self/net/dev``, so call before Landlock.

    Returns:
        True (only ``lo``: e.g. under :func:`bwrap_prefix`), False, or None if unknown.

    Example:
        alone = network_isolated()
    """
    try:
        with open("/proc/self/net/dev", encoding="ascii") as f:
            lines = f.read().splitlines()[2:]
    except (OSError, ValueError):
        return None
    names = {line.split(":", 1)[0].strip() for line in lines if ":" in line}
    return names <= {"lo"}


def read_paths() -> list[str]:
    """Directories the worker may still read after hardening: the Python installation.

    Returns:
        sys.prefix, sys.base_prefix, the existing ``sys.path`` directories, and the system
        library directories (for lazily loaded extension modules).

    Example:
        paths = read_paths()
    """
    paths = [sys.prefix, sys.base_prefix, sys.exec_prefix, *sys.path]
    paths += ["/usr/lib", "/usr/lib64", "/lib", "/lib64", "/etc/ld.so.cache"]
    seen: list[str] = []
    for p in paths:
        if p and os.path.exists(p) and p not in seen:
            seen.append(p)
    return seen


def readable_by(path: str, uid: int, gid: int) -> bool:
    """Whether a user with no supplementary groups could read ``path`` by its permission bits
    (every directory on the way searchable, the path itself readable; ACLs are not looked at).

    Args:
        path: an absolute path.
        uid: the user.
        gid: the user's group.

    Returns:
        True if it could.

    Example:
        ok = readable_by(sys.base_prefix, DROP_UID, DROP_GID)
    """

    def allowed(st: os.stat_result, want: int) -> bool:
        shift = 6 if st.st_uid == uid else 3 if st.st_gid == gid else 0
        return (st.st_mode >> shift) & want == want

    current = os.path.abspath(path)
    try:
        st = os.stat(current)
        if not allowed(st, 0o5 if os.path.isdir(current) else 0o4):
            return False
        while current != os.path.dirname(current):
            current = os.path.dirname(current)
            if not allowed(os.stat(current), 0o1):
                return False
    except OSError:
        return False
    return True


def bwrap_command() -> list[str] | None:
    """The bubblewrap arguments that start a command in fresh namespaces (not probed).

    No network (only loopback), private IPC, PID, UTS and (where possible) cgroup namespaces, a
    new session (no terminal to inject into), killed with its parent, the whole filesystem
    read-only with a minimal ``/dev`` and the namespace's own ``/proc``; as root, only the
    capabilities the worker needs to drop to ``nobody`` (setuid, setgid) are kept.

    Returns:
        The argument list ending with ``--`` (append the command), or None if ``bwrap`` is not
        installed.

    Example:
        prefix = bwrap_command()
    """
    exe = shutil.which("bwrap", path=os.environ.get("PATH") or "/usr/bin:/bin:/usr/local/bin")
    if exe is None:
        return None
    cmd = [exe, "--die-with-parent", "--new-session", "--unshare-net", "--unshare-ipc",
           "--unshare-pid", "--unshare-uts", "--unshare-cgroup-try",
           "--ro-bind", "/", "/", "--dev", "/dev", "--proc", "/proc",
           "--setenv", BWRAP_MARK, "1"]  # fmt: skip
    if os.geteuid() == 0:
        cmd += ["--cap-drop", "ALL", "--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"]
    return [*cmd, "--"]


@functools.lru_cache(maxsize=1)
def _probed_bwrap() -> tuple[str, ...] | None:
    import subprocess

    cmd = bwrap_command()
    if cmd is None:
        return None
    probe = [*cmd, sys.executable, "-I", "-c", "import os; assert os.getpid() < 10"]
    try:
        done = subprocess.run(probe, stdin=subprocess.DEVNULL, capture_output=True, timeout=20,
                              env={}, cwd="/", check=False)  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return tuple(cmd) if done.returncode == 0 else None


def bwrap_prefix() -> list[str] | None:
    """The argv prefix that starts the sandbox worker in fresh namespaces on this machine.

    ``bwrap`` must be installed and work here (it may not inside containers, or where
    unprivileged user namespaces are off): it is probed once per process by starting this Python
    in it. See :func:`bwrap_command` for what the namespaces hold.

    Returns:
        A new list ending with ``--`` (prepend it to the worker's command), or None when
        bubblewrap is not available.

    Example:
        cmd = (bwrap_prefix() or []) + [sys.executable, "-I", "-m", "lan2cb.sandbox.worker"]
    """
    found = _probed_bwrap()
    return list(found) if found is not None else None


def harden(memory_limit_mb: int) -> dict[str, object]:
    """Apply every layer to the current process, in order, and report what holds.

    Args:
        memory_limit_mb: address-space limit, MiB.

    Returns:
        {"rlimits": {...}, "no_new_privs": bool, "landlock": bool, "landlock_abi": int,
        "uid_drop": bool, "uid": int, "gid": int, "uid_before": int, "seccomp": bool,
        "seccomp_denied": int, "bwrap": bool, "network_isolated": bool | None,
        "imports_after_drop": bool, "warnings": [...]}; "uid" and "gid" are the worker's after
        hardening, "uid_drop" is True when it started as root and now runs unprivileged (then
        "imports_after_drop" says whether the Python installation is still readable to it:
        modules not imported before hardening can no longer be imported when it is not).

    Example:
        report = harden(1024)
    """
    from .landlock import restrict_filesystem

    warnings: list[str] = []
    report: dict[str, object] = {"uid_before": os.getuid(), "warnings": warnings}
    report["bwrap"] = os.environ.get(BWRAP_MARK) == "1"
    report["network_isolated"] = network_isolated()
    report["rlimits"] = set_rlimits(memory_limit_mb)
    report["no_new_privs"] = nnp = no_new_privs()
    if not nnp:
        warnings.append("PR_SET_NO_NEW_PRIVS could not be set")
    report["landlock"] = False
    report["landlock_abi"] = 0
    paths = read_paths()
    if nnp:
        try:
            ll = restrict_filesystem(paths)
            report["landlock"] = True
            report["landlock_abi"] = ll["abi"]
        except OSError as exc:
            warnings.append(
                f"Landlock unavailable ({exc}); files outside the sandbox stay readable"
            )
    report["uid_drop"] = False
    if os.geteuid() == 0:
        report["imports_after_drop"] = all(readable_by(p, DROP_UID, DROP_GID) for p in paths)
    try:
        ids = drop_privileges()
        report["uid_drop"] = ids["dropped"]
    except OSError as exc:
        warnings.append(f"could not drop root ({exc}); the worker runs as root")
    report["uid"], report["gid"] = os.getuid(), os.getgid()
    report["seccomp"] = False
    report["seccomp_denied"] = 0
    try:
        sec = install_seccomp()
        report["seccomp"] = True
        report["seccomp_denied"] = len(sec["denied"])  # type: ignore[arg-type]
    except (ImportError, OSError, RuntimeError) as exc:
        warnings.append(
            f"seccomp unavailable ({type(exc).__name__}: {exc}); fork, threads, sockets, SysV IPC "
            "and file writes are NOT blocked by the kernel (install pyseccomp and libseccomp2)"
        )
    for w in warnings:
        _warn(w)
    return report
