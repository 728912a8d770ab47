def finished(state, memory):
    """Robot 0 has passed, in order, every 10th point of the spiral (within 0.12 m)."""
    cx, cy = 2.5, 5.0
    checkpoints = []
    for k in range(0, 91, 10):
        a = 2 * math.pi * 3 * k / 90
        r = 1.5 * k / 90
        checkpoints.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    reached = memory.get("reached", 0)
    x, y = state.robot(0).position
    if reached < len(checkpoints):
        px, py = checkpoints[reached]
        if math.hypot(x - px, y - py) < 0.12:
            reached += 1
    memory["reached"] = reached
    return reached == len(checkpoints)
