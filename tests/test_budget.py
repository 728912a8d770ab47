"""Cost budgets and per-stage costs: reference responses are priced, metered and budgeted at the
reference model's prices, the stages add up to the total, and the budget is checked before each
call against the cost so far."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from lan2cb.cli import app
from lan2cb.errors import BudgetExceeded, LLMConfigError
from lan2cb.llm import (
    Budget,
    Message,
    MeteredProvider,
    Request,
    Response,
    ScriptedProvider,
    Usage,
    UsageMeter,
    cost_usd,
)
from lan2cb.llm.usage import MAX_TOKENS, REFERENCE_MODEL, is_reference
from lan2cb.planner.dialogue import PlannerStats
from lan2cb.planner.pipeline import llm_summary
from lan2cb.runtime.session import read_session

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
MISSION = DATASET / "A01_visit_gather_enclose"
runner = CliRunner()


def _req(stage: str) -> Request:
    return Request(stage, (Message("system", "rules " * 200), Message("user", "do it " * 50)))


def _script(n: int = 6) -> ScriptedProvider:
    stages = ["standardise", "dependencies", "tree", "code", "code", "replan"]
    return ScriptedProvider.from_responses(
        [(stages[i % len(stages)], "x " * (100 + 40 * i)) for i in range(n)], model="reference"
    )


def test_reference_labels() -> None:
    assert is_reference("scripted/reference") and is_reference("replay/scripted/reference")
    assert not is_reference("openai/gpt-4.1") and not is_reference("replay/openai/gpt-4.1")
    assert not is_reference("ollama/llama3.1")


def test_reference_responses_are_priced_per_stage_like_the_total() -> None:
    llm = MeteredProvider(_script())
    responses = [llm.complete(_req(s)) for s in ("standardise", "dependencies", "tree", "code")]
    summary = llm.meter.summary()
    expected = sum(cost_usd(REFERENCE_MODEL, r.usage) or 0.0 for r in responses)
    assert expected > 0
    assert summary["cost_usd"] == pytest.approx(expected, abs=1e-6)
    stages = summary["by_stage"]
    assert set(stages) == {"standardise", "dependencies", "tree", "code"}
    assert all(s["cost_usd"] > 0 for s in stages.values())
    assert sum(s["cost_usd"] for s in stages.values()) == pytest.approx(
        summary["cost_usd"], abs=1e-6
    )
    assert summary["priced_as"] == {"scripted/reference": REFERENCE_MODEL}
    record = llm_summary(llm, llm.meter, PlannerStats())
    assert record["cost_usd"] == summary["cost_usd"]
    assert record["by_stage"] == stages
    assert record["cost_basis"] == f"{REFERENCE_MODEL} prices for the reference responses"


def test_reference_pricing_can_be_turned_off() -> None:
    llm = MeteredProvider(_script(), reference_prices=None)
    llm.complete(_req("standardise"))
    summary = llm.meter.summary()
    assert summary["cost_usd"] == 0.0 and summary["priced_as"] == {}


def test_summary_names_the_basis_even_without_calls() -> None:
    record = llm_summary(_script(), UsageMeter(), PlannerStats())
    assert record["cost_usd"] == 0.0 and REFERENCE_MODEL in record["cost_basis"]
    assert "cost_basis" not in llm_summary(_Priced(), UsageMeter(), PlannerStats())


class _Priced:
    model = "openai/gpt-4.1"


def test_budget_is_checked_before_each_call_against_the_cost_so_far() -> None:
    first = cost_usd(REFERENCE_MODEL, _script().complete(_req("standardise")).usage) or 0.0
    assert first > 0
    # a limit below the first call's cost: the first call is made (nothing spent yet), the
    # second is refused, so the run ends above the limit by at most one call
    inner = _script()
    llm = MeteredProvider(inner, budget=Budget(max_cost=first / 2))
    llm.complete(_req("standardise"))
    with pytest.raises(BudgetExceeded, match=r"budget reached: \$0\.\d{4} spent"):
        llm.complete(_req("dependencies"))
    assert inner.remaining() == 5 and llm.meter.calls == 1
    # --max-cost 0: not even the first call
    zero = MeteredProvider(_script(), budget=Budget(max_cost=0))
    with pytest.raises(BudgetExceeded):
        zero.complete(_req("standardise"))
    assert zero.meter.calls == 0
    # a limit above the total never refuses
    roomy = MeteredProvider(_script(), budget=Budget(max_cost=10.0))
    for stage in ("standardise", "dependencies", "tree", "code", "code", "replan"):
        roomy.complete(_req(stage))
    assert roomy.meter.calls == 6


def _run(tmp_path: Path, *flags: str) -> dict:
    out = tmp_path / "run"
    result = runner.invoke(app, ["run", str(MISSION), "--out", str(out), "--no-gif", *flags])
    assert result.exit_code in (0, 1), result.output
    return json.loads((out / "result.json").read_text())


@pytest.fixture
def offline(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in ("OPENAI_API_KEY", "LAN2CB_MODEL", "LAN2CB_BASE_URL", "LAN2CB_PRICES"):
        monkeypatch.delenv(name, raising=False)


def test_small_cost_limit_stops_a_reference_replay(tmp_path: Path, offline: None) -> None:
    record = _run(tmp_path, "--max-cost", "0.01")
    llm = record["llm"]
    assert record["stop_reason"] == "budget"
    assert 0.01 <= llm["cost_usd"] < 0.03  # stopped at the first call after $0.01 was reached
    assert sum(s["cost_usd"] for s in llm["by_stage"].values()) == pytest.approx(
        llm["cost_usd"], abs=1e-5
    )
    calls = [e for e in read_session(tmp_path / "run" / "session.jsonl") if e["event"] == "llm"]
    costs = [cost_usd(REFERENCE_MODEL, Usage(**_counts(e["response"]["usage"]))) for e in calls]
    assert len(costs) == llm["calls"] >= 2
    assert sum(costs) == pytest.approx(llm["cost_usd"], abs=1e-5)
    assert sum(costs[:-1]) < 0.01  # every call was allowed by the cost before it


def _counts(usage: dict) -> dict:
    keys = ("input_tokens", "output_tokens", "estimated", "cached_input_tokens")
    return {k: usage[k] for k in keys if k in usage}


def test_zero_cost_limit_makes_no_call(tmp_path: Path, offline: None) -> None:
    record = _run(tmp_path, "--max-cost", "0")
    assert record["stop_reason"] == "budget"
    assert record["llm"]["calls"] == 0 and record["llm"]["cost_usd"] == 0.0


class _HugeUsage:
    """A provider whose responses carry usage of any size (say, read back from a session log)."""

    model = "openai/gpt-4.1"

    def __init__(self, n: int) -> None:
        self.n = n

    def complete(self, request: Request) -> Response:
        return Response("ok", Usage(self.n, self.n, False, self.n), 0.1, self.model, request.stage)


@pytest.mark.parametrize("n", [10**400, 10**13, -(10**400)])
def test_usage_of_any_size_never_overflows_the_cost_or_the_budget(n: int) -> None:
    llm = MeteredProvider(_HugeUsage(n), budget=Budget(max_cost=0.5))
    llm.complete(_req("tree"))
    summary = llm.meter.summary()
    json.dumps(summary)  # no 400-digit count: every number is within MAX_TOKENS
    assert 0 <= summary["input_tokens"] <= MAX_TOKENS and summary["estimated"] is True
    assert summary["cost_usd"] is not None and summary["cost_usd"] < float("inf")
    if n > 0:
        with pytest.raises(BudgetExceeded, match=r"^budget reached: \$\d+\.\d{4} spent"):
            llm.complete(_req("code"))
    assert cost_usd("openai/gpt-4.1", Usage(n, n, False)) is not None


@pytest.mark.parametrize("limit", [10**400, float("inf"), 1e308])
def test_a_cost_limit_of_any_size_is_a_limit(limit: float) -> None:
    budget = Budget(max_cost=limit)
    assert isinstance(budget.max_cost, float)
    budget.check(UsageMeter())


@pytest.mark.parametrize("limit", [-(10**400), float("nan"), "1", True])
def test_a_bad_cost_limit_is_one_line(limit: object) -> None:
    with pytest.raises(LLMConfigError, match=r"^--max-cost must be a non-negative number of USD"):
        Budget(max_cost=limit)  # type: ignore[arg-type]
    with pytest.raises(LLMConfigError) as info:
        Budget(max_cost=-(10**400))
    assert len(str(info.value)) < 120
