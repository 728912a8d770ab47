"""Running a plan into a run folder (DESIGN section 6), and drawing a run folder's pictures.

A run folder holds ``mission.yaml`` (the mission with its world inline, so the folder is
self-contained), ``session.jsonl``, ``plan/`` (the final tree and its nodes' units; units of nodes
a replan replaced are in ``plan/superseded/``, numbered in deployment order), ``trajectory.npz``,
``result.json`` (with ``source``: the mission's folder, for running it again), ``replay.gif`` and
``report.html``.

A run claims its folder first (:func:`.folder.claim_run_folder`: a lock, and an empty folder
unless ``force``), and stops cleanly on SIGINT/SIGTERM (:mod:`.stopping`): ``result.json`` (stop
reason ``interrupted``) and the report are still written and the sandbox worker is stopped; the
GIF of an interrupted run is left out (``lan2cb render`` draws it), and a signal while the GIF is
drawn skips it. Replays are in :mod:`.replay`.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from ..behaviors.packs import Pack, absolute_spec, mission_packs
from ..bt import Node, tree_from_data
from ..errors import Interrupted, Lan2cbError, Problem, ValidationError
from ..llm.redact import known_secrets, redact_data, secret_values
from ..mission import Mission, load_mission, mission_path
from ..sandbox import Sandbox
from ..sandbox.limits import RunLimits
from ..sim import Trajectory
from ..viz.animation import StatusFrame, save_gif
from .executive import Executive, Replanner, RunOutcome, UnitSource, timeline_frame
from .folder import RunFiles, RunLock, claim_run_folder
from .outcome import stopped_frame
from .plan import Plan, load_plan, write_plan_file
from .plant import Plant
from .record import EMPTY_LLM, apply_oracle, failed_record, mission_to_data, result_record
from .session import SessionLog, read_session
from .stopping import StopRequest, stop_on_signals

if TYPE_CHECKING:
    from ..viz.live import LiveView

__all__ = ["EMPTY_LLM", "RunFiles", "Setup", "SetupFailed", "execute", "failed_record",
           "mission_to_data", "render", "result_record", "run_plan_folder"]  # fmt: skip


class FixtureReplanner:
    """Serves hand-written replans: ``plan/replans/<idx>/`` replaces the plan when action <idx>'s
    trigger fires."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder

    def replan(
        self, tree: Node, node: Node, state: dict[str, Any], *, memory: dict[str, Any] | None = None
    ) -> Plan | None:
        path = self.folder / str(node.idx)
        return load_plan(path, complete=False) if path.is_dir() else None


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
    force: bool = False,
    stop: StopRequest | None = None,
    source: Path | None = None,
    plant: Plant | None = None,
    packs: Sequence[str] = (),
    on_event: Callable[[dict[str, Any]], None] | None = None,
    live: LiveView | None = None,
) -> tuple[RunOutcome | None, dict[str, Any]]:
    """Run a mission into the run folder ``out``; returns the outcome (None if setup failed) and
    the result record.

    The folder is claimed first: locked, and it must be empty unless ``force`` (which replaces an
    earlier run's files; see :func:`.folder.claim_run_folder`). The session log is written as the
    run goes, so a killed run leaves it readable. ``max_wall`` bounds the executive's run in
    wall-clock seconds (stop reason "max_wall"; the planning before it is not counted).
    ``finalize`` may add to the record (LLM usage, the oracle's verdict) before it is written.
    ``stop``: the stop request SIGINT/SIGTERM go to (default: one of its own, for the duration of
    the run). ``source``: the mission's folder, recorded (``result.json``'s ``source``) so that
    the run can be run again with its reference responses and oracle. ``plant``: what the
    executive drives instead of a new simulator (a ROS 2 fleet); its ``world`` (the measured
    positions) replaces the mission's, and its ``description`` is recorded in the config.
    ``packs``: behavior packs (``--pack``) added to the mission's own; every pack the run uses
    (those, the mission's and the installed ones) is recorded in the config and ``result.json``.
    ``on_event``: sees every session event as it is written (:class:`.session.SessionLog`'s
    observer; the command line prints rejected units and failed nodes from it). ``live``: a
    :class:`~lan2cb.viz.live.LiveView` that is sent the world before planning, then every step
    and every event, and that paces the run (``--live``).

    Raises:
        PackError: a pack cannot be loaded (nothing is written).
        RunFolderError: ``out`` is not empty (without ``force``), not safe to replace, or used by
            another run.
    """
    config = {**(config or {}), "source": None if source is None else str(Path(source).resolve())}
    if plant is not None:
        mission = mission.model_copy(update={"world": plant.world})
        config["plant"] = getattr(plant, "description", type(plant).__name__)
    mission = with_packs(mission, packs)
    loaded = mission_packs(mission.id, mission.packs)
    if loaded:
        config["packs"] = [p.to_data() for p in loaded]
    with stop_on_signals(stop) as active, claim_run_folder(out, force=force):
        return _execute(mission, setup, RunFiles(out), active, seed=seed, gif=gif,
                        condition_every=condition_every, max_time=max_time, max_wall=max_wall,
                        on_tick=on_tick, config=config, finalize=finalize, plant=plant,
                        packs=loaded, on_event=on_event, live=live)  # fmt: skip


def with_packs(mission: Mission, packs: Sequence[str]) -> Mission:
    """``mission`` with the extra packs (``--pack``: paths made absolute) after its own."""
    extra = [absolute_spec(s, None) for s in packs]
    extra = [s for s in extra if s not in mission.packs]
    return mission.model_copy(update={"packs": [*mission.packs, *extra]}) if extra else mission


def _execute(
    mission: Mission,
    setup: Plan | Setup | SetupFactory,
    files: RunFiles,
    stop: StopRequest,
    *,
    seed: int | None,
    gif: bool,
    condition_every: int,
    max_time: float | None,
    max_wall: float | None,
    on_tick: Callable[[float], None] | None,
    config: dict[str, Any],
    finalize: Callable[[RunOutcome | None, dict[str, Any]], None] | None,
    plant: Plant | None = None,
    packs: Sequence[Pack] = (),
    on_event: Callable[[dict[str, Any]], None] | None = None,
    live: LiveView | None = None,
) -> tuple[RunOutcome | None, dict[str, Any]]:
    """:func:`execute` in a claimed folder."""
    outcome: RunOutcome | None = None
    traj: Trajectory | None = None
    if live is not None:
        live.scene(0.0)  # the world, while the model plans
        on_event = _both(on_event, live.event)
    with SessionLog(files.session, observer=on_event) as log:
        files.mission.write_text(
            yaml.safe_dump(mission_to_data(mission), sort_keys=False), encoding="utf-8"
        )
        log.write("config", seed=seed, condition_every=condition_every, max_time=max_time,
                  max_wall=max_wall, **config)  # fmt: skip
        limits = RunLimits.for_team(len(mission.world.robots))
        with Sandbox(mission.world, packs=packs, **limits.sandbox_options()) as sandbox:
            reason = message = ""
            try:
                stop.check("before planning")
                if isinstance(setup, Plan):
                    ready = Setup(setup)
                else:
                    ready = setup(log, sandbox) if callable(setup) else setup
                stop.check("while planning")
            except SetupFailed as exc:
                reason, message = exc.reason, str(exc)
            except Interrupted as exc:
                reason, message = "interrupted", str(exc)
            else:
                executive = Executive(
                    mission, ready.plan, log, units=ready.units, replanner=ready.replanner,
                    seed=seed, condition_every=condition_every, on_tick=on_tick, sandbox=sandbox,
                    select_ready=ready.select_ready, apply_finish=ready.apply_finish, stop=stop,
                    plant=plant,
                )  # fmt: skip
                if live is not None:
                    executive.on_tick = _both(on_tick, live.follow(executive))
                outcome = executive.run(max_time=max_time, max_wall=max_wall)
                save_final_plan(outcome, files.plan, log.secrets)
                traj = executive.sim.trajectory
                traj.save(files.trajectory)
                record = result_record(mission, outcome, seed=executive.sim.seed)
            if outcome is None:
                log.write("error", message=message, reason=reason)
                record = failed_record(mission, reason, message)
                record["sandbox"] = dict(sandbox.hardening)
            if stop.requested:
                sandbox.close(wait=False)  # stopping: no need to wait for the worker's own exit
        # the sandbox worker has stopped: the verdict, the GIF and the report need none
        record["source"] = config.get("source")
        if packs:
            record["packs"] = [p.to_data() for p in packs]
        if finalize is not None:
            finalize(outcome, record)
    _write_record(files, record, log.secrets)
    if outcome is not None and traj is not None and gif:
        skipped = _draw_gif(mission, traj, outcome.timeline, files, stop)
        if skipped:
            record["gif_skipped"] = skipped
            _write_record(files, record, log.secrets)
    write_report_if_available(files.root, log.secrets)
    return outcome, record


def _both(
    first: Callable[[Any], None] | None, then: Callable[[Any], None]
) -> Callable[[Any], None]:
    """A callback that calls ``first`` (if any), then ``then``."""
    if first is None:
        return then

    def both(value: Any) -> None:
        first(value)
        then(value)

    return both


def _write_record(files: RunFiles, record: dict[str, Any], secrets: Sequence[str]) -> None:
    """Write ``result.json``, every string in it redacted (a give-up message may repeat a reply,
    a fault message may hold a key a unit joined at run time)."""
    safe = redact_data(record, secrets)
    files.result.write_text(json.dumps(safe, indent=2) + "\n", encoding="utf-8")


def _draw_gif(
    mission: Mission,
    traj: Trajectory,
    timeline: list[StatusFrame],
    files: RunFiles,
    stop: StopRequest,
) -> str:
    """Draw ``replay.gif`` (into a temporary file, renamed when done); returns why it was skipped
    ("" when drawn): after a stop request there is none (drawing may take longer than a stop may),
    and a signal while drawing ends the drawing."""
    if stop.requested:
        return f"skipped: {stop.message()}; 'lan2cb render' draws it"
    partial = files.root / ".partial.replay.gif"  # PIL picks the format from the suffix
    _preload_gif_modules()
    try:
        with stop.interruptible("while drawing replay.gif"):
            save_gif(mission.world, traj.times, traj.robots, traj.objects, partial, timeline,
                     title=mission.id)  # fmt: skip
    except Interrupted as exc:
        partial.unlink(missing_ok=True)
        return f"skipped: {exc}; 'lan2cb render' draws it"
    os.replace(partial, files.gif)
    return ""


def _preload_gif_modules() -> None:
    """Import what drawing the GIF imports on first use (the Agg canvas, PIL's GIF writer), so
    that a signal while drawing cannot cut an import short."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import PIL.GifImagePlugin  # noqa: F401


def save_final_plan(
    outcome: RunOutcome, folder: Path, secrets: Sequence[str] | None = None
) -> None:
    """Write the final plan into ``plan/``: the final tree and the units of its nodes; units of
    nodes a replan replaced go to ``plan/superseded/NNN_<unit file>`` (NNN: deployment order).
    Every file is written with ``secrets`` redacted (the environment's when None)."""
    units, superseded = outcome.plan_units()
    values = secret_values(known_secrets() if secrets is None else secrets)
    Plan(outcome.tree, units).save(folder, values)
    if superseded:
        old = folder / "superseded"
        old.mkdir(exist_ok=True)
        for d in superseded:
            write_plan_file(old / f"{d.seq:03d}_{d.unit.filename}", d.unit.source, values)


def run_plan_folder(
    folder: str | Path, out: Path, **options: Any
) -> tuple[RunOutcome, dict[str, Any]]:
    """Run a hand-written plan folder (``mission.yaml`` + ``plan/``) into the run folder ``out``;
    the folder's ``oracle.py``, when there is one, judges the run. ``options``: as for
    :func:`execute`.

    The plan and its replan fixtures are loaded before the run folder is claimed: a bad plan file
    (a folder, empty, not UTF-8, too long, a bad tree) raises :class:`ValidationError` and
    nothing is written."""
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
    if replanner is not None:  # a broken replan fixture: bad input now, not an error mid-run
        _check_replans(replans)
    oracle = root / "oracle.py"
    run_dir = Path(out)

    def finalize(outcome: RunOutcome | None, record: dict[str, Any]) -> None:
        apply_oracle(oracle if oracle.is_file() else None, outcome, record, run_dir)

    return execute(  # type: ignore[return-value]
        mission, Setup(plan, replanner=replanner), run_dir, config={"mode": "plan"},
        finalize=finalize, source=options.pop("source", root), **options,
    )  # fmt: skip


def _check_replans(replans: Path) -> None:
    """Load every replan fixture (``plan/replans/<idx>/``) once; raise every problem found."""
    problems: list[Problem] = []
    for folder in sorted(q for q in replans.iterdir() if q.is_dir()):
        try:
            load_plan(folder, complete=False)
        except ValidationError as err:
            problems += err.problems
    if problems:
        raise ValidationError(problems)


def timeline_from_session(events: list[dict[str, Any]]) -> list[StatusFrame]:
    """The tree's statuses over time, from the ``tree`` events of a session log; nodes the
    ``run_end`` event lists as stopped are ``Stopped`` in a last frame at the end."""
    frames: list[StatusFrame] = []
    last: Node | None = None
    for e in events:
        if e.get("event") == "tree":
            last = tree_from_data(e["tree"])
            frames.append(timeline_frame(last, float(e.get("t", 0.0))))
        elif e.get("event") == "run_end" and e.get("stopped") and last is not None:
            frames.append(stopped_frame(last, float(e.get("t", 0.0))))
    return frames


def render(run_dir: str | Path, *, gif: bool = True, stop: StopRequest | None = None) -> list[Path]:
    """(Re)draw a run folder's ``replay.gif`` and its report, holding the folder's lock.

    A run that never started (no trajectory) gets its report only. A stop signal while the GIF is
    drawn skips it (the report is still written) and then raises
    :class:`~lan2cb.errors.Interrupted`.

    Raises:
        ValidationError: not a run folder.
        RunFolderBusy: a run or another render is writing the folder.
        Interrupted: SIGINT/SIGTERM came while drawing.
    """
    files = RunFiles(Path(run_dir))
    for needed in (files.session, files.mission):
        if not needed.is_file():
            raise ValidationError(
                [Problem("", f"not a run folder: {needed.name} is missing", str(files.root))]
            )
    written: list[Path] = []
    with stop_on_signals(stop) as active, RunLock(files.root, "render"):
        skipped = ""
        if gif and files.trajectory.is_file():
            mission = load_mission(files.mission)
            traj = Trajectory.load(files.trajectory)
            timeline = timeline_from_session(list(read_session(files.session)))
            skipped = _draw_gif(mission, traj, timeline, files, active)
            if not skipped:
                written.append(files.gif)
        written += write_report_if_available(files.root)
    if skipped:
        raise Interrupted(f"replay.gif {skipped}; wrote {', '.join(map(str, written))}")
    return written


def write_report_if_available(run_dir: Path, secrets: Sequence[str] | None = None) -> list[Path]:
    """Write ``report.html`` into a run folder (the report renderer lives in :mod:`lan2cb.viz`),
    ``secrets`` redacted (the environment's when None)."""
    try:
        from ..viz.report import write_report
    except ImportError:  # pragma: no cover - the report module ships with the package
        return []
    return [write_report(run_dir, secrets=secrets)]


def __getattr__(name: str) -> Any:
    """``replay``, ``replay_max_time`` and ``ReplayReport`` live in :mod:`.replay` (importable
    from here too)."""
    if name in ("replay", "replay_max_time", "ReplayReport"):
        from . import replay as replay_module

        return getattr(replay_module, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
