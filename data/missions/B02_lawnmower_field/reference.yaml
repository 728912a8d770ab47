# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2 sweep region 0 (the field, x 4-12 m, y 2-8 m) lawnmower style, one 2 m strip each:
        robot 0 (southernmost) y 2-4 m, robot 1 y 4-6 m, robot 2 (northernmost) y 6-8 m. In its strip a
        robot drives east-west lanes 0.5 m apart at y = strip bottom + 0.25, + 0.75, + 1.25, + 1.75 m,
        each from x = 4.25 to x = 11.75 m, alternating direction (first lane eastwards), planned around
        obstacle 0 (the shed) and obstacle 1 (the tree), at most 0.8 m/s, until every robot has passed
        all its lane ends in order (within 0.15 m).

    Dependencies:
    none ([1] starts at once)

    Triggers:
    - none

    Mission finish condition:
    - [1] is finished: robots 0, 1 and 2 have each passed every lane end of their strip in order.

    Assumptions:
    - strips: y 2-4 m robot 0, 4-6 m robot 1, 6-8 m robot 2 (text)
    - sweep end: last lanes done, not 95 % coverage (text)
    - lane ends: in order within 0.15 m (choice)
    - clearance round obstacles 0 (shed), 1 (tree): 0.2 m (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2], "description": "sweep the field in east-west lanes 0.5 m apart, one strip per robot"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "mow the field",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-2 sweep the field in lanes, one strip each",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2
       ],
       "region_ids": [
        0
       ],
       "constraints": "lanes east-west 0.5 m apart; around obstacles 0 and 1; at most 0.8 m/s",
       "finish_condition": "every robot passed all the lane ends of its strip in order",
       "hints": "build the boustrophedon lanes from points; PathPlanner.path_through around the shed and the tree"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Each robot mows its strip in alternating east-west lanes 0.5 m apart, around the obstacles."""
        ids = [0, 1, 2]  # south, middle, north: strips from the bottom up
        if "paths" not in memory:
            xmin, ymin, xmax, ymax = state.region(0).bounds
            strip = (ymax - ymin) / 3
            planner = lib.motion.PathPlanner(state.world, clearance=0.2)
            paths = {}
            for k, rid in enumerate(ids):
                points = []
                for lane in range(4):
                    y = ymin + k * strip + 0.25 + 0.5 * lane
                    pair = [(xmin + 0.25, y), (xmax - 0.25, y)]
                    points += pair if lane % 2 == 0 else pair[::-1]
                wps = planner.path_through(state.robot(rid).position, points, max_speed=0.8)
                paths[str(rid)] = [[w.x, w.y] for w in wps]
            memory["paths"] = paths
        return {rid: lib.commands.follow_path(memory["paths"][str(rid)], speed=0.8) for rid in ids}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every robot has passed, in order, the lane ends of its strip (within 0.15 m)."""
        xmin, ymin, xmax, ymax = state.region(0).bounds
        strip = (ymax - ymin) / 3
        progress = memory.get("progress", {})
        done = True
        for k, rid in enumerate([0, 1, 2]):
            ends = []
            for lane in range(4):
                y = ymin + k * strip + 0.25 + 0.5 * lane
                pair = [(xmin + 0.25, y), (xmax - 0.25, y)]
                ends += pair if lane % 2 == 0 else pair[::-1]
            i = progress.get(str(rid), 0)
            x, y = state.robot(rid).position
            if i < len(ends) and math.hypot(x - ends[i][0], y - ends[i][1]) < 0.15:
                i += 1
            progress[str(rid)] = i
            done = done and i == len(ends)
        memory["progress"] = progress
        return done
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every robot has passed, in order, the lane ends of its strip (within 0.15 m)."""
        xmin, ymin, xmax, ymax = state.region(0).bounds
        strip = (ymax - ymin) / 3
        progress = memory.get("progress", {})
        done = True
        for k, rid in enumerate([0, 1, 2]):
            ends = []
            for lane in range(4):
                y = ymin + k * strip + 0.25 + 0.5 * lane
                pair = [(xmin + 0.25, y), (xmax - 0.25, y)]
                ends += pair if lane % 2 == 0 else pair[::-1]
            i = progress.get(str(rid), 0)
            x, y = state.robot(rid).position
            if i < len(ends) and math.hypot(x - ends[i][0], y - ends[i][1]) < 0.15:
                i += 1
            progress[str(rid)] = i
            done = done and i == len(ends)
        memory["progress"] = progress
        return done
    ```
- stage: ready
  text: |
    {"ready": [1]}
- stage: status
  text: |
    {"statuses": {"1": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
