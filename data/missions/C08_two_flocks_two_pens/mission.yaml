id: C08_two_flocks_two_pens
category: C
description: Three sheepdog robots. First they bring the six white sheep into the north-east pen
  (region 0); only then do they go for the seven orange ones and bring them into the south-west pen
  (region 1). Nobody may enter the pond (region 2). The job is done when every white sheep is in the
  north-east pen and every orange sheep in the south-west pen.
limits:
  max_time: 70
world:
  arena: {xmin: 0, xmax: 18, ymin: 0, ymax: 12}
  dt: 0.05
  seed: 11
  herding: {n_neighbors: 5}
  robots:
  - {id: 0, position: [1.0, 9.0], max_speed: 1.3}
  - {id: 1, position: [1.0, 10.0], max_speed: 1.3}
  - {id: 2, position: [1.0, 11.0], max_speed: 1.3}
  objects:
  - {id: 0, kind: herdable, color: white, position: [6.6, 9.7]}
  - {id: 1, kind: herdable, color: white, position: [7.0, 10.1]}
  - {id: 2, kind: herdable, color: white, position: [7.4, 9.6]}
  - {id: 3, kind: herdable, color: white, position: [6.9, 9.3]}
  - {id: 4, kind: herdable, color: white, position: [7.3, 10.5]}
  - {id: 5, kind: herdable, color: white, position: [6.5, 10.3]}
  - {id: 6, kind: herdable, color: orange, position: [10.1, 2.2]}
  - {id: 7, kind: herdable, color: orange, position: [10.5, 2.6]}
  - {id: 8, kind: herdable, color: orange, position: [10.9, 2.1]}
  - {id: 9, kind: herdable, color: orange, position: [10.3, 1.8]}
  - {id: 10, kind: herdable, color: orange, position: [10.7, 2.9]}
  - {id: 11, kind: herdable, color: orange, position: [11.1, 2.5]}
  - {id: 12, kind: herdable, color: orange, position: [9.9, 2.7]}
  regions:
  - id: 0
    name: north-east pen
    polygon: [[14.0, 8.0], [18.0, 8.0], [18.0, 12.0], [14.0, 12.0]]
  - id: 1
    name: south-west pen
    polygon: [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]]
  - id: 2
    name: pond
    forbidden: true
    circle: {center: [9.5, 6.2], radius: 1.0}
