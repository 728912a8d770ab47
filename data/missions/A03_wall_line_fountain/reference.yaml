# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-7 line up along the south wall (y = 0): eight points on the line y = 0.6, 1 m apart,
        centred on x = 7 (x = 3.5, 4.5, ..., 10.5), crossing-free allocation, paths around obstacles 0
        (the fountain) and 1, until every point has a robot within 0.1 m.
    [2] Robots 0-7 form a circle of radius 3 m around the centre of region 0 (the fountain, (7, 7)),
        eight points evenly spaced (45 degrees apart), crossing-free allocation, paths around the
        fountain, until every robot is within 0.1 m of the circle and no angular gap exceeds 55 degrees.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: eight robots evenly on the 3 m circle around (7, 7) (+-0.1 m) and stopped.

    Assumptions:
    - line: y = 0.6, centred on x = 7 (wall clearance; line up)
    - line tolerance: 0.1 m at each point (choice; line up: 0.05 m)
    - circle: 8 points 45 deg apart about region 0 (7, 7), first due east (shape)
    - circle done: within 0.1 m of r 3 m, gaps < 55 deg, stopped < 0.05 m/s (choice)
    - speeds: 1 m/s (max) to the line, 0.8 m/s to the circle (choice)
    - clearance round fountain, obstacle 1: 0.25 m to line, 0.3 m to circle (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5, 6, 7], "description": "line up along the south wall, 1 m apart"}, {"id": 2, "robots": [0, 1, 2, 3, 4, 5, 6, 7], "description": "circle of radius 3 m around the fountain"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "line along the south wall, then a circle around the fountain",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-7 line up along the south wall",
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
         3.5,
         0.6
        ],
        [
         4.5,
         0.6
        ],
        [
         5.5,
         0.6
        ],
        [
         6.5,
         0.6
        ],
        [
         7.5,
         0.6
        ],
        [
         8.5,
         0.6
        ],
        [
         9.5,
         0.6
        ],
        [
         10.5,
         0.6
        ]
       ],
       "finish_condition": "every point of the line y = 0.6, x = 3.5..10.5 has a robot within 0.1 m",
       "hints": "line_formation centred at (7, 0.6), spacing 1; min_conflict; PathPlanner"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-7 circle the fountain at 3 m",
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
       "region_ids": [
        0
       ],
       "finish_condition": "all robots 3 m (+-0.1 m) from (7, 7), no angular gap over 55 degrees",
       "hints": "circle_formation radius 3; min_conflict; paths around obstacle 0"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The eight robots take the points of a line 0.6 m from the south wall, 1 m apart."""
        ids = [0, 1, 2, 3, 4, 5, 6, 7]
        if "paths" not in memory:
            spots = lib.goals.line_formation((7.0, 0.6), n=8, spacing=1.0, angle=0.0)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, tolerance=0.15)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every point of the line (x = 3.5..10.5, y = 0.6) has a robot within 0.1 m."""
        robots = [r.position for r in state.robots]
        for k in range(8):
            px, py = 3.5 + k, 0.6
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.1:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The eight robots stand evenly on the 3 m circle around the fountain and are stopped."""
        cx, cy = state.region(0).centroid
        angles = []
        for robot in state.robots:
            x, y = robot.position
            if abs(math.hypot(x - cx, y - cy) - 3.0) > 0.1 or math.hypot(*robot.velocity) > 0.05:
                return False
            angles.append(math.atan2(y - cy, x - cx))
        angles = sorted(angles)
        gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
        return max(gaps) < math.radians(55)
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """The eight robots spread evenly on a circle of radius 3 m around the fountain."""
        ids = [0, 1, 2, 3, 4, 5, 6, 7]
        if "paths" not in memory:
            spots = lib.goals.circle_formation(state.region(0).centroid, radius=3.0, n=8)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, speed=0.8, tolerance=0.15)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """All robots are 3 m (+-0.1 m) from the fountain's centre, stopped, no gap over 55 degrees."""
        cx, cy = state.region(0).centroid
        angles = []
        for robot in state.robots:
            x, y = robot.position
            if abs(math.hypot(x - cx, y - cy) - 3.0) > 0.1 or math.hypot(*robot.velocity) > 0.05:
                return False
            angles.append(math.atan2(y - cy, x - cx))
        angles = sorted(angles)
        gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
        return max(gaps) < math.radians(55)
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
