id: A01_visit_gather_enclose
category: A
description: The left three robots visit regions 0, 1 and 2, one region each, while the right three gather
  around region 3. Afterwards all six robots enclose region 3, standing evenly around it about half a
  metre outside its edge.
limits:
  max_time: 90
world:
  arena:
    xmin: 0
    xmax: 12
    ymin: 0
    ymax: 10
  dt: 0.05
  robots:
  - id: 0
    position:
    - 1.0
    - 1.0
  - id: 1
    position:
    - 2.0
    - 1.0
  - id: 2
    position:
    - 3.0
    - 1.0
  - id: 3
    position:
    - 9.0
    - 1.0
  - id: 4
    position:
    - 10.0
    - 1.0
  - id: 5
    position:
    - 11.0
    - 1.0
  regions:
  - id: 0
    name: north-west
    circle:
      center:
      - 2.0
      - 8.5
      radius: 0.6
  - id: 1
    name: north
    circle:
      center:
      - 6.0
      - 8.5
      radius: 0.6
  - id: 2
    name: north-east
    circle:
      center:
      - 10.0
      - 8.5
      radius: 0.6
  - id: 3
    name: yard
    circle:
      center:
      - 6.0
      - 4.5
      radius: 1.0
  obstacles:
  - id: 0
    polygon:
    - - 4.0
      - 6.0
    - - 4.6
      - 6.0
    - - 4.6
      - 7.0
    - - 4.0
      - 7.0
