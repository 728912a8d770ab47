"""``lan2cb doctor``: which protections this machine offers, and which a real sandbox worker has.

The worker's side comes from its own hardening report (``Sandbox.hardening``): a worker is started
on a one-robot world, reports what held, and is stopped again.

Example:
    for line in doctor_lines(): print(line)
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import os
from dataclasses import dataclass
from typing import Any

from ..world import World, world_from_data
from .harden import bwrap_command, bwrap_prefix
from .landlock import landlock_abi

TINY_WORLD: dict[str, Any] = {
    "arena": {"xmin": 0, "xmax": 4, "ymin": 0, "ymax": 4},
    "robots": [{"id": 0, "position": [1, 1]}],
}
"""The world the doctor's worker is started on."""


@dataclass(frozen=True)
class Layer:
    """One protection: its name, its status for the worker and what it holds.

    Attributes:
        name: "seccomp", "landlock", "no_new_privs", "rlimits", "uid drop" or "bwrap".
        status: "active", "OFF" (the machine offers it, the worker does not have it),
            "unavailable" (this machine cannot), "available" (offered, not used by the worker)
            or "not needed".
        detail: one line of detail.
    """

    name: str
    status: str
    detail: str

    def line(self) -> str:
        return f"{self.name:<13} {self.status:<12} {self.detail}".rstrip()


def machine_offers() -> dict[str, Any]:
    """What this machine can offer the worker, probed from the host process.

    Returns:
        {"seccomp": bool, "seccomp_version": str, "landlock_abi": int, "root": bool,
        "bwrap_installed": bool, "bwrap": bool (installed and working here)}.

    Example:
        offers = machine_offers()
    """
    version = ""
    try:
        import pyseccomp

        version = f"pyseccomp {pyseccomp.__version__}, libseccomp {_libseccomp_version()}"
        seccomp = True
    except (ImportError, RuntimeError, OSError):
        seccomp = False
    return {
        "seccomp": seccomp,
        "seccomp_version": version,
        "landlock_abi": landlock_abi(),
        "root": os.geteuid() == 0,
        "bwrap_installed": bwrap_command() is not None,
        "bwrap": bwrap_prefix() is not None,
    }


def _libseccomp_version() -> str:
    class Version(ctypes.Structure):
        _fields_ = [("major", ctypes.c_uint), ("minor", ctypes.c_uint), ("micro", ctypes.c_uint)]

    with contextlib.suppress(OSError, AttributeError, ValueError):
        lib = ctypes.CDLL(ctypes.util.find_library("seccomp") or "libseccomp.so.2")
        lib.seccomp_version.restype = ctypes.POINTER(Version)
        v = lib.seccomp_version().contents
        return f"{v.major}.{v.minor}.{v.micro}"
    return "?"


def worker_report(world: World | None = None) -> dict[str, Any]:
    """Start a real sandbox worker, return its hardening report and stop it.

    Args:
        world: the world to start it on (default: :data:`TINY_WORLD`).

    Returns:
        ``Sandbox.hardening``.

    Raises:
        SandboxError: the worker could not be started.

    Example:
        report = worker_report()
    """
    from .client import Sandbox

    with Sandbox(world or world_from_data(TINY_WORLD)) as sb:
        return dict(sb.hardening)


def layers(report: dict[str, Any], offers: dict[str, Any]) -> list[Layer]:
    """The protections, one :class:`Layer` each, from a worker's report and the machine's offers.

    Args:
        report: a worker's hardening report (``Sandbox.hardening``).
        offers: :func:`machine_offers`.

    Returns:
        seccomp, landlock, no_new_privs, rlimits, uid drop and bwrap, in that order.

    Example:
        print("\\n".join(layer.line() for layer in layers(worker_report(), machine_offers())))
    """

    def status(active: bool, offered: bool) -> str:
        return "active" if active else "OFF" if offered else "unavailable"

    out = []
    if report.get("seccomp"):
        detail = f"{report.get('seccomp_denied', 0)} system calls refused"
        detail += f" ({offers['seccomp_version']})" if offers.get("seccomp_version") else ""
    elif offers["seccomp"]:
        detail = "pyseccomp is installed but the worker could not load its filter"
    else:
        detail = "no filter: install pyseccomp and libseccomp2"
    out.append(Layer("seccomp", status(bool(report.get("seccomp")), offers["seccomp"]), detail))

    abi, kernel = int(report.get("landlock_abi") or 0), int(offers.get("landlock_abi") or 0)
    if report.get("landlock"):
        what = ["read-only Python installation"]
        what += ["no TCP"] if abi >= 4 else []
        what += ["signals scoped"] if abi >= 6 else []
        detail = f"ABI {abi}: " + ", ".join(what)
    else:
        detail = (
            f"the kernel offers ABI {kernel}" if kernel else "not in this kernel (Linux >= 5.13)"
        )
    out.append(Layer("landlock", status(bool(report.get("landlock")), kernel > 0), detail))

    nnp = bool(report.get("no_new_privs"))
    out.append(Layer("no_new_privs", status(nnp, True), "" if nnp else "prctl refused"))

    limits = report.get("rlimits") or {}
    names = {"RLIMIT_AS": "memory", "RLIMIT_FSIZE": "file size", "RLIMIT_CORE": "core dumps",
             "RLIMIT_NOFILE": "open files", "RLIMIT_NPROC": "processes",
             "RLIMIT_MSGQUEUE": "message queues"}  # fmt: skip
    parts = []
    for key, label in names.items():
        if key in limits:
            value = limits[key]
            parts.append(f"{label} {value // (1024 * 1024)} MiB" if key == "RLIMIT_AS" else
                         f"{label} {value}")  # fmt: skip
    missing = [names[k] for k in names if k not in limits]
    detail = ", ".join(parts) + (f" (not set: {', '.join(missing)})" if missing else "")
    out.append(Layer("rlimits", status(bool(limits) and not missing, True), detail))

    uid, gid = report.get("uid"), report.get("gid")
    if report.get("uid_drop"):
        detail = f"uid {uid} gid {gid} (lan2cb runs as root)"
        if report.get("imports_after_drop") is False:
            detail += "; the Python installation is not readable to it: no import after hardening"
        out.append(Layer("uid drop", "active", detail))
    elif report.get("uid_before", uid) == 0:
        out.append(Layer("uid drop", "OFF", f"the worker runs as root (uid {uid})"))
    else:
        out.append(Layer("uid drop", "not needed", f"not root: the worker runs as uid {uid}"))

    if report.get("bwrap"):
        net = {True: "no network", False: "network NOT isolated", None: "network unknown"}
        detail = f"fresh namespaces: {net[report.get('network_isolated')]}, private IPC and PID"
        out.append(Layer("bwrap", "active", detail))
    elif offers.get("bwrap"):
        detail = "works here; the worker is not started in it"
        out.append(Layer("bwrap", "available", detail))
    elif offers.get("bwrap_installed"):
        out.append(Layer("bwrap", "unavailable", "installed but does not work here"))
    else:
        out.append(Layer("bwrap", "unavailable", "not installed (apt-get install bubblewrap)"))
    return out


def doctor_lines(world: World | None = None) -> list[str]:
    """What ``lan2cb doctor`` prints: one line per protection, then the worker's warnings.

    Args:
        world: the world to start the worker on (default: :data:`TINY_WORLD`).

    Returns:
        The lines.

    Raises:
        SandboxError: the worker could not be started.

    Example:
        print("\\n".join(doctor_lines()))
    """
    report = worker_report(world)
    out = [layer.line() for layer in layers(report, machine_offers())]
    out += [f"warning: {w}" for w in report.get("warnings") or ()]
    out += [f"library error: {k}: {v}" for k, v in (report.get("lib_errors") or {}).items()]
    return out
