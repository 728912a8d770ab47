"""Hardening of the sandbox worker process, applied after its imports and before any untrusted code.

Layers, each reported in :func:`harden`'s result (the host exposes it as ``Sandbox.hardening``):

1. rlimits: address space (memory), no file writes (``RLIMIT_FSIZE`` 0), no core dumps, few open
   files, no new processes (``RLIMIT_NPROC`` 0, not enforced for root).
2. ``PR_SET_NO_NEW_PRIVS``: no privilege gain through exec (also required by 3 and 4).
3. Landlock: read-only access to the Python installation only; no TCP; signals scoped.
4. seccomp (through ``pyseccomp`` over libseccomp): EPERM for process creation (fork, vfork,
   clone without CLONE_THREAD, clone3, execve, execveat), sockets, file writes and creation
   (open/openat for writing, creat, unlink, rename, mkdir, link, chmod, truncate, ...), signals
   to other processes, rlimit changes, ptrace and the privileged system calls.

A layer that cannot be applied is skipped with a loud warning on stderr, never silently.
"""

from __future__ import annotations

import ctypes
import errno
import os
import resource
import signal
import sys

_PR_SET_NO_NEW_PRIVS = 38
_CLONE_THREAD = 0x00010000
_TIOCSTI = 0x5412
_TIOCLINUX = 0x541C
_WRITE_FLAGS = (os.O_WRONLY, os.O_RDWR, os.O_CREAT, os.O_TRUNC, os.O_APPEND)

DENIED_SYSCALLS: tuple[str, ...] = (
    # processes
    "fork", "vfork", "execve", "execveat",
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
        {"denied": [syscall names refused], "skipped": [names this libseccomp does not know]}.

    Raises:
        ImportError: if ``pyseccomp`` or libseccomp is missing.
        OSError: if the filter cannot be loaded.

    Example:
        report = install_seccomp()
    """
    import pyseccomp as sc

    f = sc.SyscallFilter(sc.ALLOW)
    eperm = sc.ERRNO(errno.EPERM)
    denied: list[str] = []
    skipped: list[str] = []

    def rule(action: int, name: str, *args: object) -> None:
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
    rule(eperm, "clone", sc.Arg(0, sc.MASKED_EQ, _CLONE_THREAD, 0))
    rule(sc.ERRNO(errno.ENOSYS), "clone3")  # libc falls back to clone, which is checked above
    pid = os.getpid()
    rule(eperm, "kill", sc.Arg(0, sc.NE, pid))
    rule(eperm, "tkill", sc.Arg(0, sc.NE, pid))
    rule(eperm, "tgkill", sc.Arg(0, sc.NE, pid))
    rule(eperm, "prlimit64", sc.Arg(2, sc.NE, 0))
    rule(eperm, "ioctl", sc.Arg(1, sc.EQ, _TIOCSTI))
    rule(eperm, "ioctl", sc.Arg(1, sc.EQ, _TIOCLINUX))
    f.load()
    return {"denied": sorted(set(denied)), "skipped": sorted(set(skipped))}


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


def harden(memory_limit_mb: int) -> dict[str, object]:
    """Apply every layer to the current process, in order, and report what holds.

    Args:
        memory_limit_mb: address-space limit, MiB.

    Returns:
        {"rlimits": {...}, "no_new_privs": bool, "landlock": bool, "landlock_abi": int,
        "seccomp": bool, "seccomp_denied": int, "uid": int, "warnings": [...]}.

    Example:
        report = harden(1024)
    """
    from .landlock import restrict_filesystem

    warnings: list[str] = []
    report: dict[str, object] = {"uid": os.getuid(), "warnings": warnings}
    report["rlimits"] = set_rlimits(memory_limit_mb)
    report["no_new_privs"] = nnp = no_new_privs()
    if not nnp:
        warnings.append("PR_SET_NO_NEW_PRIVS could not be set")
    report["landlock"] = False
    report["landlock_abi"] = 0
    if nnp:
        try:
            ll = restrict_filesystem(read_paths())
            report["landlock"] = True
            report["landlock_abi"] = ll["abi"]
        except OSError as exc:
            warnings.append(
                f"Landlock unavailable ({exc}); files outside the sandbox stay readable"
            )
    report["seccomp"] = False
    report["seccomp_denied"] = 0
    try:
        sec = install_seccomp()
        report["seccomp"] = True
        report["seccomp_denied"] = len(sec["denied"])  # type: ignore[arg-type]
    except (ImportError, OSError, RuntimeError) as exc:
        warnings.append(
            f"seccomp unavailable ({type(exc).__name__}: {exc}); fork, sockets and file writes "
            "are NOT blocked by the kernel (install pyseccomp and libseccomp2)"
        )
    for w in warnings:
        _warn(w)
    return report
