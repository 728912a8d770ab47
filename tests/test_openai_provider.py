"""The OpenAI-compatible provider, on the real ``openai`` SDK, against the local fake server."""

from __future__ import annotations

import json
import random
import socket
from collections.abc import Iterator

import pytest

from fake_openai import FakeOpenAI, fake_openai
from lan2cb.errors import LLMConfigError, LLMError
from lan2cb.llm import (
    Message,
    OpenAICompatProvider,
    Request,
    exchange_record,
    make_provider,
    parse_model_spec,
)
from lan2cb.llm.usage import estimate_usage

__all__ = ["fake_openai"]  # the fixture, imported explicitly

SECRET = "sk-test-SECRET-123"
SCHEMA = {
    "type": "object",
    "properties": {"answer": {"type": "string"}},
    "required": ["answer"],
    "additionalProperties": False,
}


def _request(stage: str = "tree", schema: dict | None = None) -> Request:
    return Request(
        stage,
        (Message("system", "You plan robot missions."), Message("user", "Circle the pen.")),
        json_schema=schema,
        schema_name="answer",
        meta={"node": 3},
    )


class Sleeps:
    """Records the waits the provider asks for instead of sleeping."""

    def __init__(self) -> None:
        self.delays: list[float] = []

    def __call__(self, seconds: float) -> None:
        self.delays.append(seconds)


@pytest.fixture
def env(monkeypatch: pytest.MonkeyPatch) -> Iterator[None]:
    for var in ("LAN2CB_MODEL", "LAN2CB_BASE_URL", "LAN2CB_API_KEY", "LAN2CB_PRICES"):
        monkeypatch.delenv(var, raising=False)
    monkeypatch.setenv("OPENAI_API_KEY", SECRET)
    yield


@pytest.fixture
def sleeps() -> Sleeps:
    return Sleeps()


def _provider(fake: FakeOpenAI, sleeps: Sleeps, **kw: object) -> OpenAICompatProvider:
    kw.setdefault("timeout_s", 0.5)
    provider = make_provider(
        "openai/gpt-4.1", base_url=fake.base_url, sleep=sleeps, rng=random.Random(7), **kw
    )
    assert isinstance(provider, OpenAICompatProvider)
    return provider


def test_plain_reply_with_usage(env: None, fake_openai: FakeOpenAI, sleeps: Sleeps) -> None:
    fake_openai.add_reply(text="hello robots", usage=(100, 20, 30))
    provider = _provider(fake_openai, sleeps)
    response = provider.complete(_request())
    assert response.text == "hello robots"
    assert response.model == "openai/gpt-4.1"
    assert response.stage == "tree"
    assert response.finish_reason == "stop"
    assert response.latency_s >= 0
    u = response.usage
    assert (u.input_tokens, u.output_tokens, u.cached_input_tokens, u.estimated) == (
        100,
        20,
        30,
        False,
    )
    [sent] = fake_openai.requests
    assert sent.path == "/v1/chat/completions"
    assert sent.body is not None
    assert sent.body["model"] == "gpt-4.1"
    assert sent.body["messages"] == [
        {"role": "system", "content": "You plan robot missions."},
        {"role": "user", "content": "Circle the pen."},
    ]
    assert "response_format" not in sent.body  # no schema -> plain text
    assert sent.headers["authorization"] == f"Bearer {SECRET}"
    assert sent.headers.get("x-stainless-retry-count", "0") == "0"  # SDK retries are off
    assert sleeps.delays == []


def test_structured_output_sends_the_json_schema(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_reply(text='{"answer": "yes"}')
    _provider(fake_openai, sleeps).complete(_request(schema=SCHEMA))
    body = fake_openai.requests[0].body
    assert body is not None
    assert body["response_format"] == {
        "type": "json_schema",
        "json_schema": {"name": "answer", "schema": SCHEMA, "strict": True},
    }


def test_rejected_response_format_falls_back_for_the_session(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_error(400, "Invalid parameter: 'response_format' of type 'json_schema'")
    fake_openai.add_reply(text='{"answer": "a"}')
    fake_openai.add_reply(text='{"answer": "b"}')
    provider = _provider(fake_openai, sleeps)
    assert provider.complete(_request(schema=SCHEMA)).text == '{"answer": "a"}'
    assert provider.structured is False
    assert provider.complete(_request(schema=SCHEMA)).text == '{"answer": "b"}'
    bodies = [r.body or {} for r in fake_openai.requests]
    assert ["response_format" in b for b in bodies] == [True, False, False]
    assert sleeps.delays == []


def test_other_bad_request_is_not_retried(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_error(400, "messages: too long")
    with pytest.raises(LLMError) as info:
        _provider(fake_openai, sleeps).complete(_request(schema=SCHEMA))
    assert str(info.value) == "openai/gpt-4.1: HTTP 400: messages: too long"
    assert info.value.status == 400 and info.value.stage == "tree"
    assert len(fake_openai.requests) == 1


def test_retry_after_is_honoured_then_backoff_grows(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_error(429, "slow down", retry_after="3")
    fake_openai.add_error(429, "slow down", headers={"retry-after-ms": "1500"})
    fake_openai.add_error(500)
    fake_openai.add_error(429, "way too fast", retry_after="3600")
    fake_openai.add_reply(text="finally")
    # a total budget longer than the server's 3600 s: the wait is capped, not refused
    response = _provider(fake_openai, sleeps, total_timeout_s=7200).complete(_request())
    assert response.text == "finally"
    assert len(fake_openai.requests) == 5
    assert sleeps.delays[0] == 3.0
    assert sleeps.delays[1] == 1.5
    assert 2.0 <= sleeps.delays[2] <= 4.0  # 3rd failure: 1 s * 2**2, jitter down to half
    assert sleeps.delays[3] == 60.0  # Retry-After capped


def test_gives_up_with_a_clear_error(env: None, fake_openai: FakeOpenAI, sleeps: Sleeps) -> None:
    for _ in range(5):
        fake_openai.add_error(503, "overloaded")
    with pytest.raises(LLMError) as info:
        _provider(fake_openai, sleeps).complete(_request())
    assert str(info.value) == "openai/gpt-4.1: gave up after 5 attempts: HTTP 503: overloaded"
    assert info.value.__context__ is None and info.value.__cause__ is None
    assert len(fake_openai.requests) == 5
    assert len(sleeps.delays) == 4
    for delay, full in zip(sleeps.delays, (1.0, 2.0, 4.0, 8.0), strict=True):
        assert full / 2 <= delay <= full
    assert len(set(sleeps.delays)) == 4  # jittered, not constant


@pytest.mark.parametrize("fault", ["hang", "drop", "truncated"])
def test_transport_faults_are_survived(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps, fault: str
) -> None:
    fake_openai.add_fault(fault, seconds=2.0)
    fake_openai.add_reply(text="recovered", usage=(7, 3))
    response = _provider(fake_openai, sleeps).complete(_request())
    assert response.text == "recovered"
    assert response.usage.input_tokens == 7
    assert len(fake_openai.requests) == 2
    assert len(sleeps.delays) == 1


def test_every_fault_in_a_row_ends_in_one_llm_error(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_fault("drop")
    fake_openai.add_fault("truncated")
    fake_openai.add_error(500, "boom")
    fake_openai.add_fault("hang", seconds=2.0)
    with pytest.raises(LLMError) as info:
        _provider(fake_openai, sleeps, max_retries=3).complete(_request())
    message = str(info.value)
    assert message.startswith("openai/gpt-4.1: gave up after 4 attempts: ")
    assert "timed out" in message
    assert len(fake_openai.requests) == 4


def test_truncated_body_message_when_it_persists(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_fault("truncated")
    fake_openai.add_fault("truncated")
    with pytest.raises(LLMError, match="gave up after 2 attempts: malformed response"):
        _provider(fake_openai, sleeps, max_retries=1).complete(_request())


def test_refused_connection_names_the_server(env: None, sleeps: Sleeps) -> None:
    with socket.socket() as s:  # a loopback port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    provider = make_provider(
        "ollama/llama3.1",
        base_url=f"http://127.0.0.1:{port}/v1",
        timeout_s=0.5,
        max_retries=1,
        sleep=sleeps,
    )
    with pytest.raises(LLMError) as info:
        provider.complete(_request())
    message = str(info.value)
    assert message.startswith("ollama/llama3.1: gave up after 2 attempts: connection failed")
    assert f"is the server at http://127.0.0.1:{port}/v1 running?" in message


def test_reply_without_usage_is_estimated(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_reply(text="a reply without any usage field", usage=None)
    request = _request()
    response = _provider(fake_openai, sleeps).complete(request)
    assert response.usage.estimated is True
    assert response.usage == estimate_usage(request, response.text, "openai/gpt-4.1")
    assert response.usage.input_tokens > 10 and response.usage.output_tokens > 3


def test_unauthorised_is_not_retried_and_never_leaks_the_key(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_error(401, "Incorrect API key provided", echo_auth=True)
    provider = _provider(fake_openai, sleeps)
    with pytest.raises(LLMConfigError) as info:
        provider.complete(_request())
    exc = info.value
    assert "HTTP 401" in str(exc) and "check the API key in OPENAI_API_KEY" in str(exc)
    assert "[REDACTED]" in str(exc)  # the server did echo it
    for text in (str(exc), repr(exc), repr(exc.args), repr(provider)):
        assert SECRET not in text
    assert len(fake_openai.requests) == 1
    assert sleeps.delays == []


def test_exchange_record_never_holds_the_key(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_reply(text=f"your key is {SECRET}, and Bearer {SECRET}")
    request = Request("status", (Message("user", f"key={SECRET}"),))
    response = _provider(fake_openai, sleeps).complete(request)
    record = exchange_record(request, response)
    assert SECRET not in json.dumps(record)
    assert "[REDACTED]" in record["response"]["text"]


@pytest.mark.parametrize(
    ("status", "hint"),
    [(403, "check that the key in OPENAI_API_KEY may use model 'gpt-4.1'"), (404, "base URL")],
)
def test_forbidden_and_not_found_are_not_retried(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps, status: int, hint: str
) -> None:
    fake_openai.add_error(status, "nope")
    with pytest.raises(LLMConfigError) as info:
        _provider(fake_openai, sleeps).complete(_request())
    assert f"HTTP {status}" in str(info.value) and hint in str(info.value)
    assert len(fake_openai.requests) == 1


def test_local_preset_sends_a_dummy_key_and_no_response_format(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_reply(text='{"answer": "local"}')
    provider = make_provider("ollama/qwen2.5:7b", base_url=fake_openai.base_url, sleep=sleeps)
    assert provider.model == "ollama/qwen2.5:7b"
    provider.complete(_request(schema=SCHEMA))
    [sent] = fake_openai.requests
    assert sent.body is not None
    assert sent.body["model"] == "qwen2.5:7b"
    assert "response_format" not in sent.body
    assert sent.headers["authorization"] == "Bearer not-needed"


def test_azure_deployment_path_and_key_header(
    monkeypatch: pytest.MonkeyPatch, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_reply(text="from azure", usage=(11, 2))
    env = {"AZURE_OPENAI_ENDPOINT": fake_openai.root_url, "AZURE_OPENAI_API_KEY": SECRET}
    provider = make_provider("azure/my-gpt41", env=env, sleep=sleeps, timeout_s=2)
    assert provider.complete(_request(schema=SCHEMA)).text == "from azure"
    [sent] = fake_openai.requests
    assert sent.path.startswith("/openai/deployments/my-gpt41/chat/completions")
    assert "api-version=2024-10-21" in sent.path
    assert sent.headers["api-key"] == SECRET
    assert sent.body is not None and "response_format" in sent.body


def test_latency_is_measured_per_call(env: None, fake_openai: FakeOpenAI) -> None:
    fake_openai.add_reply(text="x")
    ticks = iter([10.0, 12.5])
    provider = OpenAICompatProvider(
        parse_model_spec("gpt-4.1", base_url=fake_openai.base_url),
        api_key="sk-whatever-000000",
        timeout_s=2,
        clock=lambda: next(ticks),
    )
    assert provider.complete(_request()).latency_s == 2.5


@pytest.mark.parametrize("usage", [("many", 5), (12, None), (-3, 4), ("12x", 1)])
def test_malformed_usage_is_estimated_not_a_crash(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps, usage: tuple
) -> None:
    fake_openai.add_reply(text="a reply whose server miscounts", usage=usage)
    request = _request()
    response = _provider(fake_openai, sleeps).complete(request)
    assert response.usage.estimated is True
    assert response.usage == estimate_usage(request, response.text, "openai/gpt-4.1")


def test_cached_tokens_never_exceed_the_prompt(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_reply(text="cached", usage=(100, 5, 500))
    response = _provider(fake_openai, sleeps).complete(_request())
    assert response.usage.input_tokens == 100 and response.usage.cached_input_tokens == 100


def test_content_as_a_list_of_parts_is_joined(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    parts = [
        {"type": "text", "text": '{"answer": '},
        {"type": "image_url", "image_url": {"url": "http://127.0.0.1/x.png"}},
        {"type": "text", "text": '"yes"}'},
    ]
    fake_openai.add_reply(content=parts, finish_reason="length")
    response = _provider(fake_openai, sleeps).complete(_request(schema=SCHEMA))
    assert response.text == '{"answer": "yes"}'
    assert response.finish_reason == "length"
    assert response.usage.input_tokens == 10
    assert sleeps.delays == []


def test_content_parts_without_text_are_malformed_and_retried(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps
) -> None:
    fake_openai.add_reply(content=[{"type": "image_url", "image_url": {"url": "x"}}])
    fake_openai.add_reply(content=[])
    fake_openai.add_reply(text="plain at last")
    response = _provider(fake_openai, sleeps).complete(_request())
    assert response.text == "plain at last"
    assert len(fake_openai.requests) == 3 and len(sleeps.delays) == 2
    fake_openai.add_reply(content=[{"type": "audio"}])
    fake_openai.add_reply(content={"text": "a dict, not parts"})
    with pytest.raises(LLMError) as info:
        _provider(fake_openai, sleeps, max_retries=1).complete(_request())
    assert str(info.value) == (
        "openai/gpt-4.1: gave up after 2 attempts: the server's reply has "
        'choices[0].message.content = {"text": "a dict, not parts"}, not text, a list of parts '
        "or null"
    )


def test_refusal_part_is_a_refusal(env: None, fake_openai: FakeOpenAI, sleeps: Sleeps) -> None:
    fake_openai.add_reply(content=[{"type": "refusal", "refusal": "I cannot help with that."}])
    with pytest.raises(LLMError, match=r"^openai/gpt-4.1: the model refused: I cannot help"):
        _provider(fake_openai, sleeps).complete(_request())
    assert len(fake_openai.requests) == 1  # not retried


@pytest.mark.parametrize("text", ["cut off mid", None])
def test_finish_reason_is_passed_through(
    env: None, fake_openai: FakeOpenAI, sleeps: Sleeps, text: str | None
) -> None:
    fake_openai.add_reply(text=text, finish_reason="length")  # type: ignore[arg-type]
    response = _provider(fake_openai, sleeps).complete(_request())
    assert response.finish_reason == "length"
    assert response.text == (text or "")
