# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2, 3 (the four in region 2, the guard house) wait there, holding their positions;
        this task has no finish of its own (it ends by its trigger).
    [2] Robots 4-9 stand evenly around region 3 (the tower, centre (4.5, 4.5), radius 1 m): six points
        on a circle of radius 2.0 m, crossing-free allocation, until every robot is within 0.1 m of its
        point.

    Dependencies:
    none ([1] and [2] start at once)

    Triggers:
    - while [1] runs: if object 0 (the intruder) is inside region 1 (the courtyard) then stop [1] and
      start
      [3] Robots 0-3 escort object 0: four goals 0.7 m around it, the first behind it, until all four
          have stayed within 1.2 m of it for 15 s without a break (the clock starts when all four are
          first within 1.2 m).

    Mission finish condition:
    - the escort is over (after the intruder entered region 1, robots 0-3 stayed within 1.2 m of it for
      15 s in a row) and robots 4-9 stand on the circle of radius 2.0 m around (4.5, 4.5) (+-0.1 m, no
      angular gap above 80 degrees).

    Assumptions:
    - wait in region 2 at the starts until object 0's centre is in region 1 (choice)
    - escort: 4 goals 0.7 m round the intruder, first behind (choice; follow: 0.5 m)
    - 15 s: unbroken from all four within 1.2 m; a break restarts (text)
    - tower ring: 6 points, r 2.0 m, first due east (text; surround)
    - ring tolerance: 0.1 m each; finish: r +-0.1 m, gaps < 80 deg (choice)
    - speeds: 1 m/s (max) escorting, 0.8 m/s to the ring (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3], "description": "wait in region 2"}, {"id": 2, "robots": [4, 5, 6, 7, 8, 9], "description": "ring of radius 2 m around region 3"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Parallel",
     "task_name": "guard the courtyard and ring the tower",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-3 wait in the guard house",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3
       ],
       "object_ids": [
        0
       ],
       "region_ids": [
        2,
        1
       ],
       "trigger_condition": "object 0 inside region 1 (the courtyard)",
       "finish_condition": "none: ends only by its trigger",
       "hints": "hold"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 4-9 ring the tower",
       "action_type": "visit_points",
       "robot_ids": [
        4,
        5,
        6,
        7,
        8,
        9
       ],
       "region_ids": [
        3
       ],
       "finish_condition": "every robot within 0.1 m of its point on the circle of radius 2.0 m",
       "hints": "surround_region(region 3, n=6, standoff=1.0), min_conflict"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Robots 0-3 hold their positions in the guard house."""
        return {rid: lib.commands.hold() for rid in (0, 1, 2, 3)}
    ```

    ```python
    # node 1 trigger
    def trigger(state, memory):
        """The intruder is inside the courtyard."""
        return state.region(1).contains(state.object(0).position)
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Waiting has no finish of its own: only the trigger ends it."""
        return False
    ```

    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 4-9 take six evenly spaced points 1 m outside the tower."""
        ids = [4, 5, 6, 7, 8, 9]
        if "spots" not in memory:
            spots = lib.goals.surround_region(state.region(3), n=6, standoff=1.0)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            memory["spots"] = [list(spots[k]) for k in order]
        return {rid: lib.commands.go_to(spot, speed=0.8) for rid, spot in zip(ids, memory["spots"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every one of the six points 2.0 m from the tower's centre has one of robots 4-9 within 0.1 m."""
        cx, cy = state.region(3).centroid
        spots = [(cx + 2.0 * math.cos(k * math.pi / 3), cy + 2.0 * math.sin(k * math.pi / 3)) for k in range(6)]
        robots = [state.robot(i).position for i in (4, 5, 6, 7, 8, 9)]
        return all(min(math.hypot(x - sx, y - sy) for x, y in robots) <= 0.1 for sx, sy in spots)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The escort is over (robots 0-3 within 1.2 m of the intruder for 15 s in a row after it entered
        the courtyard) and robots 4-9 stand evenly 2.0 m from the tower's centre."""
        ix, iy = state.object(0).position
        if state.region(1).contains((ix, iy)):
            memory["entered"] = True
        if memory.get("entered"):
            close = all(math.hypot(state.robot(i).position[0] - ix, state.robot(i).position[1] - iy) <= 1.2
                        for i in (0, 1, 2, 3))
            if not close:
                memory["since"] = None
            elif memory.get("since") is None:
                memory["since"] = state.time
        since = memory.get("since")
        if since is None or state.time - since < 15.0:
            return False
        cx, cy = state.region(3).centroid
        angles = []
        for i in (4, 5, 6, 7, 8, 9):
            x, y = state.robot(i).position
            if abs(math.hypot(x - cx, y - cy) - 2.0) > 0.1:
                return False
            angles.append(math.atan2(y - cy, x - cx))
        angles = sorted(angles)
        gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
        return max(gaps) < math.radians(80)
    ```
- stage: replan
  text: |
    {"tasks": [{"id": 3, "robots": [0, 1, 2, 3], "description": "escort object 0 within 1.2 m for 15 s"}, {"id": 2, "robots": [4, 5, 6, 7, 8, 9], "description": "ring of radius 2 m around region 3"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Parallel",
     "task_name": "escort the intruder and ring the tower",
     "children": [
      {
       "idx": 3,
       "node_type": "Action",
       "task_name": "robots 0-3 escort the intruder for 15 s",
       "action_type": "follow_targets",
       "robot_ids": [
        0,
        1,
        2,
        3
       ],
       "object_ids": [
        0
       ],
       "constraints": "each within 1.2 m of object 0",
       "finish_condition": "all four within 1.2 m of object 0 for 15 s in a row",
       "hints": "follow_targets(robots_per_target=4, standoff=0.7, target_velocities), min_conflict"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 4-9 ring the tower",
       "action_type": "visit_points",
       "robot_ids": [
        4,
        5,
        6,
        7,
        8,
        9
       ],
       "region_ids": [
        3
       ],
       "finish_condition": "every robot within 0.1 m of its point on the circle of radius 2.0 m",
       "hints": "surround_region(region 3, n=6, standoff=1.0), min_conflict",
       "status": "Success"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robots 0-3 keep to four points 0.7 m around the intruder, the first right behind it."""
        ids = [0, 1, 2, 3]
        target = state.object(0)
        goals = lib.goals.follow_targets([target.position], robots_per_target=4, standoff=0.7,
                                         target_velocities=[target.velocity])
        if "order" not in memory:
            memory["order"] = lib.alloc.min_conflict([state.robot(i).position for i in ids], goals)
        return {rid: lib.commands.go_to(goals[k]) for rid, k in zip(ids, memory["order"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """All four escorts have stayed within 1.2 m of the intruder for 15 s in a row."""
        ix, iy = state.object(0).position
        close = all(math.hypot(state.robot(i).position[0] - ix, state.robot(i).position[1] - iy) <= 1.2
                    for i in (0, 1, 2, 3))
        if not close:
            memory["since"] = None
            return False
        if memory.get("since") is None:
            memory["since"] = state.time
        return state.time - memory["since"] >= 15.0
    ```
- stage: ready
  text: |
    {"ready": [1, 2]}
- stage: status
  text: |
    {"statuses": {"2": "Success"}}
- stage: ready
  text: |
    {"ready": [1]}
- stage: ready
  text: |
    {"ready": [3]}
- stage: status
  text: |
    {"statuses": {"3": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
