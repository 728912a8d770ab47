"""How fast SIGTERM and SIGINT stop a run while its units hang in C.

A hand-written plan of 16 nodes in parallel, each with one robot, whose execute hangs in C
(``any(iter(int, 1))``) from 1 s simulated time on: every tick from then on is hard kills, trials
of the named unit alone and worker restarts. ``lan2cb run --plan`` is started, the signal is sent
``--after`` seconds after the first hang was killed (plus 0.61 s more for each repeat, to land at
different points of a kill and a restart), and the time until the process has exited is measured,
``--repeats`` times per signal.

Prints ``signal=<TERM|INT> after_s=<x> exit=<code> stop_s=<x>`` per run, then
``worst_stop_s=<x> target<=2``. Run: ``.venv/bin/python bench/stop_latency.py [--repeats 3]``
(beside ``bench/under_load.py`` for a busy machine).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

N = 16
HANG = """def execute(state, lib, memory):
    if state.time >= 1.0:
        any(iter(int, 1))
    return {}
"""


def make_plan(folder: Path) -> Path:
    robots = [{"id": i, "position": [0.5 + 0.6 * (i % 8), 1.0 + 0.6 * (i // 8)]} for i in range(N)]
    mission = {"id": "stop-latency", "category": "A", "description": "hang in C",
               "world": {"arena": {"xmin": 0, "xmax": 6, "ymin": 0, "ymax": 3}, "robots": robots},
               "limits": {"max_time": 60}}  # fmt: skip
    (folder / "mission.yaml").write_text(yaml.safe_dump(mission), encoding="utf-8")
    plan = folder / "plan"
    plan.mkdir()
    tree = {"idx": 0, "node_type": "Parallel", "task_name": "all", "children": [
        {"idx": i + 1, "node_type": "Action", "task_name": f"hang {i}", "action_type": "hold",
         "robot_ids": [i]} for i in range(N)]}  # fmt: skip
    (plan / "bt.json").write_text(json.dumps(tree), encoding="utf-8")
    for i in range(N):
        (plan / f"node{i + 1}_execute.py").write_text(HANG, encoding="utf-8")
        (plan / f"node{i + 1}_finished.py").write_text(
            "def finished(state, memory):\n    return False\n", encoding="utf-8"
        )
    (plan / "mission_finished.py").write_text(
        "def mission_finished(state, memory):\n    return False\n", encoding="utf-8"
    )
    return folder


def _hanging(out: Path) -> bool:
    """True once the run's session shows a unit's fault (a hang killed at its deadline)."""
    try:
        return '"event":"fault"' in (out / "session.jsonl").read_text(encoding="utf-8")
    except OSError:
        return False


def once(mission: Path, out: Path, signum: int, after: float) -> tuple[int, float]:
    cli = [sys.executable, "-m", "lan2cb.cli", "run", str(mission), "--plan", "--no-gif",
           "--out", str(out)]  # fmt: skip
    proc = subprocess.Popen(cli, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    start = time.monotonic()
    while not _hanging(out) and time.monotonic() - start < 120:
        time.sleep(0.05)  # until the first hang was killed: the units hang from then on
    time.sleep(after)
    sent = time.monotonic()
    os.kill(proc.pid, signum)
    code = proc.wait(timeout=120)
    took = time.monotonic() - sent
    if code != 130:
        raise SystemExit(f"the run ended with status {code}, not 130 (interrupted): see {out}")
    return code, took


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--after", type=float, default=0.2,
                        help="seconds from the first killed hang to the signal")  # fmt: skip
    args = parser.parse_args()
    worst = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        mission = make_plan(Path(tmp))
        for name, signum in (("TERM", signal.SIGTERM), ("INT", signal.SIGINT)):
            for k in range(args.repeats):
                after = args.after + 0.61 * k  # at different points of a kill and restart
                code, took = once(mission, Path(tmp) / f"run-{name}-{k}", signum, after)
                worst = max(worst, took)
                print(f"signal={name} after_s={after:.2f} exit={code} stop_s={took:.2f}",
                      flush=True)  # fmt: skip
    print(f"worst_stop_s={worst:.2f} target<=2")


if __name__ == "__main__":
    main()
