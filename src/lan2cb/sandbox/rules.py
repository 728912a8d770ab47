"""The gate's tables: allowed AST nodes, forbidden names and attributes, and their reasons."""

from __future__ import annotations

import ast

ALLOWED_NODES: frozenset[type[ast.AST]] = frozenset(
    {
        # structure
        ast.Module, ast.FunctionDef, ast.arguments, ast.arg, ast.keyword, ast.Lambda,
        # statements
        ast.Return, ast.Delete, ast.Assign, ast.AugAssign, ast.AnnAssign, ast.For, ast.While,
        ast.If, ast.Raise, ast.Try, ast.ExceptHandler, ast.Assert, ast.Expr, ast.Pass, ast.Break,
        ast.Continue,
        # expressions
        ast.BoolOp, ast.NamedExpr, ast.BinOp, ast.UnaryOp, ast.IfExp, ast.Dict, ast.Set,
        ast.ListComp, ast.SetComp, ast.DictComp, ast.GeneratorExp, ast.comprehension,
        ast.Compare, ast.Call, ast.FormattedValue, ast.JoinedStr, ast.Constant, ast.Attribute,
        ast.Subscript, ast.Starred, ast.Name, ast.List, ast.Tuple, ast.Slice,
        # contexts and operators
        ast.Load, ast.Store, ast.Del, ast.And, ast.Or, ast.Add, ast.Sub, ast.Mult, ast.MatMult,
        ast.Div, ast.Mod, ast.Pow, ast.LShift, ast.RShift, ast.BitOr, ast.BitXor, ast.BitAnd,
        ast.FloorDiv, ast.Invert, ast.Not, ast.UAdd, ast.USub, ast.Eq, ast.NotEq, ast.Lt,
        ast.LtE, ast.Gt, ast.GtE, ast.Is, ast.IsNot, ast.In, ast.NotIn,
    }
)  # fmt: skip
"""Every AST node type a unit may contain; anything else is rejected."""

NODE_WORDS: dict[str, str] = {
    "ClassDef": "classes are not allowed",
    "AsyncFunctionDef": "async functions are not allowed",
    "Await": "'await' is not allowed",
    "AsyncFor": "'async for' is not allowed",
    "AsyncWith": "'async with' is not allowed",
    "With": "'with' statements are not allowed",
    "Match": "'match' statements are not allowed; use if/elif",
    "Global": "'global' is not allowed; keep state in memory",
    "Nonlocal": "'nonlocal' is not allowed; keep state in memory",
    "Yield": "'yield' is not allowed (no generators); return a list",
    "YieldFrom": "'yield from' is not allowed (no generators); return a list",
    "TryStar": "'except*' is not allowed",
}
"""Reasons for the rejected node types, by class name."""

FORBIDDEN_NAMES: frozenset[str] = frozenset(
    {
        "breakpoint", "builtins", "classmethod", "compile", "copyright", "credits", "delattr",
        "dir", "eval", "exec", "exit", "format", "getattr", "globals", "hasattr", "hash", "help",
        "id", "input", "license", "locals", "memoryview", "object", "open", "print", "property",
        "quit", "setattr", "staticmethod", "super", "type", "vars", "BaseException",
        "SystemExit", "KeyboardInterrupt", "GeneratorExit",
    }
)  # fmt: skip
"""Names that give access to introspection, files, output or the interpreter."""

NAME_HINTS: dict[str, str] = {
    "print": ": generated code has no output; return values (or keep notes in memory)",
    "open": ": generated code cannot use files",
    "np": " (numpy is not available; use lists, math and lib)",
    "numpy": " (numpy is not available; use lists, math and lib)",
    "world": " (use state; pass state.world where the library asks for a world)",
    "BaseException": "; catch Exception instead",
}
"""Extra advice appended to some name problems."""

FORBIDDEN_ATTRIBUTES: frozenset[str] = frozenset(
    {
        "format", "format_map", "mro", "func_globals", "func_code", "im_func", "im_self",
        "im_class", "ctypes", "tofile", "dump", "dumps", "load", "loads", "parse_file",
        "parse_raw", "from_orm", "system", "popen", "environ", "getenv", "modules",
    }
)  # fmt: skip
"""Attribute names refused even without a leading underscore."""

FORBIDDEN_ATTRIBUTE_PREFIXES: tuple[str, ...] = ("gi_", "f_", "tb_", "co_", "cr_", "ag_")
"""Prefixes of generator, frame, traceback, code, coroutine and async-generator attributes."""


def is_docstring(stmt: ast.stmt) -> bool:
    """True if a statement is a bare string (a docstring).

    Args:
        stmt: a module-level statement.

    Returns:
        Whether it is a docstring.

    Example:
        body = tree.body[1:] if is_docstring(tree.body[0]) else tree.body
    """
    return (
        isinstance(stmt, ast.Expr)
        and isinstance(stmt.value, ast.Constant)
        and isinstance(stmt.value.value, str)
    )


def describe_top(stmt: ast.stmt) -> str:
    """A statement described in plain words for a problem message.

    Args:
        stmt: a statement found at module level.

    Returns:
        E.g. "an import (import os)", "an assignment".

    Example:
        words = describe_top(ast.parse("x = 1").body[0])  # -> "an assignment"
    """
    if isinstance(stmt, ast.Import | ast.ImportFrom):
        return f"an import ({ast.unparse(stmt)[:60]})"
    if isinstance(stmt, ast.ClassDef):
        return "a class"
    if isinstance(stmt, ast.Assign | ast.AugAssign | ast.AnnAssign):
        return "an assignment"
    return f"a '{type(stmt).__name__}' statement"


def exact_args(args: ast.arguments, params: tuple[str, ...]) -> bool:
    """True if a function takes exactly these positional parameters (no defaults, no extras).

    Args:
        args: the function's arguments node.
        params: the required names, in order.

    Returns:
        Whether they match exactly.

    Example:
        ok = exact_args(fn.args, ("state", "memory"))
    """
    return (
        not args.posonlyargs
        and not args.kwonlyargs
        and args.vararg is None
        and args.kwarg is None
        and not args.defaults
        and tuple(a.arg for a in args.args) == params
    )


def strip_annotations(tree: ast.Module) -> ast.Module:
    """Drop function annotations: they would be evaluated when the ``def`` runs, outside the unit.

    Args:
        tree: a gated module (changed in place).

    Returns:
        The same tree, without argument and return annotations.

    Example:
        code = compile(strip_annotations(tree), "<unit>", "exec")
    """
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            node.returns = None
            for a in node.args.posonlyargs + node.args.args + node.args.kwonlyargs:
                a.annotation = None
            for a in (node.args.vararg, node.args.kwarg):
                if a is not None:
                    a.annotation = None
    return tree
