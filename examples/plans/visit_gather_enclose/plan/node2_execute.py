def execute(state, lib, memory):
    """Robots 0-2 each drive to the centre of one of regions 0, 1, 2 (crossing-free allocation)."""
    ids = [0, 1, 2]
    if "goals" not in memory:
        starts = [state.robot(i).position for i in ids]
        centres = [state.region(r).centroid for r in (0, 1, 2)]
        order = lib.alloc.min_conflict(starts, centres)
        memory["goals"] = [list(centres[k]) for k in order]
    planner = lib.motion.PathPlanner(state.world, clearance=0.3)
    if "paths" not in memory:
        memory["paths"] = [
            [[w.x, w.y] for w in planner.path(state.robot(i).position, goal)]
            for i, goal in zip(ids, memory["goals"])
        ]
    return {rid: lib.commands.follow_path(path) for rid, path in zip(ids, memory["paths"])}
