"""The knowledge base is rendered from the library itself: every public function is in it, documented."""

from __future__ import annotations

import importlib
import inspect

import pytest

from lan2cb.behaviors import knowledge_base
from lan2cb.behaviors.knowledge import SUBLIBRARIES, knowledge_base_compact, public_members
from lan2cb.bt import ACTION_TYPES

MEMBERS = [
    (modname, name, obj)
    for modname, _ in SUBLIBRARIES
    for name, obj in public_members(importlib.import_module(f"lan2cb.behaviors.{modname}"))
]


def test_every_sublibrary_has_members() -> None:
    assert {m for m, _, _ in MEMBERS} == {"goals", "alloc", "motion", "commands"}


@pytest.mark.parametrize(
    ("modname", "name", "obj"), MEMBERS, ids=[f"{m}.{n}" for m, n, _ in MEMBERS]
)
def test_member_is_in_the_knowledge_base_with_its_docstring(
    modname: str, name: str, obj: object
) -> None:
    kb = knowledge_base()
    assert f"lib.{modname}.{name}(" in kb
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{modname}.{name} has no docstring"
    assert doc.splitlines()[0] in kb
    assert "Example:" in doc, f"{modname}.{name} has no example"
    if inspect.isfunction(obj) and list(inspect.signature(obj).parameters):
        assert "Args:" in doc, f"{modname}.{name} does not document its arguments"
    if inspect.isfunction(obj):
        assert "Returns:" in doc, f"{modname}.{name} does not document what it returns"


def test_knowledge_base_follows_the_code(monkeypatch: pytest.MonkeyPatch) -> None:
    goals = importlib.import_module("lan2cb.behaviors.goals")

    def herd(robot_positions, object_positions, goal, new_knob=3.0):  # type: ignore[no-untyped-def]
        """Changed docstring line."""

    monkeypatch.setattr(goals, "herd", herd)
    kb = knowledge_base()
    assert "new_knob=3.0" in kb and "Changed docstring line." in kb


def test_shield_guarantees_are_explained() -> None:
    kb = knowledge_base()
    assert "safety shield" in kb.lower()
    assert "forbidden" in kb


def test_every_action_type_says_which_lib_calls_implement_it() -> None:
    compact = knowledge_base_compact()
    intro = compact.split("## lib.goals:", 1)[1].split("\n")[1]
    for kind in ACTION_TYPES:
        assert f"{kind}: " in intro, kind
    assert "hold: lib.commands.hold()" in intro
    assert "trace_path: lib.commands.follow_path with the node's points in order" in intro
