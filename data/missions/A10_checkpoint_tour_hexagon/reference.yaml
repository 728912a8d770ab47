# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robot 0 tours the centres of region 0 (checkpoint A, (3, 10.5)), region 1 (checkpoint B,
        (9, 10.5)) and region 2 (checkpoint C, (10.5, 6)) in that order, then returns to its start (1, 6),
        on a path around obstacles 0, 1 and 2, until it has passed within 0.2 m of A, B and C in order and
        is then within 0.1 m of (1, 6).
    [2] Robots 1-5 form a regular pentagon around region 3 (the beacon, (6, 3)): corners 1.5 m from the
        centre, the first pointing north (angle pi/2), crossing-free allocation, until every corner has a
        robot within 0.1 m.
    [3] Robots 0-5 form a regular hexagon around region 3: corners 1.5 m from the centre, one pointing
        north, crossing-free allocation, paths around the obstacles, until every corner has a robot within
        0.1 m and all are stopped.

    Dependencies:
    ([1], [2]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - [3] is finished: the six hexagon corners around (6, 3) each have a robot within 0.1 m, all stopped.

    Assumptions:
    - checkpoints: robot 0 passes A, B, C in order within 0.2 m (choice)
    - home: within 0.1 m of (1, 6) (choice; return: 0.05 m)
    - hexagon: corners 1.5 m from the beacon, one due north (text: same size)
    - tolerance: 0.1 m each corner, hexagon stopped < 0.05 m/s (choice; shape: 0.05)
    - speed 0.8 m/s (robot max); clearance round obstacles 0-2: 0.25 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0], "description": "tour checkpoints A, B, C in order, then home"}, {"id": 2, "robots": [1, 2, 3, 4, 5], "description": "pentagon around region 3, corner north"}, {"id": 3, "robots": [0, 1, 2, 3, 4, 5], "description": "hexagon around region 3, corner north"}], "dependencies": [{"task": 3, "after": [1, 2]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "tour and pentagon, then a hexagon",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "robot 0 tours while the others make a pentagon",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robot 0 tours A, B, C and comes home",
         "action_type": "visit_points",
         "robot_ids": [
          0
         ],
         "region_ids": [
          0,
          1,
          2
         ],
         "points": [
          [
           1.0,
           6.0
          ]
         ],
         "finish_condition": "robot 0 passed A, B, C in order (within 0.2 m) and is within 0.1 m of (1, 6)",
         "hints": "PathPlanner.path_through the checkpoint centres and home"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robots 1-5 form a pentagon around the beacon",
         "action_type": "visit_points",
         "robot_ids": [
          1,
          2,
          3,
          4,
          5
         ],
         "region_ids": [
          3
         ],
         "finish_condition": "every pentagon corner has a robot within 0.1 m",
         "hints": "polygon_formation radius 1.5, sides 5, rotation pi/2; min_conflict"
        }
       ]
      },
      {
       "idx": 4,
       "node_type": "Action",
       "task_name": "all six form a hexagon around the beacon",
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
       "finish_condition": "every hexagon corner has a robot within 0.1 m, all stopped",
       "hints": "polygon_formation radius 1.5, sides 6, rotation pi/2; min_conflict; PathPlanner"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robot 0 drives through checkpoints A, B and C in order, then home to (1, 6), around obstacles."""
        if "path" not in memory:
            stops = [state.region(r).centroid for r in (0, 1, 2)] + [(1.0, 6.0)]
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["path"] = [
                [w.x, w.y] for w in planner.path_through(state.robot(0).position, stops)
            ]
        return {0: lib.commands.follow_path(memory["path"], tolerance=0.1)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Robot 0 passed within 0.2 m of A, B, C in that order, and then came within 0.1 m of (1, 6)."""
        stops = [state.region(r).centroid for r in (0, 1, 2)] + [(1.0, 6.0)]
        reached = memory.get("reached", 0)
        if reached >= len(stops):
            return True
        x, y = state.robot(0).position
        sx, sy = stops[reached]
        if math.hypot(x - sx, y - sy) <= (0.2 if reached < 3 else 0.1):
            reached += 1
        memory["reached"] = reached
        return reached >= len(stops)
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robots 1-5 take the corners of a regular pentagon (1.5 m, a corner north) around the beacon."""
        ids = [1, 2, 3, 4, 5]
        if "spots" not in memory:
            corners = lib.goals.polygon_formation(
                state.region(3).centroid, radius=1.5, sides=5, n=5, rotation=math.pi / 2
            )
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], corners)
            memory["spots"] = [list(corners[k]) for k in order]
        return {rid: lib.commands.go_to(spot) for rid, spot in zip(ids, memory["spots"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Every corner of the 1.5 m pentagon around the beacon has one of robots 1-5 within 0.1 m."""
        cx, cy = state.region(3).centroid
        robots = [state.robot(i).position for i in (1, 2, 3, 4, 5)]
        for k in range(5):
            a = math.pi / 2 + k * 2 * math.pi / 5
            px, py = cx + 1.5 * math.cos(a), cy + 1.5 * math.sin(a)
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.1:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The six robots stand on the corners of the 1.5 m hexagon around the beacon, stopped."""
        cx, cy = state.region(3).centroid
        robots = [r.position for r in state.robots]
        for k in range(6):
            a = math.pi / 2 + k * math.pi / 3
            px, py = cx + 1.5 * math.cos(a), cy + 1.5 * math.sin(a)
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.1:
                return False
        return all(math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: code
  text: |
    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """All six robots take the corners of a regular hexagon (1.5 m, a corner north) around the beacon."""
        ids = [0, 1, 2, 3, 4, 5]
        if "paths" not in memory:
            corners = lib.goals.polygon_formation(
                state.region(3).centroid, radius=1.5, sides=6, n=6, rotation=math.pi / 2
            )
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], corners)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, corners[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, tolerance=0.15)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Every corner of the 1.5 m hexagon around the beacon has a robot within 0.1 m; all stopped."""
        cx, cy = state.region(3).centroid
        robots = [r.position for r in state.robots]
        for k in range(6):
            a = math.pi / 2 + k * math.pi / 3
            px, py = cx + 1.5 * math.cos(a), cy + 1.5 * math.sin(a)
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.1:
                return False
        return all(math.hypot(*r.velocity) < 0.05 for r in state.robots)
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
