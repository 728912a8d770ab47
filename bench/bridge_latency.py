"""ROS 2 bridge latency over DDS: prints ``case=<name> ms=<number>`` lines (medians).

Run as ``python bench/bridge_latency.py`` (needs the ros2 extra). A fleet process publishes every
robot's ``nav_msgs/Odometry`` (stamped with the host's monotonic clock, which both processes share)
in rounds; the bridge process (:class:`lan2cb.ros2.bridge.FleetPlant`, as in ``run --fleet``)
waits for the round's poses, does its tick work (``sense``: read the poses, stale checks, state
arrays, coverage, trajectory frame; ``send``: a body-frame Twist per robot) and the fleet process
times when every robot's Twist has arrived. Cases, for 10 and 50 robots:

* ``bridge_tick_robots<N>``: the bridge's own work per tick (``sense`` + ``send``), the time the
  bridge adds to every control tick; target at 50 robots: median < 5 ms;
* ``pose_to_command_robots<N>``: from the fleet publishing the poses to the bridge having written
  the commands (DDS pose transit + the bridge's work);
* ``round_trip_robots<N>``: from the fleet publishing the poses to the fleet holding every command.

DDS runs over 127.0.0.1 only (loopback), on a random domain.
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import random
import statistics
import time
from typing import Any

import numpy as np

from lan2cb.ros2.serve import fleet_for_world
from lan2cb.world.io import world_from_data
from lan2cb.world.model import World


def team(n: int) -> World:
    """``n`` holonomic robots on a grid in an open 100 m arena."""
    side = int(np.ceil(np.sqrt(n)))
    robots = [
        {"id": i, "position": [5.0 + 3 * (i % side), 5.0 + 3 * (i // side)]} for i in range(n)
    ]
    return world_from_data(
        {"arena": {"xmin": 0, "xmax": 100, "ymin": 0, "ymax": 100}, "robots": robots}
    )


def fleet_side(n: int, domain: int, rounds: int, ready: Any, results: Any) -> None:
    """The fleet: publish a round of poses, wait for every robot's command, repeat."""
    from lan2cb.ros2.dds import DdsLink
    from lan2cb.ros2.messages import Header, Odometry, Twist, stamp, yaw_to_quaternion

    fleet = fleet_for_world(team(n), domain)
    link = DdsLink(domain, loopback=True)
    pq, cq = fleet.qos.poses, fleet.qos.commands
    odom = [link.writer(fleet.pose_topic(i), Odometry, pq.reliability, pq.depth) for i in range(n)]
    cmds = [link.reader(fleet.command_topic(i), Twist, cq.reliability, cq.depth) for i in range(n)]
    world = team(n)
    ready.set()
    trips: list[float] = []
    for k in range(rounds + 20):  # the first rounds are discovery and warm-up
        for reader in cmds:  # only the answers to this round count
            while reader.take(64):
                pass
        t0 = time.monotonic()
        for i, r in enumerate(world.robots):
            msg = Odometry(header=Header(stamp=stamp(t0), frame_id="odom"))
            msg.pose.pose.position.x, msg.pose.pose.position.y = r.position
            msg.pose.pose.orientation = yaw_to_quaternion(0.0)
            link.write(odom[i], msg)
        got = [False] * n
        deadline = t0 + 1.0
        while not all(got) and time.monotonic() < deadline:
            for i, reader in enumerate(cmds):
                if not got[i] and reader.take(8):
                    got[i] = True
            time.sleep(0.0001)
        if all(got) and k >= 20:
            trips.append(time.monotonic() - t0)
        time.sleep(0.01)
    results.put(trips)
    link.close()


def bridge_side(n: int, domain: int, rounds: int) -> tuple[list[float], list[float]]:
    """The bridge: per round, wait for the poses, then ``sense`` + ``send``."""
    from lan2cb.ros2.bridge import FleetPlant

    world = team(n)
    plant = FleetPlant(world, fleet_for_world(world, domain), loopback=True)
    ticks: list[float] = []
    to_command: list[float] = []
    try:
        plant.wait_for_poses(30.0)
        plant.start()
        velocities = np.full((n, 2), 0.1)
        last = max(s for s in plant.pose_stamps if s is not None)
        for _ in range(rounds + 20):
            end = time.monotonic() + 2.0
            while time.monotonic() < end:  # until the round's poses are waiting
                plant.read_poses()
                stamps = plant.pose_stamps
                if all(s is not None and s > last for s in stamps):
                    break
                time.sleep(0.0001)
            else:
                break
            t0 = time.perf_counter()
            plant.sense()
            plant.send(velocities)
            ticks.append(time.perf_counter() - t0)
            last = max(s for s in stamps if s is not None)
            to_command.append(time.monotonic() - last)
    finally:
        plant.close()
    return ticks[20:], to_command[20:]


def measure(n: int, rounds: int) -> dict[str, float]:
    domain = random.randint(100, 230)
    ctx = mp.get_context("spawn")
    ready, results = ctx.Event(), ctx.Queue()
    proc = ctx.Process(target=fleet_side, args=(n, domain, rounds, ready, results), daemon=True)
    proc.start()
    ready.wait(30)
    ticks, to_command = bridge_side(n, domain, rounds)
    trips = results.get(timeout=60)
    proc.join(10)
    ms = lambda xs: round(1000 * statistics.median(xs), 3) if xs else float("nan")  # noqa: E731
    return {
        f"bridge_tick_robots{n}": ms(ticks),
        f"pose_to_command_robots{n}": ms(to_command),
        f"round_trip_robots{n}": ms(trips),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=200, help="measured rounds per team size")
    parser.add_argument("--robots", type=int, nargs="+", default=[10, 50])
    args = parser.parse_args()
    for n in args.robots:
        for name, value in measure(n, args.rounds).items():
            print(f"case={name} ms={value}", flush=True)
    print("target: bridge_tick_robots50 median < 5 ms", flush=True)


if __name__ == "__main__":
    main()
