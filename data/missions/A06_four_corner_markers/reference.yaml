# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2, 3 visit the centres of regions 0, 1, 2, 3 (the corner markers), one marker each,
        crossing-free allocation, paths around obstacles 0, 1 and 2, until each marker has one of the
        robots within 0.15 m of its centre.
    [2] Robots 0, 1, 2, 3 form a square with 1.2 m sides centred on region 4 ((5, 5)), sides parallel to
        the walls: corners (4.4, 4.4), (5.6, 4.4), (5.6, 5.6), (4.4, 5.6), crossing-free allocation, paths
        around the obstacles, until every corner has a robot within 0.1 m and all are stopped.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: the four corners of the square around (5, 5) each have a robot within 0.1 m, all
      robots stopped.

    Assumptions:
    - markers: crossing-free (min_conflict), within 0.15 m of centres (choice)
    - square tolerance: 0.1 m, stopped < 0.05 m/s (choice; shape: 0.05 m)
    - speed 1 m/s (max); clearance round obstacles 0-2: 0.3 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3], "description": "visit the four corner markers, one each"}, {"id": 2, "robots": [0, 1, 2, 3], "description": "square with 1.2 m sides centred on region 4"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "corner markers, then a square in the middle",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-3 visit the corner markers",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3
       ],
       "region_ids": [
        0,
        1,
        2,
        3
       ],
       "finish_condition": "each of regions 0-3 has a robot within 0.15 m of its centre",
       "hints": "min_conflict allocation; PathPlanner around the walls"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-3 form a 1.2 m square on region 4",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3
       ],
       "region_ids": [
        4
       ],
       "points": [
        [
         5.6,
         5.6
        ],
        [
         4.4,
         5.6
        ],
        [
         4.4,
         4.4
        ],
        [
         5.6,
         4.4
        ]
       ],
       "finish_condition": "each corner of the square has a robot within 0.1 m, all stopped",
       "hints": "polygon_formation sides 4, radius 0.6*sqrt(2), rotation pi/4"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Each robot drives to a different corner marker, around the walls."""
        ids = [0, 1, 2, 3]
        if "paths" not in memory:
            markers = [state.region(r).centroid for r in (0, 1, 2, 3)]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], markers)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, markers[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, tolerance=0.2)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Each corner marker (regions 0-3) has a robot within 0.15 m of its centre."""
        robots = [r.position for r in state.robots]
        for region_id in (0, 1, 2, 3):
            cx, cy = state.region(region_id).centroid
            if min(math.hypot(x - cx, y - cy) for x, y in robots) > 0.15:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The four robots stand on the corners of the 1.2 m square around region 4, stopped."""
        cx, cy = state.region(4).centroid
        robots = [r.position for r in state.robots]
        for dx, dy in ((0.6, 0.6), (-0.6, 0.6), (-0.6, -0.6), (0.6, -0.6)):
            if min(math.hypot(x - cx - dx, y - cy - dy) for x, y in robots) > 0.1:
                return False
        return all(math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """The four robots return to the middle and take the corners of a 1.2 m axis-aligned square."""
        ids = [0, 1, 2, 3]
        if "paths" not in memory:
            corners = lib.goals.polygon_formation(
                state.region(4).centroid, radius=0.6 * math.sqrt(2), sides=4, n=4, rotation=math.pi / 4
            )
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], corners)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, corners[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, tolerance=0.2)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Each corner of the 1.2 m square around region 4 has a robot within 0.1 m; all stopped."""
        cx, cy = state.region(4).centroid
        robots = [r.position for r in state.robots]
        for dx, dy in ((0.6, 0.6), (-0.6, 0.6), (-0.6, -0.6), (0.6, -0.6)):
            if min(math.hypot(x - cx - dx, y - cy - dy) for x, y in robots) > 0.1:
                return False
        return all(math.hypot(*r.velocity) < 0.05 for r in state.robots)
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
