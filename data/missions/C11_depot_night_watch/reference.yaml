# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-49 park on a grid of 5 rows of 10, 1 m apart, centred on region 0 (20, 20).
    [2] Robots 50-99 line up in two rows of 25, 1 m apart, centred on region 1 (37.5, 32).
    [3] Robots 100-149 stand on x = 1, y = 8, 8.5, ..., 32.5.
    [4] Robots 150-199 hold in region 2; no finish of its own (ends by its trigger).
    Each of [1]-[3]: crossing-free allocation, until every robot is at its point.

    Dependencies:
    none (all start at once)

    Triggers:
    - while [4] runs: if object 0 is inside region 3 then stop [4] and start
      [5] Robots 150-199 stand evenly 1 m outside region 3's boundary, arriving together (CAPT),
          until every robot is at its point.

    Mission finish condition:
    - [1], [2], [3] and [5] are finished.

    Assumptions:
    - at its point: within 0.05 m (conventions)
    - intruder in the yard: object 0's centre inside region 3 (choice)
    - speeds: 1 m/s (max) (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": "0-49", "description": "5 x 10 grid on region 0"}, {"id": 2, "robots": "50-99", "description": "two rows of 25 on region 1"}, {"id": 3, "robots": "100-149", "description": "line on x = 1, y 8..32.5"}, {"id": 4, "robots": "150-199", "description": "wait in region 2"}], "dependencies": []}
- stage: tree
  text: |
    {"idx": 0, "node_type": "Parallel", "task_name": "night watch",
     "children": [
      {"idx": 1, "node_type": "Action", "task_name": "robots 0-49 park in the car park",
       "action_type": "visit_points", "robot_ids": "0-49", "region_ids": [0],
       "finish_condition": "every robot at its point", "hints": "10 x 5 grid, scale 1; min_conflict, go_to_each"},
      {"idx": 2, "node_type": "Action", "task_name": "robots 50-99 line up on the dock",
       "action_type": "visit_points", "robot_ids": "50-99", "region_ids": [1],
       "finish_condition": "every robot at its point", "hints": "25 x 2 grid, scale 1; min_conflict, go_to_each"},
      {"idx": 3, "node_type": "Action", "task_name": "robots 100-149 line the west fence",
       "action_type": "visit_points", "robot_ids": "100-149",
       "finish_condition": "every robot at its point", "hints": "x = 1, y = 8 + 0.5 k; min_conflict, go_to_each"},
      {"idx": 4, "node_type": "Action", "task_name": "robots 150-199 wait in the barracks",
       "action_type": "visit_points", "robot_ids": "150-199", "object_ids": [0], "region_ids": [2, 3],
       "trigger_condition": "object 0 inside region 3", "finish_condition": "none: ends by its trigger",
       "hints": "hold_each"}
     ]}
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The node's robots take a 10 x 5 grid, 1 m apart, centred on the car park."""
        ids = list(state.node(1).robot_ids)
        if "goals" not in memory:
            grid = lib.goals.shape_formation([(i, j) for j in range(5) for i in range(10)], state.region(0).centroid)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], grid)
            memory["goals"] = [grid[k] for k in order]
        return lib.commands.go_to_each(ids, memory["goals"])
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every robot is at its point."""
        return all(state.robot(i).command_done for i in state.node(1).robot_ids)
    ```

    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """The node's robots take two rows of 25, 1 m apart, centred on the loading dock."""
        ids = list(state.node(2).robot_ids)
        if "goals" not in memory:
            rows = lib.goals.shape_formation([(i, j) for j in range(2) for i in range(25)], state.region(1).centroid)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], rows)
            memory["goals"] = [rows[k] for k in order]
        return lib.commands.go_to_each(ids, memory["goals"])
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every robot is at its point."""
        return all(state.robot(i).command_done for i in state.node(2).robot_ids)
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """The node's robots stand on x = 1 from y = 8 to y = 32.5, 0.5 m apart."""
        ids = list(state.node(3).robot_ids)
        if "goals" not in memory:
            line = [(1.0, 8.0 + 0.5 * k) for k in range(len(ids))]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], line)
            memory["goals"] = [line[k] for k in order]
        return lib.commands.go_to_each(ids, memory["goals"])
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Every robot is at its point."""
        return all(state.robot(i).command_done for i in state.node(3).robot_ids)
    ```

    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """The node's robots hold in the barracks."""
        return lib.commands.hold_each(list(state.node(4).robot_ids))
    ```

    ```python
    # node 4 trigger
    def trigger(state, memory):
        """The intruder is inside the storehouse yard."""
        return state.region(3).contains(state.object(0).position)
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Waiting has no finish of its own: only the trigger ends it."""
        return False
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every task of the tree (after the replan too) is done."""
        return state.root.status == "Success"
    ```
- stage: replan
  text: |
    {"tasks": [{"id": 1, "robots": "0-49", "description": "5 x 10 grid on region 0"}, {"id": 2, "robots": "50-99", "description": "two rows of 25 on region 1"}, {"id": 3, "robots": "100-149", "description": "line on x = 1, y 8..32.5"}, {"id": 5, "robots": "150-199", "description": "surround region 3, 1 m out"}], "dependencies": []}
- stage: tree
  text: |
    {"idx": 0, "node_type": "Parallel", "task_name": "night watch",
     "children": [
      {"idx": 1, "node_type": "Action", "task_name": "robots 0-49 park in the car park",
       "action_type": "visit_points", "robot_ids": "0-49", "region_ids": [0],
       "finish_condition": "every robot at its point", "hints": "10 x 5 grid, scale 1; min_conflict, go_to_each",
       "status": "Success"},
      {"idx": 2, "node_type": "Action", "task_name": "robots 50-99 line up on the dock",
       "action_type": "visit_points", "robot_ids": "50-99", "region_ids": [1],
       "finish_condition": "every robot at its point", "hints": "25 x 2 grid, scale 1; min_conflict, go_to_each",
       "status": "Success"},
      {"idx": 3, "node_type": "Action", "task_name": "robots 100-149 line the west fence",
       "action_type": "visit_points", "robot_ids": "100-149",
       "finish_condition": "every robot at its point", "hints": "x = 1, y = 8 + 0.5 k; min_conflict, go_to_each",
       "status": "Success"},
      {"idx": 5, "node_type": "Action", "task_name": "robots 150-199 surround the storehouse yard",
       "action_type": "visit_points", "robot_ids": "150-199", "region_ids": [3],
       "finish_condition": "every robot at its point", "hints": "surround_region(region 3, n=50, standoff=1), capt"}
     ]}
- stage: code
  text: |
    ```python
    # node 5 execute
    def execute(state, lib, memory):
        """The node's robots spread evenly 1 m outside the storehouse yard, all arriving together."""
        ids = list(state.node(5).robot_ids)
        if "goals" not in memory:
            ring = lib.goals.surround_region(state.region(3), n=len(ids), standoff=1.0)
            plan = lib.alloc.capt([state.robot(i).position for i in ids], ring, 1.0)
            memory["goals"] = [ring[k] for k in plan.goal_index]
            memory["speeds"] = plan.speeds
        return {rid: lib.commands.go_to(goal, speed=v)
                for rid, goal, v in zip(ids, memory["goals"], memory["speeds"])}
    ```

    ```python
    # node 5 finished
    def finished(state, memory):
        """Every robot is at its point."""
        return all(state.robot(i).command_done for i in state.node(5).robot_ids)
    ```
- stage: ready
  text: |
    {"ready": [1, 2, 3, 4]}
- stage: status
  text: |
    {"statuses": {"1": "Success"}}
- stage: ready
  text: |
    {"ready": [2, 3, 4]}
- stage: status
  text: |
    {"statuses": {"2": "Success"}}
- stage: ready
  text: |
    {"ready": [3, 4]}
- stage: status
  text: |
    {"statuses": {"3": "Success"}}
- stage: ready
  text: |
    {"ready": [4]}
- stage: ready
  text: |
    {"ready": [5]}
- stage: status
  text: |
    {"statuses": {"5": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
