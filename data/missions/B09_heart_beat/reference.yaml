# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-11 form a heart: the points (8 + 0.15 * 16 sin^3 t, 8 + 0.15 * (13 cos t - 5 cos 2t -
        2 cos 3t - cos 4t)) for t = 0, 30, ..., 330 degrees, crossing-free allocation, collision-free
        paths that keep out of region 0 (the flowerbed, forbidden), until every point has a robot
        within 0.05 m.
    [2] Robots 0-11 beat the heart twice: each robot moves straight between its heart point at scale
        1.0 and the same point at scale 1.25 about (8, 8), in the order 1.25, 1.0, 1.25, 1.0, all
        together (the next move starts when every robot is within 0.05 m of its current target), at
        most 0.4 m/s, until the heart has been seen complete at 1.25, 1.0, 1.25 and 1.0 in that order.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: after the heart formed, it was complete at scale 1.25, 1.0, 1.25 and again 1.0.

    Assumptions:
    - heart tolerance: 0.05 m at each point (shape)
    - beats: next move once all within 0.05 m of targets (choice)
    - beat done: within 0.08 m at 1.25, 1.0, 1.25, 1.0 in order (choice)
    - forming speed 0.9 m/s; 0.25 m from the flowerbed (region 0) (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11], "description": "form the heart curve (0.15 m units, origin (8, 8)), one robot every 30 degrees of t"}, {"id": 2, "robots": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11], "description": "beat twice: scale 1.25 and back, twice, at most 0.4 m/s"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "draw a heart, then make it beat twice",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-11 form the heart",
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
       "points": [
        [
         8.0,
         8.75
        ],
        [
         8.3,
         9.389
        ],
        [
         9.559,
         9.725
        ],
        [
         10.4,
         8.6
        ],
        [
         9.559,
         7.175
        ],
        [
         8.3,
         6.011
        ],
        [
         8.0,
         5.45
        ],
        [
         7.7,
         6.011
        ],
        [
         6.441,
         7.175
        ],
        [
         5.6,
         8.6
        ],
        [
         6.441,
         9.725
        ],
        [
         7.7,
         9.389
        ]
       ],
       "region_ids": [
        0
       ],
       "constraints": "keep out of region 0 (the flowerbed)",
       "finish_condition": "every heart point has a robot within 0.05 m",
       "hints": "heart points from the parametric curve; min_conflict allocation; PathPlanner paths"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "the heart beats twice (scale 1.25 and back, twice)",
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
       "points": [
        [
         8.0,
         8.75
        ],
        [
         8.3,
         9.389
        ],
        [
         9.559,
         9.725
        ],
        [
         10.4,
         8.6
        ],
        [
         9.559,
         7.175
        ],
        [
         8.3,
         6.011
        ],
        [
         8.0,
         5.45
        ],
        [
         7.7,
         6.011
        ],
        [
         6.441,
         7.175
        ],
        [
         5.6,
         8.6
        ],
        [
         6.441,
         9.725
        ],
        [
         7.7,
         9.389
        ]
       ],
       "constraints": "straight radial moves about (8, 8); at most 0.4 m/s",
       "finish_condition": "heart seen complete at scale 1.25, 1.0, 1.25, 1.0 in order",
       "hints": "phase index in memory"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The twelve robots drive around the flowerbed to the twelve points of the heart."""
        ids = list(range(12))
        if "paths" not in memory:
            points = []
            for k in range(12):
                t = math.radians(30 * k)
                x = 16 * math.sin(t) ** 3
                y = 13 * math.cos(t) - 5 * math.cos(2 * t) - 2 * math.cos(3 * t) - math.cos(4 * t)
                points.append((8.0 + 0.15 * x, 8.0 + 0.15 * y))
            starts = [state.robot(i).position for i in ids]
            order = lib.alloc.min_conflict(starts, points)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(s, points[k])] for s, k in zip(starts, order)
            ]
        return {rid: lib.commands.follow_path(path, speed=0.9) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every point of the heart has a robot within 0.05 m."""
        def heart(scale):
            points = []
            for k in range(12):
                t = math.radians(30 * k)
                x = 16 * math.sin(t) ** 3
                y = 13 * math.cos(t) - 5 * math.cos(2 * t) - 2 * math.cos(3 * t) - math.cos(4 * t)
                points.append((8.0 + 0.15 * scale * x, 8.0 + 0.15 * scale * y))
            return points

        def complete(points, tol):
            return all(
                min(math.hypot(r.position[0] - px, r.position[1] - py) for r in state.robots) <= tol
                for px, py in points
            )

        return complete(heart(1.0), 0.05)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """After the heart formed, it was complete at scale 1.25, 1.0, 1.25 and 1.0 in that order."""
        def heart(scale):
            points = []
            for k in range(12):
                t = math.radians(30 * k)
                x = 16 * math.sin(t) ** 3
                y = 13 * math.cos(t) - 5 * math.cos(2 * t) - 2 * math.cos(3 * t) - math.cos(4 * t)
                points.append((8.0 + 0.15 * scale * x, 8.0 + 0.15 * scale * y))
            return points

        def complete(points, tol):
            return all(
                min(math.hypot(r.position[0] - px, r.position[1] - py) for r in state.robots) <= tol
                for px, py in points
            )

        if not memory.get("formed"):
            memory["formed"] = complete(heart(1.0), 0.05)
            return False
        seen = memory.get("seen", 0)
        scales = [1.25, 1.0, 1.25, 1.0]
        if seen < len(scales) and complete(heart(scales[seen]), 0.08):
            seen += 1
        memory["seen"] = seen
        return seen == len(scales)
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """All robots move together between scale 1.0 and 1.25 of their heart point: 1.25, 1, 1.25, 1."""
        ids = list(range(12))
        def heart(scale):
            points = []
            for k in range(12):
                t = math.radians(30 * k)
                x = 16 * math.sin(t) ** 3
                y = 13 * math.cos(t) - 5 * math.cos(2 * t) - 2 * math.cos(3 * t) - math.cos(4 * t)
                points.append((8.0 + 0.15 * scale * x, 8.0 + 0.15 * scale * y))
            return points

        if "slot" not in memory:
            memory["slot"] = lib.alloc.min_conflict([state.robot(i).position for i in ids], heart(1.0))
            memory["phase"] = 0
        scales = [1.25, 1.0, 1.25, 1.0]
        phase = memory["phase"]
        targets = heart(scales[min(phase, 3)])
        goals = [targets[k] for k in memory["slot"]]
        arrived = all(
            math.hypot(state.robot(i).position[0] - g[0], state.robot(i).position[1] - g[1]) <= 0.05
            for i, g in zip(ids, goals)
        )
        if arrived and phase < 3:
            memory["phase"] = phase + 1
            targets = heart(scales[phase + 1])
            goals = [targets[k] for k in memory["slot"]]
        return {rid: lib.commands.go_to(g, speed=0.4) for rid, g in zip(ids, goals)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """The heart has been seen complete at scale 1.25, 1.0, 1.25 and 1.0, in that order."""
        def heart(scale):
            points = []
            for k in range(12):
                t = math.radians(30 * k)
                x = 16 * math.sin(t) ** 3
                y = 13 * math.cos(t) - 5 * math.cos(2 * t) - 2 * math.cos(3 * t) - math.cos(4 * t)
                points.append((8.0 + 0.15 * scale * x, 8.0 + 0.15 * scale * y))
            return points

        def complete(points, tol):
            return all(
                min(math.hypot(r.position[0] - px, r.position[1] - py) for r in state.robots) <= tol
                for px, py in points
            )

        seen = memory.get("seen", 0)
        scales = [1.25, 1.0, 1.25, 1.0]
        if seen < len(scales) and complete(heart(scales[seen]), 0.08):
            seen += 1
        memory["seen"] = seen
        return seen == len(scales)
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
