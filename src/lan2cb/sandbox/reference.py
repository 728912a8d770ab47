"""The rules of generated code as text for the LLM: the contract, the ``state`` API, the names
available and what the gate refuses. Rendered from the sandbox's own tables and docstrings, so
the description and the sandbox cannot drift apart."""

from __future__ import annotations

import inspect

from .allowed import CATCHABLE_EXCEPTIONS, LIBRARY_EXCEPTIONS, MATH_NAMES, SAFE_FUNCTIONS
from .gate import MAX_SOURCE_CHARS, PARAMETERS
from .rules import FORBIDDEN_NAMES
from .sizes import MAX_RANGE, MAX_REPEAT
from .snapshot import StateView
from .views import ArenaView, CircleView, ObjectView, RegionView, RobotView, ShapeView

_RETURNS = {
    "execute": "{robot_id: command} for this action's own robots (commands from lib.commands)",
    "trigger": "True or False (a bool): should the plan change?",
    "finished": "True or False (a bool): is this action done?",
    "mission_finished": "True or False (a bool): is the whole mission done?",
}


def _doc(obj: object) -> str:
    return inspect.cleandoc(inspect.getdoc(obj) or "")


def _indent(text: str, prefix: str = "    ") -> str:
    return "\n".join(prefix + line if line else line for line in text.splitlines())


def _methods(prefix: str, cls: type) -> list[str]:
    out = []
    for name, fn in sorted(vars(cls).items()):
        if name.startswith("_") or not inspect.isfunction(fn):
            continue
        params = list(inspect.signature(fn).parameters.values())[1:]
        sig = ", ".join(
            p.name if p.default is inspect.Parameter.empty else f"{p.name}={p.default!r}"
            for p in params
        )
        out.append(f"{prefix}.{name}({sig})")
        out.append(_indent(_doc(fn)))
    return out


def unit_reference(call_budget_s: float = 0.05) -> str:
    """The generated-code rules as Markdown-like text for prompts.

    Args:
        call_budget_s: the time budget of one call, seconds (as configured in the Sandbox).

    Returns:
        The text: contract, ``state`` API, available names, forbidden constructs and limits.

    Example:
        prompt = knowledge_base() + unit_reference()
    """
    parts = ["# Generated code: the contract",
             "Each unit is one small module defining exactly one function, with no imports and no "
             "top-level code (a docstring is fine):"]  # fmt: skip
    for kind, params in PARAMETERS.items():
        parts.append(f"    def {kind}({', '.join(params)}):  # -> {_RETURNS[kind]}")
    parts += [
        "`memory` is this unit's own dict, kept between its calls; store only JSON-able values "
        "(numbers, strings, None, lists, dicts).",
        "`state` is a read-only snapshot of this tick; `lib` is the behavior library (only "
        "execute receives it). Anything a unit does wrong (an exception, a wrong return type, "
        "a command for another robot, NaN) disables it; its robots then hold still.",
        "\n## state (read-only)",
        _doc(StateView),
        *_methods("state", StateView),
    ]
    for cls, prefix in ((RobotView, "robot"), (ObjectView, "object"), (CircleView, "circle"),
                        (ArenaView, "state.arena")):  # fmt: skip
        parts += ["", f"### {cls.__name__}", _doc(cls), *_methods(prefix, cls)]
    parts += ["", "### RegionView and ObstacleView", _doc(RegionView), _doc(ShapeView),
              *_methods("region", ShapeView)]  # fmt: skip
    parts += [
        "\n## Names you can use",
        "Builtins: " + ", ".join(SAFE_FUNCTIONS) + ".",
        "Exceptions to raise or catch by name: "
        + ", ".join(sorted(CATCHABLE_EXCEPTIONS + tuple(LIBRARY_EXCEPTIONS)))
        + ".",
        "`math` (also `lib.math`): " + ", ".join(MATH_NAMES) + ".",
        "\n## Not allowed (the code is rejected with the line and the reason)",
        "- imports (`math` and `lib` are already there), names or attributes starting with `_`",
        "- assigning or deleting attributes (`x.y = ...`), `global`, `nonlocal`",
        "- classes, generators (`yield`), `async`/`await`, `with`, `match`, `try`/`finally`, "
        "bare `except:` (write `except Exception:`)",
        "- " + ", ".join(sorted(n for n in FORBIDDEN_NAMES if n[0].islower())) + "; the "
        "attributes `format` and `format_map` (use f-strings)",
        f"- obviously huge constants: `range()` over more than {MAX_RANGE:,} numbers, a sequence "
        f"repeated more than {MAX_REPEAT:,} times, huge powers",
        f"- more than {MAX_SOURCE_CHARS:,} characters",
        "Nested helper functions and `lambda` are fine.",
        f"\nLimits: one call may take {call_budget_s:g} s (an endless loop is stopped and the unit "
        "disabled); memory is limited; there is no output (no print), no files, no network.",
    ]
    return "\n".join(parts) + "\n"
