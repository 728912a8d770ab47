"""Replaying a recorded run: the same plan, units and replans, no LLM, and the trajectories
compared frame by frame."""

from __future__ import annotations

from collections import defaultdict, deque
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..behaviors.packs import check_recorded
from ..bt import Node, tree_from_data
from ..errors import Problem, ValidationError
from ..mission import load_mission
from ..sim import Trajectory
from .folder import RunFiles, RunLock, claim_run_folder
from .outcome import RunOutcome
from .plan import Plan, Unit
from .runfolder import Setup, execute
from .session import read_session
from .stopping import StopRequest

if TYPE_CHECKING:
    from ..viz.live import LiveView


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

    def replan(
        self, tree: Node, node: Node, state: dict[str, Any], *, memory: dict[str, Any] | None = None
    ) -> Plan | None:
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
    plant: str | None = None
    """What the recording drove when it was not the simulator (a ROS 2 fleet): the replay runs on
    the simulator, so differences are expected."""
    deviation_m: float = 0.0
    """The largest distance between a recorded and a replayed robot position (common frames)."""


def replay(
    run_dir: str | Path,
    out: Path | None = None,
    *,
    gif: bool = False,
    llm_replay: Callable[[Path, Path, bool], tuple[RunOutcome | None, dict[str, Any]]]
    | None = None,
    force: bool = False,
    stop: StopRequest | None = None,
    live: LiveView | None = None,
) -> ReplayReport:
    """Re-run a recorded run from its folder with no LLM and compare the trajectories.

    A run of a fixed plan is re-run from the units it deployed; an LLM run is re-run by
    ``llm_replay`` (the planner's pipeline with the recorded answers), so token counts reproduce too.
    The replay goes to ``out`` (default: ``<run_dir>/replay``, replaced each time); an ``out`` that
    is not empty is refused unless ``force`` (as for a run). The recorded folder is locked while
    it is read (a run still writing it is refused). ``stop``: the stop request SIGINT/SIGTERM go
    to during a fixed plan's replay (default: one of its own). ``live``: a live view the fixed
    plan's replay is sent to (an LLM run's ``llm_replay`` brings its own).
    """
    files = RunFiles(Path(run_dir))
    check_run_files(files)
    with RunLock(files.root, "replay"):
        target = out or files.root / "replay"
        # claim the target now: refused early if busy, not empty or unsafe; the run claims it again
        claim_run_folder(target, force=force or out is None, purpose="replay").release()
        return _replay(files, target, gif, llm_replay, stop, live)


def check_run_files(files: RunFiles) -> None:
    """Raise :class:`ValidationError` unless the folder has what a replay or a render reads."""
    for needed in (files.session, files.mission, files.trajectory):
        if not needed.is_file():
            raise ValidationError(
                [Problem("", f"not a run folder: {needed.name} is missing", str(files.root))]
            )


def _replay(
    files: RunFiles,
    target: Path,
    gif: bool,
    llm_replay: Callable[[Path, Path, bool], tuple[RunOutcome | None, dict[str, Any]]] | None,
    stop: StopRequest | None,
    live: LiveView | None = None,
) -> ReplayReport:
    events = list(read_session(files.session))
    config = next((e for e in events if e["event"] == "config"), {})
    start = next((e for e in events if e["event"] == "run_start"), None)
    if start is None:
        raise ValidationError(
            [Problem("", "the session log has no run_start event", str(files.session))]
        )
    check_recorded(config.get("packs") or [], str(files.root))
    if config.get("mode") == "llm" and llm_replay is not None:
        outcome, record = llm_replay(files.root, target, gif)
        return _compare(files, target, outcome, record, config.get("plant"))
    mission = load_mission(files.mission)
    units = RecordedUnits(events)
    mission_unit = units.take("mission_finished")
    plan = Plan(tree_from_data(start["tree"]))
    if mission_unit is not None:
        plan.add(mission_unit)
    outcome, record = execute(
        mission, Setup(plan, units=units, replanner=RecordedReplanner(events)), target,
        seed=start.get("seed"), gif=gif, condition_every=config.get("condition_every", 1),
        max_time=replay_max_time(events), config={"mode": "plan"}, stop=stop,
        source=Path(config["source"]) if config.get("source") else None, live=live,
    )  # fmt: skip
    return _compare(files, target, outcome, record, config.get("plant"))


def replay_max_time(events: list[dict[str, Any]]) -> float | None:
    """The simulated-time limit a replay of a recorded run uses: the recorded one, or, for a run
    stopped by its wall-clock limit or interrupted (neither reproduces), the simulated time it
    stopped at, so the replay stops at the same tick."""
    config = next((e for e in events if e["event"] == "config"), {})
    end = next((e for e in reversed(events) if e["event"] == "run_end"), None)
    unrepeatable = ("max_wall", "interrupted")
    if end is not None and end.get("reason") in unrepeatable and end.get("t") is not None:
        return float(end["t"])
    return config.get("max_time")


def _compare(
    files: RunFiles,
    target: Path,
    outcome: RunOutcome | None,
    record: dict[str, Any],
    plant: str | None = None,
) -> ReplayReport:
    recorded = Trajectory.load(files.trajectory)
    fresh = Trajectory.load(RunFiles(target).trajectory)
    first = _first_difference(recorded, fresh)
    n = min(len(recorded.times), len(fresh.times))
    gap = np.linalg.norm(recorded.robots[:n] - fresh.robots[:n], axis=-1) if n else np.zeros(1)
    return ReplayReport(first is None, fresh.robots.shape[0], first, outcome, record, plant,
                        float(gap.max()) if gap.size else 0.0)  # fmt: skip


def _first_difference(a: Trajectory, b: Trajectory) -> int | None:
    n = min(len(a.times), len(b.times))
    for name in ("robots", "objects"):
        x, y = getattr(a, name)[:n], getattr(b, name)[:n]
        diff = np.flatnonzero(~np.all(np.isclose(x, y, rtol=0, atol=1e-9).reshape(n, -1), axis=1))
        if len(diff):
            return int(diff[0])
    return None if len(a.times) == len(b.times) else n
