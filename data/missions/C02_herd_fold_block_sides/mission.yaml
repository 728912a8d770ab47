id: C02_herd_fold_block_sides
category: C
description: All five robots herd the nine purple sheep into the fold (region 1). When every sheep
  is inside, the three robots that started furthest west block the fold's left side and the other
  two block its right side, each group standing in a line about half a metre outside that side and
  spread evenly along it, so the flock stays in the fold. The mission is over once both sides are
  blocked.
limits:
  max_time: 70
world:
  arena: {xmin: 0, xmax: 16, ymin: 0, ymax: 12}
  dt: 0.05
  seed: 5
  herding: {detection_radius: 2.2}
  robots:
  - {id: 0, position: [1.0, 1.0], max_speed: 1.2}
  - {id: 1, position: [2.5, 1.0], max_speed: 1.2}
  - {id: 2, position: [4.0, 1.0], max_speed: 1.2}
  - {id: 3, position: [5.5, 1.0], max_speed: 1.2}
  - {id: 4, position: [7.0, 1.0], max_speed: 1.2}
  objects:
  - {id: 0, kind: herdable, position: [5.0, 4.4]}
  - {id: 1, kind: herdable, position: [5.6, 4.0]}
  - {id: 2, kind: herdable, position: [6.2, 4.6]}
  - {id: 3, kind: herdable, position: [5.3, 5.1]}
  - {id: 4, kind: herdable, position: [6.0, 5.4]}
  - {id: 5, kind: herdable, position: [6.6, 4.1]}
  - {id: 6, kind: herdable, position: [4.7, 4.9]}
  - {id: 7, kind: herdable, position: [5.8, 4.8]}
  - {id: 8, kind: herdable, position: [6.4, 5.2]}
  regions:
  - id: 0
    name: gate
    circle: {center: [2.0, 10.0], radius: 0.8}
  - id: 1
    name: fold
    polygon: [[9.0, 5.6], [13.0, 5.6], [13.0, 9.6], [9.0, 9.6]]
  obstacles:
  - id: 0
    circle: {center: [13.5, 2.5], radius: 0.7}
