def mission_finished(state, memory):
    """The enclosure of region 3 is complete: six robots evenly around it and stopped."""
    cx, cy = state.region(3).centroid
    angles = []
    for robot in state.robots:
        x, y = robot.position
        if abs(math.hypot(x - cx, y - cy) - 1.5) > 0.1 or math.hypot(*robot.velocity) > 0.05:
            return False
        angles.append(math.atan2(y - cy, x - cx))
    angles = sorted(angles)
    gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
    return max(gaps) < math.radians(75)
