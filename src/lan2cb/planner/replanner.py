"""Replanning on a trigger: the LLM updates the dependency analysis and builds a new tree."""

from __future__ import annotations

from typing import Any

from ..bt import Node
from ..runtime.plan import Plan
from .analysis import Analysis, MissionAnalyst


class LLMReplanner:
    """A :class:`~lan2cb.runtime.executive.Replanner` backed by the mission analyst."""

    def __init__(self, analyst: MissionAnalyst, analysis: Analysis) -> None:
        self.analyst = analyst
        self.analysis = analysis

    def replan(
        self, tree: Node, node: Node, state: dict[str, Any], *, memory: dict[str, Any] | None = None
    ) -> Plan | None:
        """The new plan (a tree; its units are written as its nodes start), the LLM seeing the
        tree, the situation now and what fired (``memory``: the stopped node's)."""
        return Plan(self.analyst.replan(self.analysis, tree, node, state, memory=memory))
