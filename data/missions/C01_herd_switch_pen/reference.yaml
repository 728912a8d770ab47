# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-3 herd sheep 0-7 (herdable, purple) into region 0 (the east pen) with Strombom herding,
        staying out of region 1 (the lake, forbidden), until every sheep is inside region 0.

    Dependencies:
    none ([1] starts at once)

    Triggers:
    - while [1] runs: if any robot is within 1.0 m of region 1 then stop [1] and start
      [2] Robots 0-3 herd sheep 0-7 into region 2 (the south pen), staying out of region 1, until every
          sheep is inside region 2.

    Mission finish condition:
    - every sheep is inside region 0, or every sheep is inside region 2.

    Assumptions:
    - purple sheep: all herdable objects, 0-7 (no colours)
    - herding: Strombom (lib.goals.herd, standoff 0.6 m) to the pen centre (choice)
    - near the lake: centre under 1.0 m from its boundary (text; centre: choice)
    - speed 1.2 m/s (max) (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3], "description": "herd sheep 0-7 into region 0"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "herd the sheep into a pen",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "herd all sheep into the east pen",
       "action_type": "herd",
       "robot_ids": [
        0,
        1,
        2,
        3
       ],
       "object_ids": [
        0,
        1,
        2,
        3,
        4,
        5,
        6,
        7
       ],
       "region_ids": [
        0,
        1
       ],
       "constraints": "stay out of the lake (region 1)",
       "trigger_condition": "any robot within 1 m of the lake (region 1)",
       "finish_condition": "every sheep inside region 0"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Strombom herding of the sheep still outside the east pen."""
        ids = [0, 1, 2, 3]
        pen = state.region(0)
        outside = [o.position for o in state.objects if o.kind == "herdable" and not pen.contains(o.position)]
        goals = lib.goals.herd([state.robot(i).position for i in ids], outside, pen.centroid)
        return {rid: lib.commands.go_to(goal) for rid, goal in zip(ids, goals)}
    ```

    ```python
    # node 1 trigger
    def trigger(state, memory):
        """A robot within 1 m of the lake."""
        lake = state.region(1)
        return any(lake.distance(robot.position) < 1.0 for robot in state.robots)
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every sheep is inside the east pen."""
        pen = state.region(0)
        return all(pen.contains(o.position) for o in state.objects if o.kind == "herdable")
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every sheep is inside one pen: the east pen (region 0) or the south pen (region 2)."""
        sheep = [o.position for o in state.objects if o.kind == "herdable"]
        return any(all(state.region(r).contains(p) for p in sheep) for r in (0, 2))
    ```
- stage: replan
  text: |
    {"tasks": [{"id": 2, "robots": [0, 1, 2, 3], "description": "herd sheep 0-7 into region 2"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "herd the sheep into the south pen (the lake was reached)",
     "children": [
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "herd all sheep into the south pen",
       "action_type": "herd",
       "robot_ids": [
        0,
        1,
        2,
        3
       ],
       "object_ids": [
        0,
        1,
        2,
        3,
        4,
        5,
        6,
        7
       ],
       "region_ids": [
        2,
        1
       ],
       "constraints": "stay out of the lake (region 1)",
       "finish_condition": "every sheep inside region 2"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Strombom herding of the sheep still outside the south pen."""
        ids = [0, 1, 2, 3]
        pen = state.region(2)
        outside = [o.position for o in state.objects if o.kind == "herdable" and not pen.contains(o.position)]
        goals = lib.goals.herd([state.robot(i).position for i in ids], outside, pen.centroid)
        return {rid: lib.commands.go_to(goal) for rid, goal in zip(ids, goals)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every sheep is inside the south pen."""
        pen = state.region(2)
        return all(pen.contains(o.position) for o in state.objects if o.kind == "herdable")
    ```
- stage: ready
  text: |
    {"ready": [1]}
- stage: ready
  text: |
    {"ready": [2]}
- stage: status
  text: |
    {"statuses": {"2": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
