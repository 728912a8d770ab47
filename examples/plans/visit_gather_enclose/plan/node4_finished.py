def finished(state, memory):
    """Six robots sit 0.5 m (+-0.1 m) outside region 3, no angular gap over 75 degrees."""
    cx, cy = state.region(3).centroid
    radius = 1.5
    angles = []
    for robot in state.robots:
        x, y = robot.position
        if abs(math.hypot(x - cx, y - cy) - radius) > 0.1:
            return False
        angles.append(math.atan2(y - cy, x - cx))
    angles = sorted(angles)
    gaps = [b - a for a, b in zip(angles, angles[1:])] + [angles[0] + 2 * math.pi - angles[-1]]
    return max(gaps) < math.radians(75)
