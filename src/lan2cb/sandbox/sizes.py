"""The gate's size guards: node count and depth, and obviously huge constant computations.

They only catch what is visible in the source (``10 ** 10 ** 8``, ``'a' * 10 ** 10``,
``range(10 ** 10)``); the real defence against expensive code is the worker's memory limit, its
soft time budget and the host's hard deadline.
"""

from __future__ import annotations

import ast

MAX_RANGE = 10_000_000
"""Largest constant ``range()`` length the gate lets through."""
MAX_EXPONENT = 10_000
"""Largest constant exponent (or shift) the gate lets through."""
MAX_REPEAT = 1_000_000
"""Largest constant repetition count of a sequence (``'a' * n``, ``[0] * n``)."""
MAX_BITS = 100_000
"""Constant integers the gate folds are kept below this many bits (larger counts as huge)."""

_HUGE = object()


def _const(node: ast.AST) -> int | float | object | None:
    """The value of a small constant integer/float expression, ``_HUGE``, or None if not constant."""
    if isinstance(node, ast.Constant):
        v = node.value
        return v if isinstance(v, int | float) and not isinstance(v, bool) else None
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        v = _const(node.operand)
        if v is None or v is _HUGE:
            return v
        return -v if isinstance(node.op, ast.USub) else v  # type: ignore[operator]
    if isinstance(node, ast.BinOp):
        a, b = _const(node.left), _const(node.right)
        if a is None or b is None:
            return None
        if a is _HUGE or b is _HUGE:
            return _HUGE
        return _fold(node.op, a, b)  # type: ignore[arg-type]
    return None


def _fold(op: ast.operator, a: float, b: float) -> int | float | object | None:
    """``a op b`` for the few operators the size guard needs, never building a huge number."""
    big_a = a.bit_length() if isinstance(a, int) else 0
    big_b = b.bit_length() if isinstance(b, int) else 0
    try:
        if isinstance(op, ast.Pow):
            if abs(a) <= 1:
                return a**b
            if _too_big_exponent(b) or big_a * max(b, 0) > MAX_BITS:
                return _HUGE
            return a**b
        if isinstance(op, ast.LShift):
            return _HUGE if _too_big_exponent(b) or big_a + b > MAX_BITS else a << b  # type: ignore[operator]
        if isinstance(op, ast.Mult):
            return _HUGE if big_a + big_b > MAX_BITS else a * b
        if isinstance(op, ast.Add):
            return a + b
        if isinstance(op, ast.Sub):
            return a - b
    except (ArithmeticError, TypeError, ValueError):
        return None
    return None


def _too_big_exponent(value: object) -> bool:
    return value is _HUGE or (isinstance(value, int | float) and value > MAX_EXPONENT)


def huge_binop(node: ast.BinOp) -> str:
    """Why a constant power, shift or sequence repetition is too large ("" if it is not).

    Args:
        node: a binary operation.

    Returns:
        The problem text, or "".

    Example:
        reason = huge_binop(ast.parse("10 ** 10 ** 8", mode="eval").body)
    """
    if isinstance(node.op, ast.Pow | ast.LShift):
        exponent = _const(node.right)
        if _too_big_exponent(exponent):
            op = "power" if isinstance(node.op, ast.Pow) else "shift"
            return f"the {op} {ast.unparse(node)[:60]} is too large"
    if isinstance(node.op, ast.Mult):
        for seq, count in ((node.left, node.right), (node.right, node.left)):
            n = _const(count)
            if _is_sequence_literal(seq) and (
                n is _HUGE or (isinstance(n, int) and n > MAX_REPEAT)
            ):
                return (
                    f"repeating a sequence that many times is too large "
                    f"({ast.unparse(node)[:60]}; at most {MAX_REPEAT})"
                )
    return ""


def _is_sequence_literal(node: ast.AST) -> bool:
    if isinstance(node, ast.Constant):
        return isinstance(node.value, str | bytes)
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Mult):
        return _is_sequence_literal(node.left) or _is_sequence_literal(node.right)
    return isinstance(node, ast.List | ast.Tuple | ast.JoinedStr)


def _range_length(values: list[int]) -> int:
    start, stop, step = 0, 0, 1
    if len(values) == 1:
        stop = values[0]
    elif len(values) >= 2:
        start, stop = values[0], values[1]
        step = values[2] if len(values) > 2 and values[2] else 1
    try:
        return len(range(start, stop, step))
    except OverflowError:
        return MAX_RANGE + 1


def huge_call(node: ast.Call) -> str:
    """Why a call of ``range`` or ``pow`` with constant arguments is too large ("" if it is not).

    Args:
        node: a call.

    Returns:
        The problem text, or "".

    Example:
        reason = huge_call(ast.parse("range(10 ** 10)", mode="eval").body)
    """
    if not (isinstance(node.func, ast.Name) and node.func.id in ("range", "pow")):
        return ""
    values = [_const(a) for a in node.args]
    if node.func.id == "range" and values and all(isinstance(v, int) for v in values):
        length = _range_length(values)  # type: ignore[arg-type]
        if length > MAX_RANGE:
            return f"range() of {length} numbers is too large (at most {MAX_RANGE})"
    if node.func.id == "pow" and len(values) == 2 and _too_big_exponent(values[1]):
        return f"the power {ast.unparse(node)[:60]} is too large"
    return ""


def check_sizes(tree: ast.AST, max_nodes: int, max_depth: int) -> tuple[str, int]:
    """Count nodes and measure nesting without recursion.

    Args:
        tree: the parsed module.
        max_nodes: most nodes allowed.
        max_depth: deepest nesting allowed.

    Returns:
        (problem text or "", number of nodes counted; counting stops past ``max_nodes``).

    Example:
        problem, nodes = check_sizes(ast.parse(code), 5_000, 100)
    """
    stack: list[tuple[ast.AST, int]] = [(tree, 1)]
    count = 0
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > max_nodes:
            return f"the code is too large (more than {max_nodes} syntax nodes)", count
        if depth > max_depth:
            return f"the code is nested too deeply (more than {max_depth} levels)", count
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return "", count
