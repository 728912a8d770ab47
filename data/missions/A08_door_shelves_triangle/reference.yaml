# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 2 and 1 (the two nearest the door, region 0: 1.8 m and 2.5 m from its centre) visit the
        centres of region 1 (shelf A) and region 2 (shelf B), one shelf each, least total distance
        (robot 1 -> region 1, robot 2 -> region 2), paths around obstacles 0 and 1, until each shelf has
        one of them within 0.1 m of its centre.
    [2] Robot 0 (the remaining one) goes to the centre of region 0 (the door, (0.5, 3.5)), path around
        the obstacles, until it is within 0.1 m of it; it then waits there.
    [3] Robots 0, 1, 2 form an equilateral triangle with 1 m sides centred on region 3 (the workbench,
        (4.5, 3)): corners 0.577 m from the centre, one pointing north, crossing-free allocation, paths
        around the obstacles, until every corner has a robot within 0.08 m and all are stopped.

    Dependencies:
    ([1], [2]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - [3] is finished: the three corners of the triangle around (4.5, 3) each have a robot within
      0.08 m, all robots stopped.

    Assumptions:
    - nearest the door: robots 2, 1 (1.8 m, 2.5 m; robot 0: 6.5 m) (geometry)
    - shelves: robot 1 -> A (region 1), robot 2 -> B (region 2) (least distance)
    - shelf and door: within 0.1 m of the centre; robot 0 then holds (choice)
    - triangle: corners 0.577 m from the workbench, one due north (shape; choice)
    - triangle tolerance: 0.08 m, stopped < 0.05 m/s (choice)
    - speeds: 1 m/s (max), 0.8 m/s to the triangle (choice)
    - clearance round obstacles 0, 1: 0.25 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [1, 2], "description": "check shelves 1 and 2, one each"}, {"id": 2, "robots": [0], "description": "go to the door (region 0) and wait"}, {"id": 3, "robots": [0, 1, 2], "description": "equilateral triangle, 1 m sides, on region 3"}], "dependencies": [{"task": 3, "after": [1, 2]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "shelves and door, then a triangle at the workbench",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "check the shelves while robot 0 goes to the door",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robots 1 and 2 check the shelves",
         "action_type": "visit_points",
         "robot_ids": [
          1,
          2
         ],
         "region_ids": [
          1,
          2
         ],
         "finish_condition": "each shelf (regions 1, 2) has robot 1 or 2 within 0.1 m of its centre",
         "hints": "min_conflict; PathPlanner around obstacles"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robot 0 goes to the door",
         "action_type": "visit_points",
         "robot_ids": [
          0
         ],
         "region_ids": [
          0
         ],
         "finish_condition": "robot 0 within 0.1 m of the door's centre",
         "hints": "PathPlanner around obstacle 0"
        }
       ]
      },
      {
       "idx": 4,
       "node_type": "Action",
       "task_name": "all three form a triangle on the workbench",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2
       ],
       "region_ids": [
        3
       ],
       "finish_condition": "each corner of the 1 m triangle around region 3 has a robot within 0.08 m, all stopped",
       "hints": "polygon_formation sides 3, radius 1/sqrt(3), rotation pi/2"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 1 and 2 each drive to one shelf (least total distance), around the obstacles."""
        ids = [1, 2]
        if "paths" not in memory:
            shelves = [state.region(1).centroid, state.region(2).centroid]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], shelves)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, shelves[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, tolerance=0.15)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Each shelf has robot 1 or robot 2 within 0.1 m of its centre."""
        robots = [state.robot(i).position for i in (1, 2)]
        for shelf in (1, 2):
            cx, cy = state.region(shelf).centroid
            if min(math.hypot(x - cx, y - cy) for x, y in robots) > 0.1:
                return False
        return True
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robot 0 drives to the door's centre around the obstacles."""
        if "path" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            door = state.region(0).centroid
            memory["path"] = [[w.x, w.y] for w in planner.path(state.robot(0).position, door)]
        return {0: lib.commands.follow_path(memory["path"], tolerance=0.15)}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Robot 0 is within 0.1 m of the door's centre."""
        x, y = state.robot(0).position
        cx, cy = state.region(0).centroid
        return math.hypot(x - cx, y - cy) <= 0.1
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The three robots stand on the corners of the 1 m triangle centred on the workbench, stopped."""
        cx, cy = state.region(3).centroid
        radius = 1.0 / math.sqrt(3)
        robots = [r.position for r in state.robots]
        for k in range(3):
            a = math.pi / 2 + k * 2 * math.pi / 3
            px, py = cx + radius * math.cos(a), cy + radius * math.sin(a)
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.08:
                return False
        return all(math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: code
  text: |
    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """The three robots take the corners of an equilateral triangle with 1 m sides on the workbench."""
        ids = [0, 1, 2]
        if "paths" not in memory:
            corners = lib.goals.polygon_formation(
                state.region(3).centroid, radius=1.0 / math.sqrt(3), sides=3, n=3, rotation=math.pi / 2
            )
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], corners)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, corners[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, speed=0.8, tolerance=0.15)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Each corner of the 1 m triangle on the workbench has a robot within 0.08 m; all stopped."""
        cx, cy = state.region(3).centroid
        radius = 1.0 / math.sqrt(3)
        robots = [r.position for r in state.robots]
        for k in range(3):
            a = math.pi / 2 + k * 2 * math.pi / 3
            px, py = cx + radius * math.cos(a), cy + radius * math.sin(a)
            if min(math.hypot(x - px, y - py) for x, y in robots) > 0.08:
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
