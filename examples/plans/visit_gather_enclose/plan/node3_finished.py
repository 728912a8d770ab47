def finished(state, memory):
    """Robots 3-5 are inside region 3 and nearly stopped."""
    yard = state.region(3)
    for i in (3, 4, 5):
        robot = state.robot(i)
        if not yard.contains(robot.position) or math.hypot(*robot.velocity) > 0.05:
            return False
    return True
