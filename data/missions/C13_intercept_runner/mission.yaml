id: C13_intercept_runner
category: C
description: |-
  The runner (object 0) is making for the gate (region 1) at half a metre per second, and it bolts
  away from any robot that comes within 2.5 m of it, at 0.8 m/s. Robots 0, 1 and 2 have to catch it
  before it gets to the gate: a robot that comes within 0.4 m of the runner catches it, and it stops
  where it is. The mission is over as soon as the runner is caught.
limits:
  max_time: 60
world:
  arena: {xmin: 0, xmax: 16, ymin: 0, ymax: 10}
  dt: 0.05
  robots:
  - {id: 0, position: [6.0, 0.8]}
  - {id: 1, position: [8.0, 0.8]}
  - {id: 2, position: [10.0, 0.8]}
  objects:
  - id: 0
    kind: target
    color: orange
    position: [2.0, 5.0]
    motion:
      goal_region: 1
      speed: 0.5
      flee: {radius: 2.5, speed: 0.8}
      capture_radius: 0.4
  regions:
  - id: 1
    name: gate
    polygon: [[14.5, 3.5], [16.0, 3.5], [16.0, 6.5], [14.5, 6.5]]
  obstacles:
  - id: 0
    polygon: [[7.0, 7.0], [8.0, 7.0], [8.0, 8.5], [7.0, 8.5]]
