"""Running a plan into a run folder (DESIGN section 6) and replaying a recorded run.

A run folder holds ``mission.yaml`` (the mission with its world inline, so the folder is
self-contained), ``session.jsonl``, ``plan/`` (the latest tree and every deployed unit),
``trajectory.npz``, ``result.json`` and ``replay.gif``.
"""

from __future__ import annotations

import json
from collections import defaultdict, deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..bt import Node, tree_from_data
from ..errors import Lan2cbError, Problem, ValidationError
from ..mission import Mission, load_mission, mission_path
from ..sandbox import Sandbox
from ..sim import Trajectory
from ..viz.animation import StatusFrame, save_gif
from ..world.io import world_to_data
from .executive import Executive, Replanner, RunOutcome, UnitSource, timeline_frame
from .plan import Plan, Unit, load_plan
from .session import SessionLog, read_session


class FixtureReplanner:
    """Serves hand-written replans: ``plan/replans/<idx>/`` replaces the plan when action <idx>'s
    trigger fires."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def replan(self, tree: Node, node: Node, state: dict[str, Any]) -> Plan | None:
        path = self.folder / str(node.idx)
        return load_plan(path, complete=False) if path.is_dir() else None


def mission_to_data(mission: Mission) -> dict[str, Any]:
    """The mission as plain data with its world inline."""
    data = mission.model_dump(mode="json", exclude={"world"}, exclude_none=True)
    data["world"] = world_to_data(mission.world)
    return data


CALL_BUDGET_S = 0.25
"""Soft time budget of one unit call in runs, seconds: a guard against runaway code, generous enough
that a first call planning many paths on a loaded machine is not mistaken for one."""

EMPTY_LLM: dict[str, Any] = {
    "calls": 0, "input_tokens": 0, "output_tokens": 0, "cost_usd": 0.0, "errors": 0, "repairs": 0,
}  # fmt: skip


def result_record(mission: Mission, outcome: RunOutcome, **extra: Any) -> dict[str, Any]:
    """The ``result.json`` of a run (DESIGN section 6 plus the executive's counts)."""
    record: dict[str, Any] = {
        "mission": mission.id,
        "model": None,
        "template": None,
        "success": None,
        "mission_finished": outcome.mission_finished,
        "stop_reason": outcome.stop_reason,
        "stop_message": outcome.stop_message,
        "sim_time_s": round(outcome.sim_time, 6),
        "ticks": outcome.ticks,
        "wall_s": round(outcome.wall_s, 3),
        "llm": {
            "calls": 0,
            "input_tokens": 0,
            "output_tokens": 0,
            "cost_usd": 0.0,
            "errors": 0,
            "repairs": 0,
        },
        "faults": outcome.faults,
        "gate_failures": outcome.gate_failures,
        "replans": outcome.replans,
        "shield": outcome.shield,
        "final_statuses": {str(n.idx): n.status for n in outcome.tree.iter_nodes()},
        "unit_times": dict(outcome.unit_times),
        "sandbox": dict(outcome.sandbox),
    }
    if outcome.stop_reason in ("budget", "error", "interrupted"):
        record["message"] = outcome.stop_message
    record.update(extra)
    return record


@dataclass
class RunFiles:
    """Where a run folder's files are."""

    root: Path

    @property
    def session(self) -> Path:
        return self.root / "session.jsonl"

    @property
    def result(self) -> Path:
        return self.root / "result.json"

    @property
    def trajectory(self) -> Path:
        return self.root / "trajectory.npz"

    @property
    def gif(self) -> Path:
        return self.root / "replay.gif"

    @property
    def mission(self) -> Path:
        return self.root / "mission.yaml"

    @property
    def plan(self) -> Path:
        return self.root / "plan"


@dataclass
class Setup:
    """What the executive runs: a plan, where units of newly ready actions come from, the replanner
    and (for ``--faithful``) LLM-driven tree bookkeeping."""

    plan: Plan
    units: UnitSource | None = None
    replanner: Replanner | None = None
    select_ready: Callable[[Node], list[Node]] | None = None
    apply_finish: Callable[[Node, int, bool], Node] | None = None


SetupFactory = Callable[[SessionLog, Sandbox], Setup]
"""Builds the setup once the session log and the sandbox exist (the LLM stages log and dry-run)."""


class SetupFailed(Lan2cbError):
    """Preparing the run failed (an LLM that gave up, a budget spent before the run started)."""

    def __init__(self, reason: str, message: str) -> None:
        self.reason = reason
        super().__init__(message)


def execute(
    mission: Mission,
    setup: Plan | Setup | SetupFactory,
    out: Path,
    *,
    seed: int | None = None,
    gif: bool = True,
    condition_every: int = 1,
    max_time: float | None = None,
    max_wall: float | None = None,
    on_tick: Callable[[float], None] | None = None,
    config: dict[str, Any] | None = None,
    finalize: Callable[[RunOutcome | None, dict[str, Any]], None] | None = None,
) -> tuple[RunOutcome | None, dict[str, Any]]:
    """Run a mission into the run folder ``out``; returns the outcome (None if setup failed) and
    the result record. The session log is written as the run goes, so a killed run leaves it
    readable. ``max_wall`` bounds the executive's run in wall-clock seconds (stop reason
    "max_wall"; the planning before it is not counted). ``finalize`` may add to the record (LLM
    usage, the oracle's verdict) before it is written."""
    files = RunFiles(out)
    out.mkdir(parents=True, exist_ok=True)
    files.session.unlink(missing_ok=True)
    files.mission.write_text(
        yaml.safe_dump(mission_to_data(mission), sort_keys=False), encoding="utf-8"
    )
    outcome: RunOutcome | None = None
    with (
        SessionLog(files.session) as log,
        Sandbox(mission.world, call_budget_s=CALL_BUDGET_S) as sandbox,
    ):
        log.write(
            "config",
            seed=seed,
            condition_every=condition_every,
            max_time=max_time,
            max_wall=max_wall,
            **(config or {}),
        )
        try:
            if isinstance(setup, Plan):
                ready = Setup(setup)
            else:
                ready = setup(log, sandbox) if callable(setup) else setup
        except SetupFailed as exc:
            log.write("error", message=str(exc), reason=exc.reason)
            record = failed_record(mission, exc.reason, str(exc))
            record["sandbox"] = dict(sandbox.hardening)
        else:
            executive = Executive(
                mission, ready.plan, log, units=ready.units, replanner=ready.replanner, seed=seed,
                condition_every=condition_every, on_tick=on_tick, sandbox=sandbox,
                select_ready=ready.select_ready, apply_finish=ready.apply_finish,
            )  # fmt: skip
            outcome = executive.run(max_time=max_time, max_wall=max_wall)
            final = Plan(outcome.tree, {u.unit_id: u for u in outcome.deployed.values()})
            final.save(files.plan)
            traj = executive.sim.trajectory
            traj.save(files.trajectory)
            record = result_record(mission, outcome, seed=executive.sim.seed)
            if gif:
                save_gif(mission.world, traj.times, traj.robots, traj.objects, files.gif,
                         outcome.timeline, title=mission.id)  # fmt: skip
        if finalize is not None:
            finalize(outcome, record)
    files.result.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    if outcome is not None:
        write_report_if_available(out)
    return outcome, record


def failed_record(mission: Mission, reason: str, message: str) -> dict[str, Any]:
    """The result record of a run that could not start."""
    return {
        "mission": mission.id, "model": None, "template": None, "success": False,
        "mission_finished": False, "stop_reason": reason, "message": message, "sim_time_s": 0.0,
        "ticks": 0, "wall_s": 0.0, "llm": dict(EMPTY_LLM), "faults": 0, "gate_failures": 0,
        "replans": 0, "shield": {}, "final_statuses": {},
    }  # fmt: skip


def run_plan_folder(
    folder: str | Path, out: Path, **options: Any
) -> tuple[RunOutcome, dict[str, Any]]:
    """Run a hand-written plan folder (``mission.yaml`` + ``plan/``) into the run folder ``out``."""
    root = Path(folder)
    if root.is_file():
        root = root.parent
    mission = load_mission(mission_path(root))
    plan_dir = root / "plan"
    if not plan_dir.is_dir():
        raise ValidationError([Problem("", "no plan/ folder next to mission.yaml", str(root))])
    plan = load_plan(plan_dir)
    replans = plan_dir / "replans"
    replanner = FixtureReplanner(replans) if replans.is_dir() else None
    return execute(
        mission, Setup(plan, replanner=replanner), out, config={"mode": "plan"}, **options
    )


class RecordedUnits:
    """Serves the units a recorded run deployed, in the order it deployed them."""

    def __init__(self, events: list[dict[str, Any]]) -> None:
        self.queues: dict[str, deque[Unit]] = defaultdict(deque)
        for e in events:
            if e["event"] == "deploy":
                self.queues[e["unit"]].append(
                    Unit(e["unit"], e["kind"], e["source"], e.get("node"))
                )

    def take(self, uid: str) -> Unit | None:
        queue = self.queues.get(uid)
        return queue.popleft() if queue else None

    def units_for(self, tree: Node, nodes: list[Node], state: dict[str, Any]) -> list[Unit]:
        out = []
        for node in nodes:
            for kind in ("execute", "trigger", "finished"):
                unit = self.take(f"node{node.idx}.{kind}")
                if unit is not None:
                    out.append(unit)
        return out


class RecordedReplanner:
    """Serves the replans of a recorded run, in order."""

    def __init__(self, events: list[dict[str, Any]]) -> None:
        self.replans = deque(e for e in events if e["event"] == "replan")

    def replan(self, tree: Node, node: Node, state: dict[str, Any]) -> Plan | None:
        if not self.replans:
            return None
        event = self.replans.popleft()
        if "tree" not in event:
            return None
        return Plan(tree_from_data(event["tree"]))


@dataclass
class ReplayReport:
    """How a replay compares with the recording."""

    identical: bool
    ticks: int
    first_difference: int | None
    outcome: RunOutcome | None
    record: dict[str, Any]


def replay(
    run_dir: str | Path,
    out: Path | None = None,
    *,
    gif: bool = False,
    llm_replay: Callable[[Path, Path, bool], tuple[RunOutcome | None, dict[str, Any]]]
    | None = None,
) -> ReplayReport:
    """Re-run a recorded run from its folder with no LLM and compare the trajectories.

    A run of a fixed plan is re-run from the units it deployed; an LLM run is re-run by
    ``llm_replay`` (the planner's pipeline with the recorded answers), so token counts reproduce too.
    """
    files = RunFiles(Path(run_dir))
    for needed in (files.session, files.mission, files.trajectory):
        if not needed.is_file():
            raise ValidationError(
                [Problem("", f"not a run folder: {needed.name} is missing", str(files.root))]
            )
    events = list(read_session(files.session))
    config = next((e for e in events if e["event"] == "config"), {})
    start = next((e for e in events if e["event"] == "run_start"), None)
    if start is None:
        raise ValidationError(
            [Problem("", "the session log has no run_start event", str(files.session))]
        )
    target = out or files.root / "replay"
    if config.get("mode") == "llm" and llm_replay is not None:
        outcome, record = llm_replay(files.root, target, gif)
        return _compare(files, target, outcome, record)
    mission = load_mission(files.mission)
    units = RecordedUnits(events)
    mission_unit = units.take("mission_finished")
    plan = Plan(tree_from_data(start["tree"]))
    if mission_unit is not None:
        plan.add(mission_unit)
    outcome, record = execute(
        mission, Setup(plan, units=units, replanner=RecordedReplanner(events)), target,
        seed=start.get("seed"), gif=gif, condition_every=config.get("condition_every", 1),
        max_time=replay_max_time(events), config={"mode": "plan"},
    )  # fmt: skip
    return _compare(files, target, outcome, record)


def replay_max_time(events: list[dict[str, Any]]) -> float | None:
    """The simulated-time limit a replay of a recorded run uses: the recorded one, or, for a run
    stopped by its wall-clock limit (which does not reproduce), the simulated time it stopped at,
    so the replay stops at the same tick."""
    config = next((e for e in events if e["event"] == "config"), {})
    end = next((e for e in reversed(events) if e["event"] == "run_end"), None)
    if end is not None and end.get("reason") == "max_wall" and end.get("t") is not None:
        return float(end["t"])
    return config.get("max_time")


def _compare(
    files: RunFiles, target: Path, outcome: RunOutcome | None, record: dict[str, Any]
) -> ReplayReport:
    recorded = Trajectory.load(files.trajectory)
    fresh = Trajectory.load(RunFiles(target).trajectory)
    first = _first_difference(recorded, fresh)
    return ReplayReport(first is None, fresh.robots.shape[0], first, outcome, record)


def _first_difference(a: Trajectory, b: Trajectory) -> int | None:
    n = min(len(a.times), len(b.times))
    for name in ("robots", "objects"):
        x, y = getattr(a, name)[:n], getattr(b, name)[:n]
        diff = np.flatnonzero(~np.all(np.isclose(x, y, rtol=0, atol=1e-9).reshape(n, -1), axis=1))
        if len(diff):
            return int(diff[0])
    return None if len(a.times) == len(b.times) else n


def timeline_from_session(events: list[dict[str, Any]]) -> list[StatusFrame]:
    """The tree's statuses over time, from the ``tree`` events of a session log."""
    return [
        timeline_frame(tree_from_data(e["tree"]), float(e.get("t", 0.0)))
        for e in events
        if e.get("event") == "tree"
    ]


def render(run_dir: str | Path, *, gif: bool = True) -> list[Path]:
    """(Re)draw a run folder's ``replay.gif`` (and its report, when the report module is there)."""
    files = RunFiles(Path(run_dir))
    for needed in (files.session, files.mission, files.trajectory):
        if not needed.is_file():
            raise ValidationError(
                [Problem("", f"not a run folder: {needed.name} is missing", str(files.root))]
            )
    written = []
    if gif:
        mission = load_mission(files.mission)
        traj = Trajectory.load(files.trajectory)
        timeline = timeline_from_session(list(read_session(files.session)))
        written.append(
            save_gif(
                mission.world,
                traj.times,
                traj.robots,
                traj.objects,
                files.gif,
                timeline,
                title=mission.id,
            )
        )
    written += write_report_if_available(files.root)
    return written


def write_report_if_available(run_dir: Path) -> list[Path]:
    """Write ``report.html`` into a run folder (the report renderer lives in :mod:`lan2cb.viz`)."""
    try:
        from ..viz.report import write_report
    except ImportError:  # pragma: no cover - the report module ships with the package
        return []
    return [write_report(run_dir)]
