"""The meta behavior library: goals, alloc, motion (and commands), plus the safety shield and the
low-level controller that the runtime uses. ``knowledge_base()`` renders it for the LLM."""

from .knowledge import knowledge_base

__all__ = ["knowledge_base"]
