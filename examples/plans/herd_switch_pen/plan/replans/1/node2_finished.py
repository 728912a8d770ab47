def finished(state, memory):
    """Every sheep is inside the south pen."""
    pen = state.region(2)
    return all(pen.contains(o.position) for o in state.objects if o.kind == "herdable")
