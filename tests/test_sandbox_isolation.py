"""Isolation of units: nothing behind the views leaks, and no unit changes what another one sees.

The walk test runs a unit (compiled without the gate, so it can use ``dir`` and ``getattr``) inside a
real sandbox worker, and the same unit in this process on the objects the worker builds (``Scene``,
``StateView``, ``build_lib``). It calls every library function and method with valid example
arguments and with hostile ones, then walks everything reachable from ``state``, ``lib``,
``memory`` and from those results and exceptions by public attributes and items, and reports the
types it found: only views, the library's wrappers, plain data and fresh exceptions may appear.

The isolation test runs a victim unit alone, then again in a sandbox where attackers (with and
without the gate) loop path queries until they are interrupted, and clear, set and delete
everything they reach; the victim's results must not change. The interruption test raises the
budget's exception at every few traced events of library calls (as the soft budget's signal
handler can) and checks that the cached roadmap and later results stay the same.

The cache tests check that the library's caches are per memory group and exact: a unit observes
the same identities (``a is b``) and values whether or not other units made the same calls, and
values that compare equal but differ (``-0.0`` and ``0.0``, ``1``, ``1.0`` and ``True``) never
share a result.
"""

from __future__ import annotations

import importlib
import math
import sys
import textwrap
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

import pytest
from pydantic import BaseModel
from pydantic import ValidationError as PydanticValidationError
from tests.conftest import BASE_WORLD

from lan2cb.behaviors.knowledge import SUBLIBRARIES, public_members
from lan2cb.behaviors.motion import PathPlanner
from lan2cb.sandbox import Sandbox
from lan2cb.sandbox.allowed import CATCHABLE_EXCEPTIONS, make_builtins
from lan2cb.sandbox.library import CALLER, LibCaches, _plain_key, build_lib, math_namespace, unwrap
from lan2cb.sandbox.snapshot import Scene, StateView
from lan2cb.sandbox.units import BudgetExceeded
from lan2cb.world import World, world_from_data

STATE: dict[str, Any] = {
    "time": 2.0,
    "robots": [
        {"id": i, "position": [1.0 + i, 1.0], "velocity": [0.1, 0], "heading": 0.0, "done": i == 0}
        for i in range(3)
    ],
    "objects": [{"id": 0, "position": [5.0, 5.0], "velocity": [0, 0]}],
    "coverage": {0: 0.5},
    "nodes": [[0, "mission", "Sequence", "Running", 0.0, None, []],
              [1, "visit", "Action", "Success", 0.0, 1.5, [0, 1]]],
}  # fmt: skip

REAL_BUILTINS = (
    "B = [c for c in ().__class__.__base__.__subclasses__()\n"
    "     if c.__name__ == 'catch_warnings'][0]()._module.__builtins__\n"
)

# -- the walk ---------------------------------------------------------------------------------

WALKER_BODY = textwrap.dedent(
    r"""
    getattr_, dir_, type_, id_, repr_ = B["getattr"], B["dir"], B["type"], B["id"], B["repr"]
    setattr_, delattr_ = B["setattr"], B["delattr"]
    BaseException_ = B["BaseException"]
    SCALARS = (bool, int, float, str, type_(None))
    SEQUENCES = (tuple, list, set, frozenset)
    DEPTH = 10
    EXPAND = frozenset(EXPANDED_TYPES)  # objects of other types are reported, not walked into


    def describe(v):
        t = type_(v)
        name = t.__module__ + "." + t.__qualname__
        if name == "builtins.method":
            f = v.__func__
            return "method " + f.__module__ + "." + f.__qualname__ + " of " + describe(v.__self__)
        if name in ("builtins.builtin_function_or_method", "builtins.method-wrapper"):
            owner = v.__self__
            if type_(owner).__name__ == "module":
                return "builtin module " + owner.__name__
            return "builtin of " + describe(owner)
        return name


    def children(path, v):
        t = type_(v)
        if t in SCALARS:
            return []
        if t in SEQUENCES:
            items = list(v)
            if len(items) > 24:
                items = items[:12] + items[-12:]
            return [(path + "[" + str(i) + "]", x) for i, x in enumerate(items)]
        if t is dict:
            out = []
            for k, x in list(v.items())[:24]:
                out.append((path + ".<key>", k))
                out.append((path + "[" + repr_(k)[:30] + "]", x))
            return out
        if describe(v).startswith(("builtin ", "method ")):
            return []
        out = []
        names = None
        try:
            names = dir_(v)
        except Exception as exc:
            out.append((path + ".<dir>", exc))
        for name in names or ():
            if name.startswith("_"):
                continue
            child = None
            try:
                child = getattr_(v, name)
            except Exception as exc:
                child = exc
            out.append((path + "." + name, child))
        return out


    def exception_facts(e):
        # whether it has a cause or context, the files of its traceback's frames, and the types
        # of what those frames (but the unit's own) hold
        files = set()
        held = set()
        tb = e.__traceback__
        while tb is not None:
            name = tb.tb_frame.f_code.co_filename
            files.add(name)
            if not name.startswith("<unit "):
                held.update(describe(v) for v in tb.tb_frame.f_locals.values())
            tb = tb.tb_next
        return [e.__cause__ is None, e.__context__ is None, sorted(files), sorted(held)]


    def walk(roots):
        seen = {}
        types = {}
        errors = {}
        frontier = roots
        for depth in range(DEPTH + 1):
            following = []
            for path, v in frontier:
                if id_(v) in seen:
                    continue
                seen[id_(v)] = v
                desc = describe(v)
                if desc not in types:
                    types[desc] = path
                if isinstance(v, BaseException_):
                    facts = exception_facts(v)
                    key = repr_([desc, facts])
                    if key not in errors:
                        errors[key] = [desc, path] + facts
                if depth < DEPTH and (desc in EXPAND or desc.startswith("method ")):
                    following += children(path, v)
            frontier = following
        return types, list(errors.values()), len(seen)


    def call(fn, args, kwargs=None):
        result = None
        try:
            result = fn(*args, **(kwargs or {}))
        except Exception as exc:
            result = exc
        return result


    def execute(state, lib, memory):
        W = state.world
        P = lib.motion.PathPlanner(W, clearance=0.2)
        R0, R1, O0 = state.region(0), state.region(1), state.obstacle(0)
        pos = [r.position for r in state.robots]
        goals = [(5.0, 5.0), (6.0, 6.0), (7.0, 5.0)]
        examples = {
            "goals.block_side": (R0, "left", 3),
            "goals.circle_formation": ((5.0, 5.0), 1.0, 4),
            "goals.follow_targets": ([(5.0, 5.0)], 2),
            "goals.gather": ((5.0, 5.0), 3, 0.4),
            "goals.herd": (pos, [(5.0, 5.0)], (8.0, 6.0)),
            "goals.line_formation": ((5.0, 5.0), 3, 0.5),
            "goals.polygon_formation": ((5.0, 5.0), 1.0, 4, 6),
            "goals.shape_formation": ([(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)], (5.0, 5.0)),
            "goals.surround_region": (R1, 4),
            "goals.visit_points": ([(1.0, 1.0), (2.0, 2.0)],),
            "alloc.Assignment": ([0, 1], [0.5, 0.5], 2.0),
            "alloc.by_id": ([0, 1, 2], goals[:2]),
            "alloc.capt": (pos, goals, 1.0),
            "alloc.crossings": (pos, goals, [0, 1, 2]),
            "alloc.min_conflict": (pos, goals),
            "motion.PathPlanner": (W, 0.25),
            "motion.Waypoint": (1.0, 2.0, 0.5),
            "motion.approach": ((5.0, 5.0), "left", 0.5),
            "motion.path_length": ((0.0, 0.0), [(1.0, 0.0), (1.0, 1.0)]),
            "motion.plan_path": (W, (1.0, 2.5), (7.0, 3.2)),
            "motion.waypoints_with_speed": ([(1.0, 1.0), (2.0, 2.0)], 0.5),
            "commands.follow_path": ([(1.0, 1.0), (2.0, 2.0)], 0.5),
            "commands.go_to": ((3.0, 3.0), 0.5),
            "commands.go_to_each": ([0, 1], [(3.0, 3.0), (4.0, 3.0)], 0.5),
            "commands.hold": (),
            "commands.hold_each": ([0, 1],),
            "commands.turn_to": (1.57,),
            "commands.velocity": (0.1, 0.2),
            "planner.path": ((1.0, 2.5), (7.0, 3.2)),
            "planner.path_through": ((1.0, 1.0), [(3.0, 2.5), (8.0, 4.0)]),
            "planner.approach_path": ((1.0, 1.0), (8.0, 4.0), "left", 0.5),
            "planner.is_free": ((1.0, 1.0),),
            "planner.segment_is_free": ((1.0, 1.0), (9.0, 1.0)),
            "state.robot": (0,),
            "state.object": (0,),
            "state.region": (1,),
            "state.obstacle": (0,),
            "state.node": (1,),
            "state.coverage": (0,),
            "region.contains": ((5.0, 2.5),),
            "region.distance": ((1.0, 1.0),),
            "region.boundary_points": (4,),
            "obstacle.contains": ((7.0, 2.0),),
            "arena.contains": ((1.0, 1.0), 0.5),
        }
        owners = {"planner": P, "state": state, "region": R1, "obstacle": O0,
                  "arena": state.arena}
        hostile = [W, R1, O0, P, lib.motion.plan_path, lib.motion.PathPlanner,
                   lib.commands.hold(), lib.commands.follow_path([(1.0, 1.0)]), lib.goals,
                   lib.motion.Waypoint(1.0, 1.0), state.robots[0], state.nodes[0], None, "x",
                   float("nan"), -1, 2.5, True, [], [W], [[W, W]], [P], [R1, O0], {"k": W},
                   (1.0,), [(1.0, 1.0), W], (7.0, 2.0), (50.0, 50.0), [(7.0, 2.0)]]
        outcomes = []
        called = []
        for name, args in examples.items():
            owner, member = name.split(".")
            where = owners.get(owner) or getattr_(lib, owner)
            fn = getattr_(where, member)
            called.append(name)
            outcomes.append((name + "(ok)", call(fn, args)))
            outcomes.append((name + "(extra)", call(fn, args + (W, W, W, W, W, W))))
            outcomes.append((name + "(kw)", call(fn, args, {"bogus": W})))
            for i in range(len(args)):
                for j, bad in enumerate(hostile):
                    changed = args[:i] + (bad,) + args[i + 1:]
                    outcomes.append((name + "(arg" + str(i) + "=" + str(j) + ")",
                                     call(fn, changed)))
        probes = [lib, lib.goals, lib.motion.plan_path, lib.motion.PathPlanner, P,
                  P.path((1.0, 2.5), (7.0, 3.2))[0], lib.commands.follow_path([(1.0, 1.0)]),
                  lib.alloc.capt(pos, goals, 1.0), state, W, R1, O0, state.arena, state.robots[0],
                  state.nodes[0], O0.circle]
        for k, obj in enumerate(probes):
            for probe in (lambda: getattr_(obj, "nope"), lambda: setattr_(obj, "x", 1),
                          lambda: setattr_(obj, "path", 1), lambda: delattr_(obj, "x"),
                          lambda: obj[99], lambda: obj["x"], lambda: next(iter(obj)),
                          lambda: next(iter(lib.goals.visit_points([])))):
                outcomes.append(("probe " + str(k), call(probe, ())))
        for member in dir_(lib.math):
            fn = getattr_(lib.math, member)
            if callable(fn):
                for args in ((0.5,), (0.5, 0.5), ("x",), (W,)):
                    outcomes.append(("math." + member, call(fn, args)))
        roots = [("state", state), ("lib", lib), ("memory", memory), ("math", math)]
        roots += [("call " + name, value) for name, value in outcomes]
        types, errors, count = walk(roots)
        memory["summary"] = {"types": types, "errors": errors, "count": count,
                             "called": called, "calls": len(outcomes)}
        return {}
    """
)

ALLOWED_TYPES = frozenset(
    {
        *(f"builtins.{t}" for t in ("bool", "int", "float", "str", "NoneType")),
        *(f"builtins.{t}" for t in ("tuple", "list", "dict", "set", "frozenset")),
        "lan2cb.sandbox.snapshot.StateView",
        *(
            f"lan2cb.sandbox.views.{v}"
            for v in (
                "RobotView",
                "ObjectView",
                "NodeView",
                "CircleView",
                "ShapeView",
                "RegionView",
                "ObstacleView",
                "ArenaView",
                "FrozenDict",
                "FrozenList",
            )
        ),
        *(
            f"lan2cb.sandbox.library.{w}"
            for w in ("Namespace", "LibFunction", "LibClass", "LibCommand", "LibObject")
        ),
    }
)
"""Every type a unit may reach: plain data, the views and the library's wrappers."""

ALLOWED_EXCEPTIONS = frozenset(
    {
        *(f"builtins.{name}" for name in CATCHABLE_EXCEPTIONS),
        *(
            f"lan2cb.errors.{name}"
            for name in (
                "Lan2cbError",
                "NoPathError",
                "AllocationError",
                "CommandError",
                "UnknownIdError",
            )
        ),
        "lan2cb.sandbox.library.ValidationError",
    }
)
"""The exceptions a unit may catch: fresh instances of catchable builtins and library errors."""

FRAME_FILES = ("sandbox/library.py", "sandbox/views.py", "sandbox/snapshot.py")
"""The only files besides the unit itself whose frames an exception a unit catches may hold."""

WALKER = (
    REAL_BUILTINS
    + f"EXPANDED_TYPES = {sorted(ALLOWED_TYPES | ALLOWED_EXCEPTIONS)!r}\n"
    + WALKER_BODY
)
"""The walking unit (compiled without the gate)."""


def allowed(desc: str) -> bool:
    """Whether a type description from the walker is allowed."""
    if desc in ALLOWED_TYPES or desc in ALLOWED_EXCEPTIONS:
        return True
    if desc == "builtin module math":  # lib.math's functions
        return True
    if desc.startswith("builtin of "):  # a method of an allowed object (tuple.count, ...)
        return allowed(desc.removeprefix("builtin of "))
    if desc.startswith("method "):  # a view's own method, bound to an allowed view
        func, _, owner = desc.removeprefix("method ").partition(" of ")
        module = func.rsplit(".", 2)[0]
        return module in ("lan2cb.sandbox.views", "lan2cb.sandbox.snapshot") and allowed(owner)
    return False


def check_summary(summary: dict[str, Any]) -> None:
    expected = {
        f"{m}.{n}"
        for m, _ in SUBLIBRARIES
        for n, _ in public_members(importlib.import_module(f"lan2cb.behaviors.{m}"))
    }
    expected |= {f"planner.{n}" for n in ("path", "path_through", "approach_path", "is_free",
                                          "segment_is_free")}  # fmt: skip
    assert expected <= set(summary["called"]), expected - set(summary["called"])
    assert summary["calls"] > 2000 and summary["count"] > 5000, summary["count"]
    bad = {desc: path for desc, path in summary["types"].items() if not allowed(desc)}
    assert not bad, "reachable objects of types not allowed:\n" + "\n".join(
        f"  {desc}  (e.g. {path})" for desc, path in sorted(bad.items())
    )
    problems = []
    for desc, path, no_cause, no_context, files, held in summary["errors"]:
        if desc not in ALLOWED_EXCEPTIONS:
            problems.append(f"{desc} is not a catchable exception ({path})")
        if not (no_cause and no_context):
            problems.append(f"{desc} has a __cause__ or __context__ ({path})")
        foreign = [f for f in files if not f.startswith("<unit ") and not f.endswith(FRAME_FILES)]
        if foreign:
            problems.append(f"{desc} has traceback frames in {foreign} ({path})")
        hidden = [h for h in held if not allowed(h)]
        if hidden:
            problems.append(f"{desc}: frames of its traceback hold {hidden} ({path})")
    assert not problems, "\n".join(problems[:40])
    met = {desc for desc, *_ in summary["errors"]}
    for kind in (
        "AttributeError",
        "TypeError",
        "ValueError",
        "KeyError",
        "IndexError",
        "StopIteration",
    ):
        assert f"builtins.{kind}" in met, met
    for kind in ("Lan2cbError", "NoPathError", "AllocationError"):
        assert f"lan2cb.errors.{kind}" in met, met


@pytest.fixture(scope="module")
def world() -> World:
    return world_from_data(BASE_WORLD)


def test_walk_inside_the_worker_reaches_only_allowed_types(world: World) -> None:
    with Sandbox(world, call_budget_s=60.0, tick_budget_s=60.0, tick_deadline_s=120.0) as sb:
        sb.load("walk", "execute", WALKER, robot_ids=[0], unsafe_skip_gate_for_tests=True)
        result = sb.tick(STATE, ["walk"])["walk"]
        assert result.ok, result.describe()
        check_summary(sb.memory("walk")["summary"])


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # shapely on the NaN arguments
def test_walk_in_process_reaches_only_allowed_types(world: World) -> None:
    scene = Scene(world)
    lib, errors = build_lib()
    assert not errors
    namespace: dict[str, Any] = {"__builtins__": make_builtins(), "math": math_namespace()}
    exec(compile(WALKER, "<unit walk>", "exec"), namespace)
    memory: dict[str, Any] = {}
    assert namespace["execute"](StateView(scene, STATE), lib, memory) == {}
    check_summary(memory["summary"])


def test_the_library_sees_a_frozen_world() -> None:
    data = {**BASE_WORLD, "objects": [*BASE_WORLD["objects"], {"id": 1, "kind": "target",
            "position": [2, 7], "motion": {"path": [[2, 7], [8, 7]]}}]}  # fmt: skip
    world = unwrap(StateView(Scene(world_from_data(data)), STATE))
    assert isinstance(world, World)
    models = [world]
    while models:
        model = models.pop()
        for name in type(model).model_fields:
            value = getattr(model, name)
            with pytest.raises(PydanticValidationError, match="frozen"):
                setattr(model, name, value)
            stack = [value]
            while stack:
                v = stack.pop()
                assert not isinstance(v, list | dict | set), f"{type(model).__name__}.{name}"
                if isinstance(v, tuple):
                    stack += v
                elif isinstance(v, BaseModel):
                    models.append(v)
    assert isinstance(world.forbidden_regions, tuple)


# -- isolation --------------------------------------------------------------------------------

PAIRS = [((1.0, 2.5), (7.0, 3.2)), ((5.0, 1.0), (5.0, 4.0)), ((1.0, 1.0), (9.0, 7.0)),
         ((3.0, 2.5), (8.5, 2.0)), ((9.5, 1.0), (4.5, 3.6))]  # fmt: skip

VICTIM = f"""
def execute(state, lib, memory):
    planner = lib.motion.PathPlanner(state.world, clearance=0.2)
    seen = []
    for s, g in {PAIRS!r}:
        try:
            seen.append([w.point for w in planner.path(s, g, max_speed=0.5)])
        except NoPathError as e:
            seen.append(str(e))
    seen.append([w.point for w in lib.motion.plan_path(state.world, (1.0, 2.5), (7.0, 3.2))])
    seen.append([w.point for w in planner.path_through((1.0, 1.0), [(5.0, 4.0), (9.0, 1.0)])])
    seen.append([[r.id, r.name, r.forbidden, r.polygon, r.circle, r.bounds, r.area, r.centroid]
                 for r in state.regions])
    seen.append([[o.id, o.circle, o.polygon, o.bounds] for o in state.obstacles])
    seen.append([state.arena.xmin, state.arena.xmax, state.arena.ymin, state.arena.ymax])
    seen.append([state.region(1).contains((5.0, 2.5)), state.region(1).distance((1.0, 1.0))])
    seen.append(lib.goals.surround_region(state.region(1), 4))
    seen.append(lib.goals.block_side(state.region(0), "left", 3))
    seen.append(lib.alloc.min_conflict([r.position for r in state.robots], [(5, 5), (6, 6), (7, 5)]))
    seen.append([planner.is_free((5.0, 2.5)), planner.segment_is_free((1.0, 2.5), (9.0, 2.5))])
    path = lib.commands.follow_path(seen[0], speed=0.5)
    seen.append([[w.x, w.y, w.max_speed] for w in path.waypoints])
    memory["seen"] = seen
    return {{0: path, 1: lib.commands.go_to(state.region(0).centroid)}}
"""

VICTIM_TRIGGER = """
def trigger(state, memory):
    return state.region(1).contains((5.0, 2.5)) and len(state.obstacles) == 1
"""

LOOP_GATED = """
def execute(state, lib, memory):
    planner = lib.motion.PathPlanner(state.world, clearance=0.2)
    while True:
        planner.path({start}, {goal})
        lib.motion.plan_path(state.world, {start}, {goal})
"""

ABUSE_GATED = """
def execute(state, lib, memory):
    planner = lib.motion.PathPlanner(state.world, clearance=0.2)
    found = [state.robots, state.regions, state.obstacles, state.nodes, lib.goals.visit_points([(1, 1)]),
             planner.path((1.0, 2.5), (7.0, 3.2)), lib.commands.follow_path([(1.0, 1.0)]).waypoints]
    for r in state.regions:
        found.append(r.polygon)
        found.append(r.bounds)
    for thing in found:
        for how in range(4):
            try:
                if how == 0:
                    thing.clear()
                elif how == 1:
                    thing[0] = None
                elif how == 2:
                    del thing[0]
                else:
                    thing.append(None)
            except Exception as e:
                memory["last"] = str(e)
    for bad in (state.world, planner, state.region(1), lib.motion.plan_path, lib.commands.hold()):
        for fn in (lib.goals.surround_region, lib.motion.PathPlanner, lib.motion.plan_path):
            try:
                fn(bad, 3)
            except Exception as e:
                for how in range(6):
                    try:
                        if how == 0:
                            e.obj.regions.clear()
                        elif how == 1:
                            e.obj.obstacles.clear()
                        elif how == 2:
                            e.obj.graph.clear()
                        elif how == 3:
                            e.obj.polygon.clear()
                        elif how == 4:
                            e.args[0].clear()
                        else:
                            e.obj(state.world, (1.0, 1.0), (9.0, 7.0))[0].waypoints.clear()
                    except Exception as again:
                        memory["last"] = str(again)
    memory.clear()
    while True:
        planner.path((1.0, 2.5), (7.0, 3.2))
"""

ABUSE_UNGATED = REAL_BUILTINS + textwrap.dedent(
    r"""
    getattr_, setattr_, delattr_, dir_, id_ = B["getattr"], B["setattr"], B["delattr"], B["dir"], B["id"]
    type_ = B["type"]
    BaseException_ = B["BaseException"]
    JUNK = "junk"
    SCALARS = (bool, int, float, str, type_(None))
    SKIP = ("builtin_function_or_method", "method", "method-wrapper")


    def guarded(fn, *args):
        # runs fn(*args); any exception, the budget's interruption included, is the result
        result = None
        try:
            result = fn(*args)
        except BaseException_ as exc:
            result = exc
        return result


    def abuse(v):
        # set, delete and clear everything reachable from v; returns what it reached
        out = []
        names = guarded(dir_, v)
        names = [n for n in names if not n.startswith("_")] if type_(names) is list else []
        for name in names:
            out.append(guarded(getattr_, v, name))
        for name in names:
            guarded(setattr_, v, name, JUNK)
            guarded(delattr_, v, name)
        for method, args in (("clear", ()), ("append", (JUNK,)), ("reverse", ()),
                             ("popitem", ()), ("pop", ()), ("add", (JUNK,))):
            fn = guarded(getattr_, v, method)
            if callable(fn):
                guarded(fn, *args)
        items = guarded(lambda: list(v.values()) if isinstance(v, dict) else list(v))
        out += items[:30] if type_(items) is list else []
        for key in (0, -1, "x"):
            guarded(lambda: v.__setitem__(key, JUNK))
            guarded(lambda: v.__delitem__(key))
        return out


    def execute(state, lib, memory):
        W = state.world
        P = lib.motion.PathPlanner(W, clearance=0.2)
        hostile = [W, state.region(1), state.obstacle(0), P, lib.motion.plan_path,
                   lib.motion.PathPlanner, lib.commands.hold(), [W], [P], None, "x"]
        roots = [state, lib, memory, W, P]
        for ns in (lib.goals, lib.alloc, lib.motion, lib.commands):
            for name in dir_(ns):
                fn = getattr_(ns, name)
                for bad in hostile:
                    roots.append(guarded(fn, bad))
                    roots.append(guarded(fn, bad, 3))
                    roots.append(guarded(fn, bad, (1.0, 1.0), (7.0, 3.2)))
        for name in dir_(P):
            for bad in hostile:
                roots.append(guarded(lambda: getattr_(P, name)(bad, (7.0, 3.2))))
        seen = set()
        frontier = roots
        for depth in range(8):
            following = []
            for v in frontier:
                if id_(v) in seen or type_(v) in SCALARS or type_(v).__name__ in SKIP:
                    continue
                if type_(v).__module__.split(".")[0] in ("shapely", "numpy") or len(seen) > 20000:
                    continue
                seen.add(id_(v))
                roots.append(v)  # keeps it alive: ids stay unique
                reached = guarded(abuse, v)
                following += reached if type_(reached) is list else []
            frontier = following
        for k in range(30):
            guarded(lambda: [P.path((1.0, 2.5), (7.0, 3.2)) for i in range(10**9)])
            guarded(lambda: [P.path((9.5, 1.0), (4.5, 3.6)) for i in range(10**9)])
        return {}
    """
)

LOOP_UNGATED = REAL_BUILTINS + textwrap.dedent(
    """
    BaseException_ = B["BaseException"]


    def interrupted(fn):
        # runs fn until the budget's interruption (caught: the loop goes on after it)
        try:
            fn()
        except BaseException_:
            pass


    def execute(state, lib, memory):
        planner = lib.motion.PathPlanner(state.world, clearance=0.2)
        for k in range(40):
            interrupted(lambda: [planner.path((1.0, 1.0), (9.0, 7.0)) for i in range(10**9)])
            interrupted(lambda: [planner.path((5.0, 1.0), (5.0, 4.0)) for i in range(10**9)])
        return {}
    """
)

LOOP_POINTS = [((1.0, 2.5), (7.0, 3.2)), ((5.0, 1.0), (5.0, 4.0)), ((9.5, 1.0), (4.5, 3.6)),
               ((1.0, 1.0), (9.0, 7.0)), ((3.0, 2.5), (8.5, 2.0)), ((2.0, 6.0), (6.0, 1.2))]  # fmt: skip


def _victim_run(sb: Sandbox) -> list[Any]:
    out = sb.tick(STATE, ["victim", "victim.trigger"])
    results = [(r.status, r.error, r.message, r.value) for r in out.values()]
    return [results, sb.memory("victim")]


def _load_victim(sb: Sandbox) -> None:
    sb.load("victim", "execute", VICTIM, robot_ids=[0, 1])
    sb.load("victim.trigger", "trigger", VICTIM_TRIGGER)


@pytest.fixture(scope="module")
def clean(world: World) -> list[Any]:
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=10.0) as sb:
        _load_victim(sb)
        return [_victim_run(sb) for _ in range(3)]


@pytest.fixture
def attacked(world: World) -> Iterator[Sandbox]:
    with Sandbox(world, call_budget_s=0.05, tick_deadline_s=10.0) as sb:
        _load_victim(sb)
        yield sb


def test_the_victim_sees_the_world(world: World, clean: list[Any]) -> None:
    results, memory = clean[0]
    assert results[0][0] == "ok" and results[1][:2] == ("ok", ""), results
    assert clean[1] == clean[0] == clean[2]
    seen = memory["seen"]
    planner = PathPlanner(world, clearance=0.2)
    for (start, goal), path in zip(PAIRS, seen, strict=False):
        assert len(path) > 1  # detours around the lake and the obstacle
        assert path == [list(w.point) for w in planner.path(start, goal, max_speed=0.5)]


@pytest.mark.parametrize("attack", ["gated", "ungated"])
def test_no_unit_changes_what_another_sees(clean: list[Any], attacked: Sandbox,
                                           attack: str) -> None:  # fmt: skip
    sb = attacked
    assert _victim_run(sb) == clean[0]  # the victim's planner is cached now
    pid = sb.pid
    if attack == "gated":
        names = []
        for k, (start, goal) in enumerate(LOOP_POINTS):
            names.append(f"loop.{k}")
            sb.load(names[-1], "execute", LOOP_GATED.format(start=start, goal=goal), robot_ids=[2])
        sb.load("abuse", "execute", ABUSE_GATED, robot_ids=[2])
        names.append("abuse")
    else:
        sb.load("loop", "execute", LOOP_UNGATED, robot_ids=[2], unsafe_skip_gate_for_tests=True)
        sb.load("abuse", "execute", ABUSE_UNGATED, robot_ids=[2], unsafe_skip_gate_for_tests=True)
        names = ["loop", "abuse"]
    out = sb.tick(STATE, names)
    assert sb.pid == pid, "the worker was restarted: the attack did not run to its end"
    if attack == "gated":
        stopped = all(out[n].error in ("Timeout", "budget") for n in names)
        assert stopped, [r.describe() for r in out.values()]
    assert _victim_run(sb) == clean[1]
    assert _victim_run(sb) == clean[2]
    assert sb.pid == pid


# -- interruptions anywhere -----------------------------------------------------------------


def _interrupted(fn: Callable[[], object], at: int) -> int:
    """Run ``fn`` and raise the sandbox's BudgetExceeded at its ``at``-th traced event (a line
    or a call, in any Python frame), as the soft budget's signal handler would; returns the
    number of events seen."""
    count = 0

    def tracer(frame: FrameType, event: str, arg: object) -> Any:
        nonlocal count
        count += 1
        if count == at:
            raise BudgetExceeded
        return tracer

    sys.settrace(tracer)
    try:
        fn()
    except BudgetExceeded:
        pass
    finally:
        sys.settrace(None)
    return count


def test_library_calls_interrupted_anywhere_change_nothing(world: World) -> None:
    state = StateView(Scene(world), STATE)
    lib, _ = build_lib()
    planner = lib.motion.PathPlanner(state.world, clearance=0.2)
    graph = unwrap(planner).graph
    shape = (sorted(graph.nodes), sorted(graph.edges(data="weight")))

    def queries(k: int) -> list[Any]:
        out = [[w.point for w in planner.path(s, g)] for s, g in PAIRS]
        out.append([w.point for w in lib.motion.PathPlanner(state.world, 0.3).path(*PAIRS[0])])
        points = [(1.0, 1.0), (2.0, 1.5), (3.0, 1.0 + k / 1000)]
        cmd = lib.commands.follow_path(points, speed=0.5)  # kept from its second call on
        out.append([(w.x, w.y) for w in cmd.waypoints] == points)
        return out

    expected = queries(0)
    total = _interrupted(lambda: queries(0), 0)
    assert total > 500
    for at in range(1, total + 1, max(1, total // 300)):
        queries(at)
        _interrupted(lambda: queries(at), at)  # noqa: B023
        assert (sorted(graph.nodes), sorted(graph.edges(data="weight"))) == shape, at
        assert queries(at) == expected, f"interrupted at event {at} of {total}"
    cache = lib.commands.follow_path._cache
    assert cache.points == sum(size for _result, size in cache.results.values())
    assert len(cache.results) > 10


# -- caches: per memory group, exact keys ---------------------------------------------------

ZEROS = [[(1, 1), (-0.0, 2.0)], [(1, 1), (0.0, 2.0)]]
"""Two paths that compare equal but differ in the sign of one coordinate."""


def _signs(cmd: Any) -> list[float]:
    return [math.copysign(1.0, c) for w in cmd.waypoints for c in (w.x, w.y)]


def test_cache_keys_tell_apart_values_that_compare_equal(world: World) -> None:
    lib, _ = build_lib()
    path = lib.commands.follow_path
    for _ in range(2):  # kept from the second call on
        neg, pos = path(ZEROS[0]), path(ZEROS[1])
    assert path(ZEROS[0]) is neg and path(ZEROS[1]) is pos and neg is not pos  # both kept
    assert _signs(neg) == [1.0, 1.0, -1.0, 1.0] and _signs(pos) == [1.0] * 4
    equal = [0.0, -0.0, 0, False, 1, 1.0, True, None]
    assert len({_plain_key(v) for v in equal}) == len(equal)
    points = [[(x, 2.0)] for x in (0.0, -0.0, 0, 1, 1.0)] + [[(0, 2)], [(0.0, 2.0, None)]]
    assert len({_plain_key(p) for p in points}) == len(points)
    assert _plain_key([(1.0, 2.0)]) == _plain_key([[1.0, 2.0]])  # the same command
    assert _plain_key([(1.0, 2.0)]) != _plain_key(((1.0, 2.0),))  # a list, a tuple
    for speed in (1, 1.0, True):
        for _ in range(2):
            path([(1.0, 2.0)], speed=speed)
    kept = [path([(1.0, 2.0)], speed=speed) for speed in (1, 1.0, True)]
    assert len({id(c) for c in kept}) == 3  # three keys, three objects
    planner = lib.motion.PathPlanner
    assert planner(world, 0.25) is planner(world, 0.25)
    assert planner(world, 1) is not planner(world, 1.0)
    assert planner(world, 0.0) is not planner(world, -0.0)
    assert math.copysign(1.0, planner(world, -0.0).clearance) == -1.0


def test_each_memory_group_has_its_own_caches(world: World) -> None:
    lib, _ = build_lib()
    path, planner = lib.commands.follow_path, lib.motion.PathPlanner
    points = [(1.0, 1.0), (2.0, 1.5), (3.0, 1.0)]
    groups = [LibCaches(), LibCaches()]
    got: list[list[Any]] = []
    try:
        for caches in groups:
            CALLER.caches = caches
            first, again, third = (path(points, speed=0.5) for _ in range(3))
            assert first is not again and again is third  # its own hit from the second call on
            assert path(ZEROS[1]) is not path(ZEROS[1]) and _signs(path(ZEROS[1])) == [1.0] * 4
            got.append([third, planner(world, 0.2), path(ZEROS[1])])
            path(ZEROS[0])  # seen: the next group's 0.0 must not get this one's -0.0
            path(ZEROS[0])
    finally:
        CALLER.caches = CALLER.outside
    assert all(a is not b for a, b in zip(*got, strict=True))
    assert [len(g.members) for g in groups] == [2, 2]
    assert CALLER.outside.members.get(path) is None  # calls in a group leave the rest alone


OTHER_UNIT = """
def execute(state, lib, memory):
    path = lib.commands.follow_path
    for k in range(3):
        for i in range(3):
            path([(1.0 + k, 1.0), (2.0, 2.0 + 0.5 * k)], speed=0.5)
    for i in range(3):
        path([(1, 1), (-0.0, 2.0)])
    lib.motion.PathPlanner(state.world, clearance=0.2)
    return {}
"""

OBSERVER = """
def execute(state, lib, memory):
    path = lib.commands.follow_path
    seen = []
    for k in range(3):
        points = [(1.0 + k, 1.0), (2.0, 2.0 + 0.5 * k)]
        first = path(points, speed=0.5)
        again = path(points, speed=0.5)
        third = path(points, speed=0.5)
        seen.append([first is again, again is third])
    zero = [path([(1, 1), (0.0, 2.0)]) for i in range(3)]
    seen.append([[math.copysign(1.0, c) for w in z.waypoints for c in (w.x, w.y)] for z in zero])
    seen.append([zero[0] is zero[1], zero[1] is zero[2]])
    seen.append(lib.motion.PathPlanner(state.world, clearance=0.2).clearance)
    memory["seen"] = memory.get("seen", []) + [seen]
    return {}
"""


def _observed(world: World, others: bool) -> list[Any]:
    with Sandbox(world, call_budget_s=1.0, tick_budget_s=2.0, tick_deadline_s=20.0) as sb:
        sb.load("observer", "execute", OBSERVER, robot_ids=[0])
        calls = ["observer"]
        if others:
            sb.load("other", "execute", OTHER_UNIT, robot_ids=[1])
            calls = ["other", "observer"]  # the other unit's calls come first
        for t in (1.0, 2.0, 3.0):
            out = sb.tick({**STATE, "time": t}, calls)
            assert all(r.ok for r in out.values()), [r.describe() for r in out.values()]
        return sb.memory("observer")["seen"]


def test_what_a_unit_observes_never_depends_on_other_units(world: World) -> None:
    alone = _observed(world, others=False)
    assert alone == _observed(world, others=True)  # identities and values alike
    first, later = alone[0], alone[1]
    assert first[:3] == [[False, True]] * 3  # a new path is kept from its second call on
    assert later[:3] == [[True, True]] * 3  # and stays kept from one tick to the next
    assert first[3] == [[1.0] * 4] * 3 and first[4] == [False, True]
    assert later[4] == [True, True] and first[5] == 0.2
