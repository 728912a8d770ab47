"""Behavior packs inside the sandbox: ``lib.<pack>.<member>`` gets the library's treatment."""

from __future__ import annotations

import textwrap
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from tests.conftest import BASE_WORLD, SANDBOX_STATE

from lan2cb.behaviors.packs import Pack, PackError, load_pack
from lan2cb.sandbox import GateError, Sandbox, SandboxError
from lan2cb.sandbox.library import LibObject, build_lib
from lan2cb.sandbox.packlib import (
    MAX_PACK_DEPTH,
    MAX_PACK_ITEMS,
    PackClass,
    PackFunction,
    pack_members,
    pack_result,
)
from lan2cb.world import World, world_from_data

PATTERNS = '''
"""Patterns: extra formations for tests."""

import math
import os
import time
from dataclasses import dataclass
from decimal import Decimal

import numpy as np

SECRET = "not for units"
_HANDLE = open(__file__)  # opened at import, before the worker is hardened


def spiral(center, turns=2, n=8):
    """Points on a spiral around center."""
    cx, cy = center
    return [(cx + i / n * math.cos(i * turns), cy + i / n * math.sin(i * turns)) for i in range(n)]


def linspace(n):
    """n values from 0 to 1, as a numpy array."""
    return np.linspace(0.0, 1.0, n)


def arena_width(world):
    """The arena's width (world is the unwrapped state)."""
    return world.arena.width


class PatternError(ValueError):
    """The pattern cannot be made."""


def fail(message):
    """Raises."""
    raise PatternError(message)


@dataclass
class Ring:
    """A ring of points."""

    center: tuple
    radius: float

    def points(self, n):
        """n points on the ring."""
        cx, cy = self.center
        return [(cx + self.radius * math.cos(2 * math.pi * k / n),
                 cy + self.radius * math.sin(2 * math.pi * k / n)) for k in range(n)]

    def grow(self, k):
        """A bigger ring."""
        return Ring(self.center, self.radius * k)

    @property
    def area(self):
        """Its area."""
        return math.pi * self.radius**2

    def leak(self):
        """A method that returns garbage."""
        return os

    def _hidden(self):
        return 1


def ring(radius):
    """A ring at the origin."""
    return Ring((0.0, 0.0), radius)


def gen():
    return (i for i in range(3))


def open_file():
    return _HANDLE


def module():
    return os


def lam():
    return lambda x: x


def foreign():
    return Decimal(1)


def objarray():
    return np.array([1, "a", None], dtype=object)


def loop():
    a = [1]
    a.append({"again": a})
    return a


def deep():
    x = []
    for _ in range(500):
        x = [x]
    return x


def huge():
    return [[i] for i in range(300_000)]


def nested_gen():
    return {"points": [(0, 0), (1, gen())]}


def leak_globals():
    return globals()


def slow():
    time.sleep(30)
    return 1


def bye():
    raise SystemExit(3)
'''

FIGURES_INIT = '''
"""Figures: a package pack."""

from .core import SCALE, SIZES, Box, star

__all__ = ["SCALE", "SIZES", "Box", "star"]
'''

FIGURES_CORE = '''
SCALE = 2.0
SIZES = [1, 2, {"big": 3}]


def star(n):
    """n star tips."""
    return [(float(i) * SCALE, 0.0) for i in range(n)]


class Box:
    """A box."""

    def __init__(self, w, h):
        self.w = w
        self.h = h
        self._secret = "hidden"

    def area(self):
        """Its area."""
        return self.w * self.h
'''


def write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(text).lstrip())
    return path


@pytest.fixture(scope="module")
def packs(tmp_path_factory: pytest.TempPathFactory) -> list[Pack]:
    root = tmp_path_factory.mktemp("packs")
    write(root / "patterns.py", PATTERNS)
    write(root / "figures" / "__init__.py", FIGURES_INIT)
    write(root / "figures" / "core.py", FIGURES_CORE)
    return [load_pack(str(root / "patterns.py")), load_pack(str(root / "figures"))]


@pytest.fixture(scope="module")
def world() -> World:
    return world_from_data(BASE_WORLD)


@pytest.fixture(scope="module")
def sb(world: World, packs: list[Pack]) -> Iterator[Sandbox]:
    with Sandbox(world, call_budget_s=0.3, tick_budget_s=0.5, packs=packs) as box:
        yield box


def run(sb: Sandbox, body: str, unit_id: str = "u") -> Any:
    """Run ``body`` (the statements of an execute unit, ``out`` is stored) once; the CallResult
    and the stored ``out``."""
    code = "def execute(state, lib, memory):\n" + textwrap.indent(
        textwrap.dedent(body).strip("\n") + "\n", "    "
    )
    code += "    memory['out'] = out\n    return {}\n"
    sb.load(unit_id, "execute", code, robot_ids=[0])
    result = sb.tick(SANDBOX_STATE, [unit_id])[unit_id]
    out = sb.memory(unit_id).get("out") if result.ok else None
    sb.unload(unit_id)
    return result, out


# -- in the worker -------------------------------------------------------------------------------


def test_pack_functions_return_plain_data(sb: Sandbox) -> None:
    assert sb.packs and [p.name for p in sb.packs] == ["patterns", "figures"]
    result, out = run(sb, "out = [lib.patterns.spiral((1, 2), n=3), lib.patterns.linspace(3),"
                      " lib.patterns.arena_width(state), lib.figures.star(2), lib.figures.SCALE]")  # fmt: skip
    assert result.ok, result.message
    spiral, space, width, star, scale = out
    assert len(spiral) == 3 and spiral[0] == [1.0, 2.0]
    assert space == [0.0, 0.5, 1.0] and width == 10.0
    assert star == [[0.0, 0.0], [2.0, 0.0]] and scale == 2.0


def test_pack_class_instances_are_read_only_proxies(sb: Sandbox) -> None:
    result, out = run(
        sb,
        """
        r = lib.patterns.Ring((0, 0), 2.0)
        big = r.grow(2)
        box = lib.figures.Box(2, 3)
        out = [r.radius, big.radius, round(big.area, 3), len(r.points(4)), box.area(),
               box.w, lib.patterns.ring(1.0).radius, r == lib.patterns.Ring((0, 0), 2.0)]
        try:
            box.h2
        except AttributeError as err:
            out.append(str(err))
    """,
    )
    assert result.ok, result.message
    assert out[:8] == [2.0, 4.0, 50.265, 4, 6, 2, 1.0, True]
    assert out[8] == "Box has no attribute 'h2'; it has: area, h, w"


def test_a_raising_member_is_a_catchable_error_then_a_fault(sb: Sandbox) -> None:
    result, out = run(
        sb,
        """
        try:
            lib.patterns.fail("no room")
        except ValueError as err:
            out = ["caught", str(err)]
    """,
    )
    assert result.ok and out == ["caught", "no room"]
    result, _ = run(sb, "out = lib.patterns.fail('no room for a spiral')")
    assert result.status == "error" and result.error == "ValueError"
    assert result.message == "no room for a spiral" and result.line == 2


GARBAGE = {
    "gen": "lib.patterns.gen returned a generator, not data",
    "open_file": "lib.patterns.open_file returned an open file, not data",
    "module": "lib.patterns.module returned a module (os), not data",
    "lam": "lib.patterns.lam returned a function (a lambda), not data",
    "foreign": "lib.patterns.foreign returned an object of class Decimal, not data",
    "objarray": "lib.patterns.objarray returned a numpy array of Python objects",
    "loop": "lib.patterns.loop returned a list that contains itself (at [1]['again']), not data",
    "deep": f"lib.patterns.deep returned data nested more than {MAX_PACK_DEPTH} levels deep",
    "huge": "lib.patterns.huge returned too much data",
    "nested_gen": "returned a generator (at ['points'][1][1]), not data",
    "leak_globals": "lib.patterns.leak_globals returned",
}


def test_garbage_results_fault_the_unit_not_the_worker(sb: Sandbox) -> None:
    pid, restarts = sb.pid, sb.restarts
    for name, message in GARBAGE.items():
        result, _ = run(sb, f"out = lib.patterns.{name}()", unit_id=f"garbage.{name}")
        assert result.status == "error" and result.error == "TypeError", (name, result)
        assert message in result.message and "\n" not in result.message, (name, result.message)
    result, _ = run(sb, "r = lib.patterns.ring(1.0)\nout = r.leak()")
    assert result.error == "TypeError"
    assert "lib.patterns.Ring.leak returned a module (os), not data" in result.message
    result, _ = run(sb, "try:\n    lib.patterns.bye()\nexcept Exception:\n    pass\nout = 1")
    assert result.error == "SystemExit"  # not catchable, a fault of the unit only
    assert run(sb, "out = lib.figures.star(1)")[1] == [[0.0, 0.0]]  # still serving
    assert (sb.pid, sb.restarts) == (pid, restarts)


def test_units_cannot_reach_the_pack_module(sb: Sandbox) -> None:
    for attr in ("__globals__", "_fn", "__wrapped__", "__closure__", "__module__", "_obj",
                 "__dict__", "__class__"):  # fmt: skip
        with pytest.raises(GateError, match="starting with '_'"):
            sb.load("peek", "execute", "def execute(state, lib, memory):\n"
                    f"    return lib.patterns.spiral.{attr}\n", robot_ids=[0])  # fmt: skip
    for member in ("os", "math", "np", "SECRET", "time", "Decimal"):
        result, out = run(
            sb,
            f"""
            try:
                lib.patterns.{member}
                out = "reached"
            except AttributeError as err:
                out = str(err)
        """,
        )
        assert result.ok and out.startswith(f"lib.patterns has no member {member!r}; it has: "), out
        known = out.split("it has: ")[1].split(", ")
        assert known[:3] == ["PatternError", "Ring", "arena_width"] and member not in known
    result, out = run(
        sb,
        """
        try:
            lib.figures.core
            out = "reached"
        except AttributeError as err:
            out = str(err)
    """,
    )
    assert out == "lib.figures has no member 'core'; it has: Box, SCALE, SIZES, star"
    result, out = run(
        sb,
        """
        b = lib.figures.Box(1, 2)
        try:
            b.secret
            out = "reached"
        except AttributeError as err:
            out = str(err)
    """,
    )
    assert "has no attribute 'secret'; it has: area, h, w" in out


def test_a_slow_pack_member_is_cut_by_the_call_budget(sb: Sandbox) -> None:
    """A member that waits uses no CPU time: the call's wall-clock backstop (10 x its 0.3 s CPU
    budget) stops it, softly (the worker lives on)."""
    pid = sb.pid
    result, _ = run(sb, "out = lib.patterns.slow()")
    assert result.error == "Timeout" and "wall-clock time" in result.message, result
    assert sb.pid == pid and run(sb, "out = lib.figures.star(1)")[1] == [[0.0, 0.0]]


def test_a_pack_the_worker_cannot_import_fails_the_start(world: World, tmp_path: Path) -> None:
    path = write(tmp_path / "flaky.py", "def f():\n    return 1\n")
    pack = load_pack(str(path))
    path.write_text("raise RuntimeError('gone')\n")  # changed after the host imported it
    with pytest.raises(SandboxError, match=r"pack 'flaky'.*importing it failed: RuntimeError"):
        Sandbox(world, packs=[pack])


def test_a_pack_with_a_foreign_member_is_refused_before_start(world: World, tmp_path: Path) -> None:
    mod = write(tmp_path / "modpack.py", "import os\n__all__ = ['os']\n")
    with pytest.raises(PackError, match=r"os is a module \(os\)"):
        Sandbox(world, packs=[load_pack(str(mod))])
    fn = write(tmp_path / "fnpack.py", "from math import hypot\n__all__ = ['hypot']\n")
    with pytest.raises(PackError, match="hypot is a function from math, not the pack's own"):
        Sandbox(world, packs=[load_pack(str(fn))])


# -- in this process -----------------------------------------------------------------------------

BUILT_IN = ["alloc", "commands", "goals", "math", "motion"]


def test_no_packs_leaves_lib_as_before() -> None:
    lib, errors = build_lib()
    assert dir(lib) == BUILT_IN and errors == {}


def test_build_lib_adds_one_namespace_per_pack(packs: list[Pack]) -> None:
    lib, _ = build_lib([(p.name, p.module) for p in packs])
    assert dir(lib) == sorted([*BUILT_IN, "patterns", "figures"])
    names = [n for n, _ in packs[0].members()]
    assert dir(lib.patterns) == names and "os" not in names and "SECRET" not in names
    assert isinstance(lib.patterns.spiral, PackFunction)
    assert isinstance(lib.patterns.Ring, PackClass) and lib.patterns.Ring._cache is None
    assert isinstance(lib.patterns.ring(2.0), LibObject)
    with pytest.raises(AttributeError, match=r"lib\.patterns is read-only"):
        lib.patterns.spiral = None
    ring = lib.patterns.Ring((0, 0), 1.0)
    with pytest.raises(AttributeError, match="Ring is read-only"):
        ring.radius = 5
    assert dir(ring) == ["area", "center", "grow", "leak", "points", "radius"]
    assert isinstance(ring.points, PackFunction) and ring.center == (0, 0)
    lib2, _ = build_lib(packs)  # Pack objects work as well
    assert dir(lib2.figures) == ["Box", "SCALE", "SIZES", "star"]
    sizes = lib2.figures.SIZES
    sizes.append(4)
    sizes[2]["big"] = 0
    assert lib2.figures.SIZES == [1, 2, {"big": 3}]  # every reader gets a fresh copy


def test_reserved_and_repeated_pack_names_are_refused(packs: list[Pack]) -> None:
    with pytest.raises(PackError, match="one of lib's own parts"):
        build_lib([("goals", packs[0].module)])
    with pytest.raises(PackError, match="two packs are named 'patterns'"):
        build_lib([("patterns", packs[0].module), ("patterns", packs[1].module)])
    with pytest.raises(PackError, match="one of lib's own parts"):
        pack_members("math", packs[0].module)


def test_pack_result_limits() -> None:
    assert pack_result("f", (1.0, 2.0)) == (1.0, 2.0)
    held = [1, 2]
    assert pack_result("f", held) == held and pack_result("f", held) is not held
    assert pack_result("f", {"a": [(1, 2)], 3: {4, 5}}) == {"a": [(1, 2)], 3: {4, 5}}
    shared = [1]
    assert pack_result("f", [shared, shared]) == [[1], [1]]  # shared, not a cycle
    with pytest.raises(TypeError, match="too much data"):
        pack_result("f", [0] * (MAX_PACK_ITEMS + 1))
    with pytest.raises(
        TypeError, match=r"^f returned an iterator \(list_iterator\) \(at \['k'\]\[0\]\), not data$"
    ):
        pack_result("f", {"k": [iter([])]})
