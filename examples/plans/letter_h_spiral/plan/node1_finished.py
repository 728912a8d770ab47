def finished(state, memory):
    """Every point of the H has a robot within 0.1 m."""
    slots = [(5.8, 3.8), (5.8, 5.0), (5.8, 6.2), (7.0, 5.0), (8.2, 3.8), (8.2, 5.0), (8.2, 6.2)]
    for sx, sy in slots:
        if min(math.hypot(r.position[0] - sx, r.position[1] - sy) for r in state.robots) > 0.1:
            return False
    return True
