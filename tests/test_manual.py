"""The manual provider: requests as files, replies written by a person (here: a thread)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.errors import LLMConfigError, LLMError
from lan2cb.llm import (
    ManualInterrupted,
    ManualProvider,
    ManualTimeout,
    Message,
    Request,
    ScriptedProvider,
    load_prices,
    make_provider,
    parse_model_spec,
    requests_from_session,
)
from lan2cb.llm import factory as factory_module

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
A01 = DATASET / "A01_visit_gather_enclose"

runner = CliRunner()


def _request(stage: str = "tree", text: str = "Robots 0-2: visit region 1.") -> Request:
    return Request(
        stage,
        (Message("system", "You plan robot teams.\n```python\nx = 1\n```"), Message("user", text)),
        json_schema={"type": "object"},
        schema_name="tree",
        meta={"attempt": 0},
    )


class Answerer(threading.Thread):
    """Watches a manual folder and answers each ``NNN.request.json`` with ``answer(data)``,
    writing the reply under a temporary name and renaming it into place."""

    def __init__(self, folder: Path, answer: Callable[[dict], str]) -> None:
        super().__init__(daemon=True)
        self.folder = folder
        self.answer = answer
        self.stop = threading.Event()
        self.answered: list[dict] = []
        self.error: BaseException | None = None

    def run(self) -> None:
        n = 1
        try:
            while not self.stop.is_set():
                path = self.folder / f"{n:03d}.request.json"
                if not path.is_file():
                    time.sleep(0.02)
                    continue
                data = json.loads(path.read_text(encoding="utf-8"))
                reply = Path(data["reply_file"])
                tmp = reply.with_name(reply.name + ".tmp")
                tmp.write_text(self.answer(data), encoding="utf-8")
                tmp.replace(reply)
                self.answered.append(data)
                n += 1
        except BaseException as exc:  # reported by the test
            self.error = exc

    def __enter__(self) -> Answerer:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        self.join(5)


def test_provider_answers_from_reply_files(tmp_path: Path) -> None:
    folder = tmp_path / "manual"
    lines: list[str] = []
    provider = ManualProvider(folder, timeout_s=20, poll_s=0.02, notify=lines.append)
    with Answerer(folder, lambda d: f'{{"answer": {d["n"]}}}\n') as answerer:
        first = provider.complete(_request())
        second = provider.complete(_request("code", "write the code"))
    assert answerer.error is None
    assert first.text == '{"answer": 1}\n' and second.text == '{"answer": 2}\n'
    assert first.model == provider.model == "manual" and first.stage == "tree"
    assert first.usage.estimated and first.usage.input_tokens > 0 and first.usage.output_tokens > 0
    assert first.finish_reason == "stop" and first.latency_s >= 0
    assert provider.served == 2
    # one line per request, naming the request and the reply file
    assert len(lines) == 2
    assert str(folder / "001.request.md") in lines[0] and str(folder / "001.reply.txt") in lines[0]
    # the request files: JSON with the messages, markdown with stage, reply path, verbatim text
    data = json.loads((folder / "001.request.json").read_text(encoding="utf-8"))
    assert data["stage"] == "tree" and data["n"] == 1
    assert data["messages"][1] == {"role": "user", "content": "Robots 0-2: visit region 1."}
    assert data["meta"] == {"attempt": 0} and data["json_schema"] == {"type": "object"}
    assert data["reply_file"] == str(folder / "001.reply.txt")
    md = (folder / "001.request.md").read_text(encoding="utf-8")
    head = md.splitlines()[:3]
    assert head[0] == "# Request 001: stage `tree`"
    assert head[2] == f"Write the reply to: {folder / '001.reply.txt'}"
    assert "## 1. system" in md and "## 2. user" in md
    assert "You plan robot teams.\n```python\nx = 1\n```\n" in md  # verbatim, fence kept intact
    assert "````text" in md  # a fence longer than the content's
    assert not list(folder.glob("*.tmp"))


def test_empty_and_growing_reply_waits_until_stable(tmp_path: Path) -> None:
    """An empty file is ignored, and a file still growing is not read before it is stable."""
    folder = tmp_path / "manual"
    reply = folder / "001.reply.txt"
    steps = [
        lambda: reply.write_text(""),
        lambda: None,
        lambda: reply.write_text("part one"),
        lambda: reply.write_text("part one, part two"),
    ]
    polls: list[int] = []

    def sleep(_: float) -> None:
        polls.append(1)
        if steps:
            steps.pop(0)()

    provider = ManualProvider(folder, timeout_s=10, sleep=sleep)
    assert provider.complete(_request()).text == "part one, part two"
    assert len(polls) == 5  # 4 steps, then one more poll to see the size unchanged


def test_stale_files_of_an_earlier_run_are_removed(tmp_path: Path) -> None:
    folder = tmp_path / "manual"
    folder.mkdir()
    (folder / "001.reply.txt").write_text("stale answer")
    (folder / "007.request.md").write_text("old request")
    (folder / "notes.txt").write_text("keep me")

    def sleep(_: float) -> None:
        if not (folder / "001.reply.txt").exists():  # written once: rewriting is not stable
            (folder / "001.reply.txt").write_text("fresh answer")

    provider = ManualProvider(folder, timeout_s=10, sleep=sleep)
    assert provider.complete(_request()).text == "fresh answer"
    assert not (folder / "007.request.md").exists() and (folder / "notes.txt").exists()


def test_timeout_raises_an_llm_error(tmp_path: Path) -> None:
    provider = ManualProvider(tmp_path / "m", timeout_s=0.15, poll_s=0.02)
    t0 = time.monotonic()
    with pytest.raises(ManualTimeout, match=r"no reply in .*001\.reply\.txt after 0\.15 s") as info:
        provider.complete(_request())
    assert time.monotonic() - t0 < 5
    assert isinstance(info.value, LLMError) and info.value.stage == "tree"


def test_ctrl_c_while_waiting_raises_and_sticks(tmp_path: Path) -> None:
    def interrupt(_: float) -> None:
        raise KeyboardInterrupt

    lines: list[str] = []
    provider = ManualProvider(tmp_path / "m", sleep=interrupt, notify=lines.append)
    with pytest.raises(ManualInterrupted, match="interrupted"):
        provider.complete(_request())
    assert "interrupted (Ctrl-C) while waiting for request 001" in lines[-1]
    with pytest.raises(ManualInterrupted):  # later requests fail at once, writing nothing
        provider.complete(_request("code"))
    assert not (tmp_path / "m" / "002.request.md").exists()


def test_spec_and_factory(tmp_path: Path) -> None:
    spec = parse_model_spec("manual", base_url="http://ignored:1/v1")
    assert spec.provider == "manual" and spec.label == "manual" and spec.base_url is None
    assert parse_model_spec("manual-7b").provider == "openai"  # only the bare word is manual
    with pytest.raises(LLMConfigError, match="lan2cb run MISSION --model manual"):
        make_provider("manual")
    provider = make_provider("manual", manual_dir=tmp_path / "m", manual_timeout_s=3)
    assert isinstance(provider, ManualProvider) and provider.timeout_s == 3
    with pytest.raises(LLMError):
        ManualProvider(tmp_path, timeout_s=0)


def _reference_answer(reference: Path) -> Callable[[dict], str]:
    """Answers a request with the mission's reference response of the request's stage."""
    scripted = ScriptedProvider(reference)

    def answer(data: dict) -> str:
        messages = tuple(Message(m["role"], m["content"]) for m in data["messages"])
        meta = data.get("meta") or {}  # code is served unit by unit (meta["units"])
        return scripted.complete(Request(data["stage"], messages, meta=meta)).text

    return answer


@pytest.fixture
def bounded(monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI's manual provider waits at most 60 s per reply (the CLI itself waits forever)."""

    def provider(folder: Path, **kw: object) -> ManualProvider:
        kw["timeout_s"] = 60
        return ManualProvider(folder, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(factory_module, "ManualProvider", provider)


def test_cli_run_with_manual_answers(tmp_path: Path, bounded: None) -> None:
    out = tmp_path / "run"
    with Answerer(out / "manual", _reference_answer(A01 / "reference.yaml")) as answerer:
        result = runner.invoke(
            app, ["run", str(A01), "--model", "manual", "--out", str(out), "--no-gif"]
        )
    assert answerer.error is None
    assert result.exit_code == 0, result.output
    assert "Traceback" not in result.output
    stages = [d["stage"] for d in answerer.answered]
    assert stages[:3] == ["standardise", "dependencies", "tree"]
    logged = [r.stage for r in requests_from_session(out / "session.jsonl")]
    assert logged == stages  # every manual answer was used, in order
    for d in answerer.answered:
        n = d["n"]
        md = out / "manual" / f"{n:03d}.request.md"
        assert f"manual: request {n:03d} ({d['stage']}) in {md}; waiting for " in result.output
        assert md.read_text(encoding="utf-8").startswith(f"# Request {n:03d}: stage `")
    record = json.loads((out / "result.json").read_text(encoding="utf-8"))
    assert record["success"] is True and record["model"] == "manual"
    assert record["llm"]["calls"] == len(answerer.answered)
    assert record["llm"]["tokens_estimated"] is True and record["llm"]["input_tokens"] > 0
    assert load_prices().price_for("manual") is not None
    assert record["llm"]["cost_usd"] == 0


def test_cli_ctrl_c_ends_the_run_cleanly(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def interrupt(_: float) -> None:
        raise KeyboardInterrupt

    def provider(folder: Path, **kw: object) -> ManualProvider:
        return ManualProvider(folder, sleep=interrupt, **kw)  # type: ignore[arg-type]

    monkeypatch.setattr(factory_module, "ManualProvider", provider)
    out = tmp_path / "run"
    result = runner.invoke(
        app, ["run", str(A01), "--model", "manual", "--out", str(out), "--no-gif"]
    )
    assert result.exit_code == 130, result.output
    assert "Traceback" not in result.output and result.exception is not None
    assert isinstance(result.exception, SystemExit)
    assert "manual: interrupted (Ctrl-C) while waiting for request 001" in result.output
    assert "stopped: interrupted (" in result.output
    record = json.loads((out / "result.json").read_text(encoding="utf-8"))
    assert record["stop_reason"] == "interrupted" and "interrupted" in record["message"]
    assert (out / "manual" / "001.request.md").is_file()


def test_cli_bench_refuses_manual(tmp_path: Path) -> None:
    result = runner.invoke(app, ["bench", "--model", "manual", "--out", str(tmp_path)])
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines() == [
        "error: bench does not take --model manual; answer by hand with "
        "'lan2cb run MISSION --model manual'"
    ]


@pytest.mark.skipif(os.name != "posix", reason="SIGINT stands for Ctrl-C on POSIX")
def test_real_ctrl_c_in_a_subprocess(tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "lan2cb.cli", "run", str(A01), "--model", "manual",
         "--out", str(out), "--no-gif"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 60
        while not (out / "manual" / "001.request.md").is_file():
            assert proc.poll() is None and time.monotonic() < deadline
            time.sleep(0.05)
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        output, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130, output
    assert "Traceback" not in output and "KeyboardInterrupt" not in output
    assert "manual: interrupted (Ctrl-C) while waiting for request 001" in output
    assert "stopped: interrupted" in output
