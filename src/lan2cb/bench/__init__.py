"""The mission dataset, its oracles, and the benchmark runner."""

from .oracle import Run, Verdict, judge_run, load_oracle

__all__ = ["Run", "Verdict", "judge_run", "load_oracle"]
