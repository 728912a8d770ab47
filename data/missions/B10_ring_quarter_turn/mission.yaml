id: B10_ring_quarter_turn
category: B
description: 'Eight robots are waiting by the west wall. Ring them round the tower: 2 m from its centre,
  evenly spaced, one of them due east of the tower. When the ring is complete, turn the whole ring a quarter
  turn anticlockwise: every robot slides along the circle (no cutting across), all together so that they
  stay evenly spaced, at no more than 0.3 m/s, and then stops. Done when each robot has gone a quarter
  of the way round.'
limits:
  max_time: 60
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
    - 3.5
  - id: 1
    position:
    - 1.0
    - 4.5
  - id: 2
    position:
    - 1.0
    - 5.5
  - id: 3
    position:
    - 1.0
    - 6.5
  - id: 4
    position:
    - 2.0
    - 3.5
  - id: 5
    position:
    - 2.0
    - 4.5
  - id: 6
    position:
    - 2.0
    - 5.5
  - id: 7
    position:
    - 2.0
    - 6.5
  obstacles:
  - id: 0
    circle:
      center:
      - 7.0
      - 5.0
      radius: 1.0
