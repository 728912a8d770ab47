# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-4 line up on the start points (3, 4), (3, 7), (3, 10), (3, 13), (3, 16), one robot
        per point (crossing-free allocation), until every start point has a robot within 0.05 m and all
        five are stopped.
    [2] Robots 0-4 each follow the sine wave of the lane they stand on (start point y = y0):
        y = y0 + 1.0 sin(2 pi (x - 3) / 6), eastwards from x = 3 to x = 27, at most 0.8 m/s, until every
        end point (27, y0) has a robot within 0.05 m.

    Dependencies:
    ([1]) -> [2]

    Triggers:
    - none

    Mission finish condition:
    - [2] is finished: a robot within 0.05 m of each of (27, 4), (27, 7), (27, 10), (27, 13), (27, 16).

    Assumptions:
    - allocation: crossing-free (min_conflict) (text: any)
    - start: within 0.05 m, stopped < 0.05 m/s; lane = that point (reach)
    - all five start [2] on one step; chase curve 0.4 m ahead in x (choice)
    - end: within 0.05 m of (27, y0) (reach); start speed 1 m/s (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4], "description": "line up on the five start points at x = 3"}, {"id": 2, "robots": [0, 1, 2, 3, 4], "description": "surf sine waves (amplitude 1 m, wavelength 6 m) eastwards to x = 27"}], "dependencies": [{"task": 2, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "line up, then surf the sine waves",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-4 line up on the start points",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4
       ],
       "points": [
        [
         3.0,
         4.0
        ],
        [
         3.0,
         7.0
        ],
        [
         3.0,
         10.0
        ],
        [
         3.0,
         13.0
        ],
        [
         3.0,
         16.0
        ]
       ],
       "finish_condition": "every start point has a robot within 0.05 m, all stopped",
       "hints": "min_conflict allocation"
      },
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-4 surf sine waves eastwards to x = 27",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4
       ],
       "points": [
        [
         27.0,
         4.0
        ],
        [
         27.0,
         7.0
        ],
        [
         27.0,
         10.0
        ],
        [
         27.0,
         13.0
        ],
        [
         27.0,
         16.0
        ]
       ],
       "constraints": "y = y0 + sin(2 pi (x - 3) / 6); at most 0.8 m/s",
       "finish_condition": "every end point (27, y0) has a robot within 0.05 m",
       "hints": "chase a point a little ahead on the curve (the library has no curves)"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """The five robots drive to the five start points at x = 3 (crossing-free allocation)."""
        ids = [0, 1, 2, 3, 4]
        starts = [(3.0, 4.0), (3.0, 7.0), (3.0, 10.0), (3.0, 13.0), (3.0, 16.0)]
        if "order" not in memory:
            memory["order"] = lib.alloc.min_conflict([state.robot(i).position for i in ids], starts)
        return {rid: lib.commands.go_to(starts[k]) for rid, k in zip(ids, memory["order"])}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every start point has a robot within 0.05 m and the five robots are stopped."""
        for y0 in (4.0, 7.0, 10.0, 13.0, 16.0):
            if min(math.hypot(r.position[0] - 3.0, r.position[1] - y0) for r in state.robots) > 0.05:
                return False
        return all(math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Every lane's end point (27, y0) has a robot within 0.05 m."""
        for y0 in (4.0, 7.0, 10.0, 13.0, 16.0):
            if min(math.hypot(r.position[0] - 27.0, r.position[1] - y0) for r in state.robots) > 0.05:
                return False
        return True
    ```
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Each robot chases a point 0.4 m ahead (in x) on its own sine lane, stopping at x = 27."""
        ids = [0, 1, 2, 3, 4]
        if "lanes" not in memory:
            lanes = {}
            for rid in ids:
                y = state.robot(rid).position[1]
                best = 4.0
                for y0 in (4.0, 7.0, 10.0, 13.0, 16.0):
                    if abs(y - y0) < abs(y - best):
                        best = y0
                lanes[str(rid)] = best
            memory["lanes"] = lanes
        commands = {}
        for rid in ids:
            x = state.robot(rid).position[0]
            y0 = memory["lanes"][str(rid)]
            tx = min(max(x, 3.0) + 0.4, 27.0)
            ty = y0 + 1.0 * math.sin(2 * math.pi * (tx - 3.0) / 6.0)
            commands[rid] = lib.commands.go_to((tx, ty), speed=0.8)
        return commands
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Every lane's end point (27, y0) has a robot within 0.05 m."""
        for y0 in (4.0, 7.0, 10.0, 13.0, 16.0):
            if min(math.hypot(r.position[0] - 27.0, r.position[1] - y0) for r in state.robots) > 0.05:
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
