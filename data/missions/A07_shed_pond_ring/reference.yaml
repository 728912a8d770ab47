# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-4 gather at region 0 (the shed): five packed points 0.5 m apart around its centre
        (2, 6.3), crossing-free allocation, paths around obstacle 0 (the rock) and out of region 1 (the
        pond, forbidden), until all five robots are inside region 0 and stopped.
    [2] Robots 0-4 enclose region 1 (the pond): five points evenly spaced along the line 0.4 m outside its
        shore, crossing-free allocation, paths around the rock and out of the pond, until every robot is
        within 0.08 m of its point and stopped; they then hold there.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: every robot 0.4 m (+-0.1 m) outside the pond, the five evenly spread around it,
      all stopped. No robot enters region 1 at any time.

    Assumptions:
    - shed: 5 points 0.5 m apart about (2, 6.3); inside, stopped < 0.05 m/s (gather)
    - ring points: 5, evenly 0.4 m outside the shore (text; surround)
    - ring done: 0.4 +-0.08 m off shore (finish +-0.1), 1.5 m+ apart, stopped (choice)
    - hold: ring kept until the mission ends (no time given)
    - clearance from region 1, obstacle 0: 0.3 m to shed, 0.25 m to ring (choice)
    - speeds: 0.9 m/s to the shed, 0.8 m/s to the ring (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4], "description": "gather at the shed (region 0)"}, {"id": 2, "robots": [0, 1, 2, 3, 4], "description": "spread evenly around the pond (region 1), 0.4 m outside"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "gather at the shed, then ring the pond",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-4 gather at the shed",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4
       ],
       "region_ids": [
        0,
        1
       ],
       "constraints": "never enter region 1 (the pond, forbidden)",
       "finish_condition": "all five robots inside region 0 and stopped",
       "hints": "gather spacing 0.5; min_conflict; PathPlanner avoiding the pond and the rock"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-4 spread evenly around the pond",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4
       ],
       "region_ids": [
        1
       ],
       "constraints": "never enter region 1",
       "finish_condition": "every robot within 0.08 m of its point 0.4 m outside the pond, all stopped",
       "hints": "surround_region standoff 0.4; min_conflict; PathPlanner"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The five robots gather on packed points 0.5 m apart at the shed, around the rock and the pond."""
        ids = [0, 1, 2, 3, 4]
        if "paths" not in memory:
            spots = lib.goals.gather(state.region(0).centroid, n=5, spacing=0.5)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.3)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, speed=0.9, tolerance=0.2)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """All five robots are inside the shed (region 0) and stopped."""
        shed = state.region(0)
        return all(shed.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every robot is 0.3-0.5 m outside the pond, stopped, and the five are spread around it (no two
        within 1.5 m of each other)."""
        pond = state.region(1)
        robots = [r.position for r in state.robots]
        for r in state.robots:
            if abs(pond.distance(r.position) - 0.4) > 0.1 or math.hypot(*r.velocity) > 0.05:
                return False
        for i in range(len(robots)):
            for j in range(i + 1, len(robots)):
                if math.dist(robots[i], robots[j]) < 1.5:
                    return False
        return True
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """The five robots take evenly spaced points 0.4 m outside the pond's shore, avoiding the pond."""
        ids = [0, 1, 2, 3, 4]
        if "paths" not in memory:
            spots = lib.goals.surround_region(state.region(1), n=5, standoff=0.4)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["goals"] = [list(spots[k]) for k in order]
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k])]
                for i, k in zip(ids, order)
            ]
        return {
            rid: lib.commands.follow_path(path, speed=0.8, tolerance=0.2)
            for rid, path in zip(ids, memory["paths"])
        }
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every robot is 0.4 m (+-0.08 m) outside the pond and stopped, no two within 1.5 m."""
        pond = state.region(1)
        robots = [r.position for r in state.robots]
        for r in state.robots:
            if abs(pond.distance(r.position) - 0.4) > 0.08 or math.hypot(*r.velocity) > 0.05:
                return False
        for i in range(len(robots)):
            for j in range(i + 1, len(robots)):
                if math.dist(robots[i], robots[j]) < 1.5:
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
