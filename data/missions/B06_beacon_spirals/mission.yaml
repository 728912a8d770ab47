id: B06_beacon_spirals
category: B
description: 'six robots, six orange beacons. send one robot to each beacon (no two to the same one).
  when a robot gets to its beacon it searches round it with an inward spiral: start 1.2 m due east of
  the beacon and circle counter-clockwise, closing in evenly, two full turns, finishing right on top of
  the beacon. keep it at 0.5 m/s or slower while spiralling, and stay out of the pit. the mission''s done
  when all six spirals are finished.'
limits:
  max_time: 70
world:
  arena:
    xmin: 0
    xmax: 20
    ymin: 0
    ymax: 14
  dt: 0.05
  robots:
  - id: 0
    position:
    - 1.0
    - 4.5
  - id: 1
    position:
    - 1.0
    - 5.5
  - id: 2
    position:
    - 1.0
    - 6.5
  - id: 3
    position:
    - 1.0
    - 7.5
  - id: 4
    position:
    - 1.0
    - 8.5
  - id: 5
    position:
    - 1.0
    - 9.5
  objects:
  - id: 0
    kind: static
    position:
    - 4.0
    - 11.0
    color: orange
  - id: 1
    kind: static
    position:
    - 10.0
    - 11.5
    color: orange
  - id: 2
    kind: static
    position:
    - 16.0
    - 11.0
    color: orange
  - id: 3
    kind: static
    position:
    - 4.0
    - 3.0
    color: orange
  - id: 4
    kind: static
    position:
    - 10.0
    - 2.5
    color: orange
  - id: 5
    kind: static
    position:
    - 16.0
    - 3.0
    color: orange
  regions:
  - id: 0
    name: pit
    forbidden: true
    polygon:
    - - 6.0
      - 5.5
    - - 14.0
      - 5.5
    - - 14.0
      - 8.5
    - - 6.0
      - 8.5
  obstacles:
  - id: 0
    polygon:
    - - 17.5
      - 6.0
    - - 18.5
      - 6.0
    - - 18.5
      - 8.0
    - - 17.5
      - 8.0
