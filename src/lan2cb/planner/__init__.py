"""The LLM stages of LAN2CB: mission analysis (standardise, dependencies, behavior tree), code
generation with gate, dry run and repair, replanning on triggers, and the paper's LLM-driven tree
bookkeeping (``--faithful``)."""

from .analysis import Analysis, MissionAnalyst
from .codegen import CodeGenerator
from .dialogue import Dialogue, PlannerStats
from .replanner import LLMReplanner

__all__ = [
    "Analysis",
    "CodeGenerator",
    "Dialogue",
    "LLMReplanner",
    "MissionAnalyst",
    "PlannerStats",
]
