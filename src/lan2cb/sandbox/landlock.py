"""Landlock (Linux >= 5.13) for the sandbox worker: read-only access to the Python installation,
nothing else on the filesystem, no TCP, and (ABI >= 6) no signals to processes outside the sandbox.

Landlock is an unprivileged Linux security module; the rules bind the calling process and its
future children for good. Used through raw syscalls with :mod:`ctypes`.
"""

from __future__ import annotations

import ctypes
import os
import platform

_SYSCALLS = {"x86_64": (444, 445, 446), "aarch64": (444, 445, 446)}
"""(landlock_create_ruleset, landlock_add_rule, landlock_restrict_self) by machine."""

_CREATE_RULESET_VERSION = 1
_RULE_PATH_BENEATH = 1

READ_FILE = 1 << 2
READ_DIR = 1 << 3
_FS_BY_ABI = {1: (1 << 13) - 1, 2: (1 << 14) - 1, 3: (1 << 15) - 1, 4: (1 << 15) - 1}
"""All filesystem rights each ABI knows (ABI 5 adds IOCTL_DEV = 1 << 15)."""
_NET_ALL = 0b11  # BIND_TCP | CONNECT_TCP (ABI >= 4)
_SCOPE_ALL = 0b11  # ABSTRACT_UNIX_SOCKET | SIGNAL (ABI >= 6)


class _RulesetAttr(ctypes.Structure):
    _fields_ = [
        ("handled_access_fs", ctypes.c_uint64),
        ("handled_access_net", ctypes.c_uint64),
        ("scoped", ctypes.c_uint64),
    ]


class _PathBeneath(ctypes.Structure):
    _pack_ = 1
    _fields_ = [("allowed_access", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]


def landlock_abi() -> int:
    """The Landlock ABI version the kernel offers.

    Returns:
        The version (>= 1), or 0 when Landlock is unavailable (old kernel, disabled, not Linux).

    Example:
        usable = landlock_abi() > 0
    """
    numbers = _SYSCALLS.get(platform.machine())
    if numbers is None:
        return 0
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    abi = libc.syscall(ctypes.c_long(numbers[0]), None, ctypes.c_size_t(0),
                       ctypes.c_uint32(_CREATE_RULESET_VERSION))  # fmt: skip
    return max(int(abi), 0)


def restrict_filesystem(read_paths: list[str]) -> dict[str, object]:
    """Confine this process: read-only access beneath ``read_paths``, no other file access.

    Call after ``PR_SET_NO_NEW_PRIVS``. Writing, creating, removing or renaming files is refused
    everywhere; TCP bind/connect is refused (ABI >= 4); signals and abstract Unix sockets are
    scoped to the sandbox (ABI >= 6).

    Args:
        read_paths: directories (or files) whose contents stay readable; missing ones are skipped.

    Returns:
        {"abi": int, "read_paths": [...], "net": bool, "signals": bool}.

    Raises:
        OSError: if Landlock is unavailable or a syscall fails.

    Example:
        report = restrict_filesystem([sys.prefix, sys.base_prefix])
    """
    abi = landlock_abi()
    if abi <= 0:
        raise OSError("Landlock is not available on this kernel")
    create, add_rule, restrict = _SYSCALLS[platform.machine()]
    libc = ctypes.CDLL(None, use_errno=True)
    libc.syscall.restype = ctypes.c_long
    handled_fs = _FS_BY_ABI.get(abi, (1 << 16) - 1)
    attr = _RulesetAttr(handled_fs, _NET_ALL if abi >= 4 else 0, _SCOPE_ALL if abi >= 6 else 0)
    size = 8 if abi < 4 else 16 if abi < 6 else 24
    fd = libc.syscall(ctypes.c_long(create), ctypes.byref(attr), ctypes.c_size_t(size),
                      ctypes.c_uint32(0))  # fmt: skip
    if fd < 0:
        raise OSError(ctypes.get_errno(), "landlock_create_ruleset failed")
    added: list[str] = []
    try:
        for path in read_paths:
            try:
                parent = os.open(path, os.O_PATH | os.O_CLOEXEC)
            except OSError:
                continue
            try:
                rights = READ_FILE | READ_DIR if os.path.isdir(path) else READ_FILE
                rule = _PathBeneath(rights, parent)
                rc = libc.syscall(ctypes.c_long(add_rule), ctypes.c_int(fd),
                                  ctypes.c_int(_RULE_PATH_BENEATH), ctypes.byref(rule),
                                  ctypes.c_uint32(0))  # fmt: skip
                if rc < 0:
                    raise OSError(ctypes.get_errno(), f"landlock_add_rule failed for {path}")
                added.append(path)
            finally:
                os.close(parent)
        rc = libc.syscall(ctypes.c_long(restrict), ctypes.c_int(fd), ctypes.c_uint32(0))
        if rc < 0:
            raise OSError(ctypes.get_errno(), "landlock_restrict_self failed")
    finally:
        os.close(fd)
    return {"abi": abi, "read_paths": added, "net": abi >= 4, "signals": abi >= 6}
