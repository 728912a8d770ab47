id: C06_intruder_escort_tower_ring
category: C
description: The four robots in the guard house (region 2) wait there until the intruder (object 0)
  enters the courtyard (region 1); from that moment they escort it, each staying within 1.2 m of it,
  for fifteen seconds. Meanwhile the other six robots spread evenly around the tower (region 3), one
  metre outside its edge. The mission ends when the escort is over and the ring around the tower
  stands.
limits:
  max_time: 70
world:
  arena: {xmin: 0, xmax: 18, ymin: 0, ymax: 14}
  dt: 0.05
  robots:
  - {id: 0, position: [15.0, 12.5]}
  - {id: 1, position: [16.0, 12.5]}
  - {id: 2, position: [15.0, 11.5]}
  - {id: 3, position: [16.0, 11.5]}
  - {id: 4, position: [0.8, 6.0]}
  - {id: 5, position: [0.8, 7.0]}
  - {id: 6, position: [0.8, 8.0]}
  - {id: 7, position: [0.8, 9.0]}
  - {id: 8, position: [0.8, 10.0]}
  - {id: 9, position: [0.8, 11.0]}
  objects:
  - id: 0
    kind: target
    color: black
    position: [6.0, 10.7]
    motion:
      path: [[2.0, 12.0], [8.0, 10.0], [12.0, 7.0], [16.0, 2.0]]
      speed: 0.35
      loop: false
  regions:
  - id: 1
    name: courtyard
    polygon: [[10.0, 5.0], [14.0, 5.0], [14.0, 9.0], [10.0, 9.0]]
  - id: 2
    name: guard house
    circle: {center: [15.5, 12.0], radius: 1.2}
  - id: 3
    name: tower
    circle: {center: [4.5, 4.5], radius: 1.0}
  obstacles:
  - id: 0
    polygon: [[12.0, 11.0], [13.0, 11.0], [13.0, 12.8], [12.0, 12.8]]
  - id: 1
    circle: {center: [8.5, 2.5], radius: 0.8}
