# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robot 0 flies two figure-eights around obstacles 0 (west pillar, centre (2.5, 4)) and 1 (east
        pillar, centre (4.5, 4)): from the midpoint (3.5, 4), a circle of radius 1 m counter-clockwise
        round (2.5, 4), then a circle of radius 1 m clockwise round (4.5, 4), back to (3.5, 4); the
        eight twice, built from points, at most 0.8 m/s, until it has passed the eight's checkpoints in
        order and is back at (3.5, 4).
    [2] Robot 1 patrols the boundary of region 0 (the yard, corners (7, 3), (9, 3), (9, 5), (7, 5))
        clockwise from its south-west corner (7, 3): (7, 5), (9, 5), (9, 3), (7, 3), three laps, at most
        0.6 m/s, until it has passed the twelve corners in order (within 0.12 m).

    Dependencies:
    none ([1] and [2] start at once)

    Triggers:
    - none

    Mission finish condition:
    - [1] and [2] are finished: robot 0 completed two eights and robot 1 three laps of the yard.

    Assumptions:
    - eight done: every 6th of 24 points a loop in order within 0.12 m (choice)
    - robot 0 goes straight to (3.5, 4) first and ends there (text: midpoint)
    - yard: its boundary, corner to corner (text: edge)
    - yard done: 12 corners of 3 laps in order within 0.12 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0], "description": "two figure-eights around the pillars"}, {"id": 2, "robots": [1], "description": "three clockwise laps of the yard edge"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Parallel",
     "task_name": "figure-eight and square patrols",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robot 0 flies two figure-eights around the pillars",
       "action_type": "visit_points",
       "robot_ids": [
        0
       ],
       "points": [
        [
         3.5,
         4.0
        ],
        [
         2.5,
         4.0
        ],
        [
         4.5,
         4.0
        ]
       ],
       "constraints": "1 m loops: counter-clockwise round the west pillar, clockwise round the east pillar; at most 0.8 m/s",
       "finish_condition": "robot 0 passed the checkpoints of two eights in order, back at (3.5, 4)",
       "hints": "build the eight from two tangent circles of points"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robot 1 walks the yard's edge clockwise, three laps",
       "action_type": "visit_points",
       "robot_ids": [
        1
       ],
       "region_ids": [
        0
       ],
       "constraints": "clockwise from the south-west corner; at most 0.6 m/s",
       "finish_condition": "robot 1 passed the yard's corners in order three times",
       "hints": "corners from the region's bounds"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Robot 0: to the midpoint between the pillars, then two eights (1 m loops) at 0.8 m/s."""
        points = []
        for lap in range(4):  # west loop, east loop, west loop, east loop
            for k in range(24):
                a = 2 * math.pi * k / 24
                if lap % 2 == 0:
                    points.append((2.5 + math.cos(a), 4.0 + math.sin(a)))
                else:
                    points.append((4.5 + math.cos(math.pi - a), 4.0 + math.sin(math.pi - a)))
        points.append((3.5, 4.0))
        return {0: lib.commands.follow_path([(3.5, 4.0)] + points, speed=0.8)}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Robot 0 passed every 6th point of the two eights in order and is back at the midpoint."""
        points = []
        for lap in range(4):  # west loop, east loop, west loop, east loop
            for k in range(24):
                a = 2 * math.pi * k / 24
                if lap % 2 == 0:
                    points.append((2.5 + math.cos(a), 4.0 + math.sin(a)))
                else:
                    points.append((4.5 + math.cos(math.pi - a), 4.0 + math.sin(math.pi - a)))
        points.append((3.5, 4.0))
        eight = points[::6] + [points[-1]]
        reached = memory.get("reached", 0)
        x, y = state.robot(0).position
        if reached < len(eight) and math.hypot(x - eight[reached][0], y - eight[reached][1]) < 0.12:
            reached += 1
        memory["reached"] = reached
        return reached == len(eight)
    ```

    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robot 1: to the yard's south-west corner, then three clockwise laps of its edge at 0.6 m/s."""
        xmin, ymin, xmax, ymax = state.region(0).bounds
        lap = [(xmin, ymax), (xmax, ymax), (xmax, ymin), (xmin, ymin)]
        return {1: lib.commands.follow_path([(xmin, ymin)] + lap * 3, speed=0.6)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Robot 1 passed the yard's corners in clockwise order, three laps (within 0.12 m)."""
        xmin, ymin, xmax, ymax = state.region(0).bounds
        lap = [(xmin, ymax), (xmax, ymax), (xmax, ymin), (xmin, ymin)]
        corners = lap * 3
        reached = memory.get("reached", 0)
        x, y = state.robot(1).position
        if reached < len(corners) and math.hypot(x - corners[reached][0], y - corners[reached][1]) < 0.12:
            reached += 1
        memory["reached"] = reached
        return reached == len(corners)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Robot 0 passed the checkpoints of two eights in order; robot 1 the yard's corners three times."""
        points = []
        for lap in range(4):  # west loop, east loop, west loop, east loop
            for k in range(24):
                a = 2 * math.pi * k / 24
                if lap % 2 == 0:
                    points.append((2.5 + math.cos(a), 4.0 + math.sin(a)))
                else:
                    points.append((4.5 + math.cos(math.pi - a), 4.0 + math.sin(math.pi - a)))
        points.append((3.5, 4.0))
        eight = points[::6] + [points[-1]]
        xmin, ymin, xmax, ymax = state.region(0).bounds
        lap = [(xmin, ymax), (xmax, ymax), (xmax, ymin), (xmin, ymin)]
        corners = lap * 3
        reached = memory.get("eight", 0)
        x, y = state.robot(0).position
        if reached < len(eight) and math.hypot(x - eight[reached][0], y - eight[reached][1]) < 0.12:
            reached += 1
        memory["eight"] = reached
        reached = memory.get("square", 0)
        x, y = state.robot(1).position
        if reached < len(corners) and math.hypot(x - corners[reached][0], y - corners[reached][1]) < 0.12:
            reached += 1
        memory["square"] = reached
        return memory["eight"] == len(eight) and memory["square"] == len(corners)
    ```
- stage: ready
  text: |
    {"ready": [1, 2]}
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
