"""Time budgets count the worker's CPU time, read by the host: a busy machine slows units down but
does not fault them; a unit's first call has the setup budget; a call that waits instead of
computing is stopped by the wall-clock backstop.

The busy machine is real: two busy-loop processes per core run beside the sandbox while these
tests tick (:func:`busy_loops`)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator

import pytest
from tests.conftest import HEALTHY_UNIT, SANDBOX_STATE
from tests.test_sandbox_channel import REAL_BUILTINS, SLACK, _fn

from lan2cb.sandbox import Sandbox
from lan2cb.sandbox.process import CpuClock
from lan2cb.sandbox.protocol import WALL_BACKSTOP
from lan2cb.world import World

STATE = SANDBOX_STATE

WORK = """
def trigger(state, memory):
    x = 0
    for j in range({n} // 10_000 + 1):
        for i in range(10_000):
            x += i
    return False
"""
"""A condition that does about ``n`` loop iterations of honest work on every call."""

SETUP_ONCE = """
def execute(state, lib, memory):
    if "done" not in memory:
        x = 0
        for j in range({n} // 10_000 + 1):
            for i in range(10_000):
                x += i
        memory["done"] = True
    return {{{rid}: lib.commands.hold()}}
"""
"""An execute unit for robot ``rid`` whose first call does ``n`` iterations (its setup) and later
calls nothing."""


@contextlib.contextmanager
def busy_loops() -> Iterator[int]:
    """Two busy-loop processes per core beside the block; yields their number."""
    n = 2 * (os.cpu_count() or 1)
    loops = [
        subprocess.Popen([sys.executable, "-c", "while True: pass"], stdin=subprocess.DEVNULL)
        for _ in range(n)
    ]
    try:
        time.sleep(0.2)  # let them take the cores
        yield n
    finally:
        for proc in loops:
            proc.kill()
        for proc in loops:
            proc.wait()


def _iterations(seconds: float) -> int:
    """Loop iterations of WORK that take ``seconds`` of CPU time, measured in this process (the
    worker runs the same interpreter)."""
    n = 200_000
    best = float("inf")
    for _ in range(3):
        t = time.process_time()
        x = 0
        for i in range(n):
            x += i
        best = min(best, time.process_time() - t)
    return max(1000, int(seconds * n / best))


def test_the_cpu_clock_counts_computing_not_waiting() -> None:
    """The host's reading of another process: a sleeping child uses next to no CPU time, a
    computing one about the CPU time it computed."""
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    computer = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent("""
            import sys, time
            t = time.process_time()
            while time.process_time() - t < 0.5:
                pass
            print(time.process_time(), flush=True)
            time.sleep(30)
        """)],
        stdout=subprocess.PIPE,
        text=True,
    )  # fmt: skip
    try:
        clocks = CpuClock(sleeper.pid), CpuClock(computer.pid)
        assert all(c.kind in ("schedstat", "stat") for c in clocks), [c.kind for c in clocks]
        own = float(computer.stdout.readline())  # type: ignore[union-attr]
        assert clocks[1].read() == pytest.approx(own, abs=0.05)
        assert clocks[0].read() < 0.4  # its start-up only: no CPU while it sleeps
    finally:
        for proc in (sleeper, computer):
            proc.kill()
            proc.wait()
    gone = clocks[1].read()
    assert gone >= own - 0.05  # the last value once the process is gone


def test_a_busy_machine_does_not_fault_an_honest_unit(world: World) -> None:
    """Trial runs and first ticks of half the call budget in CPU time, beside two busy loops
    per core: on the wall clock each takes longer than its budget, which used to send valid
    units to repair and disable honest ones; in CPU time nothing is over."""
    with Sandbox(world, call_budget_s=1.0, tick_budget_s=2.0) as box, busy_loops():
        # calibrated beside the busy loops: CPU time per iteration grows when a loop shares the
        # core's other hyperthread, and the units run in those conditions
        n = _iterations(0.5)
        box.load("healthy", "execute", HEALTHY_UNIT, robot_ids=[0])
        start = time.perf_counter()
        for i in (1, 2):
            box.load(f"setup.{i}", "execute", SETUP_ONCE.format(n=n, rid=i), robot_ids=[i])
            trial = box.dry_run(f"setup.{i}", STATE)
            assert trial.ok, trial
        calls = ["setup.1", "setup.2", "healthy"]
        for _ in range(5):
            out = box.tick(STATE, calls)
            assert all(r.ok for r in out.values()), out
        wall = time.perf_counter() - start
        assert box.faults == []
        assert wall > 1.5 * sum(box.unit_times().values()), wall  # the machine was busy


def test_a_units_first_call_has_the_setup_budget(world: World) -> None:
    """Its trial run and its first tick may use the setup budget; later calls keep the call
    budget (a unit doing that much work on every call is stopped from its second tick on)."""
    n = _iterations(0.3)
    with Sandbox(world, call_budget_s=0.05, setup_budget_s=2.0) as box:
        box.load("setup", "execute", SETUP_ONCE.format(n=n, rid=0), robot_ids=[0])
        assert box.dry_run("setup", STATE).ok
        for _ in range(3):
            assert box.tick(STATE, ["setup"])["setup"].ok
        box.load("heavy", "trigger", WORK.format(n=n))
        assert box.dry_run("heavy", STATE).ok
        assert box.tick(STATE, ["heavy"])["heavy"].ok
        second = box.tick(STATE, ["heavy"])["heavy"]
        assert second.error == "Timeout", second
        assert "0.05 s of CPU time" in second.message and "one call" in second.message
        assert box.faults[-1].unit_id == "heavy" and box.is_disabled("heavy")
        assert not box.is_disabled("setup")


def test_a_first_call_over_the_setup_budget_is_stopped(world: World) -> None:
    with Sandbox(world, call_budget_s=0.05, setup_budget_s=0.2) as box:
        box.load("spin", "trigger", "def trigger(state, memory):\n    while True:\n        pass\n")
        trial = box.dry_run("spin", STATE)
        assert trial.error == "Timeout"
        assert "0.2 s of CPU time" in trial.message and "first call" in trial.message
        assert not box.is_disabled("spin")  # a trial never disables
        assert box.tick(STATE, ["spin"])["spin"].error == "Timeout"
        assert box.is_disabled("spin")


def test_the_setup_budget_is_at_least_the_call_budget(world: World) -> None:
    from lan2cb.sandbox import SandboxError

    with pytest.raises(SandboxError, match="setup budget"):
        Sandbox(world, call_budget_s=0.25, setup_budget_s=0.1)


def test_a_call_that_waits_is_stopped_by_the_wall_clock_backstop(world: World) -> None:
    """A call that sleeps uses no CPU time: the worker's soft budget stops it once it has lasted
    WALL_BACKSTOP times its budget on the wall clock, and says so."""
    body = REAL_BUILTINS + "imp('time').sleep(60)\nreturn False\n"
    with Sandbox(world, call_budget_s=0.05) as box:
        box.load("sleep", "trigger", _fn("trigger", body), unsafe_skip_gate_for_tests=True)
        start = time.perf_counter()
        result = box.tick(STATE, ["sleep"])["sleep"]
        elapsed = time.perf_counter() - start
        assert result.error == "Timeout" and "wall-clock" in result.message, result
        assert WALL_BACKSTOP * 0.05 * 0.9 <= elapsed < SLACK * WALL_BACKSTOP * 0.05 + 5.0
        assert box.restarts == 0  # the soft budget did it; the worker lives on


def test_a_hang_in_c_is_killed_at_the_cpu_deadline_on_a_busy_machine(world: World) -> None:
    """A C-level loop the soft budget cannot interrupt: the host kills the worker once it has
    used the hard deadline's CPU time (later on the wall clock, as the machine is busy), blames
    that unit and the others go on."""
    hang = "def trigger(state, memory):\n    return any(iter(int, 1))\n"
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=0.5) as box:
        box.load("healthy", "execute", HEALTHY_UNIT, robot_ids=[0])
        box.load("hang", "trigger", hang)
        start = time.perf_counter()
        with busy_loops():
            out = box.tick(STATE, ["healthy", "hang"])
        elapsed = time.perf_counter() - start
        assert out["hang"].error == "Timeout" and "of CPU time" in out["hang"].message, out
        assert "past the hard deadline" in out["hang"].message
        assert out["healthy"].ok and box.restarts == 2  # named by the board, then tried alone
        assert elapsed < SLACK * WALL_BACKSTOP * box.batch_deadline_s
        # charged the CPU time the killed worker used (read before it was killed), no more
        assert 0.5 <= box.unit_times()["hang"] < 5.0, box.unit_times()
        assert box.tick(STATE, ["healthy"])["healthy"].ok


def test_run_limits_grow_with_the_team_and_reach_the_code_prompt(world: World) -> None:
    """A run's setup budget and memory grow with the team; the code prompt states the numbers of
    the sandbox it was made for."""
    from lan2cb.planner.codegen import CodeGenerator
    from lan2cb.planner.dialogue import Dialogue, PlannerStats
    from lan2cb.prompts import PromptBook
    from lan2cb.sandbox.limits import RunLimits

    small, large = RunLimits.for_team(6), RunLimits.for_team(10_000)
    assert (small.setup_budget_s, small.call_budget_s, small.memory_limit_mb) == (2.0, 0.25, 1024)
    assert large.setup_budget_s == 60.0 and large.memory_limit_mb == 1024 + 1526
    assert large.call_budget_s == small.call_budget_s  # later calls keep the per-step budget
    with Sandbox(world, **RunLimits.for_team(3).sandbox_options()) as box:
        assert box.limits == RunLimits.for_team(3)
        gen = CodeGenerator(Dialogue(None, PromptBook(), PlannerStats()), "m", "w", box)  # type: ignore[arg-type]
    assert "first step) may take 2 s, for setup" in gen.system
    assert "later calls 0.25 s, all units of a step 0.5 s" in gen.system


def test_the_budget_timer_stops_a_call_once_per_period() -> None:
    """A second signal while the first stop is being handled (or pre-empts the disarm) does
    nothing: the stopped call's report is never cut short by it; a call that caught the stop and
    went on is stopped again a period later."""
    import signal

    from lan2cb.sandbox.units import BudgetExceeded, Timer

    previous = signal.getsignal(signal.SIGALRM)
    try:
        timer = Timer(0.05)
        timer.arm(0.0)
        with pytest.raises(BudgetExceeded):
            timer._fire(signal.SIGALRM, None)
        timer._fire(signal.SIGALRM, None)  # the call was just stopped: no second raise
        time.sleep(timer.grace * 1.5)
        with pytest.raises(BudgetExceeded):  # it caught the stop and went on
            timer._fire(signal.SIGALRM, None)
        timer.disarm()
        timer._fire(signal.SIGALRM, None)
    finally:
        signal.signal(signal.SIGALRM, previous)


SPIN_FROM = """
def trigger(state, memory):
    if state.time >= {t}:
        while True:
            pass
    return False
"""


def test_spinning_units_never_cost_an_honest_unit_its_calls(world: World) -> None:
    """Ten units spin in a Python loop on the first tick, and again ten others on a later one;
    an honest unit whose first call does real work, and whose later calls are light, is never
    cut or disabled: each spinner is stopped at its own limit and only the spinners are
    disabled."""
    n = _iterations(0.1)
    with Sandbox(world, call_budget_s=0.05, tick_budget_s=0.1, setup_budget_s=0.4) as box:
        early = [f"early{i}" for i in range(10)]
        late = [f"late{i}" for i in range(10)]
        for uid in early:
            box.load(uid, "trigger", SPIN_FROM.format(t=0.0))
        for uid in late:
            box.load(uid, "trigger", SPIN_FROM.format(t=2.0))
        box.load("honest", "execute", SETUP_ONCE.format(n=n, rid=0), robot_ids=[0])
        calls = [*early, *late, "honest"]
        for t in (0.0, 1.0, 2.0, 3.0, 4.0, 5.0):
            out = box.tick({**STATE, "time": t}, calls)
            assert out["honest"].ok, (t, out["honest"])
        assert {f.unit_id for f in box.faults} == set(early) | set(late)
        assert not box.is_disabled("honest")
