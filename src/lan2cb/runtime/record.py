"""The record of a run, ``result.json`` (DESIGN section 6), and the oracle's verdict in it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..mission import Mission
from ..world.io import world_to_data
from .outcome import RunOutcome

EMPTY_LLM: dict[str, Any] = {
    "calls": 0, "input_tokens": 0, "output_tokens": 0, "cost_usd": 0.0, "errors": 0, "repairs": 0,
    "rejected_units": 0, "rejected_replies": 0,
}  # fmt: skip


def mission_to_data(mission: Mission) -> dict[str, Any]:
    """The mission as plain data with its world inline."""
    data = mission.model_dump(mode="json", exclude={"world"}, exclude_none=True)
    if not data.get("packs"):
        data.pop("packs", None)
    data["world"] = world_to_data(mission.world)
    return data


def result_record(mission: Mission, outcome: RunOutcome, **extra: Any) -> dict[str, Any]:
    """The ``result.json`` of a run (DESIGN section 6 plus the executive's counts).

    ``started`` is true (false in :func:`failed_record`); ``final_statuses`` shows a node still
    running at the end as ``Stopped`` (:mod:`.outcome`); ``faults`` counts the faults and
    ``fault_list`` lists them (unit, node, kind, error, message, t, effect); ``fault_decided`` is
    true when a fault decided the outcome (a node failed because its unit faulted, or the
    mission-finish unit faulted)."""
    record: dict[str, Any] = {
        "mission": mission.id,
        "model": None,
        "template": None,
        "success": None,
        "started": True,
        "mission_finished": outcome.mission_finished,
        "stop_reason": outcome.stop_reason,
        "stop_message": outcome.stop_message,
        "sim_time_s": round(outcome.sim_time, 6),
        "ticks": outcome.ticks,
        "wall_s": round(outcome.wall_s, 3),
        "llm": dict(EMPTY_LLM),
        "faults": outcome.faults,
        "fault_list": list(outcome.fault_list),
        "fault_decided": outcome.fault_decided,
        "gate_failures": outcome.gate_failures,
        "replans": outcome.replans,
        "shield": outcome.shield,
        "final_statuses": outcome.final_statuses,
        "unit_times": dict(outcome.unit_times),
        "sandbox": dict(outcome.sandbox),
    }
    if outcome.stop_reason in ("budget", "error", "interrupted"):
        record["message"] = outcome.stop_message
    record.update(extra)
    return record


def failed_record(mission: Mission, reason: str, message: str) -> dict[str, Any]:
    """The result record of a run that never started (``started`` false): its planning failed,
    was interrupted or spent the budget."""
    return {
        "mission": mission.id, "model": None, "template": None, "success": None,
        "started": False, "mission_finished": False, "stop_reason": reason, "stop_message": message,
        "message": message, "sim_time_s": 0.0, "ticks": 0, "wall_s": 0.0, "llm": dict(EMPTY_LLM),
        "faults": 0, "fault_list": [], "fault_decided": False, "gate_failures": 0, "replans": 0,
        "shield": {}, "final_statuses": {},
    }  # fmt: skip


def apply_oracle(
    oracle: Path | None, outcome: RunOutcome | None, record: dict[str, Any], run_dir: Path
) -> None:
    """Put the oracle's verdict on the run in ``run_dir`` into ``record`` (``success``,
    ``verdict``, ``oracle``); a run that never started fails, saying why."""
    if oracle is None:
        return
    from ..bench.oracle import judge_run, load_run

    record["oracle"] = str(oracle)
    if outcome is None:
        record["success"] = False
        record["verdict"] = f"the run never started ({record.get('stop_reason', 'setup failed')})"
        return
    verdict = judge_run(oracle, load_run(run_dir))
    record["success"] = verdict.success
    record["verdict"] = verdict.reason
