"""LLM tokens and calls per mission and per stage on the reference sessions, in three modes:
``default`` (whole-tree code, ``--code tree``), ``ready`` (one code call per batch of ready
actions, the paper's ``--code ready``) and ``faithful`` (whole-tree code with the paper's
LLM-driven bookkeeping, ``--faithful``).

Prints one line per mission and mode, one per stage and mode, and a summary per mode:
``mode=<m> missions=<n> avg_calls=<x> avg_input_tokens=<x> avg_output_tokens=<x> ...
cache_share=<x>`` with the target ratio for the default mode (target: at most 16,000 input tokens
per mission on average; the paper reports about 48,700 with GPT-4.1). Counts are lan2cb's own tokenizer counts (o200k) of the exact
prompts and reference responses. Run: ``.venv/bin/python bench/tokens.py [MISSION_DIR ...]``.

Input tokens are also split into ``cached_input_tokens`` / ``uncached_input_tokens``: what a server
with prefix caching (OpenAI, vLLM, llama.cpp) would bill at the cached rate. Scripted runs have no
server, so the cached part is estimated by :func:`lan2cb.llm.cache.estimate_cached_tokens` (the
longest prefix, at least 1,024 tokens, shared with an earlier request of the same run); runs with
server-reported usage use the reported count.
"""

from __future__ import annotations

import sys
import tempfile
from collections import defaultdict
from pathlib import Path

from lan2cb.llm import ScriptedProvider, estimate_cached_tokens, requests_from_session
from lan2cb.mission import load_mission
from lan2cb.planner.pipeline import PipelineOptions, run_mission

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"
TARGET_INPUT_TOKENS = 16_000


KEYS = ("calls", "input_tokens", "output_tokens", "cached_input_tokens", "uncached_input_tokens")


def add_cache_split(llm: dict, run_dir: Path, model: str) -> dict:
    """``llm`` (result.json's block) with ``cached_input_tokens`` and ``uncached_input_tokens``
    set, in total and per stage: server-reported when the usage was, else estimated from the
    requests in ``run_dir``'s session.jsonl."""
    if llm.get("tokens_estimated", True):
        requests = requests_from_session(run_dir / "session.jsonl")
        cached = estimate_cached_tokens(requests, model)
        for s in llm["by_stage"].values():
            s["cached_input_tokens"] = 0
        for request, n in zip(requests, cached, strict=True):
            stage = llm["by_stage"].setdefault(request.stage, {"calls": 0, "input_tokens": 0})
            stage["cached_input_tokens"] += n
        llm["cached_input_tokens"] = sum(cached)
    for block in (llm, *llm["by_stage"].values()):
        block.setdefault("cached_input_tokens", 0)
        block["uncached_input_tokens"] = block.get("input_tokens", 0) - block["cached_input_tokens"]
    return llm


MODES = {"default": PipelineOptions(), "ready": PipelineOptions(code="ready"),
         "faithful": PipelineOptions(faithful=True)}  # fmt: skip


def measure(folder: Path, mode: str, tmp: Path) -> dict:
    mission = load_mission(folder)
    out = tmp / f"{folder.name}-{mode}"
    _, record = run_mission(
        mission, ScriptedProvider(folder / "reference.yaml"), out, options=MODES[mode], gif=False
    )
    return add_cache_split(record["llm"], out, record["model"])


def main(argv: list[str]) -> None:
    folders = [Path(a) for a in argv] or sorted(
        p for p in DATASET.iterdir() if (p / "reference.yaml").is_file()
    )
    with tempfile.TemporaryDirectory() as tmp:
        for mode in MODES:
            totals: dict[str, float] = defaultdict(float)
            stages: dict[str, dict[str, float]] = defaultdict(lambda: defaultdict(float))
            for folder in folders:
                llm = measure(folder, mode, Path(tmp))
                print(f"mission={folder.name} mode={mode} calls={llm['calls']} "
                      f"input_tokens={llm['input_tokens']} output_tokens={llm['output_tokens']} "
                      f"cached_input_tokens={llm['cached_input_tokens']} "
                      f"uncached_input_tokens={llm['uncached_input_tokens']}")  # fmt: skip
                for key in KEYS:
                    totals[key] += llm[key]
                for stage, s in llm["by_stage"].items():
                    for key in KEYS:
                        stages[stage][key] += s.get(key, 0)
            n = len(folders)
            for stage, s in sorted(stages.items()):
                print(f"stage={stage} mode={mode} avg_calls={s['calls'] / n:.2f} "
                      f"avg_input_tokens={s['input_tokens'] / n:.0f} avg_output_tokens={s['output_tokens'] / n:.0f} "
                      f"avg_cached_input_tokens={s['cached_input_tokens'] / n:.0f} "
                      f"avg_uncached_input_tokens={s['uncached_input_tokens'] / n:.0f}")  # fmt: skip
            avg_in = totals["input_tokens"] / n
            line = (f"mode={mode} missions={n} avg_calls={totals['calls'] / n:.2f} "
                    f"avg_input_tokens={avg_in:.0f} avg_output_tokens={totals['output_tokens'] / n:.0f} "
                    f"avg_cached_input_tokens={totals['cached_input_tokens'] / n:.0f} "
                    f"avg_uncached_input_tokens={totals['uncached_input_tokens'] / n:.0f} "
                    f"cache_share={totals['cached_input_tokens'] / max(1, totals['input_tokens']):.2f}")  # fmt: skip
            if mode == "default":
                line += f" target_input_tokens={TARGET_INPUT_TOKENS} ratio={avg_in / TARGET_INPUT_TOKENS:.2f}"
            print(line)


if __name__ == "__main__":
    main(sys.argv[1:])
