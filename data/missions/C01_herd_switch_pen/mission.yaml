id: C01_herd_switch_pen
category: C
description: Four robots herd all the purple sheep into the east pen (region 0). If any robot gets within
  one metre of the lake (region 1, which nobody may enter), the team gives that up and herds the sheep
  into the south pen (region 2) instead. The mission is over when every sheep is inside the pen they are
  being herded to.
limits:
  max_time: 180
world:
  arena:
    xmin: 0
    xmax: 14
    ymin: 0
    ymax: 10
  dt: 0.05
  seed: 3
  robots:
  - id: 0
    position:
    - 1.0
    - 3.0
    max_speed: 1.2
  - id: 1
    position:
    - 1.0
    - 4.5
    max_speed: 1.2
  - id: 2
    position:
    - 1.0
    - 6.0
    max_speed: 1.2
  - id: 3
    position:
    - 1.0
    - 7.5
    max_speed: 1.2
  objects:
  - id: 0
    kind: herdable
    position:
    - 4.6
    - 4.2
  - id: 1
    kind: herdable
    position:
    - 5.1
    - 5.3
  - id: 2
    kind: herdable
    position:
    - 4.3
    - 5.9
  - id: 3
    kind: herdable
    position:
    - 5.6
    - 4.7
  - id: 4
    kind: herdable
    position:
    - 4.9
    - 6.4
  - id: 5
    kind: herdable
    position:
    - 5.8
    - 5.9
  - id: 6
    kind: herdable
    position:
    - 4.0
    - 4.9
  - id: 7
    kind: herdable
    position:
    - 6.2
    - 5.1
  regions:
  - id: 0
    name: east pen
    circle:
      center:
      - 12.0
      - 5.0
      radius: 1.4
  - id: 1
    name: lake
    forbidden: true
    polygon:
    - - 8.0
      - 6.2
    - - 9.6
      - 6.2
    - - 9.6
      - 7.6
    - - 8.0
      - 7.6
  - id: 2
    name: south pen
    circle:
      center:
      - 8.5
      - 1.6
      radius: 1.3
