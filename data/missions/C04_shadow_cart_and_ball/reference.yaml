# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robots 0, 1 follow object 0 (the red cart, moving along a loop at 0.4 m/s): goals 0.6 m around
        it, the first behind it, until both have stayed within 1.0 m of it for 20 s without a break
        (the clock starts when both are first within 1.0 m).
    [2] Robot 2 follows object 1 (the blue ball, bouncing at about 0.37 m/s): a goal 0.6 m behind it,
        until it has stayed within 1.0 m of it for 20 s without a break (the clock starts when it is
        first within 1.0 m).
    [3] Robots 0, 1, 2 park in region 0 (the garage): three points 0.6 m apart around its centre
        (11, 7), crossing-free allocation, until all three are inside region 0 and stopped.

    Dependencies:
    ([1], [2]) -> [3]

    Triggers:
    - none

    Mission finish condition:
    - [3] is finished: robots 0-2 inside region 0, nearly stopped.

    Assumptions:
    - caught up: whole team first within 1.0 m of its target (text)
    - follow: 0.6 m; cart: 2 goals round it, first behind; ball: 1 behind (choice)
    - 20 s: unbroken from catching up; a break restarts the clock (text)
    - garage: 3 points 0.6 m apart about (11, 7), inside, stopped < 0.05 m/s (text)
    - speeds: 1 m/s shadowing, 0.8 m/s parking; 0.25 m round obstacle 0 (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1], "description": "follow object 0 within 1 m for 20 s"}, {"id": 2, "robots": [2], "description": "follow object 1 within 1 m for 20 s"}, {"id": 3, "robots": [0, 1, 2], "description": "park in region 0"}], "dependencies": [{"task": 3, "after": [1, 2]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "shadow the cart and the ball, then park",
     "children": [
      {
       "idx": 1,
       "node_type": "Parallel",
       "task_name": "shadow both targets",
       "children": [
        {
         "idx": 2,
         "node_type": "Action",
         "task_name": "robots 0-1 shadow the red cart",
         "action_type": "follow_targets",
         "robot_ids": [
          0,
          1
         ],
         "object_ids": [
          0
         ],
         "constraints": "stay within 1 m of the cart",
         "finish_condition": "both robots within 1.0 m of object 0 for 20 s in a row",
         "hints": "follow_targets(robots_per_target=2, standoff=0.6, target_velocities)"
        },
        {
         "idx": 3,
         "node_type": "Action",
         "task_name": "robot 2 shadows the blue ball",
         "action_type": "follow_targets",
         "robot_ids": [
          2
         ],
         "object_ids": [
          1
         ],
         "constraints": "stay within 1 m of the ball",
         "finish_condition": "robot 2 within 1.0 m of object 1 for 20 s in a row",
         "hints": "follow_targets(standoff=0.6, target_velocities)"
        }
       ]
      },
      {
       "idx": 4,
       "node_type": "Action",
       "task_name": "robots 0-2 park in the garage",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1,
        2
       ],
       "region_ids": [
        0
       ],
       "finish_condition": "robots 0-2 inside region 0 and stopped",
       "hints": "gather(garage centre, n=3, spacing=0.6), min_conflict"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 0-1 keep to two points 0.6 m around the cart, the first right behind it."""
        ids = [0, 1]
        cart = state.object(0)
        goals = lib.goals.follow_targets([cart.position], robots_per_target=2, standoff=0.6,
                                         target_velocities=[cart.velocity])
        order = lib.alloc.min_conflict([state.robot(i).position for i in ids], goals)
        return {rid: lib.commands.go_to(goals[k]) for rid, k in zip(ids, order)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Both robots have stayed within 1.0 m of the cart for 20 s in a row."""
        cx, cy = state.object(0).position
        close = all(math.hypot(state.robot(i).position[0] - cx, state.robot(i).position[1] - cy) <= 1.0
                    for i in (0, 1))
        if not close:
            memory["since"] = None
            return False
        if memory.get("since") is None:
            memory["since"] = state.time
        return state.time - memory["since"] >= 20.0
    ```

    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Robot 2 keeps 0.6 m behind the ball."""
        ball = state.object(1)
        goal = lib.goals.follow_targets([ball.position], standoff=0.6, target_velocities=[ball.velocity])[0]
        return {2: lib.commands.go_to(goal)}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Robot 2 has stayed within 1.0 m of the ball for 20 s in a row."""
        bx, by = state.object(1).position
        x, y = state.robot(2).position
        if math.hypot(x - bx, y - by) > 1.0:
            memory["since"] = None
            return False
        if memory.get("since") is None:
            memory["since"] = state.time
        return state.time - memory["since"] >= 20.0
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Robots 0-2 are parked: inside the garage (region 0) and nearly stopped."""
        garage = state.region(0)
        return all(garage.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: code
  text: |
    ```python
    # node 4 execute
    def execute(state, lib, memory):
        """The three robots park on points 0.6 m apart in the garage, on paths around the bench."""
        ids = [0, 1, 2]
        if "paths" not in memory:
            spots = lib.goals.gather(state.region(0).centroid, n=3, spacing=0.6)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [
                [[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k], max_speed=0.8)]
                for i, k in zip(ids, order)
            ]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 4 finished
    def finished(state, memory):
        """Robots 0-2 are inside the garage and nearly stopped."""
        garage = state.region(0)
        return all(garage.contains(state.robot(i).position) and math.hypot(*state.robot(i).velocity) < 0.05
                   for i in (0, 1, 2))
    ```
- stage: ready
  text: |
    {"ready": [2, 3]}
- stage: status
  text: |
    {"statuses": {"2": "Success"}}
- stage: ready
  text: |
    {"ready": [3]}
- stage: status
  text: |
    {"statuses": {"3": "Success", "1": "Success"}}
- stage: ready
  text: |
    {"ready": [4]}
- stage: status
  text: |
    {"statuses": {"4": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
