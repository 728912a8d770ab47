# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-5 advance east in a north-south line (x common, y = 2.0, 3.5, 5.0, 6.5, 8.0, 9.5 by
        increasing id, 1.5 m apart) whose x grows from 2 at 0.5 m/s up to 17, until every robot is within
        0.1 m of its slot at x = 17.
    [2] Robots 0-5 stand evenly on a circle of radius 1.2 m around the centre of region 2 (the beacon,
        (18, 6)), crossing-free allocation, paths around region 0 and obstacle 0, until every robot is
        within 0.1 m of its point.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - while [1] runs: if any robot is closer than 0.8 m to region 0 (the minefield, forbidden) then stop
      [1] and start
      [3] Robots 0-5 gather at region 1 (the rally point): six points 0.6 m apart around its centre
          (7, 2.5), crossing-free allocation, paths around region 0, until all six are inside region 1
          and stopped;
      and then [2] after [3].

    Mission finish condition:
    - [2] is finished: six robots evenly on the circle of radius 1.2 m around (18, 6) (+-0.1 m).

    Assumptions:
    - slots: robots 0-5 by id at y = 2.0, 3.5, ..., 9.5, x = 2 + 0.5 t to 17 (text)
    - line speed: up to 0.6 m/s towards the moving slot (to keep up)
    - line done: within 0.1 m of slots at x = 17 (choice; line up: 0.05 m)
    - near the minefield: centre < 0.8 m from its boundary (text; centre: choice)
    - rally: 6 points 0.6 m apart at (7, 2.5), stopped < 0.05 m/s inside (choice)
    - circle: 6 points 60 deg apart about region 2, first due east (shape)
    - circle tolerance: 0.1 m each; finish: r +-0.1 m, gaps < 80 deg (choice)
    - speeds: 0.8 m/s to rally, 0.9 m/s to circle (choice)
    - clearance round the minefield and obstacle 0: 0.3 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4, 5], "description": "advance east in a line to x = 17 at 0.5 m/s"}, {"id": 2, "robots": [0, 1, 2, 3, 4, 5], "description": "circle of radius 1.2 m around region 2"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "advance east in a line, then circle the beacon",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "advance east in a north-south line to x = 17",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "region_ids": [
        0
       ],
       "constraints": "0.5 m/s; keep out of the minefield (region 0)",
       "trigger_condition": "any robot closer than 0.8 m to region 0",
       "finish_condition": "every robot within 0.1 m of its slot at x = 17",
       "hints": "line_formation(((x, 5.75), n=6, spacing=1.5, angle=pi/2) by id, x = 2 + 0.5 t"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "circle of radius 1.2 m around the beacon",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "region_ids": [
        2,
        0
       ],
       "constraints": "keep out of the minefield (region 0)",
       "finish_condition": "every robot within 0.1 m of its point on the circle",
       "hints": "circle_formation(beacon centre, radius=1.2, n=6), min_conflict, planner paths"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The line of six (1.5 m apart, north-south, by id from the south) moves east at 0.5 m/s."""
        ids = [0, 1, 2, 3, 4, 5]
        if "t0" not in memory:
            memory["t0"] = state.time
        x = min(17.0, 2.0 + 0.5 * (state.time - memory["t0"]))
        slots = lib.goals.line_formation((x, 5.75), n=6, spacing=1.5, angle=math.pi / 2)
        return {rid: lib.commands.go_to(slot, speed=0.6) for rid, slot in zip(ids, slots)}
    ```

    ```python
    # node 1 trigger
    def trigger(state, memory):
        """Some robot is closer than 0.8 m to the minefield."""
        field = state.region(0)
        return any(field.distance(r.position) < 0.8 for r in state.robots)
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every robot is within 0.1 m of its slot on the line at x = 17."""
        for k, rid in enumerate([0, 1, 2, 3, 4, 5]):
            x, y = state.robot(rid).position
            if math.hypot(x - 17.0, y - (2.0 + 1.5 * k)) > 0.1:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Six robots stand evenly on the circle of radius 1.2 m around the beacon (region 2)."""
        cx, cy = state.region(2).centroid
        angles = []
        for robot in state.robots:
            x, y = robot.position
            if abs(math.hypot(x - cx, y - cy) - 1.2) > 0.1:
                return False
            angles.append(math.atan2(y - cy, x - cx))
        angles = sorted(angles)
        gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
        return max(gaps) < math.radians(80)
    ```
- stage: replan
  text: |
    {"tasks": [{"id": 3, "robots": [0, 1, 2, 3, 4, 5], "description": "gather at region 1 (the rally point)"}, {"id": 2, "robots": [0, 1, 2, 3, 4, 5], "description": "circle of radius 1.2 m around region 2"}], "dependencies": [{"task": 2, "after": [3]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "gather at the rally point (the minefield was reached), then circle the beacon",
     "children": [
      {
       "idx": 3,
       "node_type": "Action",
       "task_name": "gather at the rally point",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "region_ids": [
        1,
        0
       ],
       "constraints": "keep out of the minefield (region 0)",
       "finish_condition": "all six robots inside region 1 and stopped",
       "hints": "gather(rally centre, n=6, spacing=0.6), min_conflict, planner paths"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "circle of radius 1.2 m around the beacon",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "region_ids": [
        2,
        0
       ],
       "constraints": "keep out of the minefield (region 0)",
       "finish_condition": "every robot within 0.1 m of its point on the circle",
       "hints": "circle_formation(beacon centre, radius=1.2, n=6), min_conflict, planner paths"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """The six robots gather on points 0.6 m apart at the rally point, on paths clear of the minefield."""
        ids = [0, 1, 2, 3, 4, 5]
        if "paths" not in memory:
            spots = lib.goals.gather(state.region(1).centroid, n=6, spacing=0.6)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k], max_speed=0.8)]
                for i, k in zip(ids, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """All six robots are inside the rally point and nearly stopped."""
        rally = state.region(1)
        return all(rally.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Six evenly spaced points on a circle of radius 1.2 m around the beacon, planner paths."""
        ids = [0, 1, 2, 3, 4, 5]
        if "paths" not in memory:
            ring = lib.goals.circle_formation(state.region(2).centroid, radius=1.2, n=6)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], ring)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, ring[k], max_speed=0.9)]
                for i, k in zip(ids, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every robot is within 0.1 m of one point of the circle (radius 1.2 m, 6 points)."""
        cx, cy = state.region(2).centroid
        ring = [(cx + 1.2 * math.cos(k * math.pi / 3), cy + 1.2 * math.sin(k * math.pi / 3)) for k in range(6)]
        robots = [r.position for r in state.robots]
        return all(min(math.hypot(x - px, y - py) for x, y in robots) <= 0.1 for px, py in ring)
    ```
- stage: ready
  text: |
    {"ready": [1]}
- stage: ready
  text: |
    {"ready": [3]}
- stage: status
  text: |
    {"statuses": {"3": "Success"}}
- stage: ready
  text: |
    {"ready": [2]}
- stage: status
  text: |
    {"statuses": {"2": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
