# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1, 2 catch object 0 (the runner, heading for region 1, the gate, at 0.5 m/s and
        fleeing robots within 2.5 m at 0.8 m/s): each robot runs at full speed at a point 0.6 m beyond
        the runner on its own line of approach (clamped 0.2 m inside the arena), until the runner is
        caught (a robot within 0.4 m of it and the runner stopped).

    Dependencies:
    none ([1] starts at once)

    Triggers:
    - none

    Mission finish condition:
    - [1] is finished: a robot within 0.4 m of object 0 and object 0 stopped (< 0.01 m/s), outside
      region 1.

    Assumptions:
    - caught: a robot within 0.4 m; the runner then stops for good (text; world)
    - pursuit: aim 0.6 m past the runner so robots do not slow down short of it (choice)
    - three robots from the south close on the runner together; it flees into a wall (choice)
    - speeds: 1 m/s (max), faster than the runner's 0.8 m/s flight (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2], "description": "catch object 0 (within 0.4 m) before it reaches region 1"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "intercept the runner before the gate",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-2 catch the runner",
       "action_type": "follow_targets",
       "robot_ids": [
        0,
        1,
        2
       ],
       "object_ids": [
        0
       ],
       "region_ids": [
        1
       ],
       "constraints": "catch object 0 before it reaches region 1 (the gate)",
       "finish_condition": "a robot within 0.4 m of object 0 and object 0 stopped",
       "hints": "pursuit at full speed, aiming 0.6 m beyond the runner"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Robots 0-2 run at full speed at a point 0.6 m beyond the runner on their line of approach."""
        tx, ty = state.object(0).position
        a = state.world.arena
        out = {}
        for rid in (0, 1, 2):
            x, y = state.robot(rid).position
            d = math.hypot(tx - x, ty - y) or 1.0
            gx = min(max(tx + 0.6 * (tx - x) / d, a.xmin + 0.2), a.xmax - 0.2)
            gy = min(max(ty + 0.6 * (ty - y) / d, a.ymin + 0.2), a.ymax - 0.2)
            out[rid] = lib.commands.go_to((gx, gy))
        return out
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """A robot is within 0.4 m of the runner and the runner has stopped (it is caught)."""
        runner = state.object(0)
        tx, ty = runner.position
        near = min(math.hypot(r.position[0] - tx, r.position[1] - ty) for r in state.robots)
        return near <= 0.4 and math.hypot(*runner.velocity) < 0.01
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """The runner is caught: a robot within 0.4 m of it, the runner stopped, outside the gate."""
        runner = state.object(0)
        tx, ty = runner.position
        near = min(math.hypot(r.position[0] - tx, r.position[1] - ty) for r in state.robots)
        return near <= 0.4 and math.hypot(*runner.velocity) < 0.01 and not state.region(1).contains((tx, ty))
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
