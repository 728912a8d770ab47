# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-7 form a guard of honour centred on (11, 5): a south row at y = 3 and a north row at
        y = 7, each at x = 8, 10, 12, 14, crossing-free allocation, and hold it, until every one of the
        eight points has a robot within 0.1 m and object 0 (the VIP) has walked past the last pair
        (its x > 14.5).
    [2] Robots 8, 9, 10, 11 (the four in region 0, the entrance) escort object 0 (the VIP, walking from
        (3, 5) to (21.5, 5) at 0.6 m/s): four goals 0.7 m around it, the first behind it; this task has
        no finish of its own (it runs until the mission ends).
    [3] Robots 0-7 close ranks behind the VIP: a line across the hall at x = 13, y = 1.5, 2.5, ..., 8.5
        (1 m apart, centred on y = 5), crossing-free allocation, until every point of the line has a
        robot within 0.1 m.

    Dependencies:
    ([1]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - object 0 (the VIP) is inside region 3 (the exit), whatever the state of [2] and [3].

    Assumptions:
    - guard and line tolerance: 0.1 m at each point (choice; line up: 0.05 m)
    - walked past: the VIP's x above 14.5, 0.5 m past the last pair (choice)
    - escorts: robots 8-11, the four in region 0 (the entrance)
    - escort: 4 goals 0.7 m round the VIP, first behind; no finish (choice)
    - speeds: 0.9 m/s to guard, 0.8 m/s to line, 1 m/s (max) escorting (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5, 6, 7], "description": "guard of honour: rows at y = 3 and y = 7, held until the VIP is past"}, {"id": 2, "robots": [8, 9, 10, 11], "description": "escort object 0 until the mission ends"}, {"id": 3, "robots": [0, 1, 2, 3, 4, 5, 6, 7], "description": "close ranks: a line at x = 13, y = 1.5..8.5"}], "dependencies": [{"task": 3, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Parallel",
     "task_name": "welcome the VIP",
     "children": [
      {
       "idx": 1,
       "node_type": "Sequence",
       "task_name": "guard of honour, then close ranks",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robots 0-7 form and hold the guard of honour",
         "action_type": "visit_points",
         "robot_ids": [
          0,
          1,
          2,
          3,
          4,
          5,
          6,
          7
         ],
         "object_ids": [
          0
         ],
         "points": [
          [
           8.0,
           3.0
          ],
          [
           10.0,
           3.0
          ],
          [
           12.0,
           3.0
          ],
          [
           14.0,
           3.0
          ],
          [
           8.0,
           7.0
          ],
          [
           10.0,
           7.0
          ],
          [
           12.0,
           7.0
          ],
          [
           14.0,
           7.0
          ]
         ],
         "finish_condition": "every one of the eight points has a robot within 0.1 m and object 0 has x > 14.5",
         "hints": "min_conflict allocation; hold the points until the VIP is past"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robots 0-7 close ranks behind the VIP",
         "action_type": "visit_points",
         "robot_ids": [
          0,
          1,
          2,
          3,
          4,
          5,
          6,
          7
         ],
         "points": [
          [
           13.0,
           1.5
          ],
          [
           13.0,
           2.5
          ],
          [
           13.0,
           3.5
          ],
          [
           13.0,
           4.5
          ],
          [
           13.0,
           5.5
          ],
          [
           13.0,
           6.5
          ],
          [
           13.0,
           7.5
          ],
          [
           13.0,
           8.5
          ]
         ],
         "finish_condition": "every point of the line at x = 13 has a robot within 0.1 m",
         "hints": "min_conflict allocation"
        }
       ]
      },
      {
       "idx": 4,
       "node_type": "Action",
       "task_name": "robots 8-11 escort the VIP",
       "action_type": "follow_targets",
       "robot_ids": [
        8,
        9,
        10,
        11
       ],
       "object_ids": [
        0
       ],
       "constraints": "stay close around the VIP",
       "finish_condition": "none: runs until the mission ends (the VIP inside region 3)",
       "hints": "follow_targets(robots_per_target=4, standoff=0.7, target_velocities)"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 0-7 take and hold the eight points of the two rows (y = 3 and y = 7, x = 8..14 every 2 m)."""
        ids = [0, 1, 2, 3, 4, 5, 6, 7]
        if "slots" not in memory:
            points = [(x, y) for y in (3.0, 7.0) for x in (8.0, 10.0, 12.0, 14.0)]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], points)
            memory["slots"] = [list(points[k]) for k in order]
        return {rid: lib.commands.go_to(slot, speed=0.9) for rid, slot in zip(ids, memory["slots"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """The guard of honour stands and the VIP has walked past its last pair (x > 14.5)."""
        points = [(x, y) for y in (3.0, 7.0) for x in (8.0, 10.0, 12.0, 14.0)]
        robots = [state.robot(i).position for i in range(8)]
        formed = all(min(math.hypot(x - px, y - py) for x, y in robots) <= 0.1 for px, py in points)
        return formed and state.object(0).position[0] > 14.5
    ```

    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """Robots 8-11 keep to four points 0.7 m around the VIP, the first right behind it."""
        ids = [8, 9, 10, 11]
        vip = state.object(0)
        goals = lib.goals.follow_targets([vip.position], robots_per_target=4, standoff=0.7,
                                         target_velocities=[vip.velocity])
        if "order" not in memory:
            memory["order"] = lib.alloc.min_conflict([state.robot(i).position for i in ids], goals)
        return {rid: lib.commands.go_to(goals[k]) for rid, k in zip(ids, memory["order"])}
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """The escort has no finish of its own: it runs until the mission ends."""
        return False
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The VIP (object 0) has reached the exit (region 3)."""
        return state.region(3).contains(state.object(0).position)
    ```
- stage: code
  text: |
    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robots 0-7 close ranks in a line across the hall at x = 13, 1 m apart, centred on y = 5."""
        ids = [0, 1, 2, 3, 4, 5, 6, 7]
        if "slots" not in memory:
            line = lib.goals.line_formation((13.0, 5.0), n=8, spacing=1.0, angle=math.pi / 2)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], line)
            memory["slots"] = [list(line[k]) for k in order]
        return {rid: lib.commands.go_to(slot, speed=0.8) for rid, slot in zip(ids, memory["slots"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Every point of the line at x = 13 (y = 1.5 .. 8.5) has one of robots 0-7 within 0.1 m."""
        line = [(13.0, 1.5 + k) for k in range(8)]
        robots = [state.robot(i).position for i in range(8)]
        return all(min(math.hypot(x - px, y - py) for x, y in robots) <= 0.1 for px, py in line)
    ```
- stage: ready
  text: |
    {"ready": [2, 4]}
- stage: status
  text: |
    {"statuses": {"2": "Success"}}
- stage: ready
  text: |
    {"ready": [3, 4]}
- stage: status
  text: |
    {"statuses": {"3": "Success", "1": "Success"}}
- stage: ready
  text: |
    {"ready": [4]}
