id: A03_wall_line_fountain
category: A
description: All eight robots first line up along the south wall, one metre apart. Then they make a
  circle of radius 3 m around the fountain, evenly spaced.
limits:
  max_time: 80
world:
  arena: {xmin: 0, xmax: 14, ymin: 0, ymax: 12}
  dt: 0.05
  robots:
  - {id: 0, position: [2.0, 9.0]}
  - {id: 1, position: [3.5, 10.5]}
  - {id: 2, position: [11.0, 10.0]}
  - {id: 3, position: [12.5, 8.5]}
  - {id: 4, position: [5.0, 4.5]}
  - {id: 5, position: [9.5, 4.0]}
  - {id: 6, position: [1.5, 6.0]}
  - {id: 7, position: [12.0, 5.0]}
  regions:
  - id: 0
    name: fountain
    circle: {center: [7.0, 7.0], radius: 1.0}
  obstacles:
  - id: 0
    circle: {center: [7.0, 7.0], radius: 1.0}
  - id: 1
    polygon: [[3.0, 2.2], [4.6, 2.2], [4.6, 2.6], [3.0, 2.6]]
