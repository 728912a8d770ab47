# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0 and 1 visit the centres of regions 0 (charging pad A) and 1 (charging pad B), one pad
        each, with the allocation of least total distance (robot 0 -> region 1, robot 1 -> region 0),
        paths around obstacles 0 and 1, until each pad has one of them within 0.1 m of its centre.
    [2] Robots 0 and 1 return to their start positions, robot 0 to (1, 2) and robot 1 to (1, 4), paths
        around obstacles 0 and 1, until each is within 0.05 m of its start and stopped.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [1] has finished and then [2] is finished: robot 0 within 0.05 m of (1, 2), robot 1 within 0.05 m of (1, 4), both stopped.

    Assumptions:
    - pads: robot 0 -> B (region 1), robot 1 -> A (region 0) (text: shorter)
    - pad tolerance: 0.1 m of each centre (choice; reach: 0.05 m)
    - home: within 0.05 m of start, stopped < 0.05 m/s (return)
    - speed 0.8 m/s; clearance round obstacles 0, 1: 0.25 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1], "description": "visit charging pads 0 and 1, one each"}, {"id": 2, "robots": [0, 1], "description": "return to the start positions"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "charge, then go home",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0 and 1 visit the charging pads",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1
       ],
       "region_ids": [
        0,
        1
       ],
       "finish_condition": "each pad has one of the robots within 0.1 m of its centre",
       "hints": "min_conflict allocation; PathPlanner around obstacles 0 and 1"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0 and 1 return to their starts",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1
       ],
       "points": [
        [
         1.0,
         2.0
        ],
        [
         1.0,
         4.0
        ]
       ],
       "finish_condition": "robot 0 within 0.05 m of (1, 2) and robot 1 within 0.05 m of (1, 4), both stopped",
       "hints": "PathPlanner around obstacles 0 and 1"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Robots 0 and 1 each drive to one charging pad (least total distance), around the obstacles."""
        ids = [0, 1]
        if "paths" not in memory:
            pads = [state.region(0).centroid, state.region(1).centroid]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], pads)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, pads[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, speed=0.8, tolerance=0.15)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Each charging pad has robot 0 or robot 1 within 0.1 m of its centre."""
        robots = [state.robot(i).position for i in (0, 1)]
        for pad in (0, 1):
            cx, cy = state.region(pad).centroid
            if min(math.hypot(x - cx, y - cy) for x, y in robots) > 0.1:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Both pads have been reached (remembered in memory), and after that both robots are back on
        their start positions and stopped."""
        robots = {rid: state.robot(rid) for rid in (0, 1)}
        if not memory.get("charged"):
            charged = True
            for pad in (0, 1):
                cx, cy = state.region(pad).centroid
                near = [math.hypot(r.position[0] - cx, r.position[1] - cy) for r in robots.values()]
                charged = charged and min(near) <= 0.1
            memory["charged"] = charged
            return False
        starts = {0: (1.0, 2.0), 1: (1.0, 4.0)}
        for rid, (sx, sy) in starts.items():
            x, y = robots[rid].position
            if math.hypot(x - sx, y - sy) > 0.05 or math.hypot(*robots[rid].velocity) > 0.05:
                return False
        return True
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 0 and 1 drive back to their start positions, around the obstacles."""
        starts = {0: (1.0, 2.0), 1: (1.0, 4.0)}
        if "paths" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = {
                str(rid): [[w.x, w.y] for w in planner.path(state.robot(rid).position, goal)]
                for rid, goal in starts.items()
            }
        return {
            rid: lib.commands.follow_path(memory["paths"][str(rid)], speed=0.8, tolerance=0.15)
            for rid in starts
        }
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Robot 0 is within 0.05 m of (1, 2), robot 1 within 0.05 m of (1, 4), both stopped."""
        starts = {0: (1.0, 2.0), 1: (1.0, 4.0)}
        for rid, (sx, sy) in starts.items():
            robot = state.robot(rid)
            x, y = robot.position
            if math.hypot(x - sx, y - sy) > 0.05 or math.hypot(*robot.velocity) > 0.05:
                return False
        return True
    ```
- stage: ready
  text: |
    {"ready": [1]}
- stage: status
  text: |
    {"statuses": {"1": "Success"}}
- stage: ready
  text: |
    {"ready": [2]}
- stage: status
  text: |
    {"statuses": {"2": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
