# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2 visit the centres of regions 0, 1 and 2, one region each (crossing-free
        allocation, paths around obstacle 0) until each of regions 0, 1, 2 has one of them within 0.15 m
        of its centre.
    [2] Robots 3, 4, 5 gather around the centre of region 3 (points 0.6 m apart) until all three are
        inside region 3 and stopped.
    [3] Robots 0-5 enclose region 3: six points evenly spaced 0.5 m outside its boundary, crossing-free
        allocation, until every robot is within 0.1 m of its point and no angular gap exceeds 75 degrees.

    Dependencies:
    ([1], [2]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - [3] is finished: six robots evenly around region 3, 1.5 m from its centre (+-0.1 m), stopped.

    Assumptions:
    - visits: crossing-free (min_conflict) (text: one region each)
    - visit tolerance: 0.15 m of each centre (choice; reach: 0.05 m)
    - gather: 0.6 m apart, inside region 3, stopped < 0.05 m/s (choice; gather 0.5 m)
    - enclosure: 6 points 0.5 m outside region 3, r 1.5 m, first due east (surround)
    - enclosed: within 0.1 m of r 1.5 m, gaps < 75 deg, stopped (choice)
    - speeds: 1 m/s (max) visit, 0.8 m/s gather, 0.6 m/s enclose (choice)
    - clearance round obstacle 0: 0.3 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2], "description": "visit regions 0, 1, 2, one each"}, {"id": 2, "robots": [3, 4, 5], "description": "gather around region 3"}, {"id": 3, "robots": [0, 1, 2, 3, 4, 5], "description": "enclose region 3"}], "dependencies": [{"task": 3, "after": [1, 2]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "visit, gather, then enclose region 3",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "visit regions 0-2 and gather at region 3",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robots 0-2 visit regions 0, 1, 2",
         "action_type": "visit_points",
         "robot_ids": [
          0,
          1,
          2
         ],
         "region_ids": [
          0,
          1,
          2
         ],
         "finish_condition": "each of regions 0, 1, 2 has one of robots 0-2 within 0.15 m of its centre",
         "hints": "allocate regions with min_conflict"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robots 3-5 gather at region 3",
         "action_type": "visit_points",
         "robot_ids": [
          3,
          4,
          5
         ],
         "region_ids": [
          3
         ],
         "finish_condition": "robots 3-5 inside region 3 and stopped",
         "hints": "gather points 0.6 m apart around the centre"
        }
       ]
      },
      {
       "idx": 4,
       "node_type": "Action",
       "task_name": "all robots enclose region 3",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "region_ids": [
        3
       ],
       "finish_condition": "six robots evenly around region 3, 0.5 m outside it",
       "hints": "surround_region with min_conflict"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 0-2 each drive to the centre of one of regions 0, 1, 2 (crossing-free allocation)."""
        ids = [0, 1, 2]
        if "goals" not in memory:
            starts = [state.robot(i).position for i in ids]
            centres = [state.region(r).centroid for r in (0, 1, 2)]
            order = lib.alloc.min_conflict(starts, centres)
            memory["goals"] = [list(centres[k]) for k in order]
        planner = lib.motion.PathPlanner(state.world, clearance=0.3)
        if "paths" not in memory:
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, goal)]
                for i, goal in zip(ids, memory["goals"])
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every region 0-2 has one of robots 0-2 within 0.15 m of its centre."""
        robots = [state.robot(i).position for i in (0, 1, 2)]
        for r in (0, 1, 2):
            cx, cy = state.region(r).centroid
            if min(math.hypot(x - cx, y - cy) for x, y in robots) > 0.15:
                return False
        return True
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robots 3-5 gather on points 0.6 m apart around the centre of region 3."""
        ids = [3, 4, 5]
        spots = lib.goals.gather(state.region(3).centroid, n=3, spacing=0.6)
        order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
        return {rid: lib.commands.go_to(spots[k], speed=0.8) for rid, k in zip(ids, order)}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Robots 3-5 are inside region 3 and nearly stopped."""
        yard = state.region(3)
        for i in (3, 4, 5):
            robot = state.robot(i)
            if not yard.contains(robot.position) or math.hypot(*robot.velocity) > 0.05:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The enclosure of region 3 is complete: six robots evenly around it and stopped."""
        cx, cy = state.region(3).centroid
        angles = []
        for robot in state.robots:
            x, y = robot.position
            if abs(math.hypot(x - cx, y - cy) - 1.5) > 0.1 or math.hypot(*robot.velocity) > 0.05:
                return False
            angles.append(math.atan2(y - cy, x - cx))
        angles = sorted(angles)
        gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
        return max(gaps) < math.radians(75)
    ```
- stage: code
  text: |
    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """All six robots take evenly spaced places 0.5 m outside region 3."""
        ids = [0, 1, 2, 3, 4, 5]
        if "spots" not in memory:
            spots = lib.goals.surround_region(state.region(3), n=6, standoff=0.5)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            memory["spots"] = [list(spots[k]) for k in order]
        return {rid: lib.commands.go_to(spot, speed=0.6) for rid, spot in zip(ids, memory["spots"])}
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Six robots sit 0.5 m (+-0.1 m) outside region 3, no angular gap over 75 degrees."""
        cx, cy = state.region(3).centroid
        radius = 1.5
        angles = []
        for robot in state.robots:
            x, y = robot.position
            if abs(math.hypot(x - cx, y - cy) - radius) > 0.1:
                return False
            angles.append(math.atan2(y - cy, x - cx))
        angles = sorted(angles)
        gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
        return max(gaps) < math.radians(75)
    ```
- stage: ready
  text: |
    {"ready": [2, 3]}
- stage: status
  text: |
    {"statuses": {"3": "Success"}}
- stage: ready
  text: |
    {"ready": [2]}
- stage: status
  text: |
    {"statuses": {"2": "Success", "1": "Success"}}
- stage: ready
  text: |
    {"ready": [4]}
- stage: status
  text: |
    {"statuses": {"4": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
