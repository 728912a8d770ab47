"""The LAN2CB pipeline end to end: mission analysis, code generation, execution with replanning,
into a run folder with every LLM exchange logged, usage and cost counted, and the oracle's verdict.

SIGINT/SIGTERM stop a run at once wherever it is (:mod:`lan2cb.runtime.stopping`): every LLM call
is an interruptible section, so a signal while waiting for a model (or for a manual reply) ends
the planning with the stop reason ``interrupted``; the run folder is written as usual."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import BudgetExceeded, Interrupted, Lan2cbError
from ..llm import (
    LLM_EVENT,
    Budget,
    MeteredProvider,
    Provider,
    UsageMeter,
    exchange_record,
)
from ..llm.base import Request, Response
from ..llm.redact import RedactingProvider
from ..llm.usage import REFERENCE_MODEL, is_reference
from ..mission import Mission
from ..prompts import PromptBook
from ..runtime.executive import RunOutcome
from ..runtime.plan import Plan
from ..runtime.plant import Plant
from ..runtime.record import apply_oracle
from ..runtime.runfolder import Setup, SetupFailed, execute
from ..runtime.session import SessionLog
from ..runtime.stopping import StopRequest, stop_on_signals
from ..sandbox import Sandbox
from .analysis import MissionAnalyst
from .codegen import CodeGenerator, CodeMode
from .dialogue import Dialogue, PlannerStats
from .faithful import FaithfulBookkeeper
from .replanner import LLMReplanner

if TYPE_CHECKING:
    from ..viz.live import LiveView


@dataclass
class PipelineOptions:
    """How the pipeline runs: template on/off, faithful bookkeeping, when code is written
    (:data:`~.codegen.CodeMode`), repairs, budget."""

    template: bool = True
    faithful: bool = False
    code: CodeMode = "tree"
    max_repairs: int = 2
    max_calls: int | None = None
    max_cost: float | None = None


class InterruptibleProvider:
    """A provider whose calls a stop signal (SIGINT/SIGTERM) ends at once, with
    :class:`~lan2cb.errors.Interrupted` (:meth:`~lan2cb.runtime.stopping.StopRequest.interruptible`).

    Example:
        llm = InterruptibleProvider(provider, stop)
    """

    def __init__(self, inner: Provider, stop: StopRequest) -> None:
        self.inner = inner
        self.model = inner.model
        self.stop = stop

    def __repr__(self) -> str:
        return f"InterruptibleProvider({self.inner!r})"

    def complete(self, request: Request) -> Response:
        """Answer ``request`` with the wrapped provider, unless a stop signal comes first.

        Raises:
            Interrupted: a stop signal came before or during the call.
            LLMError: the wrapped provider's error.
        """
        where = f"while waiting for the LLM's answer (stage {request.stage})"
        with self.stop.interruptible(where):
            return self.inner.complete(request)


def _setup(mission: Mission, provider: Provider, options: PipelineOptions, meter: UsageMeter,
           stats: PlannerStats, seed: int | None, found: list[str],
           stop: StopRequest) -> Callable[[SessionLog, Sandbox], Setup]:  # fmt: skip
    def factory(log: SessionLog, sandbox: Sandbox) -> Setup:
        llm = MeteredProvider(
            # no stage ever sees a secret a reply echoes; a stop signal ends a call at once
            InterruptibleProvider(RedactingProvider(provider), stop),
            meter=meter,
            budget=Budget(options.max_calls, options.max_cost),
            on_exchange=lambda q, r: log.write(LLM_EVENT, **exchange_record(q, r)),
            on_error=lambda q, e: log.write("llm_error", stage=q.stage, message=str(e)),
        )
        dialogue = Dialogue(
            llm, PromptBook(), stats, options.max_repairs,
            on_reject=lambda r: log.write("rejected", **r.to_data()),
        )  # fmt: skip
        analyst = MissionAnalyst(dialogue, mission, template=options.template)
        try:
            analysis = analyst.analyse()
            log.write("analysis", mission_text=analysis.mission_text, dependencies=analysis.dependencies,
                      standardised=analysis.standardised, assumptions=analysis.assumptions)  # fmt: skip
            found.extend(analysis.assumptions)
            codegen = CodeGenerator(dialogue, analysis.mission_text, analyst.world_text, sandbox,
                                    world=mission.world, mode=options.code)  # fmt: skip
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
    """The ``llm`` part of result.json.

    ``cost_usd`` is the meter's total, the sum of ``by_stage``'s costs, at the prices the budget
    used; reference responses are priced as :data:`~lan2cb.llm.usage.REFERENCE_MODEL` (by
    :class:`~lan2cb.llm.MeteredProvider`), which ``cost_basis`` says. ``rejected_units`` counts
    the code units the gate, a dry run or a time budget rejected (and those missing from a
    reply), ``rejected_by_cause`` the same by cause, ``rejected_replies`` the whole replies
    rejected (invalid or cut off).
    """
    s = meter.summary()
    summary: dict[str, Any] = {
        "calls": s["calls"],
        "input_tokens": s["input_tokens"],
        "output_tokens": s["output_tokens"],
        "cached_input_tokens": s["cached_input_tokens"],
        "cost_usd": s["cost_usd"],
        "errors": stats.errors + s.get("errors", 0),
        "repairs": stats.repairs,
        "rejected_units": stats.rejected_units,
        "rejected_by_cause": dict(stats.rejected_by_cause),
        "rejected_replies": stats.rejected_replies,
        "tokens_estimated": s["estimated"],
        "by_stage": s["by_stage"],
    }
    priced_as = sorted(set(s.get("priced_as", {}).values()))
    if not priced_as and is_reference(provider.model):  # no call made: the basis it would have
        priced_as = [REFERENCE_MODEL]
    if priced_as:
        summary["cost_basis"] = f"{', '.join(priced_as)} prices for the reference responses"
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
    force: bool = False,
    stop: StopRequest | None = None,
    source: Path | None = None,
    plant: Plant | None = None,
    packs: Sequence[str] = (),
    on_event: Callable[[dict[str, Any]], None] | None = None,
    live: LiveView | None = None,
) -> tuple[RunOutcome | None, dict[str, Any]]:
    """Run ``mission`` with the LLM pipeline into the run folder ``out`` (``max_wall``: the
    executive's wall-clock limit, seconds; ``force``: replace an earlier run in ``out``;
    ``stop``: the stop request SIGINT/SIGTERM go to, default one of its own; ``source``: the
    mission's folder, recorded for running it again; ``plant``: a ROS 2 fleet to drive instead
    of the simulator; ``packs``: behavior packs added to the mission's own; ``on_event``: sees
    every session event as written; ``live``: a live view the run is sent to; see
    :func:`..runtime.runfolder.execute`)."""
    opts = options or PipelineOptions()
    if plant is not None:  # plan for the positions the fleet measured
        mission = mission.model_copy(update={"world": plant.world})
    meter = UsageMeter()
    stats = PlannerStats()
    assumptions: list[str] = []

    def finalize(outcome: RunOutcome | None, record: dict[str, Any]) -> None:
        record["model"] = provider.model
        record["template"] = opts.template
        record["faithful"] = opts.faithful
        record["code"] = opts.code
        record["llm"] = llm_summary(provider, meter, stats)
        record["assumptions"] = list(assumptions)
        apply_oracle(oracle, outcome, record, out)

    config = {"mode": "llm", "model": provider.model, "template": opts.template,
              "faithful": opts.faithful, "code": opts.code,
              "max_repairs": opts.max_repairs}  # fmt: skip
    with stop_on_signals(stop) as active:
        return execute(
            mission, _setup(mission, provider, opts, meter, stats, seed, assumptions, active),
            out, seed=seed, gif=gif, max_time=max_time, max_wall=max_wall, on_tick=on_tick,
            config=config, finalize=finalize, force=force, stop=active, source=source, plant=plant,
            packs=packs, on_event=on_event, live=live,
        )  # fmt: skip


def replay_llm_run(
    run_dir: Path, out: Path, *, gif: bool = False, live: LiveView | None = None
) -> tuple[RunOutcome | None, dict[str, Any]]:
    """Re-run a recorded LLM run with the same options, its LLM answers served from its own
    session log (no LLM is called), into ``out``."""
    from ..llm import ReplayProvider
    from ..runtime.replay import replay_max_time
    from ..runtime.session import read_session

    events = list(read_session(run_dir / "session.jsonl"))
    config = next((e for e in events if e["event"] == "config"), {})
    start = next((e for e in events if e["event"] == "run_start"), {})
    options = PipelineOptions(
        template=config.get("template", True),
        faithful=config.get("faithful", False),
        code=config.get("code", "ready"),  # runs recorded before the whole-tree mode
        max_repairs=config.get("max_repairs", 2),
    )
    from ..mission import load_mission

    mission = load_mission(run_dir / "mission.yaml")
    oracle = None
    result_path = run_dir / "result.json"
    if result_path.is_file():
        import json

        try:
            recorded = json.loads(result_path.read_text(encoding="utf-8"))
        except (OSError, ValueError, RecursionError):  # a damaged result.json: no oracle then
            recorded = {}
        recorded = recorded if isinstance(recorded, dict) else {}
        oracle_path = recorded.get("oracle")
        if isinstance(oracle_path, str) and oracle_path and Path(oracle_path).is_file():
            oracle = Path(oracle_path)
    source = config.get("source")
    return run_mission(
        mission, ReplayProvider(run_dir / "session.jsonl"), out, options=options, oracle=oracle,
        seed=start.get("seed", config.get("seed")), gif=gif, max_time=replay_max_time(events),
        source=Path(source) if source else None, live=live,
    )  # fmt: skip
