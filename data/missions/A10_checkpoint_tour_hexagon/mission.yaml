id: A10_checkpoint_tour_hexagon
category: A
description: Robot 0 tours the checkpoints A, B and C (regions 0, 1 and 2), in that order, and then
  comes home to where it started. Meanwhile robots 1 to 5 make a regular pentagon around the beacon
  (region 3), 1.5 m from the beacon to each corner, one corner pointing north. When robot 0 is home,
  all six make a regular hexagon of the same size around the beacon, again with a corner pointing
  north.
limits:
  max_time: 90
world:
  arena: {xmin: 0, xmax: 12, ymin: 0, ymax: 12}
  dt: 0.05
  robots:
  - {id: 0, position: [1.0, 6.0], max_speed: 0.8}
  - {id: 1, position: [2.0, 1.0], max_speed: 0.8}
  - {id: 2, position: [4.0, 1.0], max_speed: 0.8}
  - {id: 3, position: [6.0, 1.0], max_speed: 0.8}
  - {id: 4, position: [8.0, 1.0], max_speed: 0.8}
  - {id: 5, position: [10.0, 1.0], max_speed: 0.8}
  regions:
  - id: 0
    name: checkpoint A
    circle: {center: [3.0, 10.5], radius: 0.4}
  - id: 1
    name: checkpoint B
    circle: {center: [9.0, 10.5], radius: 0.4}
  - id: 2
    name: checkpoint C
    circle: {center: [10.5, 6.0], radius: 0.4}
  - id: 3
    name: beacon
    circle: {center: [6.0, 3.0], radius: 0.3}
  obstacles:
  - id: 0
    circle: {center: [6.0, 10.5], radius: 0.6}
  - id: 1
    circle: {center: [5.5, 6.1], radius: 0.5}
  - id: 2
    polygon: [[9.3, 8.0], [10.3, 8.0], [10.3, 8.6], [9.3, 8.6]]
