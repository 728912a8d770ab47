def execute(state, lib, memory):
    """Strombom herding of the sheep still outside the east pen."""
    ids = [0, 1, 2, 3]
    pen = state.region(0)
    outside = [o.position for o in state.objects if o.kind == "herdable" and not pen.contains(o.position)]
    goals = lib.goals.herd([state.robot(i).position for i in ids], outside, pen.centroid)
    return {rid: lib.commands.go_to(goal) for rid, goal in zip(ids, goals)}
