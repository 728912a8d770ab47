"""The live view's cost per tick: prints ``robots=<n> case=<case> ms_per_tick=<x> ratio=<x/no_live>``.

Each case runs ``bench/scale.py``'s ring plan (``n`` robots driven to a ring by one
``go_to_each`` call, through the whole executive, sandbox included) for ``--ticks`` ticks after
the first, three ways:

* ``no_live``: no live view (the baseline);
* ``live_no_viewer``: a :class:`~lan2cb.viz.live.LiveView` at speed 0 (as fast as it goes) that
  nobody watches;
* ``live_viewer``: the same with a viewer connected: a Python ``websockets`` client in its own
  process (as Foxglove would be), subscribed to every channel and reading every message (it
  counts them, it does not decode them).

``ratio`` is the case's milliseconds per tick over ``no_live``'s; the target is at most 1.10 with
a viewer (a connected viewer costs at most a tenth of a tick). The best of ``--repeats`` runs is
reported (the least disturbed). The live cases add ``sends=`` (pose sendings per run),
``send_ms=`` (mean milliseconds per sending, :attr:`LiveView.send_s`), ``tick_ms=`` (mean
milliseconds in ``LiveView.tick`` per tick), ``tick_share=`` (that over ``no_live``'s
milliseconds per tick: the live view's own share, less noisy than ``ratio`` on a busy machine)
and, with a viewer, ``received=`` (messages the viewer read). ``--profile`` then prints the live
view's functions by cumulative time in one more viewer run (cProfile; it slows the run).
``--budget`` sets ``lan2cb.viz.live.BUDGET`` (the share of the wall time pose sending may take)
for the run, to see its effect.

Run: ``.venv/bin/python bench/live_cost.py [--robots 100 --robots 1000] [--ticks 200]``.
"""

from __future__ import annotations

import argparse
import cProfile
import importlib.util
import io
import math
import pstats
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from types import ModuleType
from typing import Any

from lan2cb.runtime.executive import Executive
from lan2cb.runtime.session import SessionLog
from lan2cb.viz import live
from lan2cb.viz.live import LiveView

CASES = ("no_live", "live_no_viewer", "live_viewer")


def _scale() -> ModuleType:
    """``bench/scale.py`` (its ring world and plan), imported by path."""
    path = Path(__file__).resolve().parent / "scale.py"
    spec = importlib.util.spec_from_file_location("lan2cb_bench_scale", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


scale = _scale()


VIEWER = """
import asyncio, json, sys, websockets

async def main(url):
    received = 0
    stdin = asyncio.get_running_loop().run_in_executor(None, sys.stdin.read)  # closed: stop
    protocols = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
    async with websockets.connect(url, subprotocols=protocols, max_size=None) as ws:
        while not stdin.done():
            try:
                frame = await asyncio.wait_for(ws.recv(), 0.2)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg.get("op") == "advertise":
                    subs = [{"id": c["id"], "channelId": c["id"]} for c in msg["channels"]]
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))
                    print("subscribed", flush=True)
            elif frame[:1] == b"\\x01":
                received += 1
                if received == 1:
                    print("reading", flush=True)
    print("received", received, flush=True)

asyncio.run(main(sys.argv[1]))
"""
"""The viewer process: subscribes to every channel, reads every message until its stdin closes,
then prints how many it read."""


class Viewer:
    """A viewer in its own process (as Foxglove would be): subscribed to every channel, reading
    every message; it counts them and does not decode them."""

    def __init__(self, url: str) -> None:
        self.proc = subprocess.Popen([sys.executable, "-c", VIEWER, url], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)  # fmt: skip
        self.lines: list[str] = []
        self.reader = threading.Thread(target=self._read, name="viewer output", daemon=True)
        self.reader.start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.append(line.strip())

    def wait_reading(self, view: LiveView, timeout: float = 30.0) -> None:
        """Until the viewer read a message (the world, sent again and again until then)."""
        end = time.monotonic() + timeout
        while "reading" not in self.lines:
            if time.monotonic() > end or self.proc.poll() is not None:
                raise SystemExit(f"the viewer read nothing: {self.lines}")
            if "subscribed" in self.lines:
                view.scene(0.0)
            time.sleep(0.05)

    def close(self) -> int:
        """Stop the viewer; returns the messages it read."""
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        self.proc.wait(30.0)
        self.reader.join(10.0)
        last = next((x for x in reversed(self.lines) if x.startswith("received ")), "received 0")
        return int(last.split()[1])


def _timed_tick(view: LiveView, spent: list[float]) -> None:
    """Count the wall time of ``view.tick`` into ``spent[0]``."""
    tick = view.tick
    clock = time.perf_counter

    def timed(*args: Any, **kwargs: Any) -> None:
        t0 = clock()
        try:
            tick(*args, **kwargs)
        finally:
            spent[0] += clock() - t0

    view.tick = timed  # type: ignore[method-assign]


def run_once(n: int, ticks: int, case: str, tmp: Path, k: int,
             profile: cProfile.Profile | None = None) -> dict[str, float]:  # fmt: skip
    """One run of ``ticks + 1`` ticks; returns its wall seconds over the last ``ticks`` and the
    live view's counters."""
    with SessionLog(tmp / f"session-{case}-{k}.jsonl", secrets=[]) as log:
        ex: Executive = scale.build(n, log, False)
        view = viewer = None
        spent = [0.0]
        follow: Callable[[float], None] | None = None
        if case != "no_live":
            view = LiveView(ex.mission.world, port=0, speed=0.0)
            _timed_tick(view, spent)
            follow = view.follow(ex)
            if case == "live_viewer":
                viewer = Viewer(view.url)
                viewer.wait_reading(view)
        marks: list[float] = []

        def on_tick(t: float) -> None:
            marks.append(time.perf_counter())
            if len(marks) == 1:  # the first tick deploys the units: not counted
                spent[0] = 0.0
                if view is not None:
                    view.sent, view.send_s = 0, 0.0
                if profile is not None:
                    profile.enable()
            if follow is not None:
                follow(t)

        ex.on_tick = on_tick
        try:
            outcome = ex.run(max_time=(ticks + 1) * scale.DT)
        finally:
            if profile is not None:
                profile.disable()
            ex.sandbox.close()
            received = viewer.close() if viewer is not None else 0
            if view is not None:
                view.close()
    if outcome.faults or outcome.ticks != ticks + 1:
        raise SystemExit(f"robots={n} case={case}: {outcome.stop_reason}, {outcome.ticks} ticks")
    wall = marks[-1] - marks[0]  # ticks 2 .. ticks + 1; the last tick's on_tick is outside it
    return {
        "wall": wall,
        "sends": float(view.sent) if view else 0.0,
        "send_s": view.send_s if view else 0.0,
        "tick_s": spent[0],
        "received": float(received),
    }


def run_size(n: int, ticks: int, repeats: int, profile: bool,
             report: Callable[[str], None]) -> None:  # fmt: skip
    """All cases for ``n`` robots, interleaved repeat by repeat (a disturbance hits every case
    alike); prints one line per case."""
    best: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats + 1):  # the first round warms up (imports, caches)
            for case in CASES[k % 3 :] + CASES[: k % 3]:  # each case first in turn
                got = run_once(n, ticks, case, Path(tmp), k)
                if k and got["wall"] < best.get(case, {"wall": math.inf})["wall"]:
                    best[case] = got
        base = best["no_live"]["wall"] / ticks * 1e3
        for case in CASES:
            got = best[case]
            ms = got["wall"] / ticks * 1e3
            line = f"robots={n} case={case} ms_per_tick={ms:.3f} ratio={ms / base:.3f}"
            if case != "no_live":
                sends = int(got["sends"])
                send_ms = got["send_s"] / sends * 1e3 if sends else 0.0
                tick_ms = got["tick_s"] / ticks * 1e3
                line += (f" sends={sends} send_ms={send_ms:.2f} tick_ms={tick_ms:.3f}"
                         f" tick_share={tick_ms / base:.3f}")  # fmt: skip
            if case == "live_viewer":
                line += f" received={int(got['received'])}"
            report(line)
        if profile:
            prof = cProfile.Profile()
            run_once(n, ticks, "live_viewer", Path(tmp), repeats + 1, prof)
            out = io.StringIO()
            stats = pstats.Stats(prof, stream=out)
            stats.sort_stats("cumulative").print_stats(r"live\.py|scene\.py|foxglove|numpy", 25)
            report(f"profile robots={n} (cumulative seconds over {ticks} ticks)")
            report(out.getvalue())


def main(argv: list[str] | None = None) -> None:
    """Runs each team size; prints ``robots=<n> case=<case> ms_per_tick=<x> ratio=<x/no_live>``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, action="append", help="team size (repeatable)")
    parser.add_argument("--ticks", type=int, default=200, help="ticks per run (default 200)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per case (best reported)")
    parser.add_argument("--profile", action="store_true", help="top functions under tick()")
    parser.add_argument("--budget", type=float, help="lan2cb.viz.live.BUDGET for this run")
    args = parser.parse_args(argv)
    if args.budget is not None:
        live.BUDGET = args.budget
        print(f"budget={live.BUDGET:g}", flush=True)
    for n in args.robots or (100, 1_000):
        run_size(n, args.ticks, args.repeats, args.profile, lambda line: print(line, flush=True))


if __name__ == "__main__":
    main()
