def execute(state, lib, memory):
    """Robot 0 flies to the spiral's centre, then an Archimedean spiral of 3 turns out to 1.5 m."""
    cx, cy = 2.5, 5.0
    turns, outer, n = 3, 1.5, 90
    points = [(cx, cy)]
    for k in range(1, n + 1):
        a = 2 * math.pi * turns * k / n
        r = outer * k / n
        points.append((cx + r * math.cos(a), cy + r * math.sin(a)))
    return {0: lib.commands.follow_path(points, speed=0.6, tolerance=0.05)}
