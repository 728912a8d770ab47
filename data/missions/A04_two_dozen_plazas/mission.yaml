id: A04_two_dozen_plazas
category: A
description: |-
  Two dozen robots, two shapes, then a meeting:
  - the twelve robots on the west side make an evenly spaced circle of radius 3 m around the west plaza (region 0);
  - at the same time the twelve on the east side make a square around the east plaza (region 1), 3 m from its centre to each corner, sides parallel to the walls, robots spread evenly along the sides;
  - once both shapes are standing, all 24 gather at the assembly area (region 2).
limits:
  max_time: 90
world:
  arena: {xmin: 0, xmax: 30, ymin: 0, ymax: 20}
  dt: 0.05
  robots:
  - {id: 0, position: [1.5, 4.0]}
  - {id: 1, position: [2.5, 4.0]}
  - {id: 2, position: [3.5, 4.0]}
  - {id: 3, position: [26.5, 4.0]}
  - {id: 4, position: [27.5, 4.0]}
  - {id: 5, position: [28.5, 4.0]}
  - {id: 6, position: [1.5, 5.0]}
  - {id: 7, position: [2.5, 5.0]}
  - {id: 8, position: [3.5, 5.0]}
  - {id: 9, position: [26.5, 5.0]}
  - {id: 10, position: [27.5, 5.0]}
  - {id: 11, position: [28.5, 5.0]}
  - {id: 12, position: [1.5, 6.0]}
  - {id: 13, position: [2.5, 6.0]}
  - {id: 14, position: [3.5, 6.0]}
  - {id: 15, position: [26.5, 6.0]}
  - {id: 16, position: [27.5, 6.0]}
  - {id: 17, position: [28.5, 6.0]}
  - {id: 18, position: [1.5, 7.0]}
  - {id: 19, position: [2.5, 7.0]}
  - {id: 20, position: [3.5, 7.0]}
  - {id: 21, position: [26.5, 7.0]}
  - {id: 22, position: [27.5, 7.0]}
  - {id: 23, position: [28.5, 7.0]}
  regions:
  - id: 0
    name: west plaza
    circle: {center: [8.0, 13.0], radius: 1.0}
  - id: 1
    name: east plaza
    circle: {center: [22.0, 13.0], radius: 1.0}
  - id: 2
    name: assembly area
    circle: {center: [15.0, 4.0], radius: 2.2}
  obstacles:
  - id: 0
    circle: {center: [15.0, 12.5], radius: 1.5}
  - id: 1
    polygon: [[10.5, 5.0], [11.5, 5.0], [11.5, 9.5], [10.5, 9.5]]
  - id: 2
    polygon: [[18.0, 8.0], [20.5, 8.0], [19.2, 10.5]]
