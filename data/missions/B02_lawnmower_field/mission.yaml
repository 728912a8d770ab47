id: B02_lawnmower_field
category: B
description: |-
  Mow the field (region 0) with the three robots, lawnmower style:
  - split the field into three equal strips running east-west; the southernmost robot takes the
    bottom strip, the middle robot the middle strip and the northernmost robot the top strip;
  - in its strip each robot drives straight east-west lanes 0.5 m apart, the first lane 0.25 m above
    the strip's southern edge, each lane from 0.25 m inside the field's west edge to 0.25 m inside its
    east edge, turning round at the ends (first lane eastwards, the next back westwards, and so on);
  - go around the shed and the tree, and never drive faster than 0.8 m/s;
  - the job is done when every robot has finished the last lane of its strip.
limits:
  max_time: 90
world:
  arena:
    xmin: 0
    xmax: 16
    ymin: 0
    ymax: 10
  dt: 0.05
  robots:
  - id: 0
    position:
    - 1.0
    - 2.5
  - id: 1
    position:
    - 1.0
    - 5.0
  - id: 2
    position:
    - 1.0
    - 7.5
  regions:
  - id: 0
    name: field
    polygon:
    - - 4.0
      - 2.0
    - - 12.0
      - 2.0
    - - 12.0
      - 8.0
    - - 4.0
      - 8.0
  obstacles:
  - id: 0
    polygon:
    - - 1.8
      - 4.2
    - - 2.6
      - 4.2
    - - 2.6
      - 5.8
    - - 1.8
      - 5.8
  - id: 1
    circle:
      center:
      - 8.0
      - 5.0
      radius: 0.3
