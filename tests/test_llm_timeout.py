"""The total time limit of one LLM call (``--llm-timeout``): stalled servers, retries, the CLI.

Real time is measured here: a server that trickles bytes or never answers must not hold a call
past its limit, and the provider must work again for the next call. Upper bounds have a 10x margin
(``SLACK``) so that a busy machine does not fail them, and every stall lasts far longer than that;
the retry arithmetic itself is tested on a clock that only the injected sleep moves.
"""

from __future__ import annotations

import json
import math
import random
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fake_openai import FakeOpenAI, fake_openai
from lan2cb.cli import app
from lan2cb.errors import LLMConfigError, LLMError
from lan2cb.llm import Message, OpenAICompatProvider, Request, make_provider
from lan2cb.llm.abortable import WORKER_NAME, CallRunner, DeadlineReached
from lan2cb.llm.retry import DEFAULT_TOTAL_TIMEOUT_S, Backoff

__all__ = ["fake_openai"]  # the fixture, imported explicitly

SECRET = "sk-test-TIMEOUT-456"
DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
SLACK = 10
"""A call must end within ``SLACK`` times its limit (thread start, socket shutdown and a busy
machine), far short of the stall it is cut from."""


def _request() -> Request:
    return Request("tree", (Message("system", "You plan."), Message("user", "Circle the pen.")))


@pytest.fixture
def env(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    for var in ("LAN2CB_MODEL", "LAN2CB_BASE_URL", "LAN2CB_API_KEY", "LAN2CB_PRICES"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    yield


def _provider(fake: FakeOpenAI, **kw: object) -> OpenAICompatProvider:
    kw.setdefault("timeout_s", 120.0)  # the per-attempt timeout alone would not help
    provider = make_provider("openai/gpt-4.1", base_url=fake.base_url, rng=random.Random(3), **kw)
    assert isinstance(provider, OpenAICompatProvider)
    return provider


def _workers_end(within_s: float = 2.0 * SLACK) -> bool:
    """True once no worker thread of an abandoned call is left (waiting up to ``within_s``)."""
    end = time.monotonic() + within_s
    for thread in threading.enumerate():
        if thread.name == WORKER_NAME:
            thread.join(max(end - time.monotonic(), 0.0))
    return not any(t.name == WORKER_NAME and t.is_alive() for t in threading.enumerate())


class FakeClock:
    """A clock that only the injected sleep moves (deterministic retry timing)."""

    def __init__(self) -> None:
        self.now = 100.0
        self.sleeps: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now += seconds


def test_trickling_server_defeats_the_per_attempt_timeout_alone(
    env: None, fake_openai: FakeOpenAI
) -> None:
    """Why the total limit is needed: a byte every 0.1 s keeps a 0.5 s read timeout alive."""
    fake_openai.add_fault("trickle", seconds=2.0, interval=0.1, text="patience")
    provider = _provider(fake_openai, timeout_s=0.5, total_timeout_s=None)
    t0 = time.monotonic()
    assert provider.complete(_request()).text == "patience"
    assert time.monotonic() - t0 >= 1.9


@pytest.mark.parametrize("warm", [False, True], ids=["new-connection", "reused-connection"])
@pytest.mark.parametrize("fault", ["trickle", "silent"])
def test_stalled_server_ends_the_call_at_the_limit(
    env: None, fake_openai: FakeOpenAI, fault: str, warm: bool
) -> None:
    provider = _provider(fake_openai, total_timeout_s=1.5)
    if warm:  # the stalled request then reuses the kept-alive connection
        fake_openai.add_reply(text="warm-up")
        assert provider.complete(_request()).text == "warm-up"
    # trickle: a byte every 0.2 s, well within the attempt's read timeout (1.5 s)
    fake_openai.add_fault(fault, seconds=30.0, interval=0.2)
    t0 = time.monotonic()
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    elapsed = time.monotonic() - t0
    assert 1.4 <= elapsed < 1.5 * SLACK, elapsed  # the stall lasts 30 s
    message = str(info.value)
    assert message == "openai/gpt-4.1: no complete reply within 1.5 s (--llm-timeout; 1 attempt)"
    assert "\n" not in message and info.value.stage == "tree"
    assert type(info.value) is LLMError  # not a config error
    # its sockets are shut down and its client closed: the worker ends too
    assert _workers_end(within_s=1.0 * SLACK), "the abandoned call's worker is still running"
    fake_openai.add_reply(text="after the stall")
    t1 = time.monotonic()
    assert provider.complete(_request()).text == "after the stall"
    assert time.monotonic() - t1 < 1.0 * SLACK


def test_a_long_trickle_is_cut_even_with_retries_left(env: None, fake_openai: FakeOpenAI) -> None:
    for _ in range(3):
        fake_openai.add_fault("trickle", seconds=60.0, interval=0.05)
    provider = _provider(fake_openai, total_timeout_s=1.0, max_retries=4)
    t0 = time.monotonic()
    with pytest.raises(LLMError, match=r"within 1 s \(--llm-timeout; 1 attempt\)$"):
        provider.complete(_request())
    assert time.monotonic() - t0 < 1.0 * SLACK  # the trickle lasts 60 s
    assert len(fake_openai.requests) == 1  # no new attempt after the deadline


def test_retries_and_waits_never_exceed_the_total(env: None, fake_openai: FakeOpenAI) -> None:
    """On a clock that only the waits move (the attempts take no time on it): the retries stop
    before the waits pass the total. Deterministic; the real-time cut of a running attempt is
    tested with the stalled servers above."""
    for _ in range(30):
        fake_openai.add_error(500, "busy")
    clock = FakeClock()
    provider = _provider(
        fake_openai,
        total_timeout_s=1.5,
        max_retries=30,
        backoff=Backoff(base_s=0.4, cap_s=0.4, jitter=0.0),
        sleep=clock.sleep,
    )
    provider._clock = clock  # the latency and deadline clock
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    assert clock.now - 100.0 <= 1.5
    attempts = len(fake_openai.requests)
    # at t = 0, 0.4, 0.8 and 1.2; then 0.3 s is left, less than the next 0.4 s wait
    assert attempts == len(clock.sleeps) + 1 == 4
    assert sum(clock.sleeps) < 1.5
    assert str(info.value) == (
        f"openai/gpt-4.1: no complete reply within 1.5 s (--llm-timeout; {attempts} attempts); "
        "last error: HTTP 500: busy"
    )
    assert info.value.status == 500


def test_waits_are_planned_on_the_time_left(env: None, fake_openai: FakeOpenAI) -> None:
    """Deterministic: a clock moved only by the waits; no attempt starts past the deadline."""
    for _ in range(10):
        fake_openai.add_error(429, "slow down", retry_after="1")
    clock = FakeClock()
    provider = _provider(fake_openai, total_timeout_s=2.5, max_retries=10, sleep=clock.sleep)
    provider._clock = clock  # the latency and deadline clock
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    assert clock.sleeps == [1.0, 1.0]  # at t = 2 only 0.5 s is left: shorter than Retry-After
    assert len(fake_openai.requests) == 3
    assert str(info.value).endswith(
        "(--llm-timeout; 3 attempts); last error: HTTP 429: slow down "
        "(the server asked to wait 1 s)"
    )


def test_retry_after_beyond_the_deadline_fails_at_once(env: None, fake_openai: FakeOpenAI) -> None:
    fake_openai.add_error(429, "daily quota used up", retry_after="3600")
    fake_openai.add_reply(text="never asked for")
    waits: list[float] = []
    provider = _provider(fake_openai, total_timeout_s=5.0, sleep=waits.append)
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    assert waits == []  # at once: neither the capped 60 s nor a wait cut to the 5 s left
    assert str(info.value) == (
        "openai/gpt-4.1: no complete reply within 5 s (--llm-timeout; 1 attempt); "
        "last error: HTTP 429: daily quota used up (the server asked to wait 3600 s)"
    )
    assert info.value.status == 429 and len(fake_openai.requests) == 1


def test_attempt_timeout_is_cut_to_the_time_left(env: None, fake_openai: FakeOpenAI) -> None:
    fake_openai.add_reply(text="a")
    fake_openai.add_reply(text="b")
    _provider(fake_openai, total_timeout_s=2.0).complete(_request())
    _provider(fake_openai, timeout_s=0.75, total_timeout_s=60.0).complete(_request())
    sent = [float(r.headers["x-stainless-read-timeout"]) for r in fake_openai.requests]
    assert 1.5 < sent[0] <= 2.0  # min(120 per attempt, ~2 s left)
    assert sent[1] == 0.75  # min(0.75 per attempt, ~60 s left)


def test_default_limit_and_its_validation(env: None, fake_openai: FakeOpenAI) -> None:
    assert DEFAULT_TOTAL_TIMEOUT_S == 300.0
    assert _provider(fake_openai).total_timeout_s == DEFAULT_TOTAL_TIMEOUT_S
    assert _provider(fake_openai, total_timeout_s=math.inf).total_timeout_s is None
    assert _provider(fake_openai, total_timeout_s=None).total_timeout_s is None
    for bad in (0, -1.0, math.nan):
        with pytest.raises(LLMConfigError, match="must be > 0"):
            _provider(fake_openai, total_timeout_s=bad)


def test_manual_provider_keeps_its_own_waiting(tmp_path: Path) -> None:
    provider = make_provider("manual", manual_dir=tmp_path, total_timeout_s=1.0)
    assert provider.model == "manual"
    assert getattr(provider, "timeout_s", "missing") is None  # waits for the person, no limit


def test_call_runner_returns_raises_and_abandons() -> None:
    runner = CallRunner()
    assert runner.run(lambda: 42, 1.0) == 42
    assert runner.run(lambda: threading.current_thread(), math.inf) is threading.current_thread()

    def boom() -> None:
        raise ValueError("bad body")

    with pytest.raises(ValueError, match="bad body"):
        runner.run(boom, 1.0)
    release = threading.Event()
    abandoned: list[bool] = []
    t0 = time.monotonic()
    with pytest.raises(DeadlineReached):
        runner.run(lambda: release.wait(10), 0.3, on_abandon=lambda: abandoned.append(True))
    assert 0.25 <= time.monotonic() - t0 < 0.3 * SLACK  # the call would wait 10 s
    assert abandoned == [True]
    release.set()
    assert _workers_end()


# --- the command line -------------------------------------------------------------------------


def test_run_with_a_silent_server_stops_with_the_reason(
    env: None, fake_openai: FakeOpenAI, tmp_path: Path
) -> None:
    for _ in range(3):
        fake_openai.add_fault("silent", seconds=60.0)
    out = tmp_path / "run"
    mission = DATASET / "A01_visit_gather_enclose"
    t0 = time.monotonic()
    result = CliRunner().invoke(
        app,
        [
            "run", str(mission), "--model", "openai/gpt-4.1", "--base-url", fake_openai.base_url,
            "--llm-timeout", "2", "--out", str(out), "--no-gif",
        ],
    )  # fmt: skip
    elapsed = time.monotonic() - t0
    assert result.exit_code == 1, result.output
    reason = "openai/gpt-4.1: no complete reply within 2 s (--llm-timeout; 1 attempt)"
    assert reason in result.output
    record = json.loads((out / "result.json").read_text(encoding="utf-8"))
    assert record["stop_reason"] == "llm_error"
    assert reason in record["message"]
    assert SECRET not in result.output and SECRET not in json.dumps(record)
    assert len(fake_openai.requests) == 1
    # the limit x SLACK plus the run's own setup (a few seconds), not the 60 s stall
    assert elapsed < 2.0 * SLACK + 15.0


@pytest.mark.parametrize("command", ["run", "bench"])
@pytest.mark.parametrize("value", ["0", "-3", "nan"])
def test_llm_timeout_must_be_positive(env: None, tmp_path: Path, command: str, value: str) -> None:
    target = str(DATASET / "A01_visit_gather_enclose") if command == "run" else str(DATASET)
    result = CliRunner().invoke(
        app,
        [command, target, "--model", "openai/gpt-4.1", "--llm-timeout", value,
         "--out", str(tmp_path / "o")],
    )  # fmt: skip
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: --llm-timeout must be more than 0")
    assert not (tmp_path / "o").exists()


def test_bench_passes_the_limit_to_each_run(
    env: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lan2cb import llm
    from lan2cb.bench.runner import Config, discover, plan_jobs, run_job

    seen: list[dict] = []

    def fake_make_provider(model: str, **kw: object) -> None:
        seen.append({"model": model, **kw})
        raise LLMConfigError("stop here")

    monkeypatch.setattr(llm, "make_provider", fake_make_provider)
    missions = discover(DATASET)[:1]
    [job] = plan_jobs(missions, [Config("openai/gpt-4.1", True)], 1, tmp_path, llm_timeout=7.5)
    assert job.llm_timeout == 7.5
    with pytest.raises(LLMConfigError):
        run_job(job)
    assert seen == [
        {"model": "openai/gpt-4.1", "base_url": None, "api_key_env": None, "total_timeout_s": 7.5}
    ]
    [default] = plan_jobs(missions, [Config("openai/gpt-4.1", True)], 1, tmp_path)
    assert default.llm_timeout is None


def test_cli_default_is_the_providers() -> None:
    import typer.main

    group = typer.main.get_command(app)
    for name in ("run", "bench"):
        command = group.commands[name]  # type: ignore[attr-defined]
        [param] = [p for p in command.params if p.name == "llm_timeout"]
        assert param.default == DEFAULT_TOTAL_TIMEOUT_S
        assert param.opts == ["--llm-timeout"]
