# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-9 form a five-pointed star centred at (7, 7.5): tips 2.2 m from the centre at 90, 162,
        234, 306 and 18 degrees, inner corners 0.9 m from the centre at 126, 198, 270, 342 and 54
        degrees; crossing-free allocation, paths around obstacle 0 (the low wall), until every corner
        has a robot within 0.1 m.
    [2] Robots 0-9 hold still on their star corners for 5 s, until 5 s have passed since [2] started.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - the star has been complete (every corner with a robot within 0.1 m) for 5 s without a break.

    Assumptions:
    - star: corners within 0.1 m, held unbroken 5 s after [1] (choice; hold)
    - allocation: crossing-free (min_conflict), 0.8 m/s (choice)
    - clearance round the low wall (obstacle 0): 0.25 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9], "description": "form a five-pointed star centred at (7, 7.5)"}, {"id": 2, "robots": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9], "description": "hold the star still for 5 s"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "form a star, then hold it for five seconds",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-9 form the five-pointed star",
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
        9
       ],
       "points": [
        [
         7.0,
         9.7
        ],
        [
         6.471,
         8.228
        ],
        [
         4.908,
         8.18
        ],
        [
         6.144,
         7.222
        ],
        [
         5.707,
         5.72
        ],
        [
         7.0,
         6.6
        ],
        [
         8.293,
         5.72
        ],
        [
         7.856,
         7.222
        ],
        [
         9.092,
         8.18
        ],
        [
         7.529,
         8.228
        ]
       ],
       "constraints": "go around obstacle 0 (the low wall)",
       "finish_condition": "every star corner has a robot within 0.1 m",
       "hints": "star corners built from points: tips at 2.2 m, inner corners at 0.9 m, alternating every 36 degrees from north; min_conflict allocation, PathPlanner paths"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-9 hold the star for 5 s",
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
        9
       ],
       "points": [
        [
         7.0,
         9.7
        ],
        [
         6.471,
         8.228
        ],
        [
         4.908,
         8.18
        ],
        [
         6.144,
         7.222
        ],
        [
         5.707,
         5.72
        ],
        [
         7.0,
         6.6
        ],
        [
         8.293,
         5.72
        ],
        [
         7.856,
         7.222
        ],
        [
         9.092,
         8.18
        ],
        [
         7.529,
         8.228
        ]
       ],
       "constraints": "stand still",
       "finish_condition": "5 s have passed since the hold began",
       "hints": "hold() every robot; time kept in memory"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The ten robots drive around the wall to the corners of the star (crossing-free allocation)."""
        ids = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
        if "paths" not in memory:
            corners = []
            for k in range(10):
                a = math.radians(90 + 36 * k)
                r = 2.2 if k % 2 == 0 else 0.9
                corners.append((7.0 + r * math.cos(a), 7.5 + r * math.sin(a)))
            starts = [state.robot(i).position for i in ids]
            order = lib.alloc.min_conflict(starts, corners)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(start, corners[k])] for start, k in zip(starts, order)
            ]
        return {rid: lib.commands.follow_path(path, speed=0.8) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every corner of the star has a robot within 0.1 m."""
        corners = []
        for k in range(10):
            a = math.radians(90 + 36 * k)
            r = 2.2 if k % 2 == 0 else 0.9
            corners.append((7.0 + r * math.cos(a), 7.5 + r * math.sin(a)))
        return all(
            min(math.hypot(r.position[0] - x, r.position[1] - y) for r in state.robots) <= 0.1
            for x, y in corners
        )
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The star has been complete, every corner with a robot within 0.1 m, for 5 s in a row."""
        corners = []
        for k in range(10):
            a = math.radians(90 + 36 * k)
            r = 2.2 if k % 2 == 0 else 0.9
            corners.append((7.0 + r * math.cos(a), 7.5 + r * math.sin(a)))
        complete = all(
            min(math.hypot(r.position[0] - x, r.position[1] - y) for r in state.robots) <= 0.1
            for x, y in corners
        )
        if not complete:
            memory.pop("since", None)
            return False
        since = memory.setdefault("since", state.time)
        return state.time - since >= 5.0
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Everyone stands still on their star corner."""
        return {rid: lib.commands.hold() for rid in range(10)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Five seconds have passed since the hold began."""
        start = memory.setdefault("start", state.time)
        return state.time - start >= 5.0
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
