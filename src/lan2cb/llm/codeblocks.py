"""The code blocks of an LLM reply: fenced Python blocks, each naming its unit with a header line
``# node <idx> <kind>`` (``# mission_finished`` for the mission unit). Shared by the code stage
(:mod:`lan2cb.planner.codegen`) and the scripted provider, which serves reference code unit by unit
(:class:`~lan2cb.llm.scripted.ScriptedProvider`)."""

from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["MAX_IDX_DIGITS", "Block", "code_blocks", "join_blocks"]

MAX_IDX_DIGITS = 9
"""Longest node idx a block header may name, digits (a longer number is no header)."""

_BLOCK = re.compile(r"```[ \t]*(?:python|py)?[ \t]*\r?\n(.*?)```", re.DOTALL | re.IGNORECASE)
_HEADER = re.compile(
    rf"^\s*#\s*node\s+(\d{{1,{MAX_IDX_DIGITS}}})\s+(execute|trigger|finished)\b",
    re.IGNORECASE | re.MULTILINE,
)
_DEF = re.compile(r"^def\s+(execute|trigger|finished|mission_finished)\s*\(", re.MULTILINE)


@dataclass(frozen=True)
class Block:
    """One code block of a reply: the node and kind it claims, and its source."""

    node: int | None
    kind: str
    source: str


def code_blocks(text: str) -> list[Block]:
    """The fenced Python blocks of a reply (or the whole reply when it has none), each with the
    kind its ``def`` names and the node its ``# node <idx> <kind>`` header names (None without
    one).

    Example:
        [b.kind for b in code_blocks(reply)]  # -> ["mission_finished", "execute", ...]
    """
    bodies = [m.group(1) for m in _BLOCK.finditer(text)] or [text]
    blocks = []
    for body in bodies:
        found = _DEF.search(body)
        if found is None:
            continue
        header = _HEADER.search(body)
        node = int(header.group(1)) if header else None
        blocks.append(Block(node, found.group(1), body.strip() + "\n"))
    return blocks


def join_blocks(blocks: list[Block]) -> str:
    """A reply holding ``blocks``, each in its own fenced Python block."""
    return "\n".join(f"```python\n{b.source}```\n" for b in blocks)
