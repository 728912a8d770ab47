id: B04_dock_approach_sides
category: B
description: |-
  Park the four robots on their charging pads. The connectors only mate one way, so each robot
  must drive the last metre straight in from the side given, at no more than 0.25 m/s:
    robot 0 -> pad A, coming in from the north
    robot 1 -> pad C, from the south
    robot 2 -> pad B, from the east
    robot 3 -> pad D, from the west
  Mind the crate and the pillar. Done when all four are parked on their pads.
limits:
  max_time: 60
world:
  arena:
    xmin: 0
    xmax: 12
    ymin: 0
    ymax: 8
  dt: 0.05
  robots:
  - id: 0
    position:
    - 4.5
    - 1.0
  - id: 1
    position:
    - 5.5
    - 1.0
  - id: 2
    position:
    - 6.5
    - 1.0
  - id: 3
    position:
    - 7.5
    - 1.0
  regions:
  - id: 0
    name: pad A
    circle:
      center:
      - 2.5
      - 5.5
      radius: 0.25
  - id: 1
    name: pad B
    circle:
      center:
      - 10.0
      - 6.0
      radius: 0.25
  - id: 2
    name: pad C
    circle:
      center:
      - 6.0
      - 6.6
      radius: 0.25
  - id: 3
    name: pad D
    circle:
      center:
      - 9.5
      - 2.0
      radius: 0.25
  obstacles:
  - id: 0
    polygon:
    - - 5.0
      - 3.0
    - - 7.0
      - 3.0
    - - 7.0
      - 5.0
    - - 5.0
      - 5.0
  - id: 1
    circle:
      center:
      - 9.5
      - 3.8
      radius: 0.4
