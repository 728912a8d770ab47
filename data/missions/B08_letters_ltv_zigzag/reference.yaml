# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 1, 8, 10, 12, 14 (the five furthest west) form the letter L: points
        (5, 8), (5, 9), (5, 10), (6, 8), (7, 8); crossing-free allocation, collision-free paths,
        until each point has one of them within 0.1 m.
    [2] Robots 0, 2, 3, 9, 15 (the next five) form the letter T: points
        (11, 10), (12, 10), (13, 10), (12, 9), (12, 8); crossing-free allocation, collision-free paths,
        until each point has one of them within 0.1 m.
    [3] Robots 4, 5, 6, 11, 13 (the next five) form the letter V: points
        (17, 10), (17.5, 9), (18, 8), (18.5, 9), (19, 10); crossing-free allocation, collision-free paths,
        until each point has one of them within 0.1 m.
    [4] Robot 7 (the furthest east) drives around obstacle 0 (the boulder) to (17, 6.9), then draws a
        zigzag through the corners x = 17, 16.5, ..., 7 with y alternately 6.9 and 6.1 (starting at
        6.9), at most 0.7 m/s, until it has passed all 21 corners in order and stopped at (7, 6.9)
        within 0.05 m. The robots of [1]-[3] hold their letter points meanwhile.

    Dependencies:
    ([1], [2], [3]) -> [4]

    Triggers:
    - none

    Mission finish condition:
    - [4] is finished: robot 7 drew the 21-corner zigzag in order and the three letters still stand.

    Assumptions:
    - letter tolerance: 0.1 m, standing within 0.15 m (choice; shape: 0.05 m)
    - zigzag done: corners in order within 0.12 m, the last within 0.05 m (reach)
    - to the first corner: path round the boulder, 0.25 m clearance (choice)
    - speeds: 1 m/s (max) to the letters, 0.7 m/s for the writer throughout (text)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [1, 8, 10, 12, 14], "description": "form the letter L with its bottom-left corner at (5, 8)"}, {"id": 2, "robots": [0, 2, 3, 9, 15], "description": "form the letter T with its bottom-left corner at (11, 8)"}, {"id": 3, "robots": [4, 5, 6, 11, 13], "description": "form the letter V with its bottom-left corner at (17, 8)"}, {"id": 4, "robots": [7], "description": "underline the word with a zigzag from x = 17 to x = 7 along y = 6.5"}], "dependencies": [{"task": 4, "after": [1, 2, 3]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "spell L T V, then underline it",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "form the three letters",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robots 1, 8, 10, 12, 14 form the letter L",
         "action_type": "visit_points",
         "robot_ids": [
          1,
          8,
          10,
          12,
          14
         ],
         "points": [
          [
           5.0,
           8.0
          ],
          [
           5.0,
           9.0
          ],
          [
           5.0,
           10.0
          ],
          [
           6.0,
           8.0
          ],
          [
           7.0,
           8.0
          ]
         ],
         "finish_condition": "each point of the L has one of its robots within 0.1 m",
         "hints": "letter points built by hand; min_conflict allocation; PathPlanner paths"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robots 0, 2, 3, 9, 15 form the letter T",
         "action_type": "visit_points",
         "robot_ids": [
          0,
          2,
          3,
          9,
          15
         ],
         "points": [
          [
           11.0,
           10.0
          ],
          [
           12.0,
           10.0
          ],
          [
           13.0,
           10.0
          ],
          [
           12.0,
           9.0
          ],
          [
           12.0,
           8.0
          ]
         ],
         "finish_condition": "each point of the T has one of its robots within 0.1 m",
         "hints": "letter points built by hand; min_conflict allocation; PathPlanner paths"
        },
        {
         "idx": 4,
         "node_type": "Action",
         "task_name": "robots 4, 5, 6, 11, 13 form the letter V",
         "action_type": "visit_points",
         "robot_ids": [
          4,
          5,
          6,
          11,
          13
         ],
         "points": [
          [
           17.0,
           10.0
          ],
          [
           17.5,
           9.0
          ],
          [
           18.0,
           8.0
          ],
          [
           18.5,
           9.0
          ],
          [
           19.0,
           10.0
          ]
         ],
         "finish_condition": "each point of the V has one of its robots within 0.1 m",
         "hints": "letter points built by hand; min_conflict allocation; PathPlanner paths"
        }
       ]
      },
      {
       "idx": 5,
       "node_type": "Action",
       "task_name": "robot 7 draws a zigzag under the letters",
       "action_type": "visit_points",
       "robot_ids": [
        7
       ],
       "points": [
        [
         17.0,
         6.9
        ],
        [
         7.0,
         6.9
        ]
       ],
       "constraints": "corners every 0.5 m in x, alternately 0.4 m above and below y = 6.5; at most 0.7 m/s; around obstacle 0",
       "finish_condition": "robot 7 passed the 21 corners in order and stopped at (7, 6.9)",
       "hints": "zigzag corners built from points; PathPlanner path to the first corner"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 1, 8, 10, 12, 14 drive to the five points of the letter L (crossing-free allocation)."""
        ids = [1, 8, 10, 12, 14]
        points = [(5.0, 8.0), (5.0, 9.0), (5.0, 10.0), (6.0, 8.0), (7.0, 8.0)]
        if "paths" not in memory:
            starts = [state.robot(i).position for i in ids]
            order = lib.alloc.min_conflict(starts, points)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(s, points[k])] for s, k in zip(starts, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Each point of the letter L has one of robots 1, 8, 10, 12, 14 within 0.1 m."""
        ids = [1, 8, 10, 12, 14]
        points = [(5.0, 8.0), (5.0, 9.0), (5.0, 10.0), (6.0, 8.0), (7.0, 8.0)]
        for px, py in points:
            near = [math.hypot(state.robot(i).position[0] - px, state.robot(i).position[1] - py) for i in ids]
            if min(near) > 0.1:
                return False
        return True
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robots 0, 2, 3, 9, 15 drive to the five points of the letter T (crossing-free allocation)."""
        ids = [0, 2, 3, 9, 15]
        points = [(11.0, 10.0), (12.0, 10.0), (13.0, 10.0), (12.0, 9.0), (12.0, 8.0)]
        if "paths" not in memory:
            starts = [state.robot(i).position for i in ids]
            order = lib.alloc.min_conflict(starts, points)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(s, points[k])] for s, k in zip(starts, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Each point of the letter T has one of robots 0, 2, 3, 9, 15 within 0.1 m."""
        ids = [0, 2, 3, 9, 15]
        points = [(11.0, 10.0), (12.0, 10.0), (13.0, 10.0), (12.0, 9.0), (12.0, 8.0)]
        for px, py in points:
            near = [math.hypot(state.robot(i).position[0] - px, state.robot(i).position[1] - py) for i in ids]
            if min(near) > 0.1:
                return False
        return True
    ```

    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """Robots 4, 5, 6, 11, 13 drive to the five points of the letter V (crossing-free allocation)."""
        ids = [4, 5, 6, 11, 13]
        points = [(17.0, 10.0), (17.5, 9.0), (18.0, 8.0), (18.5, 9.0), (19.0, 10.0)]
        if "paths" not in memory:
            starts = [state.robot(i).position for i in ids]
            order = lib.alloc.min_conflict(starts, points)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(s, points[k])] for s, k in zip(starts, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Each point of the letter V has one of robots 4, 5, 6, 11, 13 within 0.1 m."""
        ids = [4, 5, 6, 11, 13]
        points = [(17.0, 10.0), (17.5, 9.0), (18.0, 8.0), (18.5, 9.0), (19.0, 10.0)]
        for px, py in points:
            near = [math.hypot(state.robot(i).position[0] - px, state.robot(i).position[1] - py) for i in ids]
            if min(near) > 0.1:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Robot 7 passed the zigzag's 21 corners in order, and the 15 letter points are still held."""
        corners = [(17.0 - 0.5 * k, 6.9 if k % 2 == 0 else 6.1) for k in range(21)]
        reached = memory.get("reached", 0)
        x, y = state.robot(7).position
        if reached < len(corners):
            tol = 0.05 if reached == len(corners) - 1 else 0.12
            if math.hypot(x - corners[reached][0], y - corners[reached][1]) < tol:
                reached += 1
        memory["reached"] = reached
        letters = [
            (5, 8), (5, 9), (5, 10), (6, 8), (7, 8),  # L
            (11, 10), (12, 10), (13, 10), (12, 9), (12, 8),  # T
            (17, 10), (17.5, 9), (18, 8), (18.5, 9), (19, 10),  # V
        ]
        held = all(
            min(math.hypot(r.position[0] - px, r.position[1] - py) for r in state.robots) <= 0.15
            for px, py in letters
        )
        return reached == len(corners) and held
    ```
- stage: code
  text: |
    ```python
    # node 5 execute
    def execute(state, lib, memory):
        """Robot 7: around the boulder to the first corner, then the zigzag westwards at 0.7 m/s."""
        corners = [(17.0 - 0.5 * k, 6.9 if k % 2 == 0 else 6.1) for k in range(21)]
        if "approach" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["approach"] = [[w.x, w.y] for w in planner.path(state.robot(7).position, corners[0])]
        return {7: lib.commands.follow_path(memory["approach"] + corners[1:], speed=0.7)}
    ```

    ```python
    # node 5 finished
    def finished(state, memory):
        """Robot 7 passed the 21 zigzag corners in order (within 0.12 m) and is at the last one."""
        corners = [(17.0 - 0.5 * k, 6.9 if k % 2 == 0 else 6.1) for k in range(21)]
        reached = memory.get("reached", 0)
        x, y = state.robot(7).position
        if reached < len(corners):
            tol = 0.05 if reached == len(corners) - 1 else 0.12
            if math.hypot(x - corners[reached][0], y - corners[reached][1]) < tol:
                reached += 1
        memory["reached"] = reached
        return reached == len(corners)
    ```
- stage: ready
  text: |
    {"ready": [2, 3, 4]}
- stage: status
  text: |
    {"statuses": {"4": "Success"}}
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
    {"ready": [5]}
- stage: status
  text: |
    {"statuses": {"5": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
