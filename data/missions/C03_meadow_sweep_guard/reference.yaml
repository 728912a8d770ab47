# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2, 3 sweep region 0 (the meadow): eight vertical lanes 1.44 m apart across it, two
        neighbouring lanes per robot driven up and back (boustrophedon), paths around obstacle 0, until
        the coverage of region 0 is at least 0.6.
    [2] Robots 4, 5, 6 stand guard at region 1 (the gate): a row of three points 0.8 m apart, centred on
        the gate's centre (3, 12), along x, paths around obstacle 1, until each robot is within 0.1 m of
        its point.
    [3] Robots 0-6 gather inside region 2 (the base): seven points 0.6 m apart around its centre
        (2.8, 2.4), crossing-free allocation, paths around obstacles, until all seven are inside region 2
        and stopped.

    Dependencies:
    ([1], [2]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - [3] is finished after [1]: the coverage of region 0 is at least 0.6 and all seven robots are
      inside region 2, nearly stopped (they start there, so coverage must be checked too).

    Assumptions:
    - lanes: 8 vertical, 1.44 m apart, 2 per robot, ends 0.4 m in (60 % suffices)
    - guard row: centred on the gate (3, 12), along x (line up)
    - guard tolerance: 0.1 m at each point (choice; line up: 0.05 m)
    - base: 7 points 0.6 m apart about (2.8, 2.4) (choice; gather: 0.5 m)
    - based: all inside region 2, stopped < 0.05 m/s (text)
    - speeds: 1 m/s (max) sweeping and to the gate, 0.9 m/s to the base (choice)
    - clearance round obstacles 0, 1: 0.25 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3], "description": "sweep region 0 until 60% covered"}, {"id": 2, "robots": [4, 5, 6], "description": "stand in a row at region 1"}, {"id": 3, "robots": [0, 1, 2, 3, 4, 5, 6], "description": "gather inside region 2"}], "dependencies": [{"task": 3, "after": [1, 2]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "sweep and guard, then gather at the base",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "sweep the meadow while guarding the gate",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robots 0-3 sweep the meadow",
         "action_type": "visit_points",
         "robot_ids": [
          0,
          1,
          2,
          3
         ],
         "region_ids": [
          0
         ],
         "constraints": "avoid obstacle 0 (the rock in the meadow)",
         "finish_condition": "coverage of region 0 >= 0.6",
         "hints": "8 vertical lanes, 2 per robot, boustrophedon; route with PathPlanner.path_through"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robots 4-6 stand in a row at the gate",
         "action_type": "visit_points",
         "robot_ids": [
          4,
          5,
          6
         ],
         "region_ids": [
          1
         ],
         "finish_condition": "robots 4-6 each within 0.1 m of a row point",
         "hints": "line_formation(gate centre, n=3, spacing=0.8); min_conflict; plan around obstacle 1"
        }
       ]
      },
      {
       "idx": 4,
       "node_type": "Action",
       "task_name": "all robots gather at the base",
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
       "region_ids": [
        2
       ],
       "finish_condition": "all seven robots inside region 2 and stopped",
       "hints": "gather(base centre, n=7, spacing=0.6), min_conflict, planner paths"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 0-3 sweep the meadow in eight vertical lanes, two neighbouring lanes each."""
        ids = [0, 1, 2, 3]
        if "paths" not in memory:
            meadow = state.region(0)
            xmin, ymin, xmax, ymax = meadow.bounds
            lanes = 8
            width = (xmax - xmin) / lanes
            ends = []
            for k in range(lanes):
                x = xmin + (k + 0.5) * width
                ys = [ymin + 0.1 * j for j in range(int((ymax - ymin) / 0.1) + 1)]
                inside = [y for y in ys if meadow.contains((x, y))]
                ends.append(((x, min(inside) + 0.4), (x, max(inside) - 0.4)))
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = []
            for n, rid in enumerate(ids):
                a, b = ends[2 * n], ends[2 * n + 1]
                points = [a[0], a[1], b[1], b[0]]
                wps = planner.path_through(state.robot(rid).position, points)
                memory["paths"].append([[w.x, w.y] for w in wps])
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """At least 60% of the meadow has been seen."""
        return state.coverage(0) >= 0.6
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robots 4-6 take a row of three points 0.8 m apart at the gate."""
        ids = [4, 5, 6]
        if "paths" not in memory:
            row = lib.goals.line_formation(state.region(1).centroid, n=3, spacing=0.8)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], row)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["slots"] = [list(row[k]) for k in order]
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, slot)]
                for i, slot in zip(ids, memory["slots"])
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Each of robots 4-6 is within 0.1 m of one point of the row at the gate."""
        cx, cy = state.region(1).centroid
        row = [(cx - 0.8, cy), (cx, cy), (cx + 0.8, cy)]
        robots = [state.robot(i).position for i in (4, 5, 6)]
        return all(min(math.hypot(x - px, y - py) for x, y in robots) <= 0.1 for px, py in row)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The sweep is done (coverage of region 0 >= 0.6: the robots start at the base) and all seven
        robots are back inside the base (region 2), nearly stopped."""
        if state.coverage(0) < 0.6:
            return False
        base = state.region(2)
        return all(base.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: code
  text: |
    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """All seven robots gather on points 0.6 m apart around the base's centre."""
        ids = [0, 1, 2, 3, 4, 5, 6]
        if "paths" not in memory:
            spots = lib.goals.gather(state.region(2).centroid, n=7, spacing=0.6)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k], max_speed=0.9)]
                for i, k in zip(ids, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """All seven robots are inside the base and nearly stopped."""
        base = state.region(2)
        return all(base.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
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
    {"ready": [4]}
- stage: status
  text: |
    {"statuses": {"4": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
