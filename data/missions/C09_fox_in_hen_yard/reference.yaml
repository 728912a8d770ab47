# Scripted LLM responses for this mission, served per stage in call order.
# Fixtures: well-formed answers a strong model would give, not a model's output.
model: reference
responses:
- stage: standardise
  text: |
    MISSION (standardised)

    Tasks:
    [1] Robot 0 patrols the north fence back and forth between (1, 5.3) and (7, 5.3), and robot 1 the
        west fence between (0.6, 2) and (0.6, 5.2), looping; this task has no finish of its own (it
        ends by its trigger).

    Dependencies:
    none ([1] starts at once)

    Triggers:
    - while [1] runs: if object 0 (the fox) is inside region 0 (the hen yard) then stop [1] and start
      [2] Robots 0, 1 chase object 0: two goals 0.5 m around it, the first behind it, until both have
          stayed within 1.0 m of it for 10 s without a break (the clock starts when both are first
          within 1.0 m);
      [3] Robots 0, 1 go to region 2 (the kennel): two points 0.6 m apart around its centre (1.3, 0.9),
          crossing-free allocation, until both are inside region 2 and stopped;
      with ([2]) -> [3].

    Mission finish condition:
    - [3] is finished: robots 0 and 1 inside region 2, nearly stopped.

    Assumptions:
    - patrol: each loops its fence at 0.8 m/s from its start (choice)
    - fox gets in: object 0's centre inside region 0 (choice)
    - chase: 2 goals 0.5 m round the fox, first behind (follow)
    - 10 s: unbroken from both within 1.0 m; a break restarts (text)
    - kennel: 2 points 0.6 m apart at (1.3, 0.9), stopped < 0.05 m/s inside (choice)
    - speeds: 1 m/s chasing, 0.8 m/s to kennel; 0.25 m round obstacle 0 (choice)
- stage: dependencies
  text: |
    {"tasks": [{"id": 1, "robots": [0, 1], "description": "patrol the north and west fences"}], "dependencies": []}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "guard the hen house",
     "children": [
      {
       "idx": 1,
       "node_type": "Action",
       "task_name": "robots 0-1 patrol the fences",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1
       ],
       "object_ids": [
        0
       ],
       "region_ids": [
        0
       ],
       "points": [
        [
         1.0,
         5.3
        ],
        [
         7.0,
         5.3
        ],
        [
         0.6,
         2.0
        ],
        [
         0.6,
         5.2
        ]
       ],
       "trigger_condition": "object 0 (the fox) inside region 0 (the hen yard)",
       "finish_condition": "none: ends only by its trigger",
       "hints": "robot 0 loops (1, 5.3)-(7, 5.3), robot 1 loops (0.6, 2)-(0.6, 5.2): follow_path(loop=True)"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 1 execute
    def execute(state, lib, memory):
        """Robot 0 loops along the north fence, robot 1 along the west fence."""
        north = [(1.0, 5.3), (7.0, 5.3)]
        west = [(0.6, 2.0), (0.6, 5.2)]
        return {0: lib.commands.follow_path(north, speed=0.8, loop=True),
                1: lib.commands.follow_path(west, speed=0.8, loop=True)}
    ```

    ```python
    # node 1 trigger
    def trigger(state, memory):
        """The fox is inside the hen yard."""
        return state.region(0).contains(state.object(0).position)
    ```

    ```python
    # node 1 finished
    def finished(state, memory):
        """Patrolling has no finish of its own: only the trigger ends it."""
        return False
    ```

    ```python
    # mission_finished
    def mission_finished(state, memory):
        """Both robots are in the kennel (region 2) and nearly stopped."""
        kennel = state.region(2)
        return all(kennel.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: replan
  text: |
    {"tasks": [{"id": 2, "robots": [0, 1], "description": "chase object 0 within 1 m for 10 s"}, {"id": 3, "robots": [0, 1], "description": "go back to region 2 (the kennel)"}], "dependencies": [{"task": 3, "after": [2]}]}
- stage: tree
  text: |
    {
     "idx": 0,
     "node_type": "Sequence",
     "task_name": "chase the fox out of the hen yard, then back to the kennel",
     "children": [
      {
       "idx": 2,
       "node_type": "Action",
       "task_name": "robots 0-1 chase the fox for 10 s",
       "action_type": "follow_targets",
       "robot_ids": [
        0,
        1
       ],
       "object_ids": [
        0
       ],
       "constraints": "each within 1 m of the fox",
       "finish_condition": "both robots within 1.0 m of object 0 for 10 s in a row",
       "hints": "follow_targets(robots_per_target=2, standoff=0.5, target_velocities)"
      },
      {
       "idx": 3,
       "node_type": "Action",
       "task_name": "robots 0-1 go back to the kennel",
       "action_type": "visit_points",
       "robot_ids": [
        0,
        1
       ],
       "region_ids": [
        2
       ],
       "finish_condition": "robots 0 and 1 inside region 2 and stopped",
       "hints": "gather(kennel centre, n=2, spacing=0.6), min_conflict"
      }
     ]
    }
- stage: code
  text: |
    ```python
    # node 2 execute
    def execute(state, lib, memory):
        """Robots 0-1 keep to two points 0.5 m around the fox, the first right behind it."""
        fox = state.object(0)
        goals = lib.goals.follow_targets([fox.position], robots_per_target=2, standoff=0.5,
                                         target_velocities=[fox.velocity])
        order = lib.alloc.min_conflict([state.robot(i).position for i in (0, 1)], goals)
        return {rid: lib.commands.go_to(goals[k]) for rid, k in zip((0, 1), order)}
    ```

    ```python
    # node 2 finished
    def finished(state, memory):
        """Both robots have stayed within 1.0 m of the fox for 10 s in a row."""
        fx, fy = state.object(0).position
        close = all(math.hypot(r.position[0] - fx, r.position[1] - fy) <= 1.0 for r in state.robots)
        if not close:
            memory["since"] = None
            return False
        if memory.get("since") is None:
            memory["since"] = state.time
        return state.time - memory["since"] >= 10.0
    ```
- stage: code
  text: |
    ```python
    # node 3 execute
    def execute(state, lib, memory):
        """Both robots go to two points 0.6 m apart in the kennel, on paths around the well."""
        ids = [0, 1]
        if "paths" not in memory:
            spots = lib.goals.gather(state.region(2).centroid, n=2, spacing=0.6)
            order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
            planner = lib.motion.PathPlanner(state.world, clearance=0.25)
            memory["paths"] = [[[w.x, w.y] for w in planner.path(state.robot(i).position, spots[k], max_speed=0.8)]
                               for i, k in zip(ids, order)]
        return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
    ```

    ```python
    # node 3 finished
    def finished(state, memory):
        """Both robots are inside the kennel and nearly stopped."""
        kennel = state.region(2)
        return all(kennel.contains(r.position) and math.hypot(*r.velocity) < 0.05 for r in state.robots)
    ```
- stage: ready
  text: |
    {"ready": [1]}
- stage: ready
  text: |
    {"ready": [2]}
- stage: status
  text: |
    {"statuses": {"2": "Success"}}
- stage: ready
  text: |
    {"ready": [3]}
- stage: status
  text: |
    {"statuses": {"3": "Success", "0": "Success"}}
- stage: ready
  text: |
    {"ready": []}
