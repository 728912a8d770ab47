def finished(state, memory):
    """Every region 0-2 has one of robots 0-2 within 0.15 m of its centre."""
    robots = [state.robot(i).position for i in (0, 1, 2)]
    for r in (0, 1, 2):
        cx, cy = state.region(r).centroid
        if min(math.hypot(x - cx, y - cy) for x, y in robots) > 0.15:
            return False
    return True
