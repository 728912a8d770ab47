"""Oracles: each dataset mission's ``oracle.py`` judges a recorded run from its trajectory, events
and final tree only, never from the generated conditions. They are the ground truth of success.

An oracle file defines ``judge(run) -> Verdict``; it is dataset code written by hand (trusted), and
it may import numpy and ``lan2cb.bench.oracle`` helpers.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..bt import Node, load_tree
from ..errors import Problem, ValidationError
from ..mission import Mission, load_mission
from ..runtime.session import read_session
from ..sim import Trajectory
from ..world.model import World


@dataclass(frozen=True)
class Verdict:
    """An oracle's judgement: success and the reason in plain words."""

    success: bool
    reason: str


@dataclass
class Run:
    """A recorded run as an oracle sees it.

    Attributes:
        mission: the mission (its world included).
        trajectory: times (T,), robots (T, N, 2), objects (T, M, 2), ids.
        events: the session log's events.
        tree: the final behavior tree (None if the run never started).
    """

    mission: Mission
    trajectory: Trajectory
    events: list[dict[str, Any]]
    tree: Node | None = None
    result: dict[str, Any] = field(default_factory=dict)

    @property
    def world(self) -> World:
        return self.mission.world

    def robot_index(self, robot_id: int) -> int:
        return self.trajectory.robot_ids.index(robot_id)

    def robot_path(self, robot_id: int) -> np.ndarray:
        """(T, 2) positions of one robot, metres."""
        return self.trajectory.robots[:, self.robot_index(robot_id), :]

    def object_path(self, object_id: int) -> np.ndarray:
        """(T, 2) positions of one object, metres."""
        return self.trajectory.objects[:, self.trajectory.object_ids.index(object_id), :]

    def final_robots(self) -> dict[int, tuple[float, float]]:
        """Final position of every robot."""
        last = self.trajectory.robots[-1]
        return {
            rid: (float(last[i, 0]), float(last[i, 1]))
            for i, rid in enumerate(self.trajectory.robot_ids)
        }

    def final_objects(self) -> dict[int, tuple[float, float]]:
        last = self.trajectory.objects[-1]
        return {
            oid: (float(last[i, 0]), float(last[i, 1]))
            for i, oid in enumerate(self.trajectory.object_ids)
        }

    def first_time(self, predicate: Callable[[int], bool]) -> float | None:
        """The first recorded time whose frame index satisfies ``predicate`` (None if never)."""
        for k in range(len(self.trajectory.times)):
            if predicate(k):
                return float(self.trajectory.times[k])
        return None

    def events_of(self, kind: str) -> list[dict[str, Any]]:
        return [e for e in self.events if e.get("event") == kind]


def within(
    p: tuple[float, float] | np.ndarray, q: tuple[float, float] | np.ndarray, tol: float
) -> bool:
    """True if two points are at most ``tol`` metres apart."""
    return math.dist((float(p[0]), float(p[1])), (float(q[0]), float(q[1]))) <= tol


def missing_parts(
    run: Run,
    robots: Iterable[int] = (),
    regions: Iterable[int] = (),
    objects: Mapping[int, str] | None = None,
) -> list[str]:
    """What a mission's world has that the run's world lacks, so an oracle can refuse a run of
    another world: ``"robot i"``, ``"region i"``, ``"<kind> object i"`` (an object missing or of
    another kind), in that order (empty when nothing is missing).

    Example:
        missing = missing_parts(run, range(3), (1,), {0: "target"})
    """
    world = run.world
    have_robots = {r.id for r in world.robots}
    have_regions = {r.id for r in world.regions}
    kinds = {o.id: o.kind for o in world.objects}
    missing = [f"robot {i}" for i in robots if i not in have_robots]
    missing += [f"region {i}" for i in regions if i not in have_regions]
    missing += [f"{k} object {i}" for i, k in (objects or {}).items() if kinds.get(i) != k]
    return missing


def load_run(run_dir: str | Path) -> Run:
    """Read a run folder into a :class:`Run`."""
    root = Path(run_dir)
    mission = load_mission(root / "mission.yaml")
    traj_path = root / "trajectory.npz"
    if not traj_path.is_file():
        raise ValidationError(
            [Problem("", "the run has no trajectory (it never started)", str(root))]
        )
    tree_path = root / "plan" / "bt.json"
    tree = load_tree(tree_path) if tree_path.is_file() else None
    events = (
        list(read_session(root / "session.jsonl")) if (root / "session.jsonl").is_file() else []
    )
    return Run(mission, Trajectory.load(traj_path), events, tree)


def load_oracle(path: str | Path) -> Callable[[Run], Verdict]:
    """The ``judge`` function of an oracle file."""
    p = Path(path)
    spec = importlib.util.spec_from_file_location(f"lan2cb_oracle_{abs(hash(str(p.resolve())))}", p)
    if spec is None or spec.loader is None:
        raise ValidationError([Problem("", "cannot load the oracle", str(p))])
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    judge = getattr(module, "judge", None)
    if not callable(judge):
        raise ValidationError(
            [Problem("", "an oracle file must define judge(run) -> Verdict", str(p))]
        )
    return judge


def judge_run(oracle_path: str | Path, run: Run) -> Verdict:
    """Judge ``run`` with an oracle file; an oracle that crashes gives a failure naming the error."""
    judge = load_oracle(oracle_path)
    try:
        verdict = judge(run)
    except Exception as exc:  # an oracle crash on a strange run is a failed run, reported
        return Verdict(False, f"the oracle raised {type(exc).__name__}: {exc}")
    if not isinstance(verdict, Verdict):
        return Verdict(False, f"the oracle returned {type(verdict).__name__}, not a Verdict")
    return verdict
