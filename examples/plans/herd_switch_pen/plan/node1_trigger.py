def trigger(state, memory):
    """A robot within 1 m of the lake."""
    lake = state.region(1)
    return any(lake.distance(robot.position) < 1.0 for robot in state.robots)
