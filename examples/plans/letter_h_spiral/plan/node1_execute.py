def execute(state, lib, memory):
    """The seven robots take the points of a letter H (grid step 1.2 m) centred at (7, 5)."""
    ids = [0, 1, 2, 3, 4, 5, 6]
    grid = [(0, 0), (0, 1), (0, 2), (1, 1), (2, 0), (2, 1), (2, 2)]
    if "slots" not in memory:
        points = lib.goals.shape_formation(grid, (7.0, 5.0), scale=1.2)
        order = lib.alloc.min_conflict([state.robot(i).position for i in ids], points)
        memory["slots"] = [list(points[k]) for k in order]
    return {rid: lib.commands.go_to(slot, speed=0.8) for rid, slot in zip(ids, memory["slots"])}
