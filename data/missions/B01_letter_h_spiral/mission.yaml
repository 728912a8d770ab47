id: B01_letter_h_spiral
category: B
description: 'All seven robots form the letter H centred at (7, 5): two vertical bars of three robots,
  2.4 m apart and 2.4 m tall, joined by one robot in the middle. Once the H stands, robot 0 leaves it
  and flies an outward spiral of three turns around the point (2.5, 5), its radius growing evenly to 1.5
  m, at no more than 0.6 m/s.'
limits:
  max_time: 120
world:
  arena:
    xmin: 0
    xmax: 11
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
    - 4.0
    - 1.0
  - id: 4
    position:
    - 5.0
    - 1.0
  - id: 5
    position:
    - 6.0
    - 1.0
  - id: 6
    position:
    - 7.0
    - 1.0
