# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-499 stand evenly on a circle of radius 40 m around region 0's centre (50, 50), the
        first point due east, crossing-free allocation, until every robot is at its point.
    [2] Robots 0-499 form a block of 20 rows of 25, rows east-west, 1.5 m apart both ways, centred on
        (50, 50) (x 32..68, y 35.75..64.25), crossing-free allocation, until every robot is at its
        point.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished.

    Assumptions:
    - at its point: within 0.05 m (conventions)
    - speed 1 m/s (max) for both formations (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": "0-499", "description": "circle of radius 40 m around region 0"}, {"id": 2, "robots": "0-499", "description": "block of 20 rows of 25, 1.5 m apart, on region 0"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {"idx": 0, "node_type": "Sequence", "task_name": "circle, then block",
     "children": [
      {"idx": 1, "node_type": "Action", "task_name": "robots 0-499 circle the centre mark",
       "action_type": "visit_points", "robot_ids": "0-499", "region_ids": [0],
       "finish_condition": "every robot at its circle point",
       "hints": "circle_formation radius 40, min_conflict, go_to_each"},
      {"idx": 2, "node_type": "Action", "task_name": "robots 0-499 close in to a block",
       "action_type": "visit_points", "robot_ids": "0-499", "region_ids": [0],
       "finish_condition": "every robot at its block point",
       "hints": "shape_formation of a 25 x 20 grid, scale 1.5; min_conflict, go_to_each"}
     ]}
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The node's robots take 500 evenly spaced points 40 m from the centre mark, one due east."""
        ids = list(state.node(1).robot_ids)
        if "goals" not in memory:
            ring = lib.goals.circle_formation(state.region(0).centroid, radius=40.0, n=len(ids))
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], ring)
            memory["goals"] = [ring[k] for k in order]
        return lib.commands.go_to_each(ids, memory["goals"])
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every robot has reached its point on the circle."""
        return all(state.robot(i).command_done for i in state.node(1).robot_ids)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The block stands: both tasks of the tree are done."""
        return state.root.status == "Success"
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """The node's robots close in to a block of 20 rows of 25, 1.5 m apart, on the centre mark."""
        ids = list(state.node(2).robot_ids)
        if "goals" not in memory:
            grid = [(i, j) for j in range(20) for i in range(25)]
            block = lib.goals.shape_formation(grid, state.region(0).centroid, scale=1.5)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], block)
            memory["goals"] = [block[k] for k in order]
        return lib.commands.go_to_each(ids, memory["goals"])
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every robot has reached its point of the block."""
        return all(state.robot(i).command_done for i in state.node(2).robot_ids)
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
