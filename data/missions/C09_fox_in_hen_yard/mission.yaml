id: C09_fox_in_hen_yard
category: C
description: |-
  Two robots guard the hen house. Robot 0 patrols the north fence, back and forth along y = 5.3
  between x = 1 and x = 7, and robot 1 the west fence, along x = 0.6 between y = 2 and y = 5.2. As soon
  as the fox (object 0) gets into the hen yard (region 0) both drop the patrol and chase it, keeping
  within a metre of it for ten seconds; after that they go back to the kennel (region 2).
  Mission over when both are in the kennel.
limits:
  max_time: 60
world:
  arena: {xmin: 0, xmax: 8, ymin: 0, ymax: 6}
  dt: 0.05
  robots:
  - {id: 0, position: [1.0, 5.3]}
  - {id: 1, position: [0.6, 2.0]}
  objects:
  - id: 0
    kind: target
    color: orange
    position: [2.5, 3.5]
    motion:
      velocity: [0.35, -0.25]
  regions:
  - id: 0
    name: hen yard
    polygon: [[5.5, 0.0], [8.0, 0.0], [8.0, 2.5], [5.5, 2.5]]
  - id: 1
    name: orchard
    polygon: [[2.0, 3.8], [4.5, 3.8], [4.5, 4.9], [2.0, 4.9]]
  - id: 2
    name: kennel
    circle: {center: [1.3, 0.9], radius: 0.7}
  obstacles:
  - id: 0
    circle: {center: [4.0, 3.0], radius: 0.35}
