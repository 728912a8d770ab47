id: C05_advance_line_minefield
category: C
description: Keeping their north-south line with 1.5 m between neighbours, the six robots advance east
  at 0.5 m/s until the line reaches x = 17. Should any of them get closer than 0.8 m to the minefield
  (region 0, off limits), the advance is called off and the robots gather at the rally point (region
  1) instead. Whichever way it goes, they end by standing evenly on a circle of radius 1.2 m around the
  beacon (region 2).
limits:
  max_time: 80
world:
  arena: {xmin: 0, xmax: 22, ymin: 0, ymax: 12}
  dt: 0.05
  robots:
  - {id: 0, position: [2.0, 2.0]}
  - {id: 1, position: [2.0, 3.5]}
  - {id: 2, position: [2.0, 5.0]}
  - {id: 3, position: [2.0, 6.5]}
  - {id: 4, position: [2.0, 8.0]}
  - {id: 5, position: [2.0, 9.5]}
  regions:
  - id: 0
    name: minefield
    forbidden: true
    polygon: [[9.0, 7.4], [11.5, 7.0], [12.0, 10.5], [9.5, 10.8]]
  - id: 1
    name: rally point
    circle: {center: [7.0, 2.5], radius: 1.2}
  - id: 2
    name: beacon
    circle: {center: [18.0, 6.0], radius: 0.3}
  obstacles:
  - id: 0
    circle: {center: [15.0, 10.5], radius: 0.6}
