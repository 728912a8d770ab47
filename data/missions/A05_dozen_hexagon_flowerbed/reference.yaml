# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-11 form a regular hexagon around the centre of region 0 (the plaza, (10, 6)): corners
        2.5 m from the centre, the first corner due east (angle 0), twelve points evenly spaced along the
        perimeter (the six corners and the six edge midpoints), crossing-free allocation, paths that keep
        out of region 1 (the flower bed, forbidden), until every one of the twelve points has a robot
        within 0.1 m.
    [2] Robots 0-11 form a straight north-south line through (10, 6): twelve points 0.6 m apart from
        (10, 2.7) to (10, 9.3), crossing-free allocation, staying out of region 1, until every point has a
        robot within 0.1 m and all robots are stopped.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: the twelve points of the line x = 10, y = 2.7..9.3 each have a robot within 0.1 m,
      all robots stopped.

    Assumptions:
    - hexagon points: the 6 corners and the 6 edge midpoints (geometry)
    - hexagon and line tolerance: 0.1 m each; line stopped < 0.05 m/s (choice)
    - flower bed: 0.3 m clearance to the hexagon; straight to the line (choice)
    - speeds: 1 m/s (max) to the hexagon, 0.7 m/s to the line (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11], "description": "hexagon around region 0, corners 2.5 m, one due east"}, {"id": 2, "robots": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11], "description": "north-south line through region 0, 0.6 m apart"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "hexagon, then a north-south line",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-11 form a hexagon around the plaza",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5,
        6,
        7,
        8,
        9,
        10,
        11
       ],
       "region_ids": [
        0,
        1
       ],
       "constraints": "never enter region 1 (forbidden flower bed)",
       "finish_condition": "each of the 12 hexagon points (corners and edge midpoints) has a robot within 0.1 m",
       "hints": "polygon_formation radius 2.5, sides 6, n 12, rotation 0; min_conflict; PathPlanner"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-11 form a north-south line through the plaza",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5,
        6,
        7,
        8,
        9,
        10,
        11
       ],
       "region_ids": [
        0
       ],
       "constraints": "never enter region 1",
       "finish_condition": "each point x = 10, y = 2.7..9.3 (0.6 m apart) has a robot within 0.1 m, all stopped",
       "hints": "line_formation angle pi/2 spacing 0.6; min_conflict"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Twelve robots take the corners and edge midpoints of a hexagon (2.5 m, a corner due east)
        around the plaza, on paths that avoid the flower bed."""
        ids = list(range(12))
        if "paths" not in memory:
            spots = lib.goals.polygon_formation(
                state.region(0).centroid, radius=2.5, sides=6, n=12, rotation=0.0
            )
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k])]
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
        """Each corner and each edge midpoint of the hexagon has a robot within 0.1 m."""
        cx, cy = state.region(0).centroid
        corners = [
            (cx + 2.5 * math.cos(k * math.pi / 3), cy + 2.5 * math.sin(k * math.pi / 3)) for k in range(6)
        ]
        spots = list(corners)
        for k in range(6):
            (ax, ay), (bx, by) = corners[k], corners[(k + 1) % 6]
            spots.append(((ax + bx) / 2, (ay + by) / 2))
        robots = [r.position for r in state.robots]
        return all(min(math.hypot(x - sx, y - sy) for x, y in robots) <= 0.1 for sx, sy in spots)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The twelve robots stand on the north-south line x = 10, y = 2.7..9.3, 0.6 m apart, stopped."""
        robots = [r.position for r in state.robots]
        for k in range(12):
            px, py = 10.0, 2.7 + 0.6 * k
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.1:
                return False
        return all(math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """The twelve robots move from the hexagon onto a north-south line through the plaza, 0.6 m apart."""
        ids = list(range(12))
        if "spots" not in memory:
            spots = lib.goals.line_formation(
                state.region(0).centroid, n=12, spacing=0.6, angle=math.pi / 2
            )
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            memory["spots"] = [list(spots[k]) for k in order]
        return {rid: lib.commands.go_to(spot, speed=0.7) for rid, spot in zip(ids, memory["spots"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every point of the line x = 10, y = 2.7..9.3 has a robot within 0.1 m; all stopped."""
        robots = [r.position for r in state.robots]
        for k in range(12):
            px, py = 10.0, 2.7 + 0.6 * k
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.1:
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
