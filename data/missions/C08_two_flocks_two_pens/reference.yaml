# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2 herd the white sheep (objects 0-5) into region 0 (the north-east pen) with
        Strombom herding, staying out of region 2 (the pond, forbidden), until every white sheep is
        inside region 0.
    [2] Robots 0, 1, 2 herd the orange sheep (objects 6-12) into region 1 (the south-west pen), staying
        out of region 2, until every orange sheep is inside region 1.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - every white sheep (0-5) is inside region 0 and every orange sheep (6-12) is inside region 1.

    Assumptions:
    - flocks: white sheep 0-5, orange 6-12 (colour)
    - herding: Strombom (lib.goals.herd) to the pen, sheep outside (choice)
    - speed 1.3 m/s (max) (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2], "description": "herd white sheep 0-5 into region 0"}, {"id": 2, "robots": [0, 1, 2], "description": "herd orange sheep 6-12 into region 1"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "pen the white flock, then the orange flock",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "herd the white sheep into the north-east pen",
       "action_type": "herd",
       "robot_ids": [
        0,
        1,
        2
       ],
       "object_ids": [
        0,
        1,
        2,
        3,
        4,
        5
       ],
       "region_ids": [
        0,
        2
       ],
       "constraints": "stay out of the pond (region 2)",
       "finish_condition": "every white sheep inside region 0",
       "hints": "lib.goals.herd on the white sheep outside region 0, goal its centroid"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "herd the orange sheep into the south-west pen",
       "action_type": "herd",
       "robot_ids": [
        0,
        1,
        2
       ],
       "object_ids": [
        6,
        7,
        8,
        9,
        10,
        11,
        12
       ],
       "region_ids": [
        1,
        2
       ],
       "constraints": "stay out of the pond (region 2)",
       "finish_condition": "every orange sheep inside region 1",
       "hints": "lib.goals.herd on the orange sheep outside region 1, goal its centroid"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Strombom herding of the white sheep still outside the north-east pen."""
        ids = [0, 1, 2]
        pen = state.region(0)
        outside = [o.position for o in state.objects
                   if o.kind == "herdable" and o.color == "white" and not pen.contains(o.position)]
        goals = lib.goals.herd([state.robot(i).position for i in ids], outside, pen.centroid)
        return {rid: lib.commands.go_to(goal) for rid, goal in zip(ids, goals)}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every white sheep is inside the north-east pen."""
        pen = state.region(0)
        return all(pen.contains(o.position) for o in state.objects if o.kind == "herdable" and o.color == "white")
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every white sheep is in the north-east pen (region 0), every orange one in the south-west pen (region 1)."""
        for o in state.objects:
            if o.kind != "herdable":
                continue
            pen = state.region(0) if o.color == "white" else state.region(1)
            if not pen.contains(o.position):
                return False
        return True
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Strombom herding of the orange sheep still outside the south-west pen."""
        ids = [0, 1, 2]
        pen = state.region(1)
        outside = [o.position for o in state.objects
                   if o.kind == "herdable" and o.color == "orange" and not pen.contains(o.position)]
        goals = lib.goals.herd([state.robot(i).position for i in ids], outside, pen.centroid)
        return {rid: lib.commands.go_to(goal) for rid, goal in zip(ids, goals)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every orange sheep is inside the south-west pen."""
        pen = state.region(1)
        return all(pen.contains(o.position) for o in state.objects if o.kind == "herdable" and o.color == "orange")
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
