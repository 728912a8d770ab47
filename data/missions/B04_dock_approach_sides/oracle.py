"""Oracle of B04: each robot parked on its pad (robot 0 on pad A, 1 on C, 2 on B, 3 on D) and drove
its last metre straight in from the stated side (north, south, east, west): over the final stretch
before it first arrived (from 0.8 m out, leaving 0.2 m to brake from the approach speed) it stayed
on the stated side within 0.15 m of the straight line through the pad, at no more than 0.25 m/s
(+ tolerance). At the end every robot is on its pad. Reads only the recorded trajectory."""

import numpy as np

from lan2cb.bench.oracle import Run, Verdict

# robot id -> (region id, pad name, unit vector from the pad towards the side it comes from)
PLAN = {
    0: (0, "A", "north", (0.0, 1.0)),
    1: (2, "C", "south", (0.0, -1.0)),
    2: (1, "B", "east", (1.0, 0.0)),
    3: (3, "D", "west", (-1.0, 0.0)),
}
ARRIVED = 0.1
STRETCH = 0.8
LATERAL = 0.15
SPEED_LIMIT = 0.25
SPEED_TOL = 0.05
FINAL = 0.1


def judge(run: Run) -> Verdict:
    world = run.world
    traj = run.trajectory
    notes = []
    for rid, (reg, name, side, u) in PLAN.items():
        pad = np.array(world.region(reg).centroid)
        path = run.robot_path(rid)
        dist = np.linalg.norm(path - pad, axis=1)
        arrived = np.flatnonzero(dist <= ARRIVED)
        if not len(arrived):
            return Verdict(
                False, f"robot {rid} never reached pad {name} (closest {dist.min():.2f} m)"
            )
        k1 = int(arrived[0])
        far = np.flatnonzero(dist[:k1] >= STRETCH)
        if not len(far):
            return Verdict(False, f"robot {rid} started on pad {name}: no approach to judge")
        k0 = int(far[-1])
        rel = path[k0 : k1 + 1] - pad
        along = rel @ np.array(u)
        lateral = np.abs(rel @ np.array([-u[1], u[0]]))
        if along.min() < -0.05 or lateral.max() > LATERAL:
            return Verdict(
                False,
                f"robot {rid} did not come onto pad {name} straight from the {side} "
                f"(off the approach line by up to {lateral.max():.2f} m)",
            )
        steps = np.linalg.norm(np.diff(path[k0 : k1 + 1], axis=0), axis=1)
        speed = steps / np.diff(traj.times[k0 : k1 + 1])
        if speed.max() > SPEED_LIMIT + SPEED_TOL:
            return Verdict(
                False, f"robot {rid} came onto pad {name} at {speed.max():.2f} m/s, above 0.25 m/s"
            )
        if dist[-1] > FINAL:
            return Verdict(
                False, f"robot {rid} is not parked on pad {name} at the end ({dist[-1]:.2f} m off)"
            )
        notes.append(f"{rid}->{name} from the {side} at <= {speed.max():.2f} m/s")
    return Verdict(True, "all four parked: " + ", ".join(notes))
