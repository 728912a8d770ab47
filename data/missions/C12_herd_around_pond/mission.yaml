id: C12_herd_around_pond
category: C
description: Three sheepdog robots bring the ten white sheep into the east pen (region 0). The pond
  (region 1) lies between the flock and the pen; neither the robots nor any sheep may enter it. The
  mission is over when every sheep is inside the pen.
limits:
  max_time: 120
world:
  arena: {xmin: 0, xmax: 16, ymin: 0, ymax: 10}
  dt: 0.05
  seed: 5
  robots:
  - {id: 0, position: [1.0, 4.0], max_speed: 1.2}
  - {id: 1, position: [1.0, 5.0], max_speed: 1.2}
  - {id: 2, position: [1.0, 6.0], max_speed: 1.2}
  objects:
  - {id: 0, kind: herdable, color: white, position: [4.2, 4.6]}
  - {id: 1, kind: herdable, color: white, position: [4.6, 5.1]}
  - {id: 2, kind: herdable, color: white, position: [4.1, 5.5]}
  - {id: 3, kind: herdable, color: white, position: [5.0, 4.5]}
  - {id: 4, kind: herdable, color: white, position: [4.9, 5.7]}
  - {id: 5, kind: herdable, color: white, position: [5.3, 5.2]}
  - {id: 6, kind: herdable, color: white, position: [3.8, 5.0]}
  - {id: 7, kind: herdable, color: white, position: [4.5, 4.2]}
  - {id: 8, kind: herdable, color: white, position: [5.4, 4.8]}
  - {id: 9, kind: herdable, color: white, position: [4.4, 6.0]}
  regions:
  - id: 0
    name: east pen
    circle: {center: [13.5, 5.0], radius: 1.5}
  - id: 1
    name: pond
    forbidden: true
    circle: {center: [8.6, 4.8], radius: 1.2}
