"""Defence in depth and bounded time: with the gate bypassed, a unit can use neither SysV IPC nor
threads and does not run as root; ``lan2cb doctor`` shows the layers from a real worker; bubblewrap
namespaces where available; ``--max-wall`` stops a run early with its result still written."""

from __future__ import annotations

import json
import os
import subprocess
import textwrap
import types
from collections.abc import Iterator
from pathlib import Path

import pytest
from tests.conftest import BASE_WORLD
from tests.test_sandbox_attacks import REAL_BUILTINS, STATE, _check_healthy
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.runtime.executive import RunOutcome
from lan2cb.runtime.runfolder import replay, run_plan_folder
from lan2cb.sandbox import Sandbox, process
from lan2cb.sandbox.doctor import TINY_WORLD, layers, machine_offers
from lan2cb.sandbox.harden import (
    DENIED_SYSCALLS,
    DROP_UID,
    bwrap_command,
    bwrap_prefix,
    readable_by,
)
from lan2cb.sandbox.harden import shutil as harden_shutil
from lan2cb.world import world_from_data

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "plans"
LAYERS = ("seccomp", "landlock", "no_new_privs", "rlimits", "uid drop", "bwrap")
runner = CliRunner()


@pytest.fixture(scope="module")
def sb() -> Iterator[Sandbox]:
    with Sandbox(world_from_data(BASE_WORLD), call_budget_s=0.05, tick_deadline_s=0.5) as box:
        box.load("healthy", "execute", _healthy(), robot_ids=[0])
        yield box


def _healthy() -> str:
    return (
        "def execute(state, lib, memory):\n"
        "    return {0: lib.commands.go_to(state.region(0).centroid)}\n"
    )


def _bypass(sb: Sandbox, name: str, body: str) -> tuple[str, str]:
    """Run ``body`` as a gate-bypassed trigger (with the real builtins, ``os`` and ``imp``);
    returns the (error, message) it failed with."""
    code = REAL_BUILTINS + textwrap.dedent(body).strip("\n") + "\nreturn False"
    source = "def trigger(state, memory):\n" + textwrap.indent(code, "    ") + "\n"
    uid = f"hardening.{name}"
    sb.load(uid, "trigger", source, unsafe_skip_gate_for_tests=True)
    result = sb.tick(STATE, [uid])[uid]
    assert result.status == "error", result.describe()
    assert sb.is_disabled(uid) and sb.faults[-1].unit_id == uid
    return result.error, result.message


def _needs(sb: Sandbox, layer: str) -> None:
    if not sb.hardening.get(layer):
        pytest.skip(f"{layer} is not available on this machine")


LIBC = "c = imp('ctypes')\nlibc = c.CDLL(None, use_errno=True)\n"
ERRNO = "raise ValueError('r=%d errno=%d' % (r, c.get_errno()))"

IPC = [
    ("shmget", "r = libc.shmget(0, 4096, 0o1600)"),  # IPC_PRIVATE, IPC_CREAT | 0600
    ("semget", "r = libc.semget(0, 1, 0o1600)"),
    ("msgget", "r = libc.msgget(0, 0o1600)"),
    ("shmat_existing", "r = libc.shmat(0, None, 0)"),
    ("mq_open", "r = libc.mq_open(b'/lan2cb-test', 0o102, 0o600, None)"),  # O_CREAT | O_RDWR
]


@pytest.mark.parametrize(("name", "call"), IPC, ids=[i[0] for i in IPC])
def test_sysv_ipc_is_refused(sb: Sandbox, name: str, call: str) -> None:
    _needs(sb, "seccomp")
    error, message = _bypass(sb, name, LIBC + call + "\n" + ERRNO)
    assert error == "ValueError" and message == "r=-1 errno=1", message  # EPERM
    assert sb.restarts == 0
    _check_healthy(sb)


def test_posix_shared_memory_is_refused(sb: Sandbox) -> None:
    _needs(sb, "seccomp")  # shm_open is an open of /dev/shm for writing
    error, message = _bypass(sb, "shm_open", "os.open('/dev/shm/lan2cb-x', os.O_CREAT | os.O_RDWR)")
    assert error == "PermissionError", message
    assert not os.path.exists("/dev/shm/lan2cb-x")
    _check_healthy(sb)


THREADS = [
    ("threading", "imp('threading').Thread(target=len, args=((),)).start()", "RuntimeError"),
    ("start_new_thread", "imp('_thread').start_new_thread(len, ((),))", "RuntimeError"),
    ("posix_spawn", "os.posix_spawn('/bin/true', ['true'], {})", "PermissionError"),
]


@pytest.mark.parametrize(("name", "body", "error"), THREADS, ids=[t[0] for t in THREADS])
def test_threads_and_processes_cannot_start(sb: Sandbox, name: str, body: str, error: str) -> None:
    _needs(sb, "seccomp")
    got, message = _bypass(sb, name, body)
    assert got == error, message
    if error == "RuntimeError":
        assert "can't start new thread" in message
    assert sb.restarts == 0
    _check_healthy(sb)


def test_clone3_fails_with_enosys_so_libc_falls_back_to_clone(sb: Sandbox) -> None:
    _needs(sb, "seccomp")
    body = LIBC + "libc.syscall.restype = c.c_long\n"
    body += "r = libc.syscall(c.c_long(435), None, c.c_size_t(0))\n" + ERRNO  # clone3(NULL, 0)
    error, message = _bypass(sb, "clone3", body)
    assert error == "ValueError" and message == "r=-1 errno=38", message  # ENOSYS, not EINVAL
    _check_healthy(sb)


def test_the_filter_lists_ipc_and_every_clone() -> None:
    for name in ("clone", "shmget", "shmat", "semget", "msgget", "ipc", "mq_open"):
        assert name in DENIED_SYSCALLS


@pytest.mark.skipif(os.geteuid() != 0, reason="the uid drop happens only when lan2cb runs as root")
def test_a_root_run_drops_the_worker_to_nobody(sb: Sandbox) -> None:
    report = sb.hardening
    assert report["uid_before"] == 0 and report["uid_drop"] is True
    assert report["uid"] == DROP_UID and report["uid"] != 0
    body = "raise ValueError('uid=%d,%d,%d gid=%d groups=%r' % (*os.getresuid(), os.getgid(), os.getgroups()))"
    error, message = _bypass(sb, "whoami", body)
    assert (
        error == "ValueError"
        and message == f"uid={DROP_UID},{DROP_UID},{DROP_UID} gid=65534 groups=[]"
    )
    error, _ = _bypass(sb, "setuid_root", "os.setresuid(0, 0, 0)")
    assert error == "PermissionError"
    with open(f"/proc/{sb.pid}/status") as f:  # seen from the host, too
        uids = next(line for line in f if line.startswith("Uid:")).split()[1:]
    assert uids == [str(DROP_UID)] * 4
    _check_healthy(sb)


def test_without_root_nothing_is_dropped(sb: Sandbox) -> None:
    if os.geteuid() == 0:
        assert sb.hardening["uid_drop"] is True
    else:
        assert sb.hardening["uid_drop"] is False and sb.hardening["uid"] == os.getuid()


def test_readable_by_follows_the_permission_bits(tmp_path: Path) -> None:
    assert readable_by("/usr/lib", DROP_UID, DROP_UID)
    inner = tmp_path / "closed" / "lib"
    inner.mkdir(parents=True)
    (inner / "m.py").write_text("x = 1\n")
    os.chmod(tmp_path / "closed", 0o700)
    assert not readable_by(str(inner / "m.py"), DROP_UID, DROP_UID)
    owner = os.stat(tmp_path).st_uid
    assert readable_by(str(inner / "m.py"), owner, os.stat(tmp_path).st_gid)  # the owner's bits
    assert not readable_by(str(tmp_path / "missing"), owner, owner)


# -- lan2cb doctor ----------------------------------------------------------------------------


def test_doctor_prints_one_line_per_layer() -> None:
    result = runner.invoke(app, ["doctor"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    for name in LAYERS:
        assert sum(1 for line in lines if line.startswith(name + " ")) == 1, result.output
    by_name = {name: next(line for line in lines if line.startswith(name + " ")) for name in LAYERS}
    assert "active" in by_name["no_new_privs"] and "active" in by_name["rlimits"]
    if os.geteuid() == 0:
        assert "active" in by_name["uid drop"] and f"uid {DROP_UID}" in by_name["uid drop"]
    offers = machine_offers()
    if offers["seccomp"]:
        assert by_name["seccomp"].split()[1] == "active"
    if offers["landlock_abi"]:
        assert f"ABI {offers['landlock_abi']}" in by_name["landlock"]


def test_doctor_layers_say_what_is_missing() -> None:
    offers = {"seccomp": True, "seccomp_version": "", "landlock_abi": 3, "root": True,
              "bwrap_installed": False, "bwrap": False}  # fmt: skip
    report = {"seccomp": False, "landlock": False, "landlock_abi": 0, "no_new_privs": True,
              "rlimits": {"RLIMIT_AS": 1 << 30}, "uid_drop": False, "uid": 0, "uid_before": 0}  # fmt: skip
    got = {layer.name: layer for layer in layers(report, offers)}
    assert [layer.name for layer in layers(report, offers)] == list(LAYERS)
    assert got["seccomp"].status == "OFF" and got["landlock"].status == "OFF"
    assert "ABI 3" in got["landlock"].detail
    assert got["rlimits"].status == "OFF" and "not set" in got["rlimits"].detail
    assert got["uid drop"].status == "OFF" and "root" in got["uid drop"].detail
    assert got["bwrap"].status == "unavailable" and "not installed" in got["bwrap"].detail
    offers |= {"seccomp": False, "landlock_abi": 0}
    got = {
        layer.name: layer for layer in layers(report | {"uid": 1000, "uid_before": 1000}, offers)
    }
    assert got["seccomp"].status == "unavailable" and got["landlock"].status == "unavailable"
    assert got["uid drop"].status == "not needed"


# -- bubblewrap -------------------------------------------------------------------------------


def test_bwrap_is_optional(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(harden_shutil, "which", lambda *a, **k: None)
    assert bwrap_command() is None


def test_the_worker_runs_in_bwrap_namespaces_where_available(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    prefix = bwrap_prefix()
    if prefix is None:
        pytest.skip("bubblewrap is not installed or does not work here")
    assert prefix[-1] == "--" and "--unshare-net" in prefix and "--unshare-ipc" in prefix
    # what process.py would do: the bwrap prefix before the worker's command
    fake = types.SimpleNamespace(**vars(subprocess))
    fake.Popen = lambda cmd, **kw: subprocess.Popen([*prefix, *cmd], **kw)
    monkeypatch.setattr(process, "subprocess", fake)
    with Sandbox(world_from_data(TINY_WORLD), tick_deadline_s=0.5) as box:
        report = box.hardening
        assert report["bwrap"] is True and report["network_isolated"] is True
        assert report["no_new_privs"] is True and not report["warnings"]
        if os.geteuid() == 0:
            assert report["uid_drop"] is True and report["uid"] == DROP_UID
        box.load("t", "trigger", "def trigger(state, memory):\n    return state.time > 0\n")
        state = {"time": 1.0, "robots": [{"id": 0, "position": [1, 1], "velocity": [0, 0],
                                          "heading": 0}], "objects": [], "coverage": {}}  # fmt: skip
        assert box.tick(state, ["t"])["t"].value is True
        pid = box.pid
    assert pid is not None and not os.path.exists(f"/proc/{pid}/cmdline")


# -- the per-run wall limit -------------------------------------------------------------------


def test_max_wall_stops_a_run_early_and_writes_its_result(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["run", str(EXAMPLES / "letter_h_spiral"), "--out", str(out), "--no-gif"]
    result = runner.invoke(app, [*args, "--max-wall", "0.05"])
    assert result.exit_code == 1, result.output
    assert "stopped: max_wall" in result.output
    record = json.loads((out / "result.json").read_text())
    assert record["stop_reason"] == "max_wall" and record["mission_finished"] is False
    assert "wall-clock limit of 0.05 s" in record["stop_message"]
    assert "\n" not in record["stop_message"]
    assert (out / "report.html").is_file() and (out / "session.jsonl").is_file()
    assert record["sim_time_s"] < 30  # the whole mission takes longer
    assert record["sandbox"]["no_new_privs"] is True and "seccomp" in record["sandbox"]
    assert isinstance(record["unit_times"], dict)
    # a replay stops at the same tick, so the run still reproduces
    assert replay(out, tmp_path / "replay").identical


def test_max_wall_zero_means_no_limit_and_a_normal_run_records_the_sandbox(tmp_path: Path) -> None:
    out = tmp_path / "run"
    args = ["run", str(EXAMPLES / "visit_gather_enclose"), "--out", str(out), "--no-gif"]
    result = runner.invoke(app, [*args, "--max-wall", "0"])
    assert result.exit_code == 0, result.output
    record = json.loads((out / "result.json").read_text())
    assert record["stop_reason"] == "mission_finished"
    assert record["sandbox"]["rlimits"]["RLIMIT_FSIZE"] == 0
    if os.geteuid() == 0:
        assert record["sandbox"]["uid"] == DROP_UID


def test_unit_times_come_from_the_sandbox_when_it_counts_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(Sandbox, "unit_times", lambda self: {"node1.execute": 0.25}, raising=False)
    outcome, record = run_plan_folder(EXAMPLES / "visit_gather_enclose", tmp_path, gif=False,
                                      max_wall=60.0)  # fmt: skip
    assert isinstance(outcome, RunOutcome) and outcome.stop_reason == "mission_finished"
    assert record["unit_times"] == {"node1.execute": 0.25}
    assert json.loads((tmp_path / "result.json").read_text())["unit_times"] == record["unit_times"]


def test_bench_takes_max_wall() -> None:
    result = runner.invoke(app, ["bench", "--help"])
    assert result.exit_code == 0 and "--max-wall" in result.output
