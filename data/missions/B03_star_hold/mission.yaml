id: B03_star_hold
category: B
description: 'Ten robots, one star. Put the robots on the ten corners of a five-pointed star centred at
  (7, 7.5): five tips 2.2 m from the centre, one of them pointing due north, and five inner corners 0.9
  m from the centre, halfway between the tips. Go round the low wall, not through it. When the star is
  complete, everybody holds still for five seconds, and that is the end of the mission.'
limits:
  max_time: 60
world:
  arena:
    xmin: 0
    xmax: 14
    ymin: 0
    ymax: 12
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
  - id: 4
    position:
    - 8.5
    - 1.0
  - id: 5
    position:
    - 4.5
    - 2.0
  - id: 6
    position:
    - 5.5
    - 2.0
  - id: 7
    position:
    - 6.5
    - 2.0
  - id: 8
    position:
    - 7.5
    - 2.0
  - id: 9
    position:
    - 8.5
    - 2.0
  obstacles:
  - id: 0
    polygon:
    - - 5.6
      - 3.4
    - - 8.4
      - 3.4
    - - 8.4
      - 3.8
    - - 5.6
      - 3.8
