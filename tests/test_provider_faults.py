"""Inputs outside the model's text: reply bodies of the wrong shape, usage numbers of any size,
malformed base URLs and output paths the file system cannot take. Each gives one line naming the
field (or path) and the reason, never a traceback; against the local fake server only."""

from __future__ import annotations

import json
import os
import random
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from fake_openai import FakeOpenAI, FakeRequest, completion_body, fake_openai
from lan2cb.cli import app
from lan2cb.errors import LLMConfigError, LLMError, RunFolderError
from lan2cb.llm import Message, OpenAICompatProvider, Request, make_provider
from lan2cb.llm.factory import check_base_url
from lan2cb.llm.usage import MAX_TOKENS, estimate_usage
from lan2cb.runtime.folder import check_out_path, make_folder
from mutations import DATASET, ENV, MAIN, PLANTED_KEY, Script, no_backoff

__all__ = ["fake_openai"]  # the fixture, imported explicitly

SECRET = "sk-test-FAULTS-0123456789"
HUGE = 10**400
LONG_NAME = "n" * 300  # more than any file system's 255-byte name limit
OFFLINE = {**ENV, "OPENAI_API_KEY": None}
"""No LLM configured: ``run`` replays the reference responses and calls no server."""


@pytest.fixture
def env(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    for var in ("LAN2CB_MODEL", "LAN2CB_BASE_URL", "LAN2CB_API_KEY", "LAN2CB_PRICES"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    yield


def _request() -> Request:
    return Request("tree", (Message("system", "You plan."), Message("user", "Circle the pen.")))


def _provider(fake: FakeOpenAI, **kw: Any) -> OpenAICompatProvider:
    kw.setdefault("timeout_s", 2.0)
    provider = make_provider(
        "openai/gpt-4.1", base_url=fake.base_url, sleep=lambda s: None, rng=random.Random(1), **kw
    )
    assert isinstance(provider, OpenAICompatProvider)
    return provider


def _message(**fields: Any) -> dict[str, Any]:
    """A body whose ``choices[0].message`` has these fields."""
    return completion_body(message={"role": "assistant", **fields})


# -- reply bodies of the wrong shape -------------------------------------------------------------

WRONG_SHAPES: list[tuple[str, Any, str]] = [
    ("message_number", completion_body(message=5), "choices[0].message = 5, not an object"),
    ("message_text", completion_body(message="hi"), 'choices[0].message = "hi", not an object'),
    ("message_list", completion_body(message=[1]), "choices[0].message = [1], not an object"),
    ("message_missing", {"choices": [{"index": 0}]}, "has no choices[0].message"),
    ("message_null", completion_body(message=None), "has no choices[0].message"),
    ("body_number", 5, "the server's reply is 5, not a JSON object"),
    ("body_list", [1, 2], "the server's reply is [1, 2], not a JSON object"),
    ("body_text", "ok", 'the server\'s reply is "ok", not a JSON object'),
    ("choices_number", {"choices": 5}, "choices = 5, not a list"),
    ("choices_object", {"choices": {"a": 1}}, 'choices = {"a": 1}, not a list'),
    ("choices_empty", {"choices": []}, "the server's reply has no choices"),
    ("choices_missing", {"id": "x"}, "the server's reply has no choices"),
    ("choice_text", {"choices": ["x"]}, 'choices[0] = "x", not an object'),
    ("choice_big", {"choices": [HUGE]}, "choices[0] = a 401-digit number, not an object"),
    ("content_number", _message(content=5), "content = 5, not text, a list of parts or null"),
    ("content_bool", _message(content=True), "content = true, not text, a list of parts"),
    ("content_object", _message(content={"a": 1}), 'content = {"a": 1}, not text'),
    ("parts_no_text", _message(content=[5, None, {"type": "image_url"}]), "no text in choices"),
    ("refusal_number", _message(content=None, refusal=5), "refusal = 5, not text or null"),
    ("finish_number", completion_body(finish_reason=5), "finish_reason = 5, not a short text"),
    ("finish_list", completion_body(finish_reason=["stop"]), 'finish_reason = ["stop"], not a'),
    ("finish_long", completion_body(finish_reason="x" * 500), 'finish_reason = "xxxx'),
    ("error_in_200", {"error": {"message": "overloaded"}}, "no choices but an error: overloaded"),
]


@pytest.mark.parametrize(("body", "reason"), [c[1:] for c in WRONG_SHAPES],
                         ids=[c[0] for c in WRONG_SHAPES])  # fmt: skip
def test_a_wrong_shape_is_retried_then_one_line_naming_the_field(
    env: None, fake_openai: FakeOpenAI, body: Any, reason: str
) -> None:
    for _ in range(3):
        fake_openai.add_body(body)
    with pytest.raises(LLMError) as info:
        _provider(fake_openai, max_retries=2).complete(_request())
    message = str(info.value)
    assert message.startswith("openai/gpt-4.1: gave up after 3 attempts: ")
    assert reason in message
    assert "\n" not in message and len(message) < 400
    assert info.value.__cause__ is None and info.value.__context__ is None
    assert len(fake_openai.requests) == 3  # retried as a server fault, by the retry policy


RAW_BODIES: list[tuple[str, bytes, str]] = [
    ("message_5000_digits", b'{"choices": [{"message": ' + b"7" * 5000 + b"}]}",
     "choices[0].message = a 5000-digit number, not an object"),
    ("nested_100000", b'{"choices": ' + b"[" * 100_000 + b"]" * 100_000 + b"}", "nested too deeply"),
    ("invalid_utf8", b'{"choices": [{"message": {"content": "\xff\xfe"}}]}', "malformed response"),
    ("not_json", b"<html>502 Bad Gateway</html>", "malformed response from the server"),
    ("empty", b"", "malformed response from the server"),
    ("null", b"null", "the server's reply is null, not a JSON object"),
    ("nan_usage", b'{"choices": [{"message": {"content": "hi"}}], "usage": NaN}', ""),
]  # fmt: skip


@pytest.mark.parametrize(("raw", "reason"), [c[1:] for c in RAW_BODIES],
                         ids=[c[0] for c in RAW_BODIES])  # fmt: skip
def test_bodies_the_stdlib_cannot_take_are_one_line_or_used(
    env: None, fake_openai: FakeOpenAI, raw: bytes, reason: str
) -> None:
    fake_openai.add_body(raw=raw)
    provider = _provider(fake_openai, max_retries=0)
    if not reason:  # usable: the text is read, the usage estimated
        assert provider.complete(_request()).usage.estimated is True
        return
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    assert str(info.value).startswith("openai/gpt-4.1: gave up after 1 attempt: ")
    assert reason in str(info.value) and "\n" not in str(info.value)


def test_a_wrong_shape_once_is_survived(env: None, fake_openai: FakeOpenAI) -> None:
    fake_openai.add_body(completion_body(message=5))
    fake_openai.add_body({"choices": "none"})
    fake_openai.add_reply(text="at last", usage=(7, 3))
    response = _provider(fake_openai).complete(_request())
    assert response.text == "at last" and response.usage.input_tokens == 7
    assert len(fake_openai.requests) == 3


def test_the_key_in_a_wrong_shape_is_never_shown(env: None, fake_openai: FakeOpenAI) -> None:
    # the value is cut short in the message: the key must go before the cut, not half of it
    fake_openai.add_body(completion_body(message=f"{'x' * 30}{SECRET}"))
    fake_openai.add_body(_message(content=None, refusal=f"no: {SECRET}"))
    provider = _provider(fake_openai, max_retries=0)
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    assert SECRET[:10] not in str(info.value) and "[REDACTED" in str(info.value)
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    assert str(info.value) == "openai/gpt-4.1: the model refused: no: [REDACTED]"


USED: list[tuple[str, Any, str, str | None]] = [
    ("text", completion_body("hello"), "hello", "stop"),
    ("parts", _message(content=["a", {"type": "text", "text": "b"}, 5, {"text": 7}]), "ab", "stop"),
    ("null_content", _message(content=None), "", "stop"),
    ("null_finish", completion_body("x", finish_reason=None), "x", None),
    ("refusal_junk_ignored", _message(content="used", refusal=5), "used", "stop"),
    ("extra_junk", {**completion_body("j"), "model": 5, "id": [1], "system_fingerprint": {}}, "j",
     "stop"),
    ("no_finish", {"choices": [{"message": {"content": "nf"}}]}, "nf", None),
    ("lone_surrogate", completion_body("a\ud800b"), "a\ufffdb", "stop"),
]  # fmt: skip


@pytest.mark.parametrize(("body", "text", "finish"), [c[1:] for c in USED],
                         ids=[c[0] for c in USED])  # fmt: skip
def test_every_usable_shape_is_used(
    env: None, fake_openai: FakeOpenAI, body: Any, text: str, finish: str | None
) -> None:
    fake_openai.add_body(body)
    response = _provider(fake_openai, max_retries=0).complete(_request())
    assert (response.text, response.finish_reason) == (text, finish)
    assert response.model == "openai/gpt-4.1"


# -- usage of any size -------------------------------------------------------------------------

BAD_COUNTS: list[Any] = [-3, 1.5, True, "many", "12x", HUGE, MAX_TOKENS + 1, 1e300, [5], {"n": 5},
                         "9" * 400, float("inf")]  # fmt: skip


@pytest.mark.parametrize("count", BAD_COUNTS, ids=[f"count{i}" for i in range(len(BAD_COUNTS))])
@pytest.mark.parametrize("field", ["prompt_tokens", "completion_tokens"])
def test_an_implausible_count_is_estimated_and_said_once(
    env: None, fake_openai: FakeOpenAI, field: str, count: Any
) -> None:
    usage = {"prompt_tokens": 100, "completion_tokens": 20, field: count}
    for _ in range(2):
        fake_openai.add_body(completion_body("a reply", usage=usage))
    said: list[str] = []
    provider = _provider(fake_openai, notify=said.append)
    request = _request()
    for _ in range(2):
        response = provider.complete(request)
        assert response.usage == estimate_usage(request, "a reply", "openai/gpt-4.1")
    assert len(said) == 1, said
    assert said[0].startswith(f"openai/gpt-4.1: the server's reply has usage.{field} = ")
    assert said[0].endswith("not a token count; token counts are estimated")
    assert "\n" not in said[0] and len(said[0]) < 200


@pytest.mark.parametrize("usage", ["x", 5, [1, 2], True, {"prompt_tokens": {"a": HUGE}}])
def test_usage_of_the_wrong_shape_is_estimated(
    env: None, fake_openai: FakeOpenAI, usage: Any
) -> None:
    fake_openai.add_body(completion_body("hi", usage=usage))
    said: list[str] = []
    response = _provider(fake_openai, notify=said.append).complete(_request())
    assert response.usage.estimated is True and len(said) == 1


def test_usage_at_the_limit_is_believed_and_junk_details_ignored(
    env: None, fake_openai: FakeOpenAI
) -> None:
    details = {"cached_tokens": HUGE}
    usage = {"prompt_tokens": MAX_TOKENS, "completion_tokens": "7", "prompt_tokens_details": details,
             "completion_tokens_details": {"reasoning_tokens": -HUGE}, "total_tokens": "many"}  # fmt: skip
    fake_openai.add_body(completion_body("hi", usage=usage))
    fake_openai.add_body(completion_body("hi", usage={**usage, "prompt_tokens_details": 5}))
    said: list[str] = []
    provider = _provider(fake_openai, notify=said.append)
    for _ in range(2):
        u = provider.complete(_request()).usage
        assert (u.input_tokens, u.output_tokens, u.cached_input_tokens, u.estimated) == (
            MAX_TOKENS, 7, 0, False
        )  # fmt: skip
    assert said == [
        "openai/gpt-4.1: the server's reply has usage.prompt_tokens_details.cached_tokens = "
        "a 401-digit number, not a token count (no cached tokens counted); token counts are "
        "estimated"
    ]


def test_huge_usage_under_max_cost_ends_the_run_with_one_line(tmp_path: Path) -> None:
    """The fuzz's OverflowError: every reply reports 400-digit usage under --max-cost."""
    script = Script(MAIN)

    def responder(request: FakeRequest) -> Any:
        return replace(script(request), usage=(HUGE, HUGE, HUGE))

    out = tmp_path / "run"
    with FakeOpenAI() as fake, no_backoff():
        fake.responder = responder
        args = ["run", str(DATASET / MAIN), "--out", str(out), "--no-gif", "--model",
                "openai/gpt-4.1", "--base-url", fake.base_url, "--max-cost", "0.0001",
                "--max-time", "25", "--max-wall", "60"]  # fmt: skip
        result = CliRunner().invoke(app, args, env=ENV)
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    record = json.loads((out / "result.json").read_text(encoding="utf-8"))
    assert record["stop_reason"] == "budget", record
    assert record["llm"]["tokens_estimated"] is True
    assert record["llm"]["input_tokens"] < MAX_TOKENS  # estimated, never the server's numbers
    assert "budget reached" in result.output
    assert "usage.prompt_tokens = a 401-digit number, not a token count" in result.output


def test_a_wrong_shape_ends_a_run_with_one_line_and_a_result(tmp_path: Path) -> None:
    out = tmp_path / "run"
    with FakeOpenAI() as fake, no_backoff():
        fake.responder = lambda request: replace(Script(MAIN)(request), body=completion_body(
            message=5))  # fmt: skip
        args = ["run", str(DATASET / MAIN), "--out", str(out), "--no-gif", "--model",
                "openai/gpt-4.1", "--base-url", fake.base_url]  # fmt: skip
        result = CliRunner().invoke(app, args, env=ENV)
    assert result.exit_code == 1, result.output
    assert "Traceback" not in result.output
    reason = (
        "openai/gpt-4.1: gave up after 5 attempts: the server's reply has "
        "choices[0].message = 5, not an object"
    )
    [line] = [line for line in result.output.splitlines() if "choices[0]" in line]
    assert line.startswith(f"the run never started: llm_error ({reason}); command ")
    record = json.loads((out / "result.json").read_text(encoding="utf-8"))
    assert record["stop_reason"] == "llm_error" and record["message"] == reason
    for path in out.rglob("*"):
        if path.is_file():
            assert PLANTED_KEY not in path.read_text(encoding="utf-8", errors="replace")


# -- base URLs -----------------------------------------------------------------------------------

BAD_URLS: list[tuple[str, str]] = [
    ("http://[::1:1/v1", "the IPv6 address has no closing ']'"),
    ("http://::1/v1", "an IPv6 address must be in brackets"),
    ("http://[zz]/v1", "[zz] is not an IPv6 address"),
    ("http://[::1]x/v1", "'x' after the IPv6 address is not a port"),
    ("http://h]/v1", "a ']' without its '['"),
    ("http://h:abc/v1", "the port 'abc' is not a number from 1 to 65535"),
    ("http://h:99999/v1", "the port '99999' is not a number from 1 to 65535"),
    ("http://h:0/v1", "the port '0' is not"),
    ("ftp://h/v1", "the scheme must be http or https, not 'ftp'"),
    ("localhost:8000/v1", "no scheme"),
    ("http:///v1", "no host"),
    ("http://:80/v1", "no host"),
    ("http://h o/v1", "no spaces or control characters"),
    ("http://h\x00/v1", "no spaces or control characters"),
    ("", "--base-url is empty"),
]


@pytest.mark.parametrize(("url", "reason"), BAD_URLS)
def test_a_bad_base_url_is_refused_when_the_provider_is_built(
    env: None, url: str, reason: str
) -> None:
    with pytest.raises(LLMConfigError) as info:
        make_provider("openai/gpt-4.1", base_url=url)
    assert reason in str(info.value) and "\n" not in str(info.value)
    assert str(info.value).startswith("--base-url")


@pytest.mark.parametrize(
    "url", ["http://[::1]:8000/v1", "https://api.example.com", "HTTP://h:1/v1?x=1", "http://u@h/v1"]
)
def test_good_base_urls_pass(url: str) -> None:
    check_base_url(url)


def test_the_environment_url_is_named(env: None, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("LAN2CB_BASE_URL", "http://[::1:1/v1")
    with pytest.raises(LLMConfigError, match=r"^LAN2CB_BASE_URL 'http://\[::1:1/v1': the IPv6"):
        make_provider("llama3.1")


@pytest.mark.parametrize("command", ["run", "bench"])
def test_a_bad_base_url_on_the_command_line_is_exit_2_before_any_call(
    tmp_path: Path, command: str
) -> None:
    out = tmp_path / "run"
    where = ["--only", MAIN.split("_")[0]] if command == "bench" else [str(DATASET / MAIN),
                                                                      "--no-gif"]  # fmt: skip
    args = [command, *where, "--out", str(out), "--model", "openai/gpt-4.1",
            "--base-url", "http://[::1:1/v1"]  # fmt: skip
    result = CliRunner().invoke(app, args, env=ENV)
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines() == [
        "error: --base-url 'http://[::1:1/v1': the IPv6 address has no closing ']' "
        "(e.g. http://127.0.0.1:8000/v1 or http://[::1]:8000/v1)"
    ]
    assert not out.exists()


# -- output paths --------------------------------------------------------------------------------


@pytest.fixture
def blocker(tmp_path: Path) -> Path:
    """A file where a folder would have to be."""
    path = tmp_path / "a-file"
    path.write_text("not a folder\n")
    return path


def _bad_outs(tmp_path: Path, blocker: Path) -> dict[str, tuple[Path, str]]:
    return {
        "name_too_long": (tmp_path / LONG_NAME, "File name too long: the name 'nnn"),
        "deep_name_too_long": (tmp_path / "new" / LONG_NAME / "x", "File name too long"),
        "path_too_long": (tmp_path.joinpath(*["p" * 200] * 25), "File name too long: the path"),
        "under_a_file": (blocker / "run", f"{blocker} is a file, not a folder"),
        "is_a_file": (blocker, f"{blocker} is a file, not a folder"),
    }


CASES = ["name_too_long", "deep_name_too_long", "path_too_long", "under_a_file", "is_a_file"]


@pytest.mark.parametrize("case", CASES)
def test_check_out_path_gives_one_line(tmp_path: Path, blocker: Path, case: str) -> None:
    path, reason = _bad_outs(tmp_path, blocker)[case]
    with pytest.raises(RunFolderError) as info:
        check_out_path(path)
    assert reason in str(info.value) and "cannot create the folder" in str(info.value)
    assert "\n" not in str(info.value) and len(str(info.value)) < 400
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]


def test_make_folder_leaves_nothing_half_made(tmp_path: Path) -> None:
    with pytest.raises(RunFolderError, match="File name too long"):
        make_folder(tmp_path / "a" / "b" / LONG_NAME)  # unchecked: the OS refuses the last one
    assert list(tmp_path.iterdir()) == []
    assert make_folder(tmp_path / "a" / "b") == [tmp_path / "a", tmp_path / "a" / "b"]
    assert make_folder(tmp_path / "a") == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write anywhere")
def test_a_folder_that_cannot_be_written_is_one_line(tmp_path: Path) -> None:
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    try:
        with pytest.raises(RunFolderError, match="Permission denied"):
            check_out_path(locked / "run")
    finally:
        locked.chmod(0o700)


def _commands(out: Path, run_dir: Path) -> dict[str, list[str]]:
    mission = str(DATASET / MAIN)
    return {
        "run": ["run", mission, "--out", str(out), "--no-gif"],
        "run_llm": ["run", mission, "--out", str(out), "--no-gif", "--model", "ollama/llama3.1",
                    "--base-url", "http://127.0.0.1:9/v1"],  # never called: refused before
        "bench": ["bench", str(DATASET), "--only", MAIN, "--out", str(out)],
        "demo": ["demo", "--out", str(out), "--max-time", "0.5"],
        "replay": ["replay", str(run_dir), "--out", str(out)],
        "export": ["export", str(run_dir), "--mcap", str(out)],
    }  # fmt: skip


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished run folder (the reference responses), for replay and export."""
    out = tmp_path_factory.mktemp("recorded") / "run"
    result = CliRunner().invoke(app, ["run", str(DATASET / MAIN), "--out", str(out), "--no-gif"],
                                env=OFFLINE)  # fmt: skip
    assert result.exit_code == 0, result.output
    return out


@pytest.mark.parametrize("case", ["name_too_long", "path_too_long", "under_a_file"])
@pytest.mark.parametrize("command", ["run", "run_llm", "bench", "demo", "replay", "export"])
def test_every_command_refuses_a_bad_out_with_one_line(
    tmp_path: Path, blocker: Path, recorded: Path, command: str, case: str
) -> None:
    out, reason = _bad_outs(tmp_path, blocker)[case]
    result = CliRunner().invoke(app, _commands(out, recorded)[command], env=OFFLINE)
    assert result.exit_code == 2, result.output
    assert isinstance(result.exception, SystemExit | None), result.exception
    assert "Traceback" not in result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.output
    kind = "file" if command == "export" else "folder"
    assert f"cannot create the {kind}" in lines[0] and reason in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]  # nothing made
