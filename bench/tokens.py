"""LLM tokens and calls per mission and per stage on the reference sessions, default versus
``--faithful`` (the paper's LLM-driven bookkeeping).

Prints one line per mission and mode, one per stage and mode, and a summary per mode:
``mode=<m> missions=<n> avg_calls=<x> avg_input_tokens=<x> avg_output_tokens=<x>`` with the target
ratio for the default mode (target: at most 20,000 input tokens per mission on average; the paper
reports about 48,700 with GPT-4.1). Counts are lan2cb's own tokenizer counts (o200k) of the exact
prompts and reference responses. Run: ``.venv/bin/python bench/tokens.py [MISSION_DIR ...]``.
"""

from __future__ import annotations

import sys
import tempfile
from collections import defaultdict
from pathlib import Path

from lan2cb.llm import ScriptedProvider
from lan2cb.mission import load_mission
from lan2cb.planner.pipeline import PipelineOptions, run_mission

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
TARGET_INPUT_TOKENS = 20_000


def measure(folder: Path, faithful: bool, tmp: Path) -> dict:
    mission = load_mission(folder)
    _, record = run_mission(
        mission,
        ScriptedProvider(folder / "reference.yaml"),
        tmp / f"{folder.name}-{'faithful' if faithful else 'default'}",
        options=PipelineOptions(faithful=faithful),
        gif=False,
    )
    return record["llm"]


def main(argv: list[str]) -> None:
    folders = [Path(a) for a in argv] or sorted(
        p for p in DATASET.iterdir() if (p / "reference.yaml").is_file()
    )
    with tempfile.TemporaryDirectory() as tmp:
        for mode, faithful in (("default", False), ("faithful", True)):
            totals: dict[str, float] = defaultdict(float)
            stages: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
            for folder in folders:
                llm = measure(folder, faithful, Path(tmp))
                print(f"mission={folder.name} mode={mode} calls={llm['calls']} "
                      f"input_tokens={llm['input_tokens']} output_tokens={llm['output_tokens']}")  # fmt: skip
                for key in ("calls", "input_tokens", "output_tokens"):
                    totals[key] += llm[key]
                for stage, s in llm["by_stage"].items():
                    for key in ("calls", "input_tokens", "output_tokens"):
                        stages[stage][key] += s.get(key, 0)
            n = len(folders)
            for stage, s in sorted(stages.items()):
                print(f"stage={stage} mode={mode} avg_calls={s['calls'] / n:.2f} "
                      f"avg_input_tokens={s['input_tokens'] / n:.0f} avg_output_tokens={s['output_tokens'] / n:.0f}")  # fmt: skip
            avg_in = totals["input_tokens"] / n
            line = (f"mode={mode} missions={n} avg_calls={totals['calls'] / n:.2f} "
                    f"avg_input_tokens={avg_in:.0f} avg_output_tokens={totals['output_tokens'] / n:.0f}")  # fmt: skip
            if mode == "default":
                line += f" target_input_tokens={TARGET_INPUT_TOKENS} ratio={avg_in / TARGET_INPUT_TOKENS:.2f}"
            print(line)


if __name__ == "__main__":
    main(sys.argv[1:])
