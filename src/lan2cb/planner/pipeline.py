"""The LAN2CB pipeline end to end: mission analysis, code generation, execution with replanning,
into a run folder with every LLM exchange logged, usage and cost counted, and the oracle's verdict."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..bench.oracle import judge_run, load_run
from ..errors import BudgetExceeded, Interrupted, Lan2cbError
from ..llm import (
    LLM_EVENT,
    Budget,
    MeteredProvider,
    Provider,
    UsageMeter,
    cost_usd,
    exchange_record,
)
from ..llm.base import Usage
from ..mission import Mission
from ..prompts import PromptBook
from ..runtime.executive import RunOutcome
from ..runtime.plan import Plan
from ..runtime.runfolder import Setup, SetupFailed, execute
from ..runtime.session import SessionLog
from ..sandbox import Sandbox
from .analysis import MissionAnalyst
from .codegen import CodeGenerator
from .dialogue import Dialogue, PlannerStats
from .faithful import FaithfulBookkeeper
from .replanner import LLMReplanner

REFERENCE_PRICES = "openai/gpt-4.1"
"""Scripted reference responses stand for what a strong model writes; their cost is shown at this
model's prices (and labelled so)."""


@dataclass
class PipelineOptions:
    """How the pipeline runs: template on/off, faithful bookkeeping, repairs, budget."""

    template: bool = True
    faithful: bool = False
    max_repairs: int = 2
    max_calls: int | None = None
    max_cost: float | None = None


def _setup(mission: Mission, provider: Provider, options: PipelineOptions, meter: UsageMeter,
           stats: PlannerStats, seed: int | None,
           found: list[str]) -> Callable[[SessionLog, Sandbox], Setup]:  # fmt: skip
    def factory(log: SessionLog, sandbox: Sandbox) -> Setup:
        llm = MeteredProvider(
            provider,
            meter=meter,
            budget=Budget(options.max_calls, options.max_cost),
            on_exchange=lambda q, r: log.write(LLM_EVENT, **exchange_record(q, r)),
            on_error=lambda q, e: log.write("llm_error", stage=q.stage, message=str(e)),
        )
        dialogue = Dialogue(llm, PromptBook(), stats, options.max_repairs)
        analyst = MissionAnalyst(dialogue, mission, template=options.template)
        try:
            analysis = analyst.analyse()
            log.write("analysis", mission_text=analysis.mission_text, dependencies=analysis.dependencies,
                      standardised=analysis.standardised, assumptions=analysis.assumptions)  # fmt: skip
            found.extend(analysis.assumptions)
            codegen = CodeGenerator(dialogue, analysis.mission_text, analyst.world_text, sandbox,
                                    world=mission.world)  # fmt: skip
            plan = Plan(analysis.tree)
        except BudgetExceeded as exc:
            raise SetupFailed("budget", str(exc)) from None
        except Interrupted as exc:
            raise SetupFailed("interrupted", str(exc)) from None
        except Lan2cbError as exc:
            raise SetupFailed("llm_error", str(exc)) from None
        keeper = FaithfulBookkeeper(dialogue) if options.faithful else None
        return Setup(
            plan,
            units=codegen,
            replanner=LLMReplanner(analyst, analysis),
            select_ready=keeper.select_ready if keeper else None,
            apply_finish=keeper.apply_finish if keeper else None,
        )

    return factory


def llm_summary(provider: Provider, meter: UsageMeter, stats: PlannerStats) -> dict[str, Any]:
    """The ``llm`` part of result.json."""
    s = meter.summary()
    summary: dict[str, Any] = {
        "calls": s["calls"],
        "input_tokens": s["input_tokens"],
        "output_tokens": s["output_tokens"],
        "cached_input_tokens": s["cached_input_tokens"],
        "cost_usd": s["cost_usd"],
        "errors": stats.errors + s.get("errors", 0),
        "repairs": stats.repairs,
        "tokens_estimated": s["estimated"],
        "by_stage": s["by_stage"],
    }
    if provider.model.startswith(("scripted/", "replay/scripted/")):
        usage = Usage(s["input_tokens"], s["output_tokens"], True)
        summary["cost_usd"] = cost_usd(REFERENCE_PRICES, usage)
        summary["cost_basis"] = f"{REFERENCE_PRICES} prices for the reference responses"
    return summary


def run_mission(
    mission: Mission,
    provider: Provider,
    out: Path,
    *,
    options: PipelineOptions | None = None,
    oracle: Path | None = None,
    seed: int | None = None,
    gif: bool = True,
    max_time: float | None = None,
    max_wall: float | None = None,
    on_tick: Callable[[float], None] | None = None,
) -> tuple[RunOutcome | None, dict[str, Any]]:
    """Run ``mission`` with the LLM pipeline into the run folder ``out`` (``max_wall``: the
    executive's wall-clock limit, seconds; see :func:`..runtime.runfolder.execute`)."""
    opts = options or PipelineOptions()
    meter = UsageMeter()
    stats = PlannerStats()
    assumptions: list[str] = []

    def finalize(outcome: RunOutcome | None, record: dict[str, Any]) -> None:
        record["model"] = provider.model
        record["template"] = opts.template
        record["faithful"] = opts.faithful
        record["llm"] = llm_summary(provider, meter, stats)
        record["assumptions"] = list(assumptions)
        if oracle is not None:
            record["oracle"] = str(oracle)
        if oracle is not None and outcome is not None:
            verdict = judge_run(oracle, load_run(out))
            record["success"] = verdict.success
            record["verdict"] = verdict.reason
        elif oracle is not None:
            record["success"] = False
            record["verdict"] = "the run never started"

    config = {"mode": "llm", "model": provider.model, "template": opts.template,
              "faithful": opts.faithful, "max_repairs": opts.max_repairs}  # fmt: skip
    return execute(
        mission, _setup(mission, provider, opts, meter, stats, seed, assumptions), out, seed=seed,
        gif=gif, max_time=max_time, max_wall=max_wall, on_tick=on_tick, config=config,
        finalize=finalize,
    )  # fmt: skip


def replay_llm_run(
    run_dir: Path, out: Path, *, gif: bool = False
) -> tuple[RunOutcome | None, dict[str, Any]]:
    """Re-run a recorded LLM run with the same options, its LLM answers served from its own
    session log (no LLM is called), into ``out``."""
    from ..llm import ReplayProvider
    from ..runtime.runfolder import replay_max_time
    from ..runtime.session import read_session

    events = list(read_session(run_dir / "session.jsonl"))
    config = next((e for e in events if e["event"] == "config"), {})
    start = next((e for e in events if e["event"] == "run_start"), {})
    options = PipelineOptions(
        template=config.get("template", True),
        faithful=config.get("faithful", False),
        max_repairs=config.get("max_repairs", 2),
    )
    from ..mission import load_mission

    mission = load_mission(run_dir / "mission.yaml")
    oracle = None
    result_path = run_dir / "result.json"
    if result_path.is_file():
        import json

        recorded = json.loads(result_path.read_text(encoding="utf-8"))
        oracle_path = recorded.get("oracle")
        oracle = Path(oracle_path) if oracle_path and Path(oracle_path).is_file() else None
    return run_mission(
        mission, ReplayProvider(run_dir / "session.jsonl"), out, options=options, oracle=oracle,
        seed=start.get("seed", config.get("seed")), gif=gif, max_time=replay_max_time(events),
    )  # fmt: skip
