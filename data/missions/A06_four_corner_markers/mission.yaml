id: A06_four_corner_markers
category: A
description: Four robots, four corner markers (regions 0 to 3). Each robot drives to a different marker.
  When every marker has been reached, the four of them come back to the middle (region 4) and stand on
  the corners of a square with 1.2 m sides, centred there and lined up with the walls.
limits:
  max_time: 70
world:
  arena: {xmin: 0, xmax: 10, ymin: 0, ymax: 10}
  dt: 0.05
  robots:
  - {id: 0, position: [3.5, 5.0]}
  - {id: 1, position: [4.5, 5.0]}
  - {id: 2, position: [5.5, 5.0]}
  - {id: 3, position: [6.5, 5.0]}
  regions:
  - id: 0
    name: south-west marker
    circle: {center: [1.0, 1.0], radius: 0.4}
  - id: 1
    name: south-east marker
    circle: {center: [9.0, 1.0], radius: 0.4}
  - id: 2
    name: north-west marker
    circle: {center: [1.0, 9.0], radius: 0.4}
  - id: 3
    name: north-east marker
    circle: {center: [9.0, 9.0], radius: 0.4}
  - id: 4
    name: middle
    circle: {center: [5.0, 5.0], radius: 0.5}
  obstacles:
  - id: 0
    polygon: [[2.0, 7.0], [8.0, 7.0], [8.0, 7.3], [2.0, 7.3]]
  - id: 1
    polygon: [[2.0, 2.7], [8.0, 2.7], [8.0, 3.0], [2.0, 3.0]]
  - id: 2
    polygon: [[0.0, 4.6], [1.6, 4.6], [1.6, 5.4], [0.0, 5.4]]
