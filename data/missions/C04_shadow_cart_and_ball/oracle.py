"""Oracle of C04: robots 0 and 1 both stayed within 1 m of the red cart (object 0) for 20 s without a
break, robot 2 within 1 m of the blue ball (object 1) for 20 s without a break, and afterwards all
three robots are parked inside the garage (region 0). Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict, missing_parts

NEAR = 1.0 + 0.1  # metres, with a tolerance for the shield
SPELL = 20.0 - 0.5  # seconds

ROBOTS = range(3)
REGIONS = (0,)
OBJECTS = {0: "target", 1: "target"}


def _foreign(run: Run) -> str:
    """What this mission's world has that the run's world lacks ("" when nothing)."""
    return ", ".join(missing_parts(run, ROBOTS, REGIONS, OBJECTS)[:3])


def longest_spell(times: np.ndarray, ok: np.ndarray) -> tuple[float, float]:
    """The longest run of consecutive True frames: (duration in s, end time in s)."""
    best, best_end, start = 0.0, 0.0, None
    for k, flag in enumerate(ok):
        if flag and start is None:
            start = k
        if start is not None and (not flag or k == len(ok) - 1):
            end = k if flag else k - 1
            if times[end] - times[start] > best:
                best, best_end = float(times[end] - times[start]), float(times[end])
            start = None
    return best, best_end


def judge(run: Run) -> Verdict:
    missing = _foreign(run)
    if missing:
        return Verdict(False, f"not a run of this mission's world (it has no {missing})")
    times = run.trajectory.times
    cart, ball = run.object_path(0), run.object_path(1)
    pair = (
        np.maximum(
            np.linalg.norm(run.robot_path(0) - cart, axis=1),
            np.linalg.norm(run.robot_path(1) - cart, axis=1),
        )
        <= NEAR
    )
    solo = np.linalg.norm(run.robot_path(2) - ball, axis=1) <= NEAR
    d_pair, end_pair = longest_spell(times, pair)
    d_solo, end_solo = longest_spell(times, solo)
    if d_pair < SPELL:
        return Verdict(
            False, f"robots 0-1 stayed within 1 m of the cart for at most {d_pair:.1f} s"
        )
    if d_solo < SPELL:
        return Verdict(False, f"robot 2 stayed within 1 m of the ball for at most {d_solo:.1f} s")
    garage = run.world.region(0)
    final = run.final_robots()
    outside = [i for i in (0, 1, 2) if not garage.contains(final[i])]
    if outside:
        return Verdict(False, f"robots {outside} are not parked in the garage")
    if times[-1] <= max(end_pair, end_solo):
        return Verdict(False, "the robots did not park after shadowing")
    return Verdict(True, f"cart shadowed {d_pair:.0f} s, ball {d_solo:.0f} s, all three parked")
