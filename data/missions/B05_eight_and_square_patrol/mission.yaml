id: B05_eight_and_square_patrol
category: B
description: 'Two patrols at once. Robot 0 flies figure-eights around the two pillars: starting at the
  midpoint between them, a loop of 1 m radius counter-clockwise round the west pillar, then a loop of
  1 m radius clockwise round the east pillar, back to the midpoint; two full eights, never faster than
  0.8 m/s. Meanwhile robot 1 walks the edge of the yard (region 0) clockwise, starting at its south-west
  corner, three full laps at no more than 0.6 m/s. We''re finished when both patrols are complete.'
limits:
  max_time: 80
world:
  arena:
    xmin: 0
    xmax: 10
    ymin: 0
    ymax: 8
  dt: 0.05
  robots:
  - id: 0
    position:
    - 3.5
    - 1.0
  - id: 1
    position:
    - 8.0
    - 1.0
  regions:
  - id: 0
    name: yard
    polygon:
    - - 7.0
      - 3.0
    - - 9.0
      - 3.0
    - - 9.0
      - 5.0
    - - 7.0
      - 5.0
  obstacles:
  - id: 0
    circle:
      center:
      - 2.5
      - 4.0
      radius: 0.35
  - id: 1
    circle:
      center:
      - 4.5
      - 4.0
      radius: 0.35
