# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-5 search objects 0-5 (static orange beacons), one robot per beacon (crossing-free
        allocation of the spiral start points), each on a collision-free path that keeps out of region 0
        (the pit, forbidden): the robot drives to the point 1.2 m east of its beacon, then flies an
        inward Archimedean spiral counter-clockwise around the beacon, radius shrinking evenly from
        1.2 m to 0 over two full turns, ending on the beacon, at most 0.5 m/s on the spiral, until
        every beacon's spiral checkpoints (every 4th spiral point, within 0.12 m) have been passed in
        order and a robot is within 0.05 m of every beacon.

    Dependencies:
    none ([1] starts at once)

    Triggers:
    - none

    Mission finish condition:
    - [1] is finished: all six spirals flown, a robot within 0.05 m of each of objects 0-5.

    Assumptions:
    - beacons: crossing-free (min_conflict) on spiral starts (text: one each)
    - spiral: 32 points, r = 1.2 (1 - j/32) at angle 4 pi j/32 (text)
    - spiral done: every 4th point in order within 0.12 m, last 0.05 m (reach)
    - speed to start 1 m/s (max); 0.25 m from pit (region 0), obstacle 0 (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5], "description": "one robot per beacon (objects 0-5), an inward two-turn spiral from 1.2 m east of it onto it, avoiding the pit"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "spiral search of the six beacons",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-5 each spiral in onto one beacon",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "object_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "region_ids": [
        0
       ],
       "constraints": "one robot per beacon; stay out of region 0 (the pit); at most 0.5 m/s while spiralling",
       "finish_condition": "every beacon's spiral checkpoints passed in order, a robot on every beacon",
       "hints": "spiral points: r = 1.2 (1 - j / n), angle = 4 pi j / n; min_conflict on the start points; PathPlanner to the start"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Each robot drives around the pit to 1.2 m east of its beacon, then spirals in (2 turns, 0.5 m/s)."""
        ids = [0, 1, 2, 3, 4, 5]
        if "paths" not in memory:
            beacons = [state.object(b).position for b in range(6)]
            starts = [(bx + 1.2, by) for bx, by in beacons]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], starts)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            paths = []
            for rid, k in zip(ids, order):
                bx, by = beacons[k]
                route = [[w.x, w.y, 1.0] for w in planner.path(state.robot(rid).position, starts[k])]
                route[-1][2] = 0.5  # slow down already on the way onto the spiral
                for j in range(1, 33):
                    a = 4 * math.pi * j / 32
                    r = 1.2 * (1 - j / 32)
                    route.append([bx + r * math.cos(a), by + r * math.sin(a), 0.5])
                paths.append(route)
            memory["paths"] = paths
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every beacon's spiral checkpoints (every 4th of its 32 points) were passed in order by a robot."""
        progress = memory.get("progress", [0] * 6)
        done = True
        for b in range(6):
            bx, by = state.object(b).position
            checkpoints = []
            for j in range(0, 33, 4):
                a = 4 * math.pi * j / 32
                r = 1.2 * (1 - j / 32)
                checkpoints.append((bx + r * math.cos(a), by + r * math.sin(a)))
            i = progress[b]
            if i < len(checkpoints):
                cx, cy = checkpoints[i]
                tol = 0.05 if i == len(checkpoints) - 1 else 0.12  # the last one: on the beacon
                if any(math.hypot(rb.position[0] - cx, rb.position[1] - cy) < tol for rb in state.robots):
                    i += 1
            progress[b] = i
            done = done and i == len(checkpoints)
        memory["progress"] = progress
        return done
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every beacon's spiral checkpoints were passed in order, the last one on the beacon itself."""
        progress = memory.get("progress", [0] * 6)
        done = True
        for b in range(6):
            bx, by = state.object(b).position
            checkpoints = []
            for j in range(0, 33, 4):
                a = 4 * math.pi * j / 32
                r = 1.2 * (1 - j / 32)
                checkpoints.append((bx + r * math.cos(a), by + r * math.sin(a)))
            i = progress[b]
            if i < len(checkpoints):
                cx, cy = checkpoints[i]
                tol = 0.05 if i == len(checkpoints) - 1 else 0.12  # the last one: on the beacon
                if any(math.hypot(rb.position[0] - cx, rb.position[1] - cy) < tol for rb in state.robots):
                    i += 1
            progress[b] = i
            done = done and i == len(checkpoints)
        memory["progress"] = progress
        return done
    ```
- stage: ready
  text: |
    {"ready": [1]}
- stage: status
  text: |
    {"statuses": {"1": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
