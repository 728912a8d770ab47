# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 4, 8, 12 (the left column, x = 2) visit the centres of regions 0, 1, 2, 3 (the bins),
        one bin each, crossing-free allocation, paths around obstacles 0 and 1, until each bin has one of
        them within 0.15 m of its centre.
    [2] Robots 1, 2, 3, 5, 6, 7, 9, 10, 11, 13, 14, 15 form a square 4 m on a side centred on region 4
        (the well, (13, 7)), sides parallel to the walls: twelve points evenly spaced along its perimeter,
        1.33 m apart, starting at the corners (corners 2.83 m from the centre), crossing-free allocation,
        paths around obstacle 0 (the wall at x = 8.5-9), until each of the twelve points has a robot
        within 0.1 m.
    [3] Robots 0-15 gather at region 5 (the depot, (10, 2)): sixteen packed points 0.6 m apart around its
        centre, crossing-free allocation, paths around the obstacles, until all sixteen robots are inside
        region 5 and stopped.

    Dependencies:
    ([1], [2]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - [3] is finished: all sixteen robots inside region 5 and stopped.

    Assumptions:
    - the four on the left: robots 0, 4, 8, 12 (start x = 2)
    - bins: crossing-free (min_conflict), within 0.15 m of centres (choice)
    - square: about the well (13, 7), sides along the walls (shape; choice)
    - square points: corners and side thirds, 1.33 m apart, within 0.1 m (geometry)
    - depot: 16 points 0.6 m apart about (10, 2) (choice; gather: 0.5 m)
    - gathered: all inside region 5, stopped < 0.05 m/s (gather)
    - speeds: 1 m/s; gather 1.0 - 0.2 x point radius m/s (inner first)
    - clearance round obstacles 0, 1: 0.3 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 4, 8, 12], "description": "visit bins 0-3, one each"}, {"id": 2, "robots": [1, 2, 3, 5, 6, 7, 9, 10, 11, 13, 14, 15], "description": "square 4 m on a side around region 4"}, {"id": 3, "robots": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15], "description": "gather at the depot (region 5)"}], "dependencies": [{"task": 3, "after": [1, 2]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "bins and square, then gather at the depot",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "bins visited while the square forms",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "left four visit the bins",
         "action_type": "visit_points",
         "robot_ids": [
          0,
          4,
          8,
          12
         ],
         "region_ids": [
          0,
          1,
          2,
          3
         ],
         "finish_condition": "each of regions 0-3 has one of robots 0, 4, 8, 12 within 0.15 m of its centre",
         "hints": "min_conflict; PathPlanner"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "other twelve form a 4 m square around the well",
         "action_type": "visit_points",
         "robot_ids": [
          1,
          2,
          3,
          5,
          6,
          7,
          9,
          10,
          11,
          13,
          14,
          15
         ],
         "region_ids": [
          4
         ],
         "finish_condition": "each of the 12 square points has a robot within 0.1 m",
         "hints": "polygon_formation radius 2*sqrt(2), sides 4, n 12, rotation pi/4; min_conflict; PathPlanner around the wall"
        }
       ]
      },
      {
       "idx": 4,
       "node_type": "Action",
       "task_name": "everyone gathers at the depot",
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
        11,
        12,
        13,
        14,
        15
       ],
       "region_ids": [
        5
       ],
       "finish_condition": "all 16 robots inside region 5 and stopped",
       "hints": "gather spacing 0.6; min_conflict; PathPlanner"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """The four left robots each drive to a different bin."""
        ids = [0, 4, 8, 12]
        if "paths" not in memory:
            bins = [state.region(r).centroid for r in (0, 1, 2, 3)]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], bins)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, bins[k])]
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
        """Each bin (regions 0-3) has one of robots 0, 4, 8, 12 within 0.15 m of its centre."""
        robots = [state.robot(i).position for i in (0, 4, 8, 12)]
        for region_id in (0, 1, 2, 3):
            cx, cy = state.region(region_id).centroid
            if min(math.hypot(x - cx, y - cy) for x, y in robots) > 0.15:
                return False
        return True
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Twelve robots take evenly spaced points (corners first) of a 4 m square around the well,
        routed around the wall."""
        ids = [1, 2, 3, 5, 6, 7, 9, 10, 11, 13, 14, 15]
        if "paths" not in memory:
            spots = lib.goals.polygon_formation(
                state.region(4).centroid, radius=2.0 * math.sqrt(2), sides=4, n=12, rotation=math.pi / 4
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
    # node 3 finished
    def finished(state, memory):
        """Each of the twelve square points (corners and thirds of each 4 m side) has a robot within 0.1 m."""
        ids = [1, 2, 3, 5, 6, 7, 9, 10, 11, 13, 14, 15]
        cx, cy = state.region(4).centroid
        corners = [(cx + 2, cy + 2), (cx - 2, cy + 2), (cx - 2, cy - 2), (cx + 2, cy - 2)]
        robots = [state.robot(i).position for i in ids]
        for k in range(4):
            (ax, ay), (bx, by) = corners[k], corners[(k + 1) % 4]
            for f in (0.0, 1 / 3, 2 / 3):
                px, py = ax + f * (bx - ax), ay + f * (by - ay)
                if min(math.hypot(x - px, y - py) for x, y in robots) > 0.1:
                    return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """All sixteen robots are inside the depot (region 5) and stopped."""
        depot = state.region(5)
        return all(
            depot.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots
        )
    ```
- stage: code
  text: |
    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """All sixteen robots gather on packed points 0.6 m apart at the depot, routed around the
        obstacles; robots bound for inner points drive faster so they are not blocked by the outer ring."""
        ids = list(range(16))
        centre = state.region(5).centroid
        if "paths" not in memory:
            spots = lib.goals.gather(centre, n=16, spacing=0.6)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k])]
                for i, k in zip(ids, order)
            ]
            memory["speeds"] = [
                1.0 - 0.2 * math.hypot(spots[k][0] - centre[0], spots[k][1] - centre[1]) for k in order
            ]
        return {
            rid: lib.commands.follow_path(path, speed=speed, tolerance=0.2)
            for rid, path, speed in zip(ids, memory["paths"], memory["speeds"])
        }
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """All sixteen robots are inside the depot and stopped."""
        depot = state.region(5)
        return all(
            depot.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots
        )
    ```
- stage: ready
  text: |
    {"ready": [2, 3]}
- stage: status
  text: |
    {"statuses": {"2": "Success"}}
- stage: ready
  text: |
    {"ready": [3]}
- stage: status
  text: |
    {"statuses": {"3": "Success", "1": "Success"}}
- stage: ready
  text: |
    {"ready": [4]}
- stage: status
  text: |
    {"statuses": {"4": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
