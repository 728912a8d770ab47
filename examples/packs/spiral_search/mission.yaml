id: spiral_search
category: B
description: |-
  Spiral search of the three survey plots (regions 0, 1 and 2) with the three robots, one robot per
  plot (split them so that the total drive is shortest). Each robot drives to the centre of its plot
  and searches it along an outward spiral: counter-clockwise, loops 0.5 m apart, three full turns, so
  that it ends 1.5 m due east of the centre; no faster than 0.5 m/s on the spiral. Keep clear of the
  shed and the tree. Once all three plots have been searched, every robot drives back to where it
  started; the mission is done when all three are home.
packs:
- ../patterns.py
limits:
  max_time: 150
world:
  arena:
    xmin: 0
    xmax: 18
    ymin: 0
    ymax: 12
  dt: 0.05
  robots:
  - id: 0
    position:
    - 1.0
    - 2.5
  - id: 1
    position:
    - 1.0
    - 6.0
  - id: 2
    position:
    - 1.0
    - 9.5
  regions:
  - id: 0
    name: west plot
    polygon:
    - - 4.0
      - 7.5
    - - 8.0
      - 7.5
    - - 8.0
      - 11.5
    - - 4.0
      - 11.5
  - id: 1
    name: south plot
    polygon:
    - - 8.0
      - 1.0
    - - 12.0
      - 1.0
    - - 12.0
      - 5.0
    - - 8.0
      - 5.0
  - id: 2
    name: east plot
    polygon:
    - - 13.0
      - 6.0
    - - 17.0
      - 6.0
    - - 17.0
      - 10.0
    - - 13.0
      - 10.0
  obstacles:
  - id: 0
    polygon:
    - - 5.0
      - 2.0
    - - 6.5
      - 2.0
    - - 6.5
      - 4.5
    - - 5.0
      - 4.5
  - id: 1
    circle:
      center:
      - 11.5
      - 7.0
      radius: 0.4
