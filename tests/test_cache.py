"""The offline prompt-cache estimate and its use in bench/tokens.py."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

from lan2cb.errors import ValidationError
from lan2cb.llm import (
    LLM_EVENT,
    Message,
    Request,
    Response,
    Usage,
    count_tokens,
    estimate_cached_tokens,
    exchange_record,
    requests_from_session,
)
from lan2cb.llm.cache import MIN_CACHED_TOKENS, shared_prefix
from lan2cb.llm.tokens import TOKENS_PER_MESSAGE

ROOT = Path(__file__).resolve().parent.parent
MODEL = "openai/gpt-4.1"
SYSTEM = "You write behavior-tree code for robot teams. " * 200  # about 1,800 tokens
RULES = "Rules: every robot keeps 0.4 m from the others. " * 40  # well under 1,024 tokens


def _tok(text: str) -> int:
    return count_tokens(text, MODEL)[0]


def _msg(role: str, text: str) -> Message:
    return Message(role, text)  # type: ignore[arg-type]


def test_shared_prefix_whole_messages_then_characters() -> None:
    a = [_msg("system", "abc"), _msg("user", "hello world")]
    b = [_msg("system", "abc"), _msg("user", "hello there")]
    assert shared_prefix(a, b) == (1, 6)
    assert shared_prefix(a, a) == (2, 0)
    assert shared_prefix(a, [_msg("system", "abX")]) == (0, 2)
    assert shared_prefix(a, [_msg("user", "abc")]) == (0, 0)  # another role shares nothing
    assert shared_prefix(a, a[:1]) == (1, 0)
    assert shared_prefix([], a) == (0, 0)


def test_estimate_counts_the_longest_shared_prefix_over_the_threshold() -> None:
    first = Request("tree", (_msg("system", SYSTEM), _msg("user", "Mission: visit region 1.")))
    second = Request("code", (_msg("system", SYSTEM), _msg("user", "Mission: gather at 2.")))
    other = Request("ready", (_msg("system", RULES), _msg("user", "Mission: visit region 1.")))
    third = Request("code", (_msg("system", SYSTEM), _msg("user", "Mission: visit region 1!")))
    cached = estimate_cached_tokens([first, other, second, third], MODEL)
    system = TOKENS_PER_MESSAGE + _tok(SYSTEM)
    assert system >= MIN_CACHED_TOKENS
    assert cached[0] == 0 and cached[1] == 0  # nothing earlier; RULES alone is no shared prefix
    # the second SYSTEM request shares the system message and "Mission: " of the user message
    assert cached[2] == system + TOKENS_PER_MESSAGE + _tok("Mission: ")
    # the third shares more with the first (not the one just before it)
    assert cached[3] == system + TOKENS_PER_MESSAGE + _tok("Mission: visit region 1")
    assert cached[3] > cached[2]


def test_estimate_ignores_prefixes_under_the_threshold() -> None:
    a = [_msg("system", RULES), _msg("user", "one")]
    b = [_msg("system", RULES), _msg("user", "two")]
    assert TOKENS_PER_MESSAGE + _tok(RULES) < MIN_CACHED_TOKENS
    assert estimate_cached_tokens([a, b], MODEL) == [0, 0]
    n = TOKENS_PER_MESSAGE + _tok(RULES)
    assert estimate_cached_tokens([a, b], MODEL, min_tokens=n) == [0, n]
    # a repeated request is cached whole (once over the threshold)
    c = [_msg("system", SYSTEM)]
    assert estimate_cached_tokens([c, c], MODEL) == [0, TOKENS_PER_MESSAGE + _tok(SYSTEM)]


def _event(request: Request, seq: int) -> str:
    response = Response("{}", Usage(10, 2, True), 0.0, "scripted/test", request.stage)
    return json.dumps({"event": LLM_EVENT, "seq": seq, **exchange_record(request, response)})


def test_requests_from_session(tmp_path: Path) -> None:
    a = Request("tree", (_msg("system", SYSTEM), _msg("user", "x")), meta={"attempt": 0})
    b = Request("code", (_msg("system", SYSTEM), _msg("user", "y")))
    log = tmp_path / "session.jsonl"
    log.write_text(
        "\n".join(
            [json.dumps({"event": "config", "seq": 0}), _event(a, 1), _event(b, 2), '{"event": "ll']
        )
    )
    requests = requests_from_session(log)
    assert [r.stage for r in requests] == ["tree", "code"]
    assert requests[0].messages == a.messages and requests[0].meta == {"attempt": 0}
    assert estimate_cached_tokens(requests, MODEL)[1] == TOKENS_PER_MESSAGE + _tok(SYSTEM)
    log.write_text('{"event": "llm", "stage": "tree"}\n{}\n')
    with pytest.raises(ValidationError, match="malformed 'llm' event"):
        requests_from_session(log)
    with pytest.raises(ValidationError, match="cannot read"):
        requests_from_session(tmp_path / "missing.jsonl")


def test_bench_tokens_reports_cached_and_uncached(capsys: pytest.CaptureFixture[str]) -> None:
    spec = importlib.util.spec_from_file_location("bench_tokens", ROOT / "bench" / "tokens.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main([str(ROOT / "data" / "missions" / "A01_visit_gather_enclose")])
    lines = capsys.readouterr().out.splitlines()
    missions = [ln for ln in lines if ln.startswith("mission=")]
    assert len(missions) == 3  # default (whole tree), ready (per batch) and faithful
    for line in missions:
        f = dict(re.findall(r"(\w+)=(\S+)", line))
        assert int(f["cached_input_tokens"]) + int(f["uncached_input_tokens"]) == int(
            f["input_tokens"]
        )
        assert 0 <= int(f["cached_input_tokens"]) <= int(f["input_tokens"])
    summary = [ln for ln in lines if ln.startswith("mode=")]
    assert all(
        "avg_cached_input_tokens=" in ln and "avg_uncached_input_tokens=" in ln for ln in summary
    )
    assert "target_input_tokens=" in summary[0]
    assert all(
        0 <= float(dict(re.findall(r"(\w+)=(\S+)", ln))["cache_share"]) <= 1 for ln in summary
    )
    calls = {dict(re.findall(r"(\w+)=(\S+)", ln))["mode"]: ln for ln in missions}
    assert " calls=4 " in calls["default"] and " calls=5 " in calls["ready"]
