# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robot 0 parks on region 0 (pad A, centre (2.5, 5.5)): collision-free path to (2.5, 6.5), 1 m
        north of it, then straight southwards onto its centre at most 0.25 m/s, until robot 0 is within
        0.05 m of the centre and stopped.
    [2] Robot 1 parks on region 2 (pad C, centre (6.0, 6.6)): path to (6.0, 5.6), 1 m south of it, then
        straight northwards onto its centre at most 0.25 m/s, until within 0.05 m and stopped.
    [3] Robot 2 parks on region 1 (pad B, centre (10.0, 6.0)): path to (11.0, 6.0), 1 m east of it,
        then straight westwards onto its centre at most 0.25 m/s, until within 0.05 m and stopped.
    [4] Robot 3 parks on region 3 (pad D, centre (9.5, 2.0)): path to (8.5, 2.0), 1 m west of it, then
        straight eastwards onto its centre at most 0.25 m/s, until within 0.05 m and stopped.
    All paths keep clear of obstacle 0 (the crate) and obstacle 1 (the pillar).

    Dependencies:
    none ([1], [2], [3] and [4] start at once)

    Triggers:
    - none

    Mission finish condition:
    - robots 0, 1, 2, 3 are each within 0.08 m of the centre of their pad (regions 0, 2, 1, 3) and stopped.

    Assumptions:
    - staging: 1 m out from each pad on its side (text: last metre)
    - park: within 0.05 m, stopped < 0.05 m/s (park); finish: 0.08 m (choice)
    - speed to staging 0.8 m/s; 0.25 m round crate, pillar (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0], "description": "park on pad A (region 0) from the north"}, {"id": 2, "robots": [1], "description": "park on pad C (region 2) from the south"}, {"id": 3, "robots": [2], "description": "park on pad B (region 1) from the east"}, {"id": 4, "robots": [3], "description": "park on pad D (region 3) from the west"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "park every robot on its pad",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "four robots park at once",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robot 0 parks on pad A from the north",
         "action_type": "visit_points",
         "robot_ids": [
          0
         ],
         "region_ids": [
          0
         ],
         "constraints": "last metre straight southwards, at most 0.25 m/s; avoid the crate and the pillar",
         "finish_condition": "robot 0 within 0.05 m of the centre of region 0 and stopped",
         "hints": "PathPlanner.approach_path with direction \"north\", 1 m staging distance"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robot 1 parks on pad C from the south",
         "action_type": "visit_points",
         "robot_ids": [
          1
         ],
         "region_ids": [
          2
         ],
         "constraints": "last metre straight northwards, at most 0.25 m/s; avoid the crate and the pillar",
         "finish_condition": "robot 1 within 0.05 m of the centre of region 2 and stopped",
         "hints": "PathPlanner.approach_path with direction \"south\", 1 m staging distance"
        },
        {
         "idx": 4,
         "node_type": "Action",
         "task_name": "robot 2 parks on pad B from the east",
         "action_type": "visit_points",
         "robot_ids": [
          2
         ],
         "region_ids": [
          1
         ],
         "constraints": "last metre straight westwards, at most 0.25 m/s; avoid the crate and the pillar",
         "finish_condition": "robot 2 within 0.05 m of the centre of region 1 and stopped",
         "hints": "PathPlanner.approach_path with direction \"east\", 1 m staging distance"
        },
        {
         "idx": 5,
         "node_type": "Action",
         "task_name": "robot 3 parks on pad D from the west",
         "action_type": "visit_points",
         "robot_ids": [
          3
         ],
         "region_ids": [
          3
         ],
         "constraints": "last metre straight eastwards, at most 0.25 m/s; avoid the crate and the pillar",
         "finish_condition": "robot 3 within 0.05 m of the centre of region 3 and stopped",
         "hints": "PathPlanner.approach_path with direction \"west\", 1 m staging distance"
        }
       ]
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robot 0: around the obstacles to 1 m north of pad A, then straight in at 0.25 m/s."""
        if "path" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            pad = state.region(0).centroid
            wps = planner.approach_path(
                state.robot(0).position, pad, "north", 1.0, speed=0.8, final_speed=0.25
            )
            memory["path"] = [[w.x, w.y, w.max_speed] for w in wps]
        return {0: lib.commands.follow_path(memory["path"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Robot 0 is within 0.05 m of the centre of pad A (region 0) and stopped."""
        robot = state.robot(0)
        cx, cy = state.region(0).centroid
        x, y = robot.position
        return math.hypot(x - cx, y - cy) <= 0.05 and math.hypot(*robot.velocity) < 0.05
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robot 1: around the obstacles to 1 m south of pad C, then straight in at 0.25 m/s."""
        if "path" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            pad = state.region(2).centroid
            wps = planner.approach_path(
                state.robot(1).position, pad, "south", 1.0, speed=0.8, final_speed=0.25
            )
            memory["path"] = [[w.x, w.y, w.max_speed] for w in wps]
        return {1: lib.commands.follow_path(memory["path"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Robot 1 is within 0.05 m of the centre of pad C (region 2) and stopped."""
        robot = state.robot(1)
        cx, cy = state.region(2).centroid
        x, y = robot.position
        return math.hypot(x - cx, y - cy) <= 0.05 and math.hypot(*robot.velocity) < 0.05
    ```

    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """Robot 2: around the obstacles to 1 m east of pad B, then straight in at 0.25 m/s."""
        if "path" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            pad = state.region(1).centroid
            wps = planner.approach_path(
                state.robot(2).position, pad, "east", 1.0, speed=0.8, final_speed=0.25
            )
            memory["path"] = [[w.x, w.y, w.max_speed] for w in wps]
        return {2: lib.commands.follow_path(memory["path"])}
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Robot 2 is within 0.05 m of the centre of pad B (region 1) and stopped."""
        robot = state.robot(2)
        cx, cy = state.region(1).centroid
        x, y = robot.position
        return math.hypot(x - cx, y - cy) <= 0.05 and math.hypot(*robot.velocity) < 0.05
    ```

    ```python
    # node 5 execute
    def execute(state, lib, memory):
        """Robot 3: around the obstacles to 1 m west of pad D, then straight in at 0.25 m/s."""
        if "path" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            pad = state.region(3).centroid
            wps = planner.approach_path(
                state.robot(3).position, pad, "west", 1.0, speed=0.8, final_speed=0.25
            )
            memory["path"] = [[w.x, w.y, w.max_speed] for w in wps]
        return {3: lib.commands.follow_path(memory["path"])}
    ```

    ```python
    # node 5 finished
    def finished(state, memory):
        """Robot 3 is within 0.05 m of the centre of pad D (region 3) and stopped."""
        robot = state.robot(3)
        cx, cy = state.region(3).centroid
        x, y = robot.position
        return math.hypot(x - cx, y - cy) <= 0.05 and math.hypot(*robot.velocity) < 0.05
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every robot is parked on its own pad (within 0.08 m of the centre) and stopped."""
        pads = {0: 0, 1: 2, 2: 1, 3: 3}  # robot id -> region id
        for rid, reg in pads.items():
            robot = state.robot(rid)
            cx, cy = state.region(reg).centroid
            x, y = robot.position
            if math.hypot(x - cx, y - cy) > 0.08 or math.hypot(*robot.velocity) > 0.05:
                return False
        return True
    ```
- stage: ready
  text: |
    {"ready": [2, 3, 4, 5]}
- stage: status
  text: |
    {"statuses": {"5": "Success"}}
- stage: ready
  text: |
    {"ready": [2, 3, 4]}
- stage: status
  text: |
    {"statuses": {"3": "Success"}}
- stage: ready
  text: |
    {"ready": [2, 4]}
- stage: status
  text: |
    {"statuses": {"2": "Success"}}
- stage: ready
  text: |
    {"ready": [4]}
- stage: status
  text: |
    {"statuses": {"4": "Success", "1": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
