# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-7 form a ring around obstacle 0 (the tower, centre (7, 5)): eight points on the circle
        of radius 2 m about (7, 5) at 0, 45, ..., 315 degrees (the first due east), crossing-free
        allocation, collision-free paths around the tower, until every point has a robot within 0.05 m.
    [2] Robots 0-7 rotate the ring a quarter turn counter-clockwise: each robot follows the arc of the
        2 m circle from its angle a to a + 90 degrees (points every 3.75 degrees), all starting together
        at the same speed, at most 0.3 m/s, until every robot is within 0.05 m of its arc's end.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: every robot is 90 degrees counter-clockwise of where it stood in the complete
      ring (within 0.05 m) and the ring is complete again.

    Assumptions:
    - ring tolerance: 0.05 m at each point (shape)
    - arcs: 24 points a quarter, every 3.75 deg, all started on one step (choice)
    - turn done: at arc ends; finish: 0.05 m of ring point turned 90 deg ccw (reach)
    - to the ring: 1 m/s (max), 0.3 m clearance round the tower (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5, 6, 7], "description": "ring of radius 2 m around the tower, evenly spaced, one due east"}, {"id": 2, "robots": [0, 1, 2, 3, 4, 5, 6, 7], "description": "rotate the ring a quarter turn anticlockwise along the circle at most 0.3 m/s"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "ring the tower, then turn the ring",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-7 ring the tower",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5,
        6,
        7
       ],
       "points": [
        [
         9.0,
         5.0
        ],
        [
         8.414,
         6.414
        ],
        [
         7.0,
         7.0
        ],
        [
         5.586,
         6.414
        ],
        [
         5.0,
         5.0
        ],
        [
         5.586,
         3.586
        ],
        [
         7.0,
         3.0
        ],
        [
         8.414,
         3.586
        ]
       ],
       "constraints": "radius 2 m about (7, 5), evenly spaced, one due east",
       "finish_condition": "every ring point has a robot within 0.05 m",
       "hints": "circle_formation, min_conflict, PathPlanner paths around obstacle 0"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "the ring turns a quarter turn anticlockwise",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5,
        6,
        7
       ],
       "points": [
        [
         9.0,
         5.0
        ],
        [
         8.414,
         6.414
        ],
        [
         7.0,
         7.0
        ],
        [
         5.586,
         6.414
        ],
        [
         5.0,
         5.0
        ],
        [
         5.586,
         3.586
        ],
        [
         7.0,
         3.0
        ],
        [
         8.414,
         3.586
        ]
       ],
       "constraints": "along the circle, all together, at most 0.3 m/s",
       "finish_condition": "every robot within 0.05 m of the end of its 90-degree arc",
       "hints": "arc waypoints built by hand (the library moves in straight lines)"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The eight robots go around the tower to eight evenly spaced points 2 m from its centre."""
        ids = list(range(8))
        if "paths" not in memory:
            ring = lib.goals.circle_formation(state.obstacle(0).centroid, radius=2.0, n=8, phase=0.0)
            starts = [state.robot(i).position for i in ids]
            order = lib.alloc.min_conflict(starts, ring)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(s, ring[k])] for s, k in zip(starts, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every point of the ring (radius 2 m about the tower, one due east) has a robot within 0.05 m."""
        cx, cy = state.obstacle(0).centroid
        for k in range(8):
            x = cx + 2.0 * math.cos(math.radians(45 * k))
            y = cy + 2.0 * math.sin(math.radians(45 * k))
            if min(math.hypot(r.position[0] - x, r.position[1] - y) for r in state.robots) > 0.05:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every robot stands 90 degrees anticlockwise of its place in the complete ring, within 0.05 m."""
        cx, cy = 7.0, 5.0
        ring = [(cx + 2.0 * math.cos(math.radians(45 * k)), cy + 2.0 * math.sin(math.radians(45 * k)))
                for k in range(8)]
        complete = all(
            min(math.hypot(r.position[0] - x, r.position[1] - y) for r in state.robots) <= 0.05
            for x, y in ring
        )
        if "start" not in memory:
            if complete:
                memory["start"] = {
                    str(r.id): math.atan2(r.position[1] - cy, r.position[0] - cx) for r in state.robots
                }
            return False
        for r in state.robots:
            a = memory["start"][str(r.id)] + math.pi / 2
            gx, gy = cx + 2.0 * math.cos(a), cy + 2.0 * math.sin(a)
            if math.hypot(r.position[0] - gx, r.position[1] - gy) > 0.05:
                return False
        return True
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Each robot slides 90 degrees anticlockwise along the 2 m circle, all at 0.3 m/s."""
        cx, cy = state.obstacle(0).centroid
        ids = list(range(8))
        if "start" not in memory:
            memory["start"] = [
                math.atan2(state.robot(i).position[1] - cy, state.robot(i).position[0] - cx) for i in ids
            ]
        commands = {}
        for rid, a0 in zip(ids, memory["start"]):
            arc = []
            for j in range(1, 25):
                a = a0 + math.pi / 2 * j / 24
                arc.append((cx + 2.0 * math.cos(a), cy + 2.0 * math.sin(a)))
            commands[rid] = lib.commands.follow_path(arc, speed=0.3)
        return commands
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every robot has completed its quarter-turn path (execute stored the start angles)."""
        return "start" in memory and all(state.robot(i).command_done for i in range(8))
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
