id: C03_meadow_sweep_guard
category: C
description: |-
  Plan for today:
  - robots 0 to 3 sweep the meadow (region 0) in parallel lanes until at least 60% of it has been seen;
  - meanwhile the other three stand guard at the gate (region 1), in a row with 0.8 m between neighbours;
  - when both jobs are done, everybody comes back to the base (region 2) and gathers there.
  The mission is complete when all seven robots are gathered inside the base.
limits:
  max_time: 90
world:
  arena: {xmin: 0, xmax: 20, ymin: 0, ymax: 14}
  dt: 0.05
  robots:
  - {id: 0, position: [1.6, 1.8]}
  - {id: 1, position: [2.4, 1.8]}
  - {id: 2, position: [3.2, 1.8]}
  - {id: 3, position: [4.0, 1.8]}
  - {id: 4, position: [1.6, 2.8]}
  - {id: 5, position: [2.4, 2.8]}
  - {id: 6, position: [3.2, 2.8]}
  regions:
  - id: 0
    name: meadow
    polygon: [[7.0, 3.0], [18.5, 3.0], [18.5, 11.0], [12.0, 13.0], [7.0, 11.0]]
  - id: 1
    name: gate
    circle: {center: [3.0, 12.0], radius: 1.0}
  - id: 2
    name: base
    circle: {center: [2.8, 2.4], radius: 1.6}
  obstacles:
  - id: 0
    circle: {center: [13.0, 7.5], radius: 0.8}
  - id: 1
    polygon: [[4.6, 6.0], [6.0, 6.0], [6.0, 8.5], [4.6, 8.5]]
