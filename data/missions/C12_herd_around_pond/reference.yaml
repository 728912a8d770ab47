# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2 herd the white sheep (objects 0-9, herdable) into region 0 (the east pen) with
        Strombom herding, staying out of region 1 (the pond, forbidden), until every sheep is inside
        region 0.

    Dependencies:
    none ([1] starts at once)

    Triggers:
    - none

    Mission finish condition:
    - every sheep (0-9) is inside region 0.

    Assumptions:
    - white sheep: all herdable objects, 0-9 (colour)
    - herding: Strombom (lib.goals.herd) to the pen centre, sheep outside the pen (choice)
    - the pond: herdable objects keep out of forbidden regions on their own (world herding
      avoid_forbidden, default on); the robots are kept out by the safety shield
    - speed 1.2 m/s (max) (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2], "description": "herd sheep 0-9 into region 0"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "herd the flock around the pond into the pen",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "herd all sheep into the east pen",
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
        5,
        6,
        7,
        8,
        9
       ],
       "region_ids": [
        0,
        1
       ],
       "constraints": "robots and sheep stay out of the pond (region 1)",
       "finish_condition": "every sheep inside region 0",
       "hints": "lib.goals.herd on the sheep outside region 0, goal its centroid"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Strombom herding of the sheep still outside the east pen."""
        ids = [0, 1, 2]
        pen = state.region(0)
        outside = [o.position for o in state.objects if o.kind == "herdable" and not pen.contains(o.position)]
        goals = lib.goals.herd([state.robot(i).position for i in ids], outside, pen.centroid)
        return {rid: lib.commands.go_to(goal) for rid, goal in zip(ids, goals)}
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
        """Every sheep is inside the east pen (region 0)."""
        pen = state.region(0)
        return all(pen.contains(o.position) for o in state.objects if o.kind == "herdable")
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
