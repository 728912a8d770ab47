"""``lan2cb bench --ray`` against ``--jobs N``: runs per minute and Ray's per-run overhead.

Run as ``python bench/cluster.py [--only A06,B03] [--jobs 2]`` (needs the ray extra). The same
reference runs (``--template on``, each mission's reference responses; default: every mission of
data/missions) are benchmarked twice into fresh temporary folders: with local processes
(:func:`lan2cb.bench.runner.execute_jobs`, ``--jobs N``) and as Ray tasks on a new local Ray
instance, N in flight (:func:`lan2cb.bench.cluster.execute_jobs_ray`). Prints one line per
figure::

    case=local_jobs2 runs=4 wall_s=14.2 runs_per_min=16.9
    case=ray_local runs=4 wall_s=16.0 runs_per_min=15.0 init_s=3.1 wait_s=0.9 run_s=6.8
    case=ray_overhead per_run_s=0.45

``init_s``: starting the Ray instance (not in ``wall_s``); ``wait_s``/``run_s``: the mean queued
and run time of a task (``run_s`` includes unpacking the mission, packing the run folder and, for
each new Ray worker, importing lan2cb); ``per_run_s``: (Ray's wall - local wall) / runs, the wall
time Ray adds per run at the same parallelism, its start excluded.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path
from typing import Any

from lan2cb.bench.cluster import connected, execute_jobs_ray
from lan2cb.bench.runner import Config, discover, execute_jobs, plan_jobs

DATASET = Path(__file__).resolve().parent.parent / "data" / "missions"


def _timed(run: Any) -> tuple[float, list[dict[str, Any]]]:
    start = time.perf_counter()
    records = list(run())
    return time.perf_counter() - start, records


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", default="", help="mission id texts, comma separated")
    parser.add_argument("--jobs", type=int, default=2, help="runs in parallel / in flight")
    parser.add_argument("--dataset", type=Path, default=DATASET)
    args = parser.parse_args()
    missions = discover(args.dataset, only=args.only.split(","))
    configs = [Config(None, True)]
    with tempfile.TemporaryDirectory(prefix="lan2cb-bench-cluster-") as tmp:
        local_jobs = plan_jobs(missions, configs, 1, Path(tmp) / "local")
        ray_jobs = plan_jobs(missions, configs, 1, Path(tmp) / "ray")
        n = len(local_jobs)
        local_s, local = _timed(lambda: execute_jobs(local_jobs, workers=args.jobs))
        print(f"case=local_jobs{args.jobs} runs={n} wall_s={local_s:.1f} "
              f"runs_per_min={60 * n / local_s:.1f} "
              f"succeeded={sum(bool(r.get('success')) for r in local)}", flush=True)  # fmt: skip
        start = time.perf_counter()
        with connected("local"):
            init_s = time.perf_counter() - start
            ray_s, ray = _timed(lambda: execute_jobs_ray(ray_jobs, workers=args.jobs))
        wait = statistics.mean(r.get("wait_s") or 0.0 for r in ray)
        run = statistics.mean(r.get("run_s") or 0.0 for r in ray)
        print(f"case=ray_local runs={n} wall_s={ray_s:.1f} runs_per_min={60 * n / ray_s:.1f} "
              f"init_s={init_s:.1f} wait_s={wait:.2f} run_s={run:.2f} "
              f"succeeded={sum(bool(r.get('success')) for r in ray)}", flush=True)  # fmt: skip
        print(f"case=ray_overhead per_run_s={(ray_s - local_s) / n:.2f}", flush=True)


if __name__ == "__main__":
    main()
