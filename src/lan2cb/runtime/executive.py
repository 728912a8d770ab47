"""The executive: runs a plan on the simulator (or a ROS 2 fleet in its place) until the mission
finishes.

Each tick: snapshot -> execute units (in the sandbox) -> commands -> controller -> shield ->
plant step (the simulator's, or a fleet's: send Twists, wait for ``dt``, read poses). Trigger, finish and mission-finish units are evaluated every ``condition_every``
ticks. An action that finishes advances the tree (deterministic semantics) and the newly ready
actions get their units deployed; a trigger calls the replanner. Every event goes to the session log.
A stop request (SIGINT/SIGTERM, :mod:`.stopping`) is checked before every tick and ends the run
with the stop reason ``interrupted``.

Faults. A unit that faults (an error, a budget, a Timeout, a crash, a protocol breach, a bad return
value: the sandbox disables it) or that the gate rejects when its node starts takes its node down:
the node ends as ``Failure`` in the same step (a ``node_failed`` event says which unit and why), its
robots hold, and neither its ``finished`` nor its ``trigger`` is asked again. A faulted
mission-finish unit can no longer end the run (it ends when the tree is done or at a limit). Every
fault is a ``fault`` event and an entry of :attr:`RunOutcome.fault_list`; a fault that failed a node
or the mission unit makes :attr:`RunOutcome.fault_decided` true.

Command progress. Each start of a node gets a token; the controller knows which node drives each
robot and which node gave its current command, and ``state.robot(i).command_done`` is False for a
robot whose driving node has not commanded it yet (a hold left from before the node started, or one
the executive imposed, is not the node's command).
"""

from __future__ import annotations

import itertools
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..behaviors.controller import Controller
from ..bt import (
    Node,
    finish_action,
    is_done,
    ready_actions,
    reconcile,
    render_text,
    start,
    validate_tree,
)
from ..errors import BudgetExceeded, Interrupted, Lan2cbError
from ..mission import Mission
from ..sandbox import GateError, Sandbox
from ..sandbox.results import CallResult
from ..sim import Simulator
from ..viz.animation import StatusFrame
from .actuation import Actuator
from .outcome import (
    Deployment,
    FaultRecord,
    RunOutcome,
    node_key,
    running_nodes,
    stop_message,
    stopped_frame,
    timeline_frame,
)
from .plan import MISSION_UNIT, Plan, Unit, UnitKind, unit_id
from .plant import Plant
from .session import SessionLog
from .snapshot import NodeClock, dynamic_state, expand_state
from .sources import PlanUnits, Replanner, UnitSource
from .stopping import StopRequest
from .stuck import StuckWatch, stuck_message

__all__ = ["DEFAULT_MAX_WALL_S", "Executive", "PlanUnits", "Replanner", "RunOutcome", "UnitSource",
           "timeline_frame"]  # fmt: skip

DEFAULT_MAX_WALL_S = 600.0
"""Default wall-clock limit of one run on the command line (``--max-wall``), seconds."""


@dataclass
class _Deployed:
    node: Node
    execute: str | None
    trigger: str | None
    finished: str | None
    token: int = -1
    """This start of the node (the controller's driver and issuer of its robots' commands)."""
    fresh: bool = True
    """True until the node's first control step is over: its trigger and finished are first
    called on its second step, once its execute's commands are the robots' commands."""


class Executive:
    """Runs one mission's plan to completion.

    Args:
        mission: the mission (world and limits).
        plan: the initial tree and the mission-finish unit (and, for fixed plans, all units).
        log: the session log.
        units: where the units of newly ready actions come from (default: the plan's own).
        replanner: called when a trigger fires (default: the triggered action just fails).
        seed: simulator seed (default: the world's).
        condition_every: evaluate trigger/finish/mission units every this many ticks.
        sandbox: an existing sandbox to use (default: a new one, closed at the end).
        on_tick: called with the simulated time after every tick (progress display).
        done_grace_s: stop this long after the tree is done if the mission unit never fires.
        select_ready: which actions may start (default: the deterministic tree semantics).
        apply_finish: the tree after an action finished (default: the deterministic semantics).
        stop: a stop request (SIGINT/SIGTERM), checked before every tick (stop reason
            ``interrupted``).
        plant: what is driven (default: a new :class:`~lan2cb.sim.Simulator` of the world; a
            fleet's plant brings its own world, with the measured positions).
    """

    def __init__(
        self,
        mission: Mission,
        plan: Plan,
        log: SessionLog,
        *,
        units: UnitSource | None = None,
        replanner: Replanner | None = None,
        seed: int | None = None,
        condition_every: int = 1,
        sandbox: Sandbox | None = None,
        on_tick: Callable[[float], None] | None = None,
        done_grace_s: float = 2.0,
        select_ready: Callable[[Node], list[Node]] | None = None,
        apply_finish: Callable[[Node, int, bool], Node] | None = None,
        stop: StopRequest | None = None,
        plant: Plant | None = None,
    ) -> None:
        if condition_every < 1:
            raise Lan2cbError(f"condition_every must be at least 1, got {condition_every}")
        self.mission = mission
        self.world = mission.world
        self.log = log
        self.units = units or PlanUnits(plan)
        self.replanner = replanner
        self.condition_every = condition_every
        self.on_tick = on_tick
        self.done_grace_s = done_grace_s
        self.select_ready = select_ready or ready_actions
        self.apply_finish = apply_finish or finish_action
        self.sim: Plant = plant if plant is not None else Simulator(self.world, seed=seed)
        self.controller = Controller(self.world)
        self.actuator = Actuator(self.sim, self.controller, self._event, self._plant_fault)
        self.stuck = StuckWatch(self.world)
        self._own_sandbox = sandbox is None
        self.sandbox = sandbox or Sandbox(self.world)
        self.tree = validate_tree(plan.tree, self.world)
        self.mission_unit = plan.unit(None, "mission_finished")
        self._running: dict[int, _Deployed] = {}
        self.stop = stop
        self.deployed: dict[str, Unit] = {}
        self.deployments: list[Deployment] = []
        self.timeline: list[StatusFrame] = []
        self.counts: Counter[str] = Counter()
        self.clock = NodeClock()
        self._last_error = ""
        self._node_rows: list[list[Any]] = []
        self._tokens = itertools.count()
        self.fault_list: list[FaultRecord] = []
        """Every fault of the run, in order (units and the plant)."""
        self._doomed: dict[int, FaultRecord] = {}  # running nodes a fault ends as Failure
        self._reported: set[str] = set()  # units whose fault is reported (until reloaded)
        self._fault_decided = False
        self._wall_end: float | None = None  # the run's --max-wall, on time.monotonic()

    # -- deployment -------------------------------------------------------------------------
    def _load(self, unit: Unit, robot_ids: list[int] | None) -> str | None:
        try:
            self.sandbox.load(
                unit.unit_id, unit.kind, unit.source, robot_ids, memory_group=unit.memory_group
            )
        except GateError as exc:
            self.counts["gate_failures"] += 1
            self._event("gate_failure", unit=unit.unit_id, kind=unit.kind, problems=str(exc))
            message = f"rejected by the code gate: {exc}"
            t = round(self.sim.time, 6)
            self._unit_faulted(FaultRecord(unit.unit_id, unit.node, unit.kind, "gate", message, t))
            return None
        self._reported.discard(unit.unit_id)
        self.deployed[unit.unit_id] = unit
        node = self.tree.get(unit.node) if unit.node is not None else None
        key = node_key(node) if node is not None else None
        self.deployments.append(Deployment(unit, key, len(self.deployments) + 1))
        self._event("deploy", unit=unit.unit_id, kind=unit.kind, node=unit.node, source=unit.source)
        return unit.unit_id

    def _deploy_mission(self, unit: Unit) -> None:
        self.mission_unit = unit
        self._load(unit, None)

    def _start_ready(self) -> None:
        """Start every ready action that is not running yet and deploy its units; an action whose
        unit the gate rejects fails at once (and what becomes ready then starts too)."""
        while self._start_fresh():
            doomed = [idx for idx in self._running if idx in self._doomed]
            if not doomed:
                return
            for idx in doomed:
                self._fail_node(self._running[idx].node, self._doomed.pop(idx))
            self._sync_running()
            self._tree_changed("update")

    def _start_fresh(self) -> bool:
        """Start the ready actions not running yet; False when there was none."""
        fresh = [n for n in self.select_ready(self.tree) if n.idx not in self._running]
        if not fresh:
            return False
        self.tree = start(self.tree, [n.idx for n in fresh])
        self._observe_tree()
        tokens = {}
        for node in fresh:  # from now on the node's robots wait for its commands
            tokens[node.idx] = next(self._tokens)
            self.controller.drive(node.robot_ids, tokens[node.idx])
        state = self.state()
        by_id = {u.unit_id: u for u in self.units.units_for(self.tree, fresh, state)}
        mission = by_id.pop(MISSION_UNIT, None)
        if mission is not None and self.mission_unit is None:
            # an LLM source writes the mission unit together with the first actions' units
            self._deploy_mission(mission)
        for node in fresh:
            ids: dict[UnitKind, str | None] = {}
            for kind in ("execute", "trigger", "finished"):
                unit = by_id.get(unit_id(node.idx, kind))  # type: ignore[arg-type]
                robots = list(node.robot_ids) if kind == "execute" else None
                ids[kind] = self._load(unit, robots) if unit is not None else None  # type: ignore[index]
            self._running[node.idx] = _Deployed(
                node, ids["execute"], ids["trigger"], ids["finished"], tokens[node.idx]
            )
            self._event("start", node=node.idx, task=node.task_name, robots=node.robot_ids)
        self._tree_changed("start")
        return True

    def _stop_node(self, idx: int) -> None:
        deployed = self._running.pop(idx, None)
        if deployed is None:
            return
        self._doomed.pop(idx, None)
        for uid in (deployed.execute, deployed.trigger, deployed.finished):
            if uid is not None:
                self.sandbox.unload(uid)
        self.controller.stop_all(deployed.node.robot_ids, self.sim.robot_positions)
        self.controller.release(deployed.node.robot_ids, deployed.token)

    def _sync_running(self) -> None:
        """Stop the deployed actions that the tree no longer has running."""
        running = {n.idx for n in self.tree.iter_nodes() if n.is_action and n.status == "Running"}
        for idx in [i for i in self._running if i not in running]:
            self._stop_node(idx)

    # -- logging ------------------------------------------------------------------------------
    def _event(self, event: str, **fields: Any) -> None:
        self.log.write(event, tick=self.sim.tick, t=round(self.sim.time, 6), **fields)

    def _observe_tree(self) -> None:
        self.clock.observe(self.tree, round(self.sim.time, 9))
        self._node_rows = self.clock.rows(self.tree)

    def state(self, compact: bool = False) -> dict[str, Any]:
        """The dynamic state code units see now (robots, objects, coverage, tree nodes); with
        ``compact`` its robots and objects are flat columns (what each tick sends the sandbox,
        :func:`.snapshot.dynamic_state`)."""
        return dynamic_state(
            self.sim, self.controller, self._node_rows, compact=compact,
            blocked=self.stuck.blocked_ids(),
        )  # fmt: skip

    def _tree_changed(self, why: str) -> None:
        self._observe_tree()
        self.timeline.append(timeline_frame(self.tree, self.sim.time))
        self._event("tree", why=why, tree=self.tree.to_data(), text=render_text(self.tree))

    def _fault(self, result: CallResult, node: int | None) -> None:
        """A unit's call that failed (status "error"), or a unit found disabled without one (a
        reload after a sandbox restart failed): reported once until the unit is loaded again."""
        uid = result.unit_id
        if uid in self._reported:
            return
        error, message, line, tb = result.error, result.message, result.line, result.traceback
        if result.status == "disabled":
            recorded = [f for f in getattr(self.sandbox, "faults", ()) if f.unit_id == uid]
            if recorded:
                last = recorded[-1]
                error, message, line, tb = last.error, last.reason, last.line, last.traceback
        unit = self.deployed.get(uid)
        kind = unit.kind if unit is not None else uid.rpartition(".")[2]
        self.counts["faults"] += 1
        self._event("fault", unit=uid, node=node, kind=kind, error=error, message=message,
                    line=line, traceback=tb)  # fmt: skip
        where = f" (line {line})" if line else ""
        record = FaultRecord(uid, node, kind, error or "fault", f"{message}{where}",
                             round(self.sim.time, 6))  # fmt: skip
        self._unit_faulted(record)

    def _unit_faulted(self, record: FaultRecord) -> None:
        """Note a unit's fault: its node is to fail (the mission unit can no longer fire)."""
        if record.unit is not None:
            self._reported.add(record.unit)
        self.fault_list.append(record)
        if record.node is None:
            record.effect = "mission_finished can no longer end the run"
            self._fault_decided = True
        else:
            self._doomed.setdefault(record.node, record)

    def _fail_node(self, node: Node, cause: FaultRecord) -> None:
        """End a running node as Failure because one of its units faulted."""
        current = self.tree.get(node.idx)
        if current is None or current.status != "Running":
            return
        reason = f"{cause.unit} faulted: {cause.describe()}"
        self._event("node_failed", node=node.idx, task=node.task_name, unit=cause.unit,
                    error=cause.error, reason=reason)  # fmt: skip
        self.tree = self.apply_finish(self.tree, node.idx, False)
        cause.effect = f"node {node.idx} failed"
        self._fault_decided = True

    def _plant_fault(self, what: str, ident: int, message: str) -> None:
        """A fault of the plant itself (a fleet robot's stale pose): counted and logged."""
        self.counts["faults"] += 1
        self._event("fleet_fault", message=message, **{what: ident})
        self.fault_list.append(FaultRecord(None, None, "fleet", "fleet", message,
                                           round(self.sim.time, 6), f"{what} {ident}"))  # fmt: skip

    # -- the loop -----------------------------------------------------------------------------
    def run(self, max_time: float | None = None, max_wall: float | None = None) -> RunOutcome:
        """Run until the mission-finish unit fires, ``max_time`` simulated seconds (default: the
        mission's limit), ``max_wall`` wall-clock seconds on the host clock (default: none; checked
        before every tick, so one tick, e.g. a replan waiting for an LLM, is not interrupted), the
        tree is done and nothing fired for ``done_grace_s``, or an unrecoverable error."""
        limit = self.mission.limits.max_time if max_time is None else max_time
        if max_wall is not None and not max_wall > 0:
            raise Lan2cbError(f"max_wall must be > 0 seconds, got {max_wall}")
        wall0 = time.perf_counter()
        wall_end = None if max_wall is None else time.monotonic() + max_wall
        self._wall_end = wall_end
        self._event("run_start", mission=self.mission.id, seed=self.sim.seed, tree=self.tree.to_data(),
                    hardening=self.sandbox.hardening)  # fmt: skip
        reason = "max_time"
        finished = False
        done_since: float | None = None
        try:
            begin = getattr(self.sim, "start", None)
            if callable(begin):  # a fleet: hold the robots, first poses, the real-time clock
                begin()
            if self.mission_unit is not None:
                self._deploy_mission(self.mission_unit)
            self._tree_changed("initial")
            self._start_ready()
            write_mission = getattr(self.units, "mission_unit", None)
            if self.mission_unit is None and write_mission is not None:
                # nothing was ready at the start: the mission unit is written on its own
                self._deploy_mission(write_mission(self.state(), self.tree))
            while self.sim.time < limit - 1e-9:
                if self.stop is not None and self.stop.requested:
                    reason = "interrupted"
                    self._last_error = self.stop.message("during the simulation")
                    break
                if wall_end is not None and time.monotonic() >= wall_end:
                    reason = "max_wall"
                    break
                outcome = self._tick()
                if outcome is not None:
                    reason, finished = outcome, outcome == "mission_finished"
                    break
                if is_done(self.tree) and not self._running:
                    done_since = self.sim.time if done_since is None else done_since
                    if self.sim.time - done_since >= self.done_grace_s:
                        reason = "tree_done"
                        break
                if self.on_tick is not None:
                    self.on_tick(self.sim.time)
        except Interrupted as exc:
            reason = "interrupted"
            self._last_error = str(exc)
            self._event("error", message=str(exc))
        except BudgetExceeded as exc:
            reason = "budget"
            self._last_error = str(exc)
            self._event("error", message=str(exc))
        except Lan2cbError as exc:
            reason = "error"
            self._last_error = str(exc)
            self._event("error", message=str(exc))
        finally:
            halt = getattr(self.sim, "stop_all", None)
            if callable(halt):  # a fleet: every robot gets a zero Twist on every way out
                halt()
            unit_times = self._unit_times()
            if self._own_sandbox:
                self.sandbox.close()
        self.actuator.flush()
        wall = time.perf_counter() - wall0
        message = stop_message(reason, self._last_error, limit, max_wall, self.done_grace_s)
        stopped = running_nodes(self.tree)
        if stopped:  # the last frame: what was still running stopped with the run
            self.timeline.append(stopped_frame(self.tree, self.sim.time))
        self._event("run_end", reason=reason, mission_finished=finished, wall_s=round(wall, 3),
                    message=message, stopped=stopped)  # fmt: skip
        return RunOutcome(
            mission_finished=finished,
            stop_reason=reason,
            sim_time=self.sim.time,
            ticks=self.sim.tick,
            wall_s=wall,
            tree=self.tree,
            faults=self.counts["faults"],
            fault_list=[f.to_data() for f in self.fault_list],
            fault_decided=self._fault_decided,
            gate_failures=self.counts["gate_failures"],
            replans=self.counts["replans"],
            shield=dict(self.actuator.counts),
            timeline=self.timeline,
            deployed=dict(self.deployed),
            stop_message=message,
            unit_times=unit_times,
            sandbox=dict(self.sandbox.hardening),
            deployments=list(self.deployments),
        )

    def _unit_times(self) -> dict[str, float]:
        """Seconds per unit from the sandbox, when it counts them (``Sandbox.unit_times``)."""
        counter = getattr(self.sandbox, "unit_times", None)
        if not callable(counter):
            return {}
        try:
            times = counter()
        except Lan2cbError as exc:
            self._event("error", message=f"unit times unavailable: {exc}")
            return {}
        return {str(k): round(float(v), 6) for k, v in dict(times).items()}

    def _tick(self) -> str | None:
        """One control step; returns a stop reason or None."""
        evaluate = self.sim.tick % self.condition_every == 0
        calls: list[str] = []
        owner: dict[str, int | None] = {}
        for idx, dep in self._running.items():
            both = evaluate and not dep.fresh
            for uid in (dep.execute, dep.trigger, dep.finished) if both else (dep.execute,):
                if uid is not None:
                    calls.append(uid)
                    owner[uid] = idx
            dep.fresh = False
        mission_uid = MISSION_UNIT if self.mission_unit is not None and evaluate else None
        if mission_uid is not None and MISSION_UNIT in self.deployed:
            calls.append(mission_uid)
            owner[mission_uid] = None
        state = self.state(compact=True)
        results = self._run_units(state, calls) if calls else {}
        for uid, res in results.items():
            if not res.ok:  # an error now, or disabled since a sandbox restart
                self._fault(res, owner[uid])

        # Commands of running actions; a node that faulted (or has no execute unit) holds its
        # robots, which then wait for a command of their node (command_done False).
        controller = self.controller
        doomed = self._doomed
        for idx, dep in self._running.items():
            res = results.get(dep.execute) if dep.execute else None
            if res is not None and res.ok and idx not in doomed:
                token = dep.token
                for rid, cmd in res.value.items():
                    controller.set_command(rid, cmd, token)
                for team in getattr(res.value, "teams", ()):
                    controller.set_team(team, token)
            elif res is not None or dep.execute is None or idx in doomed:
                controller.hold_all(dep.node.robot_ids)

        if evaluate or doomed:
            self._conditions(results, state, evaluate)
        if evaluate and _true(results.get(MISSION_UNIT)):
            self._event("mission_finished")
            return "mission_finished"
        self.actuator.step()
        self._watch_progress()
        return None

    def _watch_progress(self) -> None:
        """Report the robots found stuck at this step (once each, :mod:`.stuck`)."""
        found = self.stuck.update(
            self.sim.time, self.sim.robot_positions, *self.controller.targets(), self.actuator.last
        )
        if found:
            self._event(
                "stuck",
                robots=[r.as_dict() for r in found],
                message=stuck_message(found, self.stuck.after_s),
            )

    def _run_units(self, state: dict[str, Any], calls: list[str]) -> dict[str, CallResult]:
        """This step's calls in the sandbox; calls the sandbox did not run (the step was cut
        short by worker restarts, the wall-clock limit or a stop signal) are left out: their
        nodes keep their robots' commands and their conditions count as not true this step."""
        stop = self.stop
        results = self.sandbox.tick(
            state, calls, until=self._wall_end,
            stop=None if stop is None else (lambda: stop.requested),
        )  # fmt: skip
        skipped = [uid for uid, res in results.items() if res.status == "skipped"]
        if skipped:
            self._event("skipped", units=skipped, message=results[skipped[0]].message)
            for uid in skipped:
                del results[uid]
        return results

    def _conditions(
        self, results: dict[str, CallResult], state: dict[str, Any], evaluate: bool = True
    ) -> None:
        """Apply this step's outcomes: nodes whose units faulted fail (always); with
        ``evaluate``, nodes whose trigger fired are replanned and nodes whose finished returned
        True succeed."""
        failed = [dep.node for idx, dep in self._running.items() if idx in self._doomed]
        live = [dep for idx, dep in self._running.items() if idx not in self._doomed]
        triggered = [
            dep.node for dep in live if evaluate and dep.trigger and _true(results.get(dep.trigger))
        ]
        done = [
            dep.node
            for dep in live
            if evaluate
            and dep.finished
            and _true(results.get(dep.finished))
            and dep.node not in triggered
        ]
        changed = False
        for node in failed:
            self._fail_node(node, self._doomed.pop(node.idx))
            changed = True
        for node in triggered:
            current = self.tree.get(node.idx)
            if current is None or current.status != "Running":
                # an earlier replan of this step already stopped it (two triggers in one step)
                self._event(
                    "trigger", node=node.idx, task=node.task_name, outcome="already replanned"
                )
                continue
            self._event("trigger", node=node.idx, task=node.task_name)
            self._replan(node, state)
            changed = True
        for node in done:
            current = self.tree.get(node.idx)
            if current is None or current.status != "Running":
                continue
            self._event("finish", node=node.idx, task=node.task_name)
            self.tree = self.apply_finish(self.tree, node.idx, True)
            changed = True
        if changed:
            self._sync_running()
            self._tree_changed("update")
            self._start_ready()

    def _replan(self, node: Node, state: dict[str, Any]) -> None:
        """Ask the replanner for a new tree after ``node``'s trigger fired (with what the node's
        memory holds now) and reconcile it with the current one (:func:`lan2cb.bt.reconcile`):
        kept nodes keep their idx and status, the stopped task is over, new nodes start under
        fresh idx (a fixed plan's units are renumbered with them)."""
        memory = self._node_memory(node.idx) if self.replanner is not None else None
        extra: dict[str, Any] = {}
        if memory and "fired_by" in memory:
            extra["fired_by"] = memory["fired_by"]
        plan = (
            self.replanner.replan(self.tree, node, expand_state(state), memory=memory)
            if self.replanner is not None
            else None
        )
        if plan is None:
            self._event("replan", node=node.idx, outcome="none: the triggered action fails",
                        **extra)  # fmt: skip
            self.tree = finish_action(self.tree, node.idx, success=False)
            return
        self.counts["replans"] += 1
        new_tree, renumbered = reconcile(self.tree, plan.tree, node.idx)
        self.tree = validate_tree(new_tree, self.world)
        units = _renumber_units(plan.units, renumbered)
        if isinstance(self.units, PlanUnits):
            self.units.add(Plan(self.tree, units))
        if renumbered:
            extra["renumbered"] = {str(k): v for k, v in renumbered.items()}
        self._event("replan", node=node.idx, outcome="new tree", tree=plan.tree.to_data(),
                    units={u.unit_id: u.source for u in units.values()}, **extra)  # fmt: skip

    def _node_memory(self, idx: int) -> dict[str, Any] | None:
        """The memory of running node ``idx`` (shared by its units), or None when it has no
        trigger unit loaded or the sandbox cannot say."""
        deployed = self._running.get(idx)
        uid = deployed.trigger if deployed is not None else None
        if uid is None:
            return None
        try:
            return self.sandbox.memory(uid)
        except Lan2cbError:
            return None


def _renumber_units(units: dict[str, Unit], renumbered: dict[int, int]) -> dict[str, Unit]:
    """A plan's units with their node idx (and unit ids) changed as ``renumbered`` says."""
    if not renumbered:
        return dict(units)
    out: dict[str, Unit] = {}
    for unit in units.values():
        if unit.node is None or unit.node not in renumbered:
            out[unit.unit_id] = unit
            continue
        node = renumbered[unit.node]
        moved = Unit(unit_id(node, unit.kind), unit.kind, unit.source, node)
        out[moved.unit_id] = moved
    return out


def _true(result: CallResult | None) -> bool:
    return result is not None and result.ok and result.value is True
