# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
# The code units call the patterns pack (lib.patterns, ../patterns.py), named in mission.yaml.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2 search regions 0 (west plot), 1 (south plot) and 2 (east plot), one robot per
        plot (allocation of least total distance on the plot centres): each drives around obstacles 0
        (the shed) and 1 (the tree) to its plot's centre, then flies an outward Archimedean spiral
        around it, counter-clockwise, loops 0.5 m apart, three full turns, starting and ending due
        east of the centre (ending 1.5 m from it), at most 0.5 m/s on the spiral, until every robot
        has completed its spiral (within 0.1 m of its outer end).
    [2] Robots 0, 1, 2 return to their start positions, (1, 2.5), (1, 6) and (1, 9.5), around
        obstacles 0 and 1, until each is within 0.05 m of its start and stopped.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [1] has finished and then [2] is finished: all three robots within 0.05 m of their starts, stopped.

    Assumptions:
    - plots: min_conflict on the plot centres (text: shortest total drive)
    - spiral: radius = 0.5 m per turn, 3 turns to 1.5 m, start heading east (text)
    - spiral done: path complete, within 0.1 m of the outer end (choice)
    - home: within 0.05 m of start, stopped < 0.05 m/s (return)
    - speed 0.8 m/s to and from the plots; clearance round obstacles 0, 1: 0.25 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2], "description": "one robot per plot (regions 0-2): drive to its centre, then an outward three-turn spiral, loops 0.5 m apart"}, {"id": 2, "robots": [0, 1, 2], "description": "return to the start positions"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "spiral search of the plots, then home",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-2 each spiral-search one plot",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2
       ],
       "region_ids": [
        0,
        1,
        2
       ],
       "constraints": "one robot per plot; around obstacles 0 and 1; at most 0.5 m/s on the spiral",
       "finish_condition": "every robot completed its spiral, within 0.1 m of its outer end (1.5 m east of its plot's centre)",
       "hints": "min_conflict on the plot centres; PathPlanner to the centre, then lib.patterns.spiral(centre, 0.5, turns=3)"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-2 return to their starts",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2
       ],
       "points": [
        [
         1.0,
         2.5
        ],
        [
         1.0,
         6.0
        ],
        [
         1.0,
         9.5
        ]
       ],
       "finish_condition": "each robot within 0.05 m of its start and stopped",
       "hints": "points in the order of robot_ids; PathPlanner around obstacles 0 and 1"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Each robot drives around the obstacles to its plot's centre, then spirals out (0.5 m/s)."""
        ids = [0, 1, 2]
        if "paths" not in memory:
            centres = [state.region(p).centroid for p in (0, 1, 2)]
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], centres)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            paths, ends = [], []
            for rid, k in zip(ids, order):
                route = [[w.x, w.y, 0.8] for w in planner.path(state.robot(rid).position, centres[k])]
                route[-1][2] = 0.5  # reach the centre at spiral speed
                spiral = lib.patterns.spiral(centres[k], 0.5, turns=3)
                route += [[x, y, 0.5] for x, y in spiral[1:]]
                paths.append(route)
                ends.append(list(spiral[-1]))
            memory["paths"] = paths
            memory["ends"] = ends
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every robot has completed its path and stands within 0.1 m of its spiral's outer end."""
        ends = memory.get("ends")
        if not ends:
            return False
        for rid, (ex, ey) in zip([0, 1, 2], ends):
            robot = state.robot(rid)
            x, y = robot.position
            if not robot.command_done or math.hypot(x - ex, y - ey) > 0.1:
                return False
        return True
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every task of the tree has finished: the three spirals, then the return home."""
        return state.root.status == "Success"
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 0-2 drive back to their start positions, around the obstacles."""
        ids = [0, 1, 2]
        if "paths" not in memory:
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, state.robot(i).start)]
                for i in ids
            ]
        return {rid: lib.commands.follow_path(path, speed=0.8) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Each robot is within 0.05 m of its start and stopped."""
        for rid in (0, 1, 2):
            robot = state.robot(rid)
            x, y = robot.position
            sx, sy = robot.start
            if math.hypot(x - sx, y - sy) > 0.05 or robot.speed > 0.05:
                return False
        return True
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
