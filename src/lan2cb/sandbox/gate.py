"""The code gate: an AST allow-list that generated code must pass before it is compiled.

A unit is one module holding exactly one function with the contract's name and parameters::

    def execute(state, lib, memory): ...      # -> {robot_id: command}
    def trigger(state, memory): ...           # -> bool
    def finished(state, memory): ...          # -> bool
    def mission_finished(state, memory): ...  # -> bool

The gate parses the source with :mod:`ast` (it never runs it) and lists every problem with its line
number and a plain reason; that text is what the LLM gets back to repair the code. Allowed: plain
expressions, arithmetic, comparisons, ``if``/``for``/``while``/``break``/``continue``/``return``,
assignments to names and subscripts, unpacking, comprehensions, f-strings, calls, attribute reads,
nested helper functions and ``lambda``, ``try``/``except`` with named exceptions, ``raise``, ``assert``.
Forbidden: imports, names and attributes starting with ``_``, attribute assignment, ``global``,
``nonlocal``, classes, generators, ``async``, ``with``, ``match``, ``finally``, bare ``except``,
introspection builtins and frame/code attributes, and obviously huge constants. Identifiers are
checked after Python's NFKC normalisation, so look-alike Unicode letters do not get through.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from typing import Literal, get_args

from ..errors import Lan2cbError
from .allowed import builtin_names, catchable_names
from .rules import (
    ALLOWED_NODES,
    FORBIDDEN_ATTRIBUTE_PREFIXES,
    FORBIDDEN_ATTRIBUTES,
    FORBIDDEN_NAMES,
    NAME_HINTS,
    NODE_WORDS,
    describe_top,
    exact_args,
    is_docstring,
    strip_annotations,
)
from .sizes import check_sizes, huge_binop, huge_call

UnitKind = Literal["execute", "trigger", "finished", "mission_finished"]
"""The four kinds of generated code units."""

UNIT_KINDS: tuple[str, ...] = get_args(UnitKind)

PARAMETERS: dict[str, tuple[str, ...]] = {
    "execute": ("state", "lib", "memory"),
    "trigger": ("state", "memory"),
    "finished": ("state", "memory"),
    "mission_finished": ("state", "memory"),
}
"""The exact parameter names of each kind's function."""

MAX_SOURCE_CHARS = 20_000
"""Longest accepted source, in characters."""
MAX_NODES = 5_000
"""Most AST nodes a unit may have."""
MAX_DEPTH = 100
"""Deepest AST nesting a unit may have."""


@dataclass(frozen=True)
class GateProblem:
    """One reason the gate rejected a unit.

    Attributes:
        line: 1-based source line (0 when the problem concerns the whole unit).
        reason: plain-words explanation, e.g. ``imports are not allowed (import os)``.

    Example:
        text = str(GateProblem(3, "imports are not allowed (import os)"))
    """

    line: int
    reason: str

    def __str__(self) -> str:
        return f"line {self.line}: {self.reason}" if self.line else self.reason


class GateError(Lan2cbError):
    """A unit failed the gate; ``problems`` lists every problem, ``str()`` is the repair text.

    Example:
        except GateError as err: prompt = f"Fix these problems:\n{err}"
    """

    def __init__(self, problems: list[GateProblem]) -> None:
        self.problems = list(problems)
        super().__init__("\n".join(str(p) for p in self.problems))

    @property
    def line(self) -> int | None:
        """Line of the first problem, or None if it concerns the whole unit."""
        return self.problems[0].line or None if self.problems else None


@dataclass(frozen=True)
class GateResult:
    """A unit that passed the gate.

    Attributes:
        kind: the unit kind.
        tree: the parsed module, annotations removed, ready for ``compile``.
        nodes: number of AST nodes.

    Example:
        code = compile(check_unit(source, "trigger").tree, "<unit>", "exec")
    """

    kind: str
    tree: ast.Module = field(repr=False)
    nodes: int


def check_unit(source: str, kind: UnitKind | str) -> GateResult:
    """Check generated code against the contract and the allow-list.

    Args:
        source: the unit's Python source text.
        kind: "execute", "trigger", "finished" or "mission_finished".

    Returns:
        A :class:`GateResult` holding the prepared AST.

    Raises:
        GateError: listing every problem as ``line N: reason``.

    Example:
        result = check_unit("def trigger(state, memory):\\n    return state.time > 5\\n", "trigger")
    """
    problems, tree, nodes = _inspect(source, kind)
    if problems:
        raise GateError(problems)
    assert tree is not None
    return GateResult(kind=str(kind), tree=strip_annotations(tree), nodes=nodes)


def gate_problems(source: str, kind: UnitKind | str) -> list[GateProblem]:
    """Every gate problem of a unit, without raising (empty when it passes).

    Args:
        source: the unit's Python source text.
        kind: the unit kind.

    Returns:
        The problems in source order.

    Example:
        text = "\\n".join(str(p) for p in gate_problems(code, "execute"))
    """
    return _inspect(source, kind)[0]


def _inspect(source: str, kind: str) -> tuple[list[GateProblem], ast.Module | None, int]:
    if kind not in PARAMETERS:
        return (
            [GateProblem(0, f"unknown unit kind {kind!r}; use one of {list(UNIT_KINDS)}")],
            None,
            0,
        )
    if not isinstance(source, str):
        return [GateProblem(0, "the source must be text")], None, 0
    if len(source) > MAX_SOURCE_CHARS:
        reason = f"the code is too long ({len(source)} characters; at most {MAX_SOURCE_CHARS})"
        return [GateProblem(0, reason)], None, 0
    try:
        tree = ast.parse(source, filename="<unit>", mode="exec")
    except SyntaxError as exc:
        detail = exc.msg or "invalid syntax"
        return [GateProblem(exc.lineno or 0, f"syntax error: {detail}")], None, 0
    except (ValueError, RecursionError, MemoryError) as exc:
        return [GateProblem(0, f"the code cannot be parsed ({type(exc).__name__})")], None, 0
    size_problem, nodes = check_sizes(tree, MAX_NODES, MAX_DEPTH)
    if size_problem:
        return [GateProblem(0, size_problem)], None, nodes
    checker = _Checker(source, kind)
    checker.check_module(tree)
    checker.check_unknown_names()
    problems = sorted(set(checker.problems), key=lambda p: (p.line, p.reason))
    return problems, tree, nodes


class _Checker:
    """Walks the tree once, collecting problems and the names bound and read."""

    def __init__(self, source: str, kind: str) -> None:
        self.lines = source.splitlines()
        self.kind = kind
        self.problems: list[GateProblem] = []
        self.bound: set[str] = set(PARAMETERS[kind]) | {kind}
        self.loads: list[tuple[int, str]] = []
        self.catchable = catchable_names()

    def add(self, node: ast.AST | None, reason: str) -> None:
        self.problems.append(GateProblem(getattr(node, "lineno", 0) or 0, reason))

    def lookalike(self, node: ast.AST, name: str) -> str:
        line = getattr(node, "lineno", 0)
        text = self.lines[line - 1] if 0 < line <= len(self.lines) else ""
        return "" if name in text else " (written with look-alike Unicode characters)"

    # -- structure ---------------------------------------------------------------------------

    def check_module(self, tree: ast.Module) -> None:
        body = list(tree.body)
        if body and is_docstring(body[0]):
            body = body[1:]
        params = PARAMETERS[self.kind]
        signature = f"def {self.kind}({', '.join(params)}):"
        defs = [s for s in body if isinstance(s, ast.FunctionDef | ast.AsyncFunctionDef)]
        for stmt in body:
            if not isinstance(stmt, ast.FunctionDef | ast.AsyncFunctionDef):
                self.add(
                    stmt,
                    f"{describe_top(stmt)} at top level is not allowed; the unit must "
                    f"contain only '{signature}' (no imports, no top-level code)",
                )
        if not defs:
            self.add(None, f"the unit must define exactly one function: '{signature}'")
        elif len(defs) > 1:
            self.add(
                defs[1],
                f"only one top-level function is allowed ('{signature}'); put helpers inside it",
            )
        for d in defs:
            if d.name != self.kind:
                self.add(d, f"the function must be named '{self.kind}', not '{d.name}'")
            if not exact_args(d.args, params):
                got = ast.unparse(d.args)
                self.add(d, f"'{d.name}' must take exactly ({', '.join(params)}), got ({got})")
            self.visit(d)

    # -- generic walk -----------------------------------------------------------------------

    def visit(self, node: ast.AST) -> None:
        stack = [node]
        while stack:
            n = stack.pop()
            if self.check_node(n):
                stack.extend(reversed(list(ast.iter_child_nodes(n))))

    def check_node(self, node: ast.AST) -> bool:
        """Check one node; False if it is not allowed at all (its children are then skipped)."""
        kind = type(node)
        if kind not in ALLOWED_NODES:
            if isinstance(node, ast.Import | ast.ImportFrom):
                self.add(
                    node,
                    f"imports are not allowed ({ast.unparse(node)[:60]}); "
                    "`math` and `lib` are already available",
                )
            else:
                self.add(node, NODE_WORDS.get(kind.__name__, f"'{kind.__name__}' is not allowed"))
            return False
        method = getattr(self, f"check_{kind.__name__}", None)
        if method is not None:
            method(node)
        return True

    def check_Name(self, node: ast.Name) -> None:
        self.check_identifier(node, node.id, "names")
        if isinstance(node.ctx, ast.Load):
            self.loads.append((node.lineno, node.id))
        else:
            self.bound.add(node.id)

    def check_identifier(self, node: ast.AST, name: str, what: str) -> None:
        if name.startswith("_"):
            self.add(
                node,
                f"{what} starting with '_' are not allowed ({name}){self.lookalike(node, name)}",
            )
        elif name in FORBIDDEN_NAMES:
            self.add(
                node,
                f"'{name}' is not allowed{self.lookalike(node, name)}{NAME_HINTS.get(name, '')}",
            )

    def check_Attribute(self, node: ast.Attribute) -> None:
        name = node.attr
        shown = f"{ast.unparse(node.value)[:40]}.{name}"
        if isinstance(node.ctx, ast.Store):
            self.add(node, f"assigning to attributes is not allowed ({shown} = ...)")
        elif isinstance(node.ctx, ast.Del):
            self.add(node, f"deleting attributes is not allowed (del {shown})")
        if name.startswith("_"):
            self.add(
                node,
                f"attributes starting with '_' are not allowed ({shown})"
                f"{self.lookalike(node, name)}",
            )
        elif name in FORBIDDEN_ATTRIBUTES or name.startswith(FORBIDDEN_ATTRIBUTE_PREFIXES):
            hint = "; use an f-string" if name in ("format", "format_map") else ""
            self.add(node, f"the attribute '{name}' is not allowed ({shown}){hint}")

    def check_FunctionDef(self, node: ast.FunctionDef) -> None:
        self.check_identifier(node, node.name, "names")
        self.bound.add(node.name)
        if node.decorator_list:
            self.add(node.decorator_list[0], "decorators are not allowed")
        self.check_arguments(node.args)

    def check_Lambda(self, node: ast.Lambda) -> None:
        self.check_arguments(node.args)

    def check_arguments(self, args: ast.arguments) -> None:
        every = args.posonlyargs + args.args + args.kwonlyargs
        every += [a for a in (args.vararg, args.kwarg) if a is not None]
        for a in every:
            self.check_identifier(a, a.arg, "names")
            self.bound.add(a.arg)

    def check_Try(self, node: ast.Try) -> None:
        if node.finalbody:
            self.add(node.finalbody[0], "'finally' is not allowed; handle errors with 'except'")
        for handler in node.handlers:
            if handler.type is None:
                self.add(
                    handler,
                    "a bare 'except:' is not allowed; name the exception, e.g. 'except Exception:'",
                )
                continue
            names = handler.type.elts if isinstance(handler.type, ast.Tuple) else [handler.type]
            for n in names:
                if not isinstance(n, ast.Name):
                    self.add(
                        handler,
                        "an 'except' clause must name exceptions, e.g. "
                        f"'except (KeyError, ValueError):', not {ast.unparse(n)[:40]}",
                    )
                elif (
                    n.id not in self.catchable
                    and not n.id.startswith("_")
                    and (n.id not in FORBIDDEN_NAMES)
                ):
                    self.add(
                        handler,
                        f"cannot catch '{n.id}'; catchable: {', '.join(sorted(self.catchable))}",
                    )

    def check_ExceptHandler(self, node: ast.ExceptHandler) -> None:
        if node.name:
            self.check_identifier(node, node.name, "names")
            self.bound.add(node.name)

    def check_comprehension(self, node: ast.comprehension) -> None:
        if node.is_async:
            self.add(node.target, "async comprehensions are not allowed")

    def check_keyword(self, node: ast.keyword) -> None:
        if node.arg is not None:
            self.check_identifier(node, node.arg, "keyword arguments")

    def check_BinOp(self, node: ast.BinOp) -> None:
        reason = huge_binop(node)
        if reason:
            self.add(node, reason)

    def check_Call(self, node: ast.Call) -> None:
        reason = huge_call(node)
        if reason:
            self.add(node, reason)

    # -- names ------------------------------------------------------------------------------

    def check_unknown_names(self) -> None:
        known = builtin_names() | self.bound
        for line, name in self.loads:
            if name in known or name.startswith("_") or name in FORBIDDEN_NAMES:
                continue
            hint = NAME_HINTS.get(name, "")
            self.problems.append(GateProblem(line, f"unknown name '{name}'{hint}"))
