def execute(state, lib, memory):
    """Robots 3-5 gather on points 0.6 m apart around the centre of region 3."""
    ids = [3, 4, 5]
    spots = lib.goals.gather(state.region(3).centroid, n=3, spacing=0.6)
    order = lib.alloc.min_conflict([state.robot(i).position for i in ids], spots)
    return {rid: lib.commands.go_to(spots[k], speed=0.8) for rid, k in zip(ids, order)}
