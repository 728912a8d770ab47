def mission_finished(state, memory):
    """Every sheep is inside one pen: the east pen (region 0) or the south pen (region 2)."""
    sheep = [o.position for o in state.objects if o.kind == "herdable"]
    return any(all(state.region(r).contains(p) for p in sheep) for r in (0, 2))
