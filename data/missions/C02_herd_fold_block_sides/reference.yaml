# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0-4 herd sheep 0-8 (herdable, purple) into region 1 (the fold) with Strombom herding,
        until every sheep is inside region 1.
    [2] Robots 0, 1, 2 (the three that started furthest west) block the left side of region 1: three
        points spread evenly along its west edge (x = 9), 0.5 m outside it (x = 8.5), crossing-free
        allocation, until each robot is within 0.1 m of its point.
    [3] Robots 3, 4 block the right side of region 1: two points spread evenly along its east edge
        (x = 13), 0.5 m outside it (x = 13.5), going round below the fold so as not to disturb the flock,
        until each robot is within 0.1 m of its point.

    Dependencies:
    ([1]) -> [2]
    ([1]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - [2] and [3] are finished: robots 0-2 stand on the three left-side points and robots 3-4 on the two
      right-side points of region 1 (within 0.1 m each).

    Assumptions:
    - herding: Strombom (lib.goals.herd) to the fold; all in region 1 (herd)
    - block: x = 8.5, y = 6.27, 7.6, 8.93; x = 13.5, y = 6.6, 8.6 (part centres)
    - block tolerance: 0.1 m at each point (choice)
    - robots 3-4: round below the fold on y = 4.4 and 3.9 (flock clear)
    - speeds: 1.2 m/s (max) herding, 0.6 m/s left, 0.9 m/s right (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1, 2, 3, 4], "description": "herd sheep 0-8 into region 1"}, {"id": 2, "robots": [0, 1, 2], "description": "block the left side of region 1"}, {"id": 3, "robots": [3, 4], "description": "block the right side of region 1"}], "dependencies": [{"task": 2, "after": [1]}, {"task": 3, "after": [1]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "herd the sheep into the fold, then block its sides",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "all robots herd the sheep into the fold",
       "action_type": "herd",
       "robot_ids": [
        0,
        1,
        2,
        3,
        4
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
        8
       ],
       "region_ids": [
        1
       ],
       "finish_condition": "every sheep inside region 1",
       "hints": "lib.goals.herd towards the fold's centroid"
      },
      {
       "idx": 2,
       "node_type": "Parallel",
       "task_name": "block both sides of the fold",
       "children": [
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robots 0-2 block the left side of the fold",
         "action_type": "visit_points",
         "robot_ids": [
          0,
          1,
          2
         ],
         "region_ids": [
          1
         ],
         "finish_condition": "robots 0-2 each within 0.1 m of one of the three left-side points",
         "hints": "lib.goals.block_side(region 1, 'left', n=3, standoff=0.5), min_conflict"
        },
        {
         "idx": 4,
         "node_type": "Action",
         "task_name": "robots 3-4 block the right side of the fold",
         "action_type": "visit_points",
         "robot_ids": [
          3,
          4
         ],
         "region_ids": [
          1
         ],
         "constraints": "go round below the fold, keeping clear of the flock",
         "finish_condition": "robots 3-4 each within 0.1 m of one of the two right-side points",
         "hints": "lib.goals.block_side(region 1, 'right', n=2, standoff=0.5); path via y = 4.4"
        }
       ]
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Strombom herding of the sheep still outside the fold."""
        ids = [0, 1, 2, 3, 4]
        fold = state.region(1)
        outside = [o.position for o in state.objects if o.kind == "herdable" and not fold.contains(o.position)]
        goals = lib.goals.herd([state.robot(i).position for i in ids], outside, fold.centroid)
        return {rid: lib.commands.go_to(goal) for rid, goal in zip(ids, goals)}
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Every sheep is inside the fold."""
        fold = state.region(1)
        return all(fold.contains(o.position) for o in state.objects if o.kind == "herdable")
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Both sides of the fold are blocked: robots 0-2 on the left points, 3-4 on the right points."""
        fold = state.region(1)
        xmin, ymin, xmax, ymax = fold.bounds
        left = [(xmin - 0.5, ymin + (k + 0.5) * (ymax - ymin) / 3) for k in range(3)]
        right = [(xmax + 0.5, ymin + (k + 0.5) * (ymax - ymin) / 2) for k in range(2)]
        for ids, slots in (([0, 1, 2], left), ([3, 4], right)):
            for sx, sy in slots:
                if min(math.hypot(state.robot(i).position[0] - sx, state.robot(i).position[1] - sy) for i in ids) > 0.1:
                    return False
        return True
    ```
- stage: code
  text: |
    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robots 0-2 take three points spread along the fold's left side, 0.5 m outside it."""
        ids = [0, 1, 2]
        if "slots" not in memory:
            slots = lib.goals.block_side(state.region(1), "left", n=3, standoff=0.5)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], slots)
            memory["slots"] = [list(slots[k]) for k in order]
        return {rid: lib.commands.go_to(slot, speed=0.6) for rid, slot in zip(ids, memory["slots"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Each of robots 0-2 is within 0.1 m of one of the left-side points."""
        xmin, ymin, xmax, ymax = state.region(1).bounds
        slots = [(xmin - 0.5, ymin + (k + 0.5) * (ymax - ymin) / 3) for k in range(3)]
        robots = [state.robot(i).position for i in (0, 1, 2)]
        return all(min(math.hypot(x - sx, y - sy) for x, y in robots) <= 0.1 for sx, sy in slots)
    ```

    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """Robots 3-4 go round below the fold, then take the two points 0.5 m beyond its right side."""
        ids = [3, 4]
        fold = state.region(1)
        xmin, ymin, xmax, ymax = fold.bounds
        if "paths" not in memory:
            slots = lib.goals.block_side(fold, "right", n=2, standoff=0.5)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], slots)
            low = ymin - 1.2
            memory["paths"] = []
            for k, rid in enumerate(ids):
                x, y = state.robot(rid).position
                slot = slots[order[k]]
                lane = low - 0.5 * k
                memory["paths"].append([[x, lane], [slot[0] + 0.4, lane], [slot[0], slot[1]]])
        return {rid: lib.commands.follow_path(path, speed=0.9) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Each of robots 3-4 is within 0.1 m of one of the right-side points."""
        xmin, ymin, xmax, ymax = state.region(1).bounds
        slots = [(xmax + 0.5, ymin + (k + 0.5) * (ymax - ymin) / 2) for k in range(2)]
        robots = [state.robot(i).position for i in (3, 4)]
        return all(min(math.hypot(x - sx, y - sy) for x, y in robots) <= 0.1 for sx, sy in slots)
    ```
- stage: ready
  text: |
    {"ready": [1]}
- stage: status
  text: |
    {"statuses": {"1": "Success"}}
- stage: ready
  text: |
    {"ready": [3, 4]}
- stage: status
  text: |
    {"statuses": {"3": "Success"}}
- stage: ready
  text: |
    {"ready": [4]}
- stage: status
  text: |
    {"statuses": {"4": "Success", "2": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
