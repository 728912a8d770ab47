"""Docstring checks: does every member carry what the knowledge base renders (issue 12)?

The knowledge base shows the LLM each member's signature and its Google-style docstring: a first
line, ``Args:`` (every parameter), ``Returns:`` and ``Example:``. A member missing one of these
is shown without it, and the model guesses. :func:`docstring_problems` lists what is missing, one
problem per missing field per member; ``lan2cb validate PACK`` prints them.
"""

from __future__ import annotations

import inspect
from typing import TYPE_CHECKING

from ..errors import Problem
from .knowledge import _items, doc_sections, public_methods

if TYPE_CHECKING:
    from .packs import Pack

__all__ = ["docstring_problems", "pack_problems"]


def _parameters(obj: object) -> list[str] | None:
    """The parameter names a caller passes (``self`` left out), or None without a signature."""
    try:
        sig = inspect.signature(obj)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return None
    return [name for name in sig.parameters if name not in ("self", "cls")]


def _documented(lines: list[str]) -> list[str]:
    """The names an ``Args:`` (or ``Attributes:``) section documents: ``name (type): text``."""
    names = []
    for item in _items(lines):
        head = item.split(":", 1)[0].strip()
        if not head:
            continue
        names.append(head.split()[0].lstrip("*"))
    return names


def _returns_nothing(obj: object) -> bool:
    """True if the function is annotated ``-> None``."""
    try:
        ret = inspect.signature(obj).return_annotation  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False
    return ret is None or ret == "None"


def _member_problems(path: str, obj: object, file: str, *, is_class: bool) -> list[Problem]:
    """What one function, method or class's docstring lacks (a class: its constructor's
    parameters, documented as ``Args:`` or ``Attributes:``; no ``Returns:``)."""
    if not (inspect.getdoc(obj) or "").strip():
        return [Problem(path, "has no docstring", file)]
    sec = doc_sections(obj)
    problems = []
    if not "\n".join(sec[""]).strip():
        problems.append(Problem(path, "docstring has no first line (a description)", file))
    params = _parameters(obj) or []
    args = _documented(sec.get("Args", []))
    known = args + (_documented(sec.get("Attributes", [])) if is_class else [])
    if params and not sec.get("Args") and not (is_class and sec.get("Attributes")):
        what = "Args: (or Attributes:) section" if is_class else "Args: section"
        problems.append(
            Problem(path, f"docstring has no {what} (it takes {', '.join(params)})", file)
        )
    else:
        for name in params:
            if name not in known:
                problems.append(
                    Problem(path, f"docstring does not document parameter {name!r}", file)
                )
    problems += [
        Problem(path, f"docstring's Args: names {name!r}, which is not a parameter", file)
        for name in args
        if name not in params
    ]
    if not is_class and not sec.get("Returns") and not _returns_nothing(obj):
        problems.append(
            Problem(path, "docstring has no Returns: section (or annotate it -> None)", file)
        )
    if not (sec.get("Example") or sec.get("Examples")):
        problems.append(Problem(path, "docstring has no Example: section", file))
    return problems


def docstring_problems(
    prefix: str, members: list[tuple[str, object]], file: str = ""
) -> list[Problem]:
    """Every field the knowledge base renders that a member's docstring lacks.

    Args:
        prefix: the path of the members' module in problems (``patterns``, ``goals``).
        members: ``(name, object)`` pairs, as :func:`~lan2cb.behaviors.knowledge.public_members`
            gives them.
        file: the file problems name.

    Returns:
        One problem per missing field per member (``patterns.Lawnmower.strips: docstring has no
        Example: section``); a class's public methods are checked too. Empty when all is there.

    Example:
        problems = docstring_problems("patterns", pack.members(), pack.origin)
    """
    problems: list[Problem] = []
    for name, obj in members:
        path = f"{prefix}.{name}" if prefix else name
        if inspect.isclass(obj):
            problems += _member_problems(path, obj, file, is_class=True)
            for mname, meth in public_methods(obj):
                problems += _member_problems(f"{path}.{mname}", meth, file, is_class=False)
        elif inspect.isfunction(obj) or inspect.isbuiltin(obj):
            problems += _member_problems(path, obj, file, is_class=False)
        else:
            problems.append(
                Problem(
                    path,
                    f"is a {type(obj).__name__}, not a function or class (lib shows only those)",
                    file,
                )
            )
    return problems


def pack_problems(pack: Pack) -> list[Problem]:
    """:func:`docstring_problems` of a pack's members, naming its file; a pack without members or
    without a module docstring (its section's title) is a problem too.

    Args:
        pack: the loaded pack.

    Returns:
        The problems, each naming ``pack.origin``; empty when the pack is fully documented.

    Example:
        problems = pack_problems(load_pack("examples/packs/patterns.py"))
    """
    problems = []
    if not (pack.module.__doc__ or "").strip():
        problems.append(
            Problem(
                pack.name, "the module has no docstring (its first line is the title)", pack.origin
            )
        )
    members = pack.members()
    if not members:
        problems.append(
            Problem(pack.name, "the pack has no public functions or classes", pack.origin)
        )
    return problems + docstring_problems(pack.name, members, pack.origin)
