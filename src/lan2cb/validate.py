"""``lan2cb validate``: check any input file (world, mission, plan folder, tree, code unit, fleet
file, behavior pack)."""

from __future__ import annotations

import os
import re
from pathlib import Path

from .bt import check_structure, check_tree, parse_tree
from .errors import Problem, ValidationError
from .files import read_text
from .mission import Mission, load_mission, mission_path
from .runtime.folder import is_run_folder
from .runtime.plan import MAX_TREE_CHARS, load_plan, read_plan_file
from .sandbox.gate import MAX_SOURCE_CHARS, gate_problems
from .wording import plural
from .world import World, load_world
from .world.io import read_yaml

_UNIT_NAME = re.compile(r"^(?:node\d+_(execute|trigger|finished)|(mission_finished))\.py$")


def unit_kind(path: Path) -> str | None:
    """The unit kind a file name implies (``node3_execute.py`` -> execute), or None."""
    m = _UNIT_NAME.match(path.name)
    return (m.group(1) or m.group(2)) if m else None


def _units_problems(folder: Path, plan_units: dict) -> list[Problem]:
    problems = []
    for unit in plan_units.values():
        for p in gate_problems(unit.source, unit.kind):
            problems.append(
                Problem(f"line {p.line}" if p.line else "", p.reason, str(folder / unit.filename))
            )
    return problems


_MISSION_KEYS = frozenset({"id", "category", "description", "limits", "world"})
_WORLD_KEYS = frozenset({"arena", "robots"})


def is_mission_data(data: object) -> bool:
    """True if YAML data is a mission (``world``, ``id``, ``description`` ...) rather than a world
    (``arena``, ``robots`` ...)."""
    if not isinstance(data, dict):
        return False
    keys = set(data)
    if "world" in keys:
        return "arena" not in keys
    return bool(keys & _MISSION_KEYS) and not keys & _WORLD_KEYS


def is_fleet_data(data: object) -> bool:
    """True if YAML data is a fleet file (``robots`` mapping ids to namespaces, no ``arena``)."""
    if not isinstance(data, dict) or "arena" in data or "world" in data:
        return False
    robots = data.get("robots")
    if "domain" in data or "transform" in data:
        return True
    return isinstance(robots, dict) and any(
        isinstance(r, dict) and "namespace" in r for r in robots.values()
    )


def _validate_fleet(p: Path, against: Path | None) -> str:
    from .ros2.fleet import load_fleet

    world = load_world(against) if against is not None else None  # a world file or a mission
    fleet = load_fleet(p, world)
    what = (
        f"fleet file for {plural(len(fleet.robots), 'robot')}, "
        f"{plural(len(fleet.objects), 'object')} on DDS domain {fleet.domain}"
    )
    return f"ok: {p}: {what}" + (f", matches {against}" if against is not None else "")


def world_text(world: World) -> str:
    """A world's contents in a few words: ``world with 3 robots, 1 object, ...``."""
    return (
        f"world with {plural(len(world.robots), 'robot')}, {plural(len(world.objects), 'object')}, "
        f"{plural(len(world.regions), 'region')}, {plural(len(world.obstacles), 'obstacle')}"
    )


def mission_text(mission: Mission) -> str:
    """A mission in a few words: ``mission 'A01' (category A, max_time 60 s), world with ...``."""
    about = [f"category {mission.category}"] if mission.category else []
    about.append(f"max_time {mission.limits.max_time:g} s")
    if mission.limits.max_llm_calls is not None:
        about.append(f"max_llm_calls {mission.limits.max_llm_calls}")
    return f"mission {mission.id!r} ({', '.join(about)}), {world_text(mission.world)}"


def _checked_mission(p: Path) -> str:
    """:func:`mission_text` of a mission whose behavior packs (``packs:``) are also loaded."""
    from .behaviors.packs import mission_packs

    mission = load_mission(p)
    text = mission_text(mission)
    if mission.packs:
        file = str(mission_path(p))
        packs = mission_packs(mission.id, mission.packs, entry_points=False, file=file)
        text += ", packs " + ", ".join(pack.name for pack in packs)
    return text


def validate_path(path: str | Path, against: str | Path | None = None) -> str:
    """Validate ``path`` and return a one-line summary; raise :class:`ValidationError` listing
    every problem (file, field, reason).

    ``path`` is a world file, a mission.yaml (checked whole, with the model ``lan2cb run`` uses), a
    mission folder, a plan folder (``plan/``, checked against the mission.yaml of its parent) or a
    mission folder holding one, a ``bt.json``, a code unit (``.py`` named as one, see
    :func:`unit_kind`), a behavior pack (any other ``.py`` file, or a package folder with
    ``__init__.py`` and no mission.yaml nor plan) or a fleet file (checked against ``against``, a
    world file or mission, when given).
    """
    p = Path(path)
    if against is not None:
        if p.is_dir() or p.suffix in (".json", ".py") or not is_fleet_data(read_yaml(p)):
            raise ValidationError(
                [
                    Problem(
                        "",
                        "--against is only for a fleet file (domain, robots: namespaces)",
                        str(p),
                    )
                ]
            )
        return _validate_fleet(p, Path(against))
    if is_pack_path(p):
        return validate_pack(p)
    if p.suffix == ".py" and unit_kind(p) is not None:  # a folder so named too: one clear line
        return _validate_unit(p)
    if p.suffix == ".json" and (p.name == "bt.json" or not p.is_dir()):
        try:
            tree = parse_tree(read_plan_file(p, MAX_TREE_CHARS))
        except ValidationError as err:  # the parser's problems name no file: this one
            raise err if all(x.file for x in err.problems) else err.with_file(str(p)) from None
        problems = [Problem(x.path, x.reason, str(p)) for x in check_structure(tree)]
        if problems:
            raise ValidationError(problems)
        return f"ok: {p}: behavior tree with {plural(sum(1 for _ in tree.iter_nodes()), 'node')}"
    if p.is_dir():
        return _validate_folder(p)
    if p.suffix == ".py":
        return _validate_unit(p)
    data = read_yaml(p)
    if is_fleet_data(data):
        return _validate_fleet(p, None)
    if is_mission_data(data):
        return f"ok: {p}: {_checked_mission(p)}"
    return f"ok: {p}: {world_text(load_world(p))}"


def is_pack_path(p: Path) -> bool:
    """True if ``p`` names a behavior pack: a ``.py`` file not named as a code unit, or a folder
    with ``__init__.py`` that is not a mission, plan or run folder."""
    if p.is_dir():
        return (
            (p / "__init__.py").is_file()
            and not (p / "mission.yaml").is_file()
            and not (p / "plan").is_dir()
            and not os.path.lexists(p / "bt.json")
            and not is_run_folder(p)
        )
    return p.suffix == ".py" and unit_kind(p) is None


def validate_pack(p: Path) -> str:
    """Load a behavior pack and check every member's docstring (what the knowledge base shows).

    Returns:
        ``ok: PATH: pack 'patterns' with 2 members (lib.patterns.spiral, lib.patterns.zigzag)``.

    Raises:
        ValidationError: the pack cannot be loaded (one line), or one problem per missing
            docstring field.
    """
    from .behaviors.doccheck import pack_problems
    from .behaviors.packs import PackError, load_pack

    try:
        pack = load_pack(str(p), where=str(p))
    except PackError as exc:
        raise ValidationError([Problem("", str(exc))]) from None
    problems = pack_problems(pack)
    if problems:
        raise ValidationError(problems)
    names = [f"lib.{pack.name}.{name}" for name, _ in pack.members()]
    count = f"{len(names)} member" + ("" if len(names) == 1 else "s")
    return f"ok: {p}: pack {pack.name!r} with {count} ({', '.join(names)})"


def _validate_unit(p: Path) -> str:
    kind = unit_kind(p)
    if kind is None:
        raise ValidationError(
            [
                Problem(
                    "",
                    "a code unit is named node<idx>_execute|trigger|finished.py or mission_finished.py",
                    str(p),
                )
            ]
        )
    problems = [
        Problem(f"line {g.line}" if g.line else "", g.reason, str(p))
        for g in gate_problems(read_plan_file(p, MAX_SOURCE_CHARS), kind)
    ]
    if problems:
        raise ValidationError(problems)
    return f"ok: {p}: {kind} unit passes the gate"


def _validate_folder(p: Path) -> str:
    """A run folder, a plan folder, a mission folder with a plan, or a mission folder."""
    if is_run_folder(p) or (p.name == "plan" and is_run_folder(p.parent)):
        return _validate_run_folder(p if is_run_folder(p) else p.parent)
    if p.name == "plan" or os.path.lexists(p / "bt.json"):
        if not (p.parent / "mission.yaml").is_file():
            raise ValidationError(
                [
                    Problem(
                        "",
                        "a plan folder is checked against its mission, but its parent folder has "
                        "no mission.yaml",
                        str(p),
                    )
                ]
            )
        return _validate_plan_folder(p.parent, shown=p)
    if (p / "plan").is_dir():
        return _validate_plan_folder(p, shown=p)
    if not (p / "mission.yaml").is_file():
        raise ValidationError(
            [
                Problem(
                    "",
                    "not a mission folder (no mission.yaml) nor a plan folder (no bt.json)",
                    str(p),
                )
            ]
        )
    return f"ok: {p}: {_checked_mission(p)}"


def _validate_run_folder(root: Path) -> str:
    """A run folder (``session.jsonl``, ``result.json``, ``mission.yaml``): its mission and its
    final plan (``plan/``: the final tree and the units of its nodes, each passing the gate and
    naming a node of that tree; an action a run never started has no units, and the units of
    nodes a replan replaced, in ``plan/superseded/``, are not checked)."""
    import json

    mission = load_mission(root / "mission.yaml")
    try:
        record = json.loads(read_text(root / "result.json"))
    except ValueError as exc:
        raise ValidationError(
            [Problem("", f"not JSON: {exc}", str(root / "result.json"))]
        ) from None
    ended = record.get("stop_reason", "?") if isinstance(record, dict) else "?"
    plan_dir = root / "plan"
    if not (plan_dir / "bt.json").is_file():
        return f"ok: {root}: run folder of {mission_text(mission)}; no plan (the run never started: {ended})"
    plan = load_plan(plan_dir, complete=False)
    problems = [
        Problem(x.path, x.reason, str(plan_dir / "bt.json"))
        for x in check_tree(plan.tree, mission.world)
    ]
    problems += _units_problems(plan_dir, plan.units)
    idxs = {n.idx for n in plan.tree.iter_nodes()}
    problems += [
        Problem(
            "",
            f"the final tree has no node {u.node} (a unit of a replaced node?)",
            str(plan_dir / u.filename),
        )
        for u in plan.units.values()
        if u.node is not None and u.node not in idxs
    ]
    if problems:
        raise ValidationError(problems)
    superseded = len(list((plan_dir / "superseded").glob("*.py")))
    older = f" ({plural(superseded, 'superseded unit')} not checked)" if superseded else ""
    return (
        f"ok: {root}: run folder of {mission_text(mission)}; final plan: tree of "
        f"{plural(sum(1 for _ in plan.tree.iter_nodes()), 'node')}, "
        f"{plural(len(plan.units), 'code unit')}{older}; "
        f"the run ended: {ended}"
    )


def _validate_plan_folder(root: Path, shown: Path) -> str:
    """The mission and its plan (and replan fixtures) in one pass: when the mission has problems,
    the plan is still checked on its own (tree structure, code gate), without the world."""
    problems: list[Problem] = []
    try:
        mission: Mission | None = load_mission(root)
    except ValidationError as err:
        problems += err.problems
        mission = None
    world = mission.world if mission is not None else None
    plan_dir = root / "plan"
    folders = [plan_dir]
    replans = plan_dir / "replans"
    if replans.is_dir():
        folders += sorted(q for q in replans.iterdir() if q.is_dir())
    plans = []
    for folder in folders:
        try:
            plan = load_plan(folder, complete=folder == plan_dir)
        except ValidationError as err:
            problems += err.problems
            continue
        plans.append(plan)
        problems += [
            Problem(x.path, x.reason, str(folder / "bt.json")) for x in check_tree(plan.tree, world)
        ]
        problems += _units_problems(folder, plan.units)
    if problems or mission is None:
        raise ValidationError(problems)
    plan, count = plans[0], len(plans) - 1
    return (
        f"ok: {shown}: {mission_text(mission)}; plan: tree of "
        f"{plural(sum(1 for _ in plan.tree.iter_nodes()), 'node')}, "
        f"{plural(len(plan.units), 'code unit')}"
        + (f", {plural(count, 'replan fixture')}" if count else "")
    )
