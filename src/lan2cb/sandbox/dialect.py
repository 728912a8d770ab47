"""The Python that code units may use, in words for the code prompt, built from the gate's own
tables (:mod:`.rules`, :mod:`.allowed`) so that the prompt and the gate can never disagree."""

from __future__ import annotations

import ast
from dataclasses import dataclass

from .allowed import CATCHABLE_EXCEPTIONS, LIBRARY_EXCEPTIONS, SAFE_FUNCTIONS
from .rules import ALLOWED_NODES, FORBIDDEN_NAMES, NODE_WORDS

KEYWORDS: dict[str, str] = {
    "ClassDef": "class", "AsyncFunctionDef": "async def", "Await": "await",
    "AsyncFor": "async for", "AsyncWith": "async with", "With": "with", "Match": "match",
    "Global": "global", "Nonlocal": "nonlocal", "Yield": "yield", "YieldFrom": "yield from",
    "TryStar": "except*",
}  # fmt: skip
SHOWN_NAMES: tuple[str, ...] = ("print", "open", "eval", "exec", "getattr", "setattr", "type",
                                 "globals", "dir")  # fmt: skip
"""The refused names the prompt lists (all in FORBIDDEN_NAMES; the gate names any other)."""

"""The keyword of each refused node type of :data:`~.rules.NODE_WORDS`, for the prompt."""


@dataclass(frozen=True)
class Construct:
    """One Python construct named in the prompt: its words, the AST nodes it needs, an example
    statement (the tests put it through the gate)."""

    words: str
    nodes: tuple[type[ast.AST], ...]
    example: str


CONSTRUCTS: tuple[Construct, ...] = (
    Construct(
        "if/elif/else, for, while, break, continue",
        (ast.If, ast.For, ast.While, ast.Break, ast.Continue),
        "for i in range(3):\n    if i == 1:\n        continue\n    break",
    ),
    Construct(
        "nested def (helper functions inside the unit)",
        (ast.FunctionDef,),
        "def helper(p):\n    return p[0]",
    ),
    Construct("lambda", (ast.Lambda,), "key = lambda p: p[0]"),
    Construct(
        "list, dict and set comprehensions",
        (ast.ListComp, ast.DictComp, ast.SetComp),
        "xs = [i for i in range(3)]; d = {i: i for i in xs}; s = {i for i in xs}",
    ),
    Construct("generator expressions", (ast.GeneratorExp,), "n = sum(i for i in range(3))"),
    Construct(
        "try/except with named exceptions (no bare except, no finally)",
        (ast.Try, ast.ExceptHandler),
        "try:\n    x = 1 / 0\nexcept ZeroDivisionError:\n    x = 0",
    ),
    Construct("raise, assert", (ast.Raise, ast.Assert), "assert True"),
    Construct(
        "tuple unpacking and starred expressions", (ast.Starred, ast.Tuple), "a, *rest = [1, 2, 3]"
    ),
    Construct(
        "conditional expressions and the walrus :=",
        (ast.IfExp, ast.NamedExpr),
        "y = (n := 2) if True else 0",
    ),
    Construct("f-strings", (ast.JoinedStr, ast.FormattedValue), "s = f'{1 + 1}'"),
    Construct("del of names, items and slices", (ast.Delete,), "d = {1: 2}\ndel d[1]"),
)
"""The allowed constructs named in the prompt (each one's nodes are in ALLOWED_NODES)."""


def allowed_python() -> str:
    """The dialect in a few lines: allowed constructs, builtins, exceptions, what is refused.

    Returns:
        Text for the code prompt.

    Example:
        text = allowed_python()
    """
    allowed = [c.words for c in CONSTRUCTS if all(n in ALLOWED_NODES for n in c.nodes)]
    refused = [
        "import",
        ", ".join(KEYWORDS[name] for name in NODE_WORDS),
        "names or attributes starting with '_'",
        "attribute assignment (obj.x = ...)",
        "finally",
        "the names "
        + ", ".join(n for n in SHOWN_NAMES if n in FORBIDDEN_NAMES)
        + " and the other introspection names",
    ]
    exceptions = sorted((*CATCHABLE_EXCEPTIONS, *LIBRARY_EXCEPTIONS))
    return "\n".join(
        [
            "Python allowed in a unit: " + "; ".join(allowed) + ".",
            "Builtins: " + ", ".join(SAFE_FUNCTIONS) + "; math.* (no import needed).",
            "Exceptions you may raise or catch: " + ", ".join(exceptions) + ".",
            "Refused by the checker: " + "; ".join(refused) + ".",
        ]
    )
