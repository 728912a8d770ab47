def finished(state, memory):
    """Every sheep is inside the east pen."""
    pen = state.region(0)
    return all(pen.contains(o.position) for o in state.objects if o.kind == "herdable")
