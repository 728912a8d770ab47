# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-6 form the letter H centred at (7, 5): grid points (0,0) (0,1) (0,2) (1,1) (2,0) (2,1)
        (2,2) scaled by 1.2 m, crossing-free allocation, until every point has a robot within 0.1 m.
    [2] Robot 0 flies an Archimedean spiral around (2.5, 5): three turns, radius growing evenly from 0 to
        1.5 m, built from 90 points, at most 0.6 m/s, until it has passed every 10th spiral point in order.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: robot 0 passed the spiral's checkpoints in order and reached its outer end.

    Assumptions:
    - H points: 3 x 3 grid, step 1.2 m, at (7, 5): side columns, centre (geometry)
    - H: crossing-free (min_conflict), 0.8 m/s, each within 0.1 m (choice)
    - spiral: Archimedean, radius 0 to 1.5 m, counter-clockwise, from east (choice)
    - spiral done: of 90 points, every 10th in order within 0.12 m (choice)
    - robots 1-6 stay on their H points (text)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5, 6], "description": "form the letter H at (7, 5)"}, {"id": 2, "robots": [0], "description": "spiral of three turns around (2.5, 5) to 1.5 m"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "letter H, then a spiral",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "all robots form the letter H",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5,
        6
       ],
       "points": [
        [
         5.8,
         3.8
        ],
        [
         5.8,
         5.0
        ],
        [
         5.8,
         6.2
        ],
        [
         7.0,
         5.0
        ],
        [
         8.2,
         3.8
        ],
        [
         8.2,
         5.0
        ],
        [
         8.2,
         6.2
        ]
       ],
       "finish_condition": "every point of the H has a robot within 0.1 m",
       "hints": "shape_formation of the H grid points, min_conflict allocation"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robot 0 flies a spiral around (2.5, 5)",
       "action_type": "visit_points",
       "robot_ids": [
        0
       ],
       "points": [
        [
         2.5,
         5.0
        ]
       ],
       "constraints": "three turns, radius growing to 1.5 m; at most 0.6 m/s",
       "finish_condition": "robot 0 passed every spiral checkpoint in order",
       "hints": "build the spiral from points (the library has straight lines only)"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The seven robots take the points of a letter H (grid step 1.2 m) centred at (7, 5)."""
        ids = [0, 1, 2, 3, 4, 5, 6]
        grid = [(0, 0), (0, 1), (0, 2), (1, 1), (2, 0), (2, 1), (2, 2)]
        if "slots" not in memory:
            points = lib.goals.shape_formation(grid, (7.0, 5.0), scale=1.2)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], points)
            memory["slots"] = [list(points[k]) for k in order]
        return {rid: lib.commands.go_to(slot, speed=0.8) for rid, slot in zip(ids, memory["slots"])}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every point of the H has a robot within 0.1 m."""
        slots = [(5.8, 3.8), (5.8, 5.0), (5.8, 6.2), (7.0, 5.0), (8.2, 3.8), (8.2, 5.0), (8.2, 6.2)]
        for sx, sy in slots:
            if min(math.hypot(r.position[0] - sx, r.position[1] - sy) for r in state.robots) > 0.1:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The spiral is done: robot 0 passed its checkpoints in order and is at the outer end."""
        cx, cy = 2.5, 5.0
        checkpoints = []
        for k in range(0, 91, 10):
            a = 2 * math.pi * 3 * k / 90
            r = 1.5 * k / 90
            checkpoints.append((cx + r * math.cos(a), cy + r * math.sin(a)))
        reached = memory.get("reached", 0)
        x, y = state.robot(0).position
        if reached < len(checkpoints):
            px, py = checkpoints[reached]
            if math.hypot(x - px, y - py) < 0.12:
                reached += 1
        memory["reached"] = reached
        return reached == len(checkpoints)
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robot 0 flies to the spiral's centre, then an Archimedean spiral of 3 turns out to 1.5 m."""
        cx, cy = 2.5, 5.0
        turns, outer, n = 3, 1.5, 90
        points = [(cx, cy)]
        for k in range(1, n + 1):
            a = 2 * math.pi * turns * k / n
            r = outer * k / n
            points.append((cx + r * math.cos(a), cy + r * math.sin(a)))
        return {0: lib.commands.follow_path(points, speed=0.6, tolerance=0.05)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Robot 0 has passed, in order, every 10th point of the spiral (within 0.12 m)."""
        cx, cy = 2.5, 5.0
        checkpoints = []
        for k in range(0, 91, 10):
            a = 2 * math.pi * 3 * k / 90
            r = 1.5 * k / 90
            checkpoints.append((cx + r * math.cos(a), cy + r * math.sin(a)))
        reached = memory.get("reached", 0)
        x, y = state.robot(0).position
        if reached < len(checkpoints):
            px, py = checkpoints[reached]
            if math.hypot(x - px, y - py) < 0.12:
                reached += 1
        memory["reached"] = reached
        return reached == len(checkpoints)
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
