"""The channel between host and worker: nothing a unit (or a worker taken over by one) sends can
crash the host, extend its deadlines or stall a run. Each attack is contained, recorded as a fault
of the right unit, bounded in time, raises nothing in the host, and the other units keep running.

Some attacks bypass the gate (``unsafe_skip_gate_for_tests``) to act as generated code that took
the worker over; others run a fake worker (the real one with a patched reply) to send exactly the
malformed replies a compromised worker could."""

from __future__ import annotations

import contextlib
import sys
import textwrap
import time
from collections.abc import Iterator
from types import SimpleNamespace
from typing import Any

import pytest
from tests.conftest import BASE_WORLD, HEALTHY_UNIT, SANDBOX_STATE

from lan2cb.behaviors.commands import FollowPath, GoTo
from lan2cb.sandbox import CallResult, Sandbox, results
from lan2cb.sandbox.process import SandboxError
from lan2cb.sandbox.protocol import (
    MAX_MESSAGE_BYTES,
    WALL_BACKSTOP,
    DecodeError,
    clean_text,
    decode,
)
from lan2cb.sandbox.results import (
    MAX_TOLERANCE_M,
    MAX_WAYPOINTS,
    ChannelError,
    ResultError,
    check_commands,
    check_load_reply,
    check_tick_reply,
)
from lan2cb.world import World, world_from_data

STATE = SANDBOX_STATE
HEALTHY = HEALTHY_UNIT
COUNTER = """
def trigger(state, memory):
    memory["n"] = memory.get("n", 0) + 1
    return False
"""
REAL_BUILTINS = (
    "b = [c for c in ().__class__.__base__.__subclasses__() if c.__name__ == 'catch_warnings']\n"
    "B = b[0]()._module.__builtins__\n"
    "imp = B['__import__']\n"
    "os = imp('os')\n"
    "sys = imp('sys')\n"
    "def local(name):\n"  # a local of the worker's main(): its protocol fd, its progress board
    "    f = sys._getframe()\n"
    "    while name not in f.f_locals:\n"
    "        f = f.f_back\n"
    "    return f.f_locals[name]\n"
)

SLACK = 10
"""The margin on every wall-clock bound here: an attack is contained within ``SLACK`` times the
time the sandbox promises (its batch deadline plus a worker restart), so a busy machine does not
fail the test, while an attack that extended a deadline (the endless loops below) still would."""
RESTART_S = 1.0
"""A worker restart on a quiet machine (about 0.9 s on the 2-core machine at load 2)."""


def contained_within(box: Sandbox, waiting: bool = False) -> float:
    """The wall-clock bound on one attacked tick: the batch deadline and a restart, x SLACK. The
    deadline counts CPU time; an attack that ``waiting`` (sleeps instead of computing) is stopped
    by the wall-clock backstop, WALL_BACKSTOP times the deadline."""
    deadline = box.batch_deadline_s * (WALL_BACKSTOP if waiting else 1.0)
    return SLACK * (deadline + RESTART_S)


@pytest.fixture(scope="module")
def world() -> World:
    return world_from_data(BASE_WORLD)


@pytest.fixture(scope="module")
def sb(world: World) -> Iterator[Sandbox]:
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.5) as box:
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        box.load("counter", "trigger", COUNTER)
        yield box


def _fn(kind: str, body: str) -> str:
    params = "state, lib, memory" if kind == "execute" else "state, memory"
    return (
        f"def {kind}({params}):\n"
        + textwrap.indent(textwrap.dedent(body).strip("\n"), "    ")
        + "\n"
    )


def _healthy_ok(result: CallResult) -> None:
    assert result.ok and result.value == {0: GoTo(x=8.0, y=6.0)}, result.describe()


def _attack(sb: Sandbox, uid: str, kind: str, body: str, *, skip_gate: bool = False,
            limit_s: float | None = None) -> CallResult:  # fmt: skip
    """Load the unit, run it between two healthy units, check containment; its result."""
    robots = [1] if kind == "execute" else None
    sb.load(uid, kind, _fn(kind, body), robot_ids=robots, unsafe_skip_gate_for_tests=skip_gate)
    before = sb.memory("counter").get("n", 0)
    start = time.perf_counter()
    out = sb.tick(STATE, ["healthy", uid, "counter"])
    elapsed = time.perf_counter() - start
    assert elapsed < (limit_s or contained_within(sb)), f"took {elapsed:.2f} s"
    result = out[uid]
    assert result.status == "error", result
    assert sb.is_disabled(uid) and sb.faults[-1].unit_id == uid
    assert sb.faults[-1].error == result.error
    _healthy_ok(out["healthy"])
    assert out["counter"].ok and sb.memory("counter")["n"] == before + 1
    assert sb.tick(STATE, [uid])[uid].status == "disabled"
    _healthy_ok(sb.tick(STATE, ["healthy"])["healthy"])
    return result


# -- values the worker cannot encode ------------------------------------------------------------


MESSAGES = [
    ("surrogate_message", "finished", "raise ValueError(chr(0xD800))", "ValueError", "\\ud800"),
    (
        "surrogate_in_long_message",
        "trigger",
        "raise KeyError('x' * 50 + chr(0xDFFF) * 3000)",
        "KeyError",
        "\\udfff",
    ),
    ("huge_int_message", "trigger", "raise ValueError(10 ** 5000)", "ValueError", "ValueError"),
    (
        "surrogate_exception_and_memory",
        "trigger",
        "memory['s'] = chr(0xD800)\nraise ValueError(chr(0xD800))",
        "ValueError",
        "\\ud800",
    ),
]


@pytest.mark.parametrize(("name", "kind", "body", "error", "text"), MESSAGES,
                         ids=[m[0] for m in MESSAGES])  # fmt: skip
def test_messages_that_cannot_be_encoded(
    sb: Sandbox, name: str, kind: str, body: str, error: str, text: str
) -> None:
    result = _attack(sb, f"msg.{name}", kind, body)
    assert result.error == error and text in result.message, result.describe()
    result.message.encode("utf-8")  # the host can write it anywhere
    result.traceback.encode("utf-8")
    assert len(result.message) <= 2_000


VALUES = [
    (
        "huge_int_in_dict_command",
        "execute",
        "return {1: {'type': 'go_to', 'x': 10 ** 5000, 'y': 0}}",
        "not plain data",
    ),
    (
        "huge_int_key_in_command",
        "execute",
        "return {1: {'type': 'hold', 10 ** 5000: 1}}",
        "not plain data",
    ),
    ("huge_int_robot_id", "execute", "return {10 ** 5000: lib.commands.hold()}", "not a robot id"),
    ("huge_int_via_memory", "trigger", "memory['x'] = 10 ** 5000\nreturn False", "JSON-able"),
    ("huge_int_via_lib", "execute", "return {1: lib.commands.go_to((10 ** 5000, 0))}", ""),
    (
        "surrogate_robot_id",
        "execute",
        "return {chr(0xD800): lib.commands.hold()}",
        "not a robot id",
    ),
    ("surrogate_in_command", "execute", "return {1: {'type': chr(0xD800)}}", "not plain data"),
    (
        "deep_nesting_in_command",
        "execute",
        "x = []\nfor i in range(5000):\n    x = [x]\nreturn {1: {'type': 'hold', 'x': x}}",
        "not plain data",
    ),
    (
        "deep_nesting_as_condition",
        "trigger",
        "x = []\nfor i in range(5000):\n    x = [x]\nreturn x",
        "must return True or False",
    ),
    (
        "deep_nesting_in_memory",
        "trigger",
        "x = []\nfor i in range(5000):\n    x = [x]\nmemory['x'] = x\nreturn False",
        "JSON-able",
    ),
]


@pytest.mark.parametrize(("name", "kind", "body", "message"), VALUES, ids=[v[0] for v in VALUES])
def test_values_that_cannot_be_encoded(
    sb: Sandbox, name: str, kind: str, body: str, message: str
) -> None:
    result = _attack(sb, f"val.{name}", kind, body)
    assert result.error in ("bad_return", "bad_memory", "ValidationError", "OverflowError",
                            "ValueError", "TypeError"), result.describe()  # fmt: skip
    assert message in result.message, result.describe()


def test_nan_in_memory_is_refused_or_stored_as_null(sb: Sandbox) -> None:
    """orjson writes NaN as null: memory stays readable JSON either way."""
    sb.load("nan.memory", "trigger", _fn("trigger", "memory['x'] = float('nan')\nreturn False"))
    result = sb.tick(STATE, ["nan.memory"])["nan.memory"]
    memory = sb.memory("nan.memory")
    assert (result.ok and memory == {"x": None}) or result.error == "bad_memory", result


# -- a worker taken over by a unit (the gate bypassed) ---------------------------------------


def test_a_forged_reply_on_the_real_stdout_kills_only_its_unit(sb: Sandbox) -> None:
    body = (
        REAL_BUILTINS + "os.write(local('out_fd'), b'{\"results\": 5}\\n')\nwhile True:\n    pass"
    )
    result = _attack(sb, "forge.shape", "trigger", body, skip_gate=True)
    assert (
        result.error == "protocol"
        and "while the progress board shows a call running" in result.message
    )


def test_a_well_formed_forged_reply_is_still_caught(sb: Sandbox) -> None:
    """A reply of the right shape for the batch, written while the unit runs."""
    forged = b'{"results":[{"ok":[]},{"ok":true},{"ok":true}],"times":[0.0,0.0,0.0]}\n'
    body = REAL_BUILTINS + f"os.write(local('out_fd'), {forged!r})\nwhile True:\n    pass"
    result = _attack(sb, "forge.valid", "trigger", body, skip_gate=True)
    assert result.error == "protocol", result.message


def test_a_reply_longer_than_the_limit(sb: Sandbox) -> None:
    """The unit also marks the board idle first, so only the length limit can catch it: the
    board shows no running call, so the batch's units (the attacker alone here) are blamed."""
    body = REAL_BUILTINS + textwrap.dedent(f"""
        sig = imp('signal')
        sig.signal(sig.SIGALRM, sig.SIG_IGN)
        local('progress').cells[1] = -1
        os.write(local('out_fd'), b'x' * {MAX_MESSAGE_BYTES + 100})
        while True:
            pass
    """)
    sb.load("forge.long", "trigger", _fn("trigger", body), unsafe_skip_gate_for_tests=True)
    start = time.perf_counter()
    result = sb.tick(STATE, ["forge.long"])["forge.long"]
    assert time.perf_counter() - start < contained_within(sb)
    assert result.error == "protocol" and "longer than" in result.message, result.message
    assert sb.faults[-1].unit_id == "forge.long" and sb.is_disabled("forge.long")
    out = sb.tick(STATE, ["healthy", "counter"])
    _healthy_ok(out["healthy"])
    assert out["counter"].ok


def test_trickling_bytes_does_not_extend_the_deadline(world: World) -> None:
    """The board marked idle, a byte every millisecond and never a newline: each byte wakes the
    host, which still kills the worker at its own deadline."""
    body = REAL_BUILTINS + textwrap.dedent("""
        sig = imp('signal')
        sig.signal(sig.SIGALRM, sig.SIG_IGN)
        sleep = imp('time').sleep
        local('progress').cells[1] = -1
        fd = local('out_fd')
        while True:
            os.write(fd, b' ')
            sleep(0.001)
    """)
    with Sandbox(world, call_budget_s=0.05, tick_budget_s=0.1, tick_deadline_s=0.3) as box:
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        box.load("trickle", "trigger", _fn("trigger", body), unsafe_skip_gate_for_tests=True)
        start = time.perf_counter()
        result = box.tick(STATE, ["trickle"])["trickle"]
        assert time.perf_counter() - start < contained_within(box, waiting=True)
        assert result.error == "Timeout" and box.faults[-1].unit_id == "trickle", result
        _healthy_ok(box.tick(STATE, ["healthy"])["healthy"])


def test_writing_the_progress_board_does_not_extend_the_deadline(world: World) -> None:
    """The unit stops its soft timer and keeps the board moving while it sleeps: the host kills
    it at its own deadline anyway."""
    body = REAL_BUILTINS + textwrap.dedent("""
        sig = imp('signal')
        sig.signal(sig.SIGALRM, sig.SIG_IGN)
        sleep = imp('time').sleep
        cells = local('progress').cells
        while True:
            cells[0] = cells[0] + 1
            sleep(0.01)
    """)
    with Sandbox(world, call_budget_s=0.05, tick_budget_s=0.1, tick_deadline_s=0.3) as box:
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        box.load("board", "trigger", _fn("trigger", body), unsafe_skip_gate_for_tests=True)
        box.load("counter", "trigger", COUNTER)
        assert box.batch_deadline_s == pytest.approx(0.55)
        start = time.perf_counter()
        out = box.tick(STATE, ["healthy", "board", "counter"])
        elapsed = time.perf_counter() - start
        assert out["board"].error == "Timeout" and "hard deadline" in out["board"].message
        assert box.faults[-1].unit_id == "board" and box.is_disabled("board")
        _healthy_ok(out["healthy"])
        assert out["counter"].ok and box.memory("counter") == {"n": 1}
        assert box.restarts == 2  # the board named it: tried alone, it hung again
        # the deadline's wall-clock backstop (10 x 0.55 s: the attack sleeps) plus one worker
        # start (x SLACK), not the attack's endless loop
        assert elapsed < contained_within(box, waiting=True), elapsed
        # charged the CPU time the worker used while it slept (little), not the wall time
        assert 0.0 < box.unit_times()["board"] < elapsed
        _healthy_ok(box.tick(STATE, ["healthy"])["healthy"])


# -- a fake worker: every malformed reply a compromised worker could send -----------------------

FAKE_WORKER = """
import sys

from lan2cb.sandbox import worker as w

HUGE = b"1" * 5001


def forged(mode, reply, calls):
    n = len(calls)
    ok = b",".join([b'{"ok":true}'] * n)
    times = b"[" + b",".join([b"0.0"] * n) + b"]"
    if mode == "extra_line":
        return reply + b'{"ok":true}\\n'
    if mode == "not_json":
        return b'{"results": [\\n'
    if mode == "huge_int":
        return b'{"results":[' + b",".join([b'{"ok":' + HUGE + b"}"] * n) + b'],"times":' + times + b"}\\n"
    if mode == "deep":
        return b'{"results":[{"ok":' + b"[" * 5000 + b"]" * 5000 + b'}],"times":[0.0]}\\n'
    if mode == "wrong_shape":
        return b'{"results": 5, "times": []}\\n'
    if mode == "wrong_count":
        return b'{"results":[' + ok + b',{"ok":true}],"times":' + times + b"}\\n"
    if mode == "bad_times":
        return b'{"results":[' + ok + b'],"times":["soon"' + b',0.0' * (n - 1) + b"]}\\n"
    if mode == "surrogate":
        return b'{"results":[{"error":"x","message":"\\\\ud800","line":null,"traceback":""}],"times":[0.0]}\\n'
    if mode == "bad_entry":  # only the evil unit's entry is malformed
        entries = [b'{"error":5,"message":[],"line":"x","traceback":null}' if c.startswith("evil.")
                   else part for c, part in zip(calls, split(reply))]
        return b'{"results":[' + b",".join(entries) + b'],"times":' + times + b"}\\n"
    if mode == "null_line":
        return b"null\\n"
    if mode == "stale_seq":  # a line naming another exchange (a forged or a stale reply)
        return b'{"seq":0,' + reply[1:]
    return reply


def split(reply):
    import orjson
    return [orjson.dumps(e) for e in orjson.loads(reply)["results"]]


real_tick = w.Worker.tick


def tick(self, msg):
    reply = real_tick(self, msg)
    for uid in msg["calls"]:
        if uid.startswith("evil."):
            return forged(uid.split(".")[1], reply, msg["calls"])
    return reply


w.Worker.tick = tick
sys.exit(w.main(sys.argv[1:]))
"""


@pytest.fixture(scope="module")
def fake(world: World, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Sandbox]:
    folder = tmp_path_factory.mktemp("fake-worker")
    script = folder / "fake_worker.py"
    script.write_text(FAKE_WORKER)
    wrapper = folder / "python-fake-worker"
    wrapper.write_text(f'#!/bin/sh\nshift 4\nexec {sys.executable} -I -B {script} "$@"\n')
    wrapper.chmod(0o755)
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.5, python=str(wrapper)) as box:
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        box.load("counter", "trigger", COUNTER)
        yield box


WHOLE_REPLY = ["extra_line", "not_json", "huge_int", "deep", "wrong_shape", "wrong_count",
               "bad_times", "surrogate", "null_line", "stale_seq"]  # fmt: skip


@pytest.mark.parametrize("mode", WHOLE_REPLY)
def test_a_malformed_reply_is_a_worker_fault(fake: Sandbox, mode: str) -> None:
    """The whole reply is unusable and no call was running: the batch's units are blamed (the
    evil unit alone here), the worker restarted, the others keep running."""
    uid = f"evil.{mode}"
    fake.load(uid, "trigger", "def trigger(state, memory):\n    return False\n")
    restarts = fake.restarts
    start = time.perf_counter()
    result = fake.tick(STATE, [uid])[uid]
    assert time.perf_counter() - start < contained_within(fake)
    assert result.status == "error" and result.error == "protocol", result
    assert fake.faults[-1].unit_id == uid and fake.is_disabled(uid)
    assert fake.restarts == restarts  # a new worker only when the sandbox is used again
    out = fake.tick(STATE, ["healthy", "counter"])
    assert fake.restarts == restarts + 1
    _healthy_ok(out["healthy"])
    assert out["counter"].ok


def test_a_malformed_entry_blames_only_its_unit(fake: Sandbox) -> None:
    fake.load("evil.bad_entry", "trigger", "def trigger(state, memory):\n    return False\n")
    n = fake.memory("counter").get("n", 0)
    out = fake.tick(STATE, ["healthy", "evil.bad_entry", "counter"])
    assert out["evil.bad_entry"].error == "protocol", out["evil.bad_entry"]
    assert fake.faults[-1].unit_id == "evil.bad_entry"
    _healthy_ok(out["healthy"])
    assert out["counter"].ok and fake.memory("counter")["n"] == n + 1


# -- the tick budget ------------------------------------------------------------------------

SLOW = """
def trigger(state, memory):
    x = 0
    for i in range({n}):
        x += i
    return False
"""


def _iterations_for(box: Sandbox, seconds: float) -> int:
    """Loop iterations one call of SLOW needs to take ``seconds`` of CPU time in this worker.

    The cost of one iteration is the slope between a short and a long call (a call's fixed cost
    drops out), the median of three pairs: CPU time per iteration still varies with what shares the
    core (another hyperthread), so tests built on this leave a factor of about 1.5 either way."""
    small, large = 100_000, 600_000
    box.load("calibrate.s", "trigger", SLOW.format(n=small))
    box.load("calibrate.l", "trigger", SLOW.format(n=large))
    box.tick(STATE, ["calibrate.s", "calibrate.l"])  # first calls: setup, not measured
    per = []
    for _ in range(3):
        before = box.unit_times()
        out = box.tick(STATE, ["calibrate.s", "calibrate.l"])
        assert out["calibrate.s"].ok and out["calibrate.l"].ok, out
        after = box.unit_times()
        spent = {u: after[u] - before[u] for u in ("calibrate.s", "calibrate.l")}
        per.append(max(1e-12, (spent["calibrate.l"] - spent["calibrate.s"]) / (large - small)))
    box.unload("calibrate.s")
    box.unload("calibrate.l")
    return max(1000, int(seconds / sorted(per)[1]))


def test_slow_conditions_are_disabled_by_the_tick_budget(world: World) -> None:
    """Three conditions of ~0.06 s a call each (within every per-call budget, as with the
    0.25 s call budget of real runs): each exceeds the sustained share of the default 0.5 s tick
    budget, so they are disabled after a few ticks instead of slowing the whole run."""
    with Sandbox(world, call_budget_s=0.25) as box:
        assert box.tick_budget_s == 0.5
        n = _iterations_for(box, 0.07)
        slow = [f"slow.{i}" for i in range(3)]
        for uid in slow:
            box.load(uid, "trigger", SLOW.format(n=n))
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        ticks = 0
        while not all(box.is_disabled(u) for u in slow) and ticks < 60:
            out = box.tick(STATE, ["healthy", *slow])
            _healthy_ok(out["healthy"])
            ticks += 1
        assert all(box.is_disabled(u) for u in slow), box.unit_times()
        budget = [f for f in box.faults if f.error == "budget"]
        assert {f.unit_id for f in budget} == set(slow)
        assert all("time" in f.reason for f in budget)
        assert ticks <= 40, ticks  # a few ticks (each bounded by its deadline), not 60
        times = box.unit_times()
        assert set(times) >= {*slow, "healthy"}
        assert all(times[u] > 0.3 for u in slow) and times["healthy"] < 0.1 * SLACK
        for _ in range(5):  # the run goes on at full speed
            _healthy_ok(box.tick(STATE, ["healthy", *slow])["healthy"])
        assert box.unit_times()["healthy"] < 0.1 * SLACK


def test_a_tick_over_its_budget_is_cut_short(world: World) -> None:
    """With a 0.1 s tick budget, the first slow unit runs and later ones are stopped at their
    share (error "budget"); the first is disabled within a few ticks for exceeding its share.
    A unit's first call has the setup budget instead: the first tick is not cut. The slow units
    spin on the CPU clock itself (past the gate, for the clock), 55 ms a call whatever the
    machine: no calibration to miss."""
    spin = REAL_BUILTINS + textwrap.dedent("""
        clock = imp('time').process_time
        t = clock()
        while clock() - t < 0.055:
            pass
        return False
    """)
    with Sandbox(world, call_budget_s=0.25, tick_budget_s=0.1) as box:
        slow = [f"slow.{i}" for i in range(3)]
        for uid in slow:
            box.load(uid, "trigger", _fn("trigger", spin), unsafe_skip_gate_for_tests=True)
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        setup = box.tick(STATE, [*slow, "healthy"])
        assert all(setup[u].ok for u in slow), setup
        start = time.perf_counter()
        first = box.tick(STATE, [*slow, "healthy"])
        assert time.perf_counter() - start < (0.1 * 2.5 + 0.1) * SLACK
        # slow.0 may use the whole 0.1 s; slow.1 the 45 ms left; slow.2 its 25 ms share
        assert first["slow.0"].ok
        assert first["slow.1"].error == "budget" and first["slow.2"].error == "budget"
        assert "time budget of one tick" in first["slow.1"].message
        _healthy_ok(first["healthy"])
        for _ in range(4):
            out = box.tick(STATE, [*slow, "healthy"])
            _healthy_ok(out["healthy"])
        assert all(box.is_disabled(u) for u in slow)
        assert {f.unit_id for f in box.faults if f.error == "budget"} == set(slow)


# -- command caps -----------------------------------------------------------------------------

LOOP_PATH = """
def execute(state, lib, memory):
    pts = [(5 + 2 * math.cos(i * 0.002), 4 + 2 * math.sin(i * 0.002)) for i in range({n})]
    return {{1: lib.commands.follow_path(pts, loop=True, tolerance={tol})}}
"""


@pytest.mark.parametrize(
    ("n", "tol", "message"),
    [
        (3000, "1e300", "3000 waypoints"),
        (3000, "0.05", "3000 waypoints"),
        (100, "1e300", "tolerance"),
        (100, "5.5", "tolerance"),
    ],
)
def test_commands_beyond_the_caps_are_rejected(sb: Sandbox, n: int, tol: str, message: str) -> None:
    uid = f"cap.{n}.{tol}"
    sb.load(uid, "execute", LOOP_PATH.format(n=n, tol=tol), robot_ids=[1])
    start = time.perf_counter()
    out = sb.tick(STATE, ["healthy", uid])
    assert time.perf_counter() - start < 1.0 * SLACK
    assert out[uid].error == "bad_return" and message in out[uid].message, out[uid].message
    assert sb.faults[-1].unit_id == uid and sb.is_disabled(uid)
    _healthy_ok(out["healthy"])


def test_commands_within_the_caps_pass(sb: Sandbox) -> None:
    sb.load("cap.ok", "execute", LOOP_PATH.format(n=MAX_WAYPOINTS, tol=MAX_TOLERANCE_M),
            robot_ids=[1])  # fmt: skip
    value = sb.tick(STATE, ["cap.ok"])["cap.ok"].value[1]
    assert isinstance(value, FollowPath) and len(value.waypoints) == MAX_WAYPOINTS


def test_a_plain_dict_path_beyond_the_cap_is_refused_before_validation(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The count is checked before the costly part (validation), which is made to fail here:
    no clock needed."""
    waypoints = [{"x": 1.0, "y": 2.0}] * 100_000

    def costly(*_: Any) -> Any:
        pytest.fail("the path was scanned or validated before its length was checked")

    with monkeypatch.context() as patch:
        patch.setattr(results, "COMMAND_ADAPTER", SimpleNamespace(validate_python=costly))
        with pytest.raises(ResultError, match="100000 waypoints"):
            check_commands([[0, {"type": "follow_path", "waypoints": waypoints}]], frozenset({0}))
    go = {"type": "go_to", "x": 1.0, "y": 2.0, "tolerance": 6.0}
    with pytest.raises(ResultError, match="tolerance"):
        check_commands([[0, go]], frozenset({0}))
    # just over the cap: the message shows enough digits to see why
    go["tolerance"] = MAX_TOLERANCE_M + 1e-6
    with pytest.raises(ResultError, match=rf"tolerance of {MAX_TOLERANCE_M + 1e-6!r} m"):
        check_commands([[0, go]], frozenset({0}))


# -- host-side checks on their own ------------------------------------------------------------


def test_decode_raises_only_decode_errors() -> None:
    for text in [b"1" * 5001, b"[" * 100_000, b'"\\ud800"', b"NaN", b"1e999", b'{"a":1}{',
                 b"\xff\xfe", b"", b"-" * 10]:  # fmt: skip
        with pytest.raises(DecodeError):
            decode(text)
    assert clean_text(chr(0xD800) + "a") == "\\ud800a" and clean_text("ok") == "ok"


@pytest.mark.parametrize(
    "reply",
    [
        None,
        5,
        [],
        {"results": []},
        {"results": 5, "times": []},
        {"results": [], "times": []},
        {"results": [{"ok": True}], "times": [None]},
        {"results": [{"ok": True}], "times": [True]},
        {"results": [{"ok": True, "x": 1}], "times": [0.0]},
        {"results": [{"error": "E", "message": "m", "line": "3", "traceback": ""}], "times": [0]},
        {"results": [{"error": "", "message": "m", "line": 3, "traceback": ""}], "times": [0]},
        {
            "results": [{"error": "E" * 101, "message": "", "line": None, "traceback": ""}],
            "times": [0],
        },
        {"results": [{"error": "E", "message": "", "traceback": "", "x": None}], "times": [0]},
        {"results": [{"ok": True}], "times": [0.0], "extra": 1},
    ],
)
def test_tick_reply_shapes(reply: Any) -> None:
    with pytest.raises(ChannelError):
        check_tick_reply(reply, 1)


def test_tick_and_load_reply_shapes_accepted() -> None:
    entries, times = check_tick_reply(
        {"results": [{"ok": True}, {"error": "E", "message": "m", "line": None, "traceback": ""}],
         "times": [1e-5, -1.0]}, 2)  # fmt: skip
    assert len(entries) == 2 and times == [1e-5, 0.0]
    assert check_load_reply({"ok": True}) == []
    assert check_load_reply({"error": {"error": "gate", "message": "no"}}) == [(0, "no")]
    problems = {"error": {"error": "gate", "problems": [{"line": 2, "reason": "r"}]}}
    assert check_load_reply(problems) == [(2, "r")]
    for bad in [{"ok": 1}, {"error": 5}, {"error": {"problems": [{"line": "x", "reason": 1}]}},
                {"error": {"problems": []}}, {"error": {}}]:  # fmt: skip
        with pytest.raises(ChannelError):
            check_load_reply(bad)


def test_unit_times_of_a_plain_run(sb: Sandbox) -> None:
    before = sb.unit_times().get("healthy", 0.0)
    for _ in range(10):
        sb.tick(STATE, ["healthy"])
    times = sb.unit_times()
    assert 0.0 < times["healthy"] - before < 0.5 * SLACK
    assert all(isinstance(v, float) and v >= 0.0 for v in times.values())


def test_nothing_is_left_running(world: World) -> None:
    """A sandbox whose worker was killed for garbage and restarted closes cleanly."""
    box = Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.3)
    body = REAL_BUILTINS + "os.write(local('out_fd'), b'garbage\\n')\nwhile True:\n    pass"
    box.load("forge", "trigger", _fn("trigger", body), unsafe_skip_gate_for_tests=True)
    first = box.pid
    assert box.tick(STATE, ["forge"])["forge"].error == "protocol"
    box.load("calm", "trigger", COUNTER)  # a new worker, for the sandbox is used again
    second = box.pid
    box.close()
    assert first != second and not _alive(first) and not _alive(second)


def _alive(pid: int | None) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_a_run_with_a_hostile_unit_goes_on_and_writes_its_result_and_report(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """End to end: a unit raising a lone surrogate and one returning a huge integer are disabled
    and recorded; the other units finish the mission; result.json and report.html are written."""
    import json
    from pathlib import Path

    from lan2cb.mission import load_mission
    from lan2cb.runtime.plan import Unit, load_plan
    from lan2cb.runtime.runfolder import execute
    from lan2cb.runtime.session import read_session

    folder = Path(__file__).resolve().parent.parent / "examples" / "plans" / "visit_gather_enclose"
    mission = load_mission(folder)
    plan = load_plan(folder / "plan")
    plan.add(Unit("node3.trigger", "trigger",
                  "def trigger(state, memory):\n    raise ValueError(chr(0xD800))\n", 3))  # fmt: skip
    plan.add(Unit("node4.trigger", "trigger",
                  "def trigger(state, memory):\n    memory['n'] = 10 ** 5000\n    return False\n", 4))  # fmt: skip
    outcome, record = execute(mission, plan, tmp_path / "run", gif=False)
    # the two nodes whose units faulted fail (never succeed); the others run to the end
    assert outcome is not None and outcome.stop_reason == "tree_done"
    assert record["fault_decided"] is True and record["mission_finished"] is False
    events = list(read_session(tmp_path / "run" / "session.jsonl"))
    faults = [e for e in events if e["event"] == "fault"]
    assert {f["unit"] for f in faults} == {"node3.trigger", "node4.trigger"}
    assert {e["node"] for e in events if e["event"] == "node_failed"} == {3, 4}
    assert {e["node"] for e in events if e["event"] == "finish"} == {2}
    result = json.loads((tmp_path / "run" / "result.json").read_text())
    assert result["faults"] == 2 and result["final_statuses"]["3"] == "Failure"
    assert (tmp_path / "run" / "report.html").is_file()


# -- memory survives a worker the others did not kill -----------------------------------------

COUNT_EXECUTE = """
def execute(state, lib, memory):
    memory["ticks"] = memory.get("ticks", 0) + 1
    memory["seen"] = memory.get("seen", []) + [state.time]
    return {}
"""
COUNT_FINISHED = """
def finished(state, memory):
    memory["checked"] = memory.get("checked", 0) + 1
    return False
"""
COUNT_MISSION = """
def mission_finished(state, memory):
    memory["ticks"] = memory.get("ticks", 0) + 1
    return False
"""
KILLERS = {
    # a C-level loop the soft budget cannot interrupt: killed at the hard deadline
    "hang": "    any(iter(int, 1))\n",
    # hashing a very deep tuple recurses in C until the worker's stack overflows
    "deep_hash": "    t = ()\n    for i in range(300000):\n        t = (t,)\n    s = {t}\n",
    # orjson cannot allocate the memory's JSON under the worker's memory limit
    "memory_json": "    n = 2000 * 1000\n    memory['x'] = ['x' * 500] * n\n",
}


@pytest.mark.parametrize("how", sorted(KILLERS))
def test_memory_survives_a_worker_another_unit_killed(world: World, how: str) -> None:
    """A unit that kills the worker (a C hang, a crash, an allocation failure) costs itself
    only: every other unit resumes with its memory as of its last call."""
    body = textwrap.indent(KILLERS[how], "    ")
    killer = f"def trigger(state, memory):\n    if state.time >= 2:\n{body}    return False\n"
    with Sandbox(world, call_budget_s=0.25) as box:
        box.load("node1.execute", "execute", COUNT_EXECUTE, robot_ids=[0], memory_group="node1")
        box.load("node1.finished", "finished", COUNT_FINISHED, memory_group="node1")
        box.load("node2.trigger", "trigger", killer, memory_group="node2")
        box.load("mission", "mission_finished", COUNT_MISSION)
        calls = ["node1.execute", "node2.trigger", "node1.finished", "mission"]
        for t in range(5):
            out = box.tick({**STATE, "time": float(t)}, calls)
            assert out["node1.execute"].ok and out["mission"].ok, out
        assert box.restarts >= 1, "the killer did not kill the worker"
        assert box.is_disabled("node2.trigger")
        assert [f.unit_id for f in box.faults] == ["node2.trigger"]
        assert box.memory("node1.execute") == {
            "ticks": 5, "seen": [0.0, 1.0, 2.0, 3.0, 4.0], "checked": 5,
        }  # fmt: skip
        assert box.memory("mission") == {"ticks": 5}


BIG_MEMORY = """
def trigger(state, memory):
    memory["x"] = "a" * 990000 + str(state.time)
    return False
"""


def test_a_tick_over_the_reply_size_blames_only_the_units_over_their_share(world: World) -> None:
    """70 units each store 990 KB (within a unit's 1 MB cap): the tick's reply would pass the
    64 MiB a reply may hold. The units over their fair share of it are refused; the honest units
    and the mission unit of the same tick are not blamed."""
    with Sandbox(world, call_budget_s=0.25) as box:
        big = [f"big{i}.trigger" for i in range(70)]
        for uid in big:
            box.load(uid, "trigger", BIG_MEMORY)
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        box.load("mission", "mission_finished", COUNT_MISSION)
        calls = ["healthy", *big, "mission"]
        out = box.tick(STATE, calls)
        assert box.restarts == 0
        _healthy_ok(out["healthy"])
        assert out["mission"].ok
        refused = [u for u in big if not out[u].ok]
        assert refused == big
        assert all(out[u].error == "bad_return" and "share" in out[u].message for u in big)
        assert not box.is_disabled("healthy") and not box.is_disabled("mission")
        assert box.memory("mission") == {"ticks": 1}
        out = box.tick(STATE, calls)
        _healthy_ok(out["healthy"])
        assert out["mission"].ok and box.memory("mission") == {"ticks": 2}


# -- restarts are bounded per tick and per run ------------------------------------------------

C_HANG = "def trigger(state, memory):\n    if state.time >= 1:\n        any(iter(int, 1))\n    return False\n"


def test_restarts_per_tick_are_bounded_and_the_rest_is_skipped(world: World) -> None:
    """Six units hang in C on the same tick: three kill the worker and are disabled, the
    others are not run that tick ("skipped", no fault) and run the next."""
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.3) as box:
        hang = [f"hang{i}" for i in range(6)]
        for uid in hang:
            box.load(uid, "trigger", C_HANG)
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        calls = [*hang, "healthy"]
        box.tick({**STATE, "time": 0.0}, calls)  # first calls: nothing hangs yet
        out = box.tick({**STATE, "time": 1.0}, calls)
        assert [out[u].status for u in calls] == ["error"] * 3 + ["skipped"] * 4
        assert all(out[u].error == "Timeout" for u in hang[:3])
        assert "restarted 3 times" in out["healthy"].message
        assert [f.unit_id for f in box.faults] == hang[:3]
        out = box.tick({**STATE, "time": 1.0}, calls)
        assert [out[u].status for u in calls] == ["disabled"] * 3 + ["error"] * 3 + ["skipped"]
        out = box.tick({**STATE, "time": 1.0}, calls)
        _healthy_ok(out["healthy"])
        assert box.restarts == 12  # each named by the board, then tried alone: two kills each


def test_a_wall_clock_limit_or_a_stop_ends_the_restarts_of_a_tick(world: World) -> None:
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.3) as box:
        for i in range(3):
            box.load(f"hang{i}", "trigger", C_HANG)
        calls = ["hang0", "hang1", "hang2"]
        box.tick({**STATE, "time": 0.0}, calls)
        past = time.monotonic()
        out = box.tick({**STATE, "time": 1.0}, calls, until=past)
        assert [out[u].status for u in calls] == ["error", "skipped", "skipped"]
        assert "wall-clock limit" in out["hang1"].message
        assert box.restarts == 0  # the killed worker is replaced only when the box is used again
        # a stop signal ends the call in progress at once, and nobody is blamed for it
        out = box.tick({**STATE, "time": 1.0}, calls, stop=lambda: True)
        assert [out[u].status for u in calls] == ["disabled", "skipped", "skipped"]
        assert "stop signal" in out["hang1"].message
        assert [f.unit_id for f in box.faults] == ["hang0"]
        assert box.memory("hang1") == {}  # the host's copy: no new worker for it
        assert box.restarts == 1
        out = box.tick({**STATE, "time": 0.0}, calls)
        assert out["hang1"].ok and out["hang2"].ok
        assert box.restarts == 2


def test_a_run_gives_up_after_too_many_restarts(
    world: World, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lan2cb.sandbox import client

    monkeypatch.setattr(client, "MAX_RESTARTS", 2)
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.3) as box:
        for i in range(3):
            box.load(f"hang{i}", "trigger", C_HANG)
        calls = ["hang0", "hang1", "hang2"]
        box.tick({**STATE, "time": 0.0}, calls)
        with pytest.raises(SandboxError, match="restarted more than 2 times"):
            for _ in range(3):
                box.tick({**STATE, "time": 1.0}, calls)


@contextlib.contextmanager
def _forger_between_honest_units(
    world: World, body: str
) -> Iterator[tuple[Sandbox, dict[str, CallResult]]]:
    """A sandbox with a healthy execute, a forger (gate skipped) and a counter, their first calls
    done; yields it and the results of a tick that runs the forger between the two."""
    with Sandbox(world, call_budget_s=0.05, tick_budget_s=0.1, tick_deadline_s=0.3) as box:
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        box.load("forger", "trigger", _fn("trigger", body), unsafe_skip_gate_for_tests=True)
        box.load("counter", "trigger", COUNTER)
        box.tick({**STATE, "time": 0.0}, ["healthy", "counter"])  # first calls done
        yield box, box.tick(STATE, ["healthy", "forger", "counter"])


@pytest.mark.parametrize("named", [0, -1])
def test_a_unit_that_forges_the_board_cannot_shift_the_blame(world: World, named: int) -> None:
    """Past the gate, a unit writes an honest unit's index (or "no call") on the progress board
    and hangs: the board names the honest unit (or nobody), which runs alone without a hang, so
    the units are tried alone and the forger, which hangs alone too, is the one disabled."""
    body = REAL_BUILTINS + textwrap.dedent(f"""
        sig = imp('signal')
        sig.signal(sig.SIGALRM, sig.SIG_IGN)
        cells = local('progress').cells
        cells[1] = {named}
        cells[0] = cells[0] + 1
        while True:
            pass
    """)
    with _forger_between_honest_units(world, body) as (box, out):
        assert out["forger"].error == "Timeout", out["forger"]
        assert [f.unit_id for f in box.faults] == ["forger"]
        assert not box.is_disabled("healthy")
        _healthy_ok(out["healthy"])
        assert out["counter"].ok and box.memory("counter") == {"n": 2}


def test_a_unit_that_forges_the_call_times_cannot_shift_the_blame(world: World) -> None:
    """Past the gate, a unit burns 40 ms a call and writes a huge time in the worker's list for
    the honest unit, so the host's split gives the honest unit nearly all of the tick's CPU time:
    the honest unit, about to be disabled for it, is measured alone and cleared; it is never
    disabled."""
    body = REAL_BUILTINS + textwrap.dedent("""
        clock = imp('time').process_time
        t = clock()
        while clock() - t < 0.04:
            pass
        times = local('times')
        if times:
            times[0] = 1000.0
        return False
    """)
    with Sandbox(world, call_budget_s=0.25, tick_budget_s=0.5) as box:
        box.load("healthy", "execute", HEALTHY, robot_ids=[0])
        box.load("forger", "trigger", _fn("trigger", body), unsafe_skip_gate_for_tests=True)
        for _ in range(40):  # the bank of 0.5 s drains in about 33 ticks at 15 ms over 25 ms
            out = box.tick(STATE, ["healthy", "forger"])
            _healthy_ok(out["healthy"])
        assert not box.is_disabled("healthy"), box.faults
        assert box.unit_times()["healthy"] > 1.0  # the forged split did reach the accounts


def test_a_reply_forged_with_the_real_sequence_number_is_never_believed(world: World) -> None:
    """Past the gate, a unit reads the sequence number of the tick from the worker's memory,
    marks the board idle and writes a whole tick reply of its own (the honest units' results
    too), then returns: the real reply that follows it gives it away before any of it is
    believed, the units are tried alone, and only the forger is disabled."""
    forged = '{"results":[{"ok":true},{"ok":true},{"ok":true}],"times":[0.0,0.0,0.0]}'
    body = REAL_BUILTINS + textwrap.dedent(f"""
        cells = local('progress').cells
        cells[1] = -1
        line = b'{{"seq":' + str(local('seq')).encode() + b',' + {forged[1:]!r}.encode() + b'\\n'
        os.write(local('out_fd'), line)
        return False
    """)
    with _forger_between_honest_units(world, body) as (box, out):
        assert out["forger"].error == "protocol", out["forger"]
        assert [f.unit_id for f in box.faults] == ["forger"]
        _healthy_ok(out["healthy"])
        assert out["counter"].ok and out["counter"].value is False
        assert box.memory("counter") == {"n": 2}


def test_a_stop_ends_the_restart_of_a_worker_between_its_reloads(world: World) -> None:
    """A tick that must first start a new worker (the last one was killed) honours a stop while
    that worker starts and while the units are loaded into it again: the reloads stop, the calls
    are skipped, and nobody is blamed."""
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.3) as box:
        box.load("hang", "trigger", C_HANG)
        for i in range(5):
            box.load(f"calm{i}", "trigger", COUNTER)
        box.tick({**STATE, "time": 0.0}, ["hang"])
        box.tick({**STATE, "time": 1.0}, ["hang"])  # killed: the next tick needs a new worker
        faults = len(box.faults)
        calls = [f"calm{i}" for i in range(5)]
        # false while the new worker starts (no process yet), true once the reloads begin
        out = box.tick({**STATE, "time": 1.0}, calls, stop=lambda: box._proc is not None)
        assert [out[u].status for u in calls] == ["skipped"] * 5, out
        assert not any(box._units[u].loaded for u in calls)  # the reloads stopped at the first
        assert len(box.faults) == faults and not any(box.is_disabled(u) for u in calls)
        out = box.tick({**STATE, "time": 1.0}, calls)
        assert all(out[u].ok for u in calls), out
        assert box.memory("calm0") == {"n": 1}  # (the skipped tick never ran it)
