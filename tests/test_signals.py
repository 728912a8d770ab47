"""SIGINT and SIGTERM stop a run cleanly, in every phase, within a second or two: exit status
130, result.json (stop reason ``interrupted``) and report.html written, the sandbox worker stopped,
no traceback. Real signals sent to real ``lan2cb`` processes, plus the stop request in-process.

The exit is timed on the wall clock with a 10x margin (``EXIT_WITHIN_S`` x ``SLACK``), so the tests
hold on a busy machine; ``-s`` prints each measured time."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from tests.conftest import alive

from lan2cb.errors import Interrupted
from lan2cb.runtime.stopping import FORCE_AFTER, StopRequest, StopSignal, stop_on_signals

ROOT = Path(__file__).resolve().parent.parent
DATASET = ROOT / "data" / "missions"
EXAMPLES = ROOT / "examples" / "plans"
FINISH = "return max(gaps) < math.radians(75)"
"""The last line of A01's mission-finish unit and of its last action's finish unit."""
EXIT_WITHIN_S = 2.0
"""The stop the README promises ("within a second or two"), on a quiet machine."""
SLACK = 10
"""The margin on every wall-clock bound here: a machine with two busy loops per core (the load of
``bench/under_load.py``) took 2.25-2.81 s for a 2 s stop; an endless run never stops at all."""


def _env() -> dict[str, str]:
    """This environment without a configured model: the reference responses are replayed."""
    drop = ("LAN2CB_MODEL", "OPENAI_API_KEY", "LAN2CB_BASE_URL")
    return {k: v for k, v in os.environ.items() if k not in drop}


def endless_mission(tmp_path: Path, name: str = "endless") -> Path:
    """A01 whose reference code never finishes (its robots hold their places for ever)."""
    folder = tmp_path / name
    shutil.copytree(DATASET / "A01_visit_gather_enclose", folder)
    reference = folder / "reference.yaml"
    text = reference.read_text(encoding="utf-8")
    assert text.count(FINISH) == 2
    reference.write_text(text.replace(FINISH, "return False"), encoding="utf-8")
    mission = folder / "mission.yaml"
    mission.write_text(
        mission.read_text(encoding="utf-8").replace("max_time: 90", "max_time: 100000"),
        encoding="utf-8",
    )
    return folder


def endless_plan(tmp_path: Path) -> Path:
    """The visit-gather-enclose plan folder whose enclosure and mission never finish."""
    folder = tmp_path / "endless_plan"
    shutil.copytree(EXAMPLES / "visit_gather_enclose", folder)
    never = "def {0}(state, memory):\n    return False\n"
    (folder / "plan" / "mission_finished.py").write_text(never.format("mission_finished"))
    (folder / "plan" / "node4_finished.py").write_text(never.format("finished"))
    return folder


def start(args: list[str], cwd: Path = ROOT) -> subprocess.Popen[str]:
    """``lan2cb ARGS`` in a session of its own, as a terminal runs a command (its process group
    is the one a terminal's Ctrl-C goes to)."""
    return subprocess.Popen(
        [sys.executable, "-m", "lan2cb.cli", *args], cwd=cwd, env=_env(),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip


def wait_for(
    check: Callable[[], bool], proc: subprocess.Popen[str], then: float = 0.0, timeout: float = 90
) -> None:
    """Wait until ``check()``, then ``then`` seconds more; fail if the process ends first."""
    deadline = time.monotonic() + timeout
    while not check():
        if proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"lan2cb ended early ({proc.returncode}):\n{out}\n{err}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail("timed out waiting for the run")
        time.sleep(0.01)
    time.sleep(then)
    assert proc.poll() is None, "lan2cb ended before the signal"


LAST_NODE = 4
"""The endless runs' last action (A01's enclosure, which never finishes): its code is asked for
once nodes 2 and 3 are done, so the run only simulates, asking for nothing, once it started."""


def simulating(out: Path) -> Callable[[], bool]:
    """True once the session log shows the last action started: from then on the run only
    simulates (the ticks go on; :func:`wait_for` waits a little more), however slow the machine
    (a fixed wait after the first actions started could still fall in node 4's code request)."""
    log = out / "session.jsonl"

    def check() -> bool:
        lines = log.read_text(encoding="utf-8").splitlines() if log.is_file() else []
        for line in lines:
            try:
                event = json.loads(line)
            except ValueError:  # the line being written
                continue
            if event["event"] == "start" and event.get("node") == LAST_NODE:
                return True
        return False

    return check


def workers_of(pid: int) -> list[int]:
    """The sandbox worker processes whose parent is ``pid``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        if ppid == pid and b"lan2cb.sandbox.worker" in cmdline:
            found.append(int(entry.name))
    return found


def interrupt(proc: subprocess.Popen[str], signum: int) -> tuple[float, str, str]:
    """Send ``signum`` as a terminal (SIGINT: Ctrl-C, to the whole process group) or ``kill PID``
    (SIGTERM, to the process) would; returns (seconds to exit, stdout, stderr)."""
    sent = time.monotonic()
    if signum == signal.SIGINT:
        os.killpg(proc.pid, signum)
    else:
        proc.send_signal(signum)
    out, err = proc.communicate(timeout=60)
    elapsed = time.monotonic() - sent
    print(f"{signal.Signals(signum).name}: exit {proc.returncode} after {elapsed:.2f} s")  # -s
    return elapsed, out, err


def assert_clean_stop(
    elapsed: float, code: int, err: str, out_dir: Path, workers: list[int]
) -> dict:
    assert code == 130, err
    assert elapsed < EXIT_WITHIN_S * SLACK, f"took {elapsed:.2f} s to exit"
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert (out_dir / "report.html").is_file()
    assert not (out_dir / ".lock").exists()
    assert workers and not [p for p in workers if alive(p)], "a sandbox worker was left behind"
    return json.loads((out_dir / "result.json").read_text())


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_mid_simulation_stops_the_run_cleanly(tmp_path: Path, signum: int) -> None:
    out = tmp_path / "run"
    proc = start(["run", str(endless_mission(tmp_path)), "--out", str(out), "--max-time", "100000"])
    wait_for(simulating(out), proc, then=0.5)
    workers = workers_of(proc.pid)
    # the worker has a session of its own: a terminal's Ctrl-C does not reach it
    assert workers and all(os.getsid(w) == w != os.getsid(proc.pid) for w in workers)
    elapsed, stdout, err = interrupt(proc, signum)
    record = assert_clean_stop(elapsed, proc.returncode, err, out, workers)
    name = "SIGINT (Ctrl-C)" if signum == signal.SIGINT else "SIGTERM"
    assert record["stop_reason"] == "interrupted"
    assert record["stop_message"] == f"interrupted by {name} during the simulation"
    assert record["started"] is True and record["ticks"] > 0
    assert record["success"] is not None  # the oracle judged what was done
    assert "Stopped" in record["final_statuses"].values()
    assert record["gif_skipped"].startswith(f"skipped: interrupted by {name}")
    assert not (out / "replay.gif").exists()
    assert (out / "trajectory.npz").is_file() and (out / "plan" / "bt.json").is_file()
    end = [json.loads(line) for line in (out / "session.jsonl").read_text().splitlines()][-1]
    assert end["event"] == "run_end" and end["reason"] == "interrupted" and end["stopped"]
    assert f"stopped: interrupted by {name} during the simulation after" in stdout


def test_sigterm_stops_a_hand_written_plan(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = start(["run", str(endless_plan(tmp_path)), "--out", str(out), "--max-time", "100000"])
    wait_for(simulating(out), proc, then=0.5)
    workers = workers_of(proc.pid)
    elapsed, _, err = interrupt(proc, signal.SIGTERM)
    record = assert_clean_stop(elapsed, proc.returncode, err, out, workers)
    assert record["stop_reason"] == "interrupted" and record["success"] is None


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_waiting_for_a_manual_reply(tmp_path: Path, signum: int) -> None:
    out = tmp_path / "run"
    mission = DATASET / "A01_visit_gather_enclose"
    proc = start(["run", str(mission), "--model", "manual", "--out", str(out)])
    # well inside the wait for the reply
    wait_for(lambda: (out / "manual" / "001.request.md").is_file(), proc, then=0.3)
    workers = workers_of(proc.pid)
    elapsed, stdout, err = interrupt(proc, signum)
    record = assert_clean_stop(elapsed, proc.returncode, err, out, workers)
    assert record["stop_reason"] == "interrupted" and record["started"] is False
    if signum == signal.SIGINT:  # Ctrl-C: the manual provider says which request it waited for
        message = "manual: interrupted (Ctrl-C) while waiting for request 001"
        assert record["message"] == message
        assert f"stopped: interrupted ({message})" in stdout
    else:
        message = "interrupted by SIGTERM while waiting for the LLM's answer (stage standardise)"
        assert record["message"] == message
        assert f"stopped: {message}" in stdout
    assert record["success"] is False
    assert "oracle: failure: the run never started (interrupted)" in stdout


def test_a_signal_while_the_gif_is_drawn_skips_it(tmp_path: Path) -> None:
    """On a busy machine this test may see result.json only once the GIF is drawn; the signal
    then lands after it (the GIF is complete, nothing is skipped), and the run is tried again."""
    for attempt in range(3):
        out = tmp_path / f"run{attempt}"
        proc = start(["run", str(DATASET / "C08_two_flocks_two_pens"), "--out", str(out)])
        # result.json is written before the GIF: the run is over, the GIF being drawn
        wait_for(lambda out=out: (out / "result.json").is_file(), proc)
        elapsed, stdout, err = interrupt(proc, signal.SIGINT)
        assert proc.returncode == 130 and elapsed < EXIT_WITHIN_S * SLACK, (elapsed, err)
        assert "Traceback" not in err and "Exception ignored" not in err
        record = json.loads((out / "result.json").read_text())
        assert record["stop_reason"] == "mission_finished" and record["success"] is True
        assert not (out / ".partial.replay.gif").exists()
        if "gif_skipped" not in record:  # too late: the GIF was complete before the signal
            assert (out / "replay.gif").is_file()
            continue
        # the signal lands while the GIF is drawn or, on a busy machine, just before it starts
        # (after result.json): either way the GIF is skipped and the reason says how to draw it
        assert record["gif_skipped"] in (
            "skipped: interrupted by SIGINT (Ctrl-C) while drawing replay.gif; 'lan2cb render' draws it",
            "skipped: interrupted by SIGINT (Ctrl-C); 'lan2cb render' draws it",
        ), record["gif_skipped"]
        assert sorted(p.name for p in out.iterdir()) == [
            "mission.yaml", "plan", "report.html", "result.json", "session.jsonl", "trajectory.npz",
        ]  # fmt: skip
        assert "replay.gif skipped: interrupted by SIGINT" in stdout
        return
    pytest.fail("in 3 runs the signal never landed before the GIF was complete (a busy machine?)")


def test_a_signal_stops_a_benchmark(tmp_path: Path) -> None:
    dataset = tmp_path / "dataset"
    for name in ("E1", "E2", "E3"):
        endless_mission(dataset, name)
        mission = dataset / name / "mission.yaml"
        text = mission.read_text().replace("id: A01_visit_gather_enclose", f"id: {name}")
        mission.write_text(text)
    out = tmp_path / "bench"
    proc = start(["bench", str(dataset), "--template", "on", "--jobs", "2", "--out", str(out)])
    run_dirs = [out / "reference-template" / n / "run1" for n in ("E1", "E2")]
    wait_for(lambda: all(simulating(d)() for d in run_dirs), proc, then=0.5)
    elapsed, stdout, err = interrupt(proc, signal.SIGINT)
    assert proc.returncode == 130 and elapsed < EXIT_WITHIN_S * SLACK, (elapsed, err)
    assert "Traceback" not in err and "Exception ignored" not in err, err
    assert (out / "bench.json").is_file() and not (out / ".lock").exists()
    assert "interrupted by SIGINT (Ctrl-C): 0 runs done, 2 interrupted, 1 not started" in stdout
    for run_dir in run_dirs:
        assert json.loads((run_dir / "result.json").read_text())["stop_reason"] == "interrupted"
        assert (run_dir / "report.html").is_file()
    assert not (out / "reference-template" / "E3").exists()
    assert json.loads((out / "bench.json").read_text())["configs"]


# -- the stop request in-process ------------------------------------------------------------------


def test_handlers_record_signals_and_are_restored() -> None:
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with stop_on_signals() as stop:
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.05)  # nothing is interrupted: the signal is only recorded
        assert stop.requested and stop.signal_name == "SIGTERM" and stop.count == 1
        with pytest.raises(Interrupted, match="interrupted by SIGTERM before x"):
            stop.check("before x")
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def test_an_interruptible_section_ends_at_once() -> None:
    with stop_on_signals() as stop:
        started = time.monotonic()
        message = r"interrupted by SIGINT \(Ctrl-C\) while waiting"
        with pytest.raises(Interrupted, match=message), stop.interruptible("while waiting"):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(100)
        assert time.monotonic() - started < 1 * SLACK  # "at once", not after the 100 s sleep
        # once stopped, a section does not even begin
        with pytest.raises(Interrupted), stop.interruptible("later"):
            pytest.fail("the section ran after the stop")


def test_handler_raises_only_inside_a_section_and_forces_at_the_third_signal(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    stop = StopRequest()
    stop.handle(signal.SIGINT, None)  # outside a section: recorded only
    kills: list[tuple[int, int]] = []
    monkeypatch.setattr(os, "kill", lambda pid, sig: kills.append((pid, sig)))
    monkeypatch.setattr(signal, "signal", lambda sig, handler: None)
    stop._armed = 1
    with pytest.raises(StopSignal):
        stop.handle(signal.SIGINT, None)
    assert kills == []
    assert FORCE_AFTER == 3
    stop.handle(signal.SIGINT, None)  # the third: the process ends with the default action
    assert kills == [(os.getpid(), signal.SIGINT)]


def test_an_ignored_signal_stays_ignored_and_linger_keeps_the_handlers() -> None:
    previous = signal.signal(signal.SIGTERM, signal.SIG_IGN)
    try:
        with stop_on_signals():
            assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
        before = signal.getsignal(signal.SIGINT)
        stop = StopRequest()
        with stop_on_signals(stop, linger=True):
            stop.request(signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) == stop.handle  # a late Ctrl-C cannot raise now
        signal.signal(signal.SIGINT, before)
        with stop_on_signals(linger=True):  # no stop: restored as usual
            pass
        assert signal.getsignal(signal.SIGINT) == before
    finally:
        signal.signal(signal.SIGTERM, previous)
