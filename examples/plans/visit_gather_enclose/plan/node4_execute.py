def execute(state, lib, memory):
    """All six robots take evenly spaced places 0.5 m outside region 3."""
    ids = [0, 1, 2, 3, 4, 5]
    if "spots" not in memory:
        spots = lib.goals.surround_region(state.region(3), n=6, standoff=0.5)
        order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
        memory["spots"] = [list(spots[k]) for k in order]
    return {rid: lib.commands.go_to(spot, speed=0.6) for rid, spot in zip(ids, memory["spots"])}
