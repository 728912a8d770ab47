id: C10_twenty_sweep_grid_ring
category: C
description: |-
  Twenty robots, two teams:
  * the ten on the west side sweep the west field (region 0) until at least 60 % of it has been seen;
  * the ten on the east side line up on the hangar apron (region 1) in two rows of five, 1 m apart
    both ways, centred on the apron;
  * once both teams are done, all twenty stand evenly on a circle of radius 4 m around the monument
    (region 2), keeping off the flower bed (region 3).
  The mission is over when the circle stands.
limits:
  max_time: 80
world:
  arena: {xmin: 0, xmax: 30, ymin: 0, ymax: 20}
  dt: 0.05
  robots:
  - {id: 0, position: [1.0, 2.6], max_speed: 1.4}
  - {id: 1, position: [1.0, 4.1], max_speed: 1.4}
  - {id: 2, position: [1.0, 5.6], max_speed: 1.4}
  - {id: 3, position: [1.0, 7.1], max_speed: 1.4}
  - {id: 4, position: [1.0, 8.6], max_speed: 1.4}
  - {id: 5, position: [1.0, 10.1], max_speed: 1.4}
  - {id: 6, position: [1.0, 11.6], max_speed: 1.4}
  - {id: 7, position: [1.0, 13.1], max_speed: 1.4}
  - {id: 8, position: [1.0, 14.6], max_speed: 1.4}
  - {id: 9, position: [1.0, 16.1], max_speed: 1.4}
  - {id: 10, position: [29.0, 2.6], max_speed: 1.4}
  - {id: 11, position: [29.0, 4.1], max_speed: 1.4}
  - {id: 12, position: [29.0, 5.6], max_speed: 1.4}
  - {id: 13, position: [29.0, 7.1], max_speed: 1.4}
  - {id: 14, position: [29.0, 8.6], max_speed: 1.4}
  - {id: 15, position: [29.0, 10.1], max_speed: 1.4}
  - {id: 16, position: [29.0, 11.6], max_speed: 1.4}
  - {id: 17, position: [29.0, 13.1], max_speed: 1.4}
  - {id: 18, position: [29.0, 14.6], max_speed: 1.4}
  - {id: 19, position: [29.0, 16.1], max_speed: 1.4}
  regions:
  - id: 0
    name: west field
    polygon: [[3.0, 2.0], [13.0, 2.0], [13.0, 16.0], [3.0, 16.0]]
  - id: 1
    name: hangar apron
    polygon: [[21.0, 13.0], [26.0, 13.0], [26.0, 17.0], [21.0, 17.0]]
  - id: 2
    name: monument
    circle: {center: [15.0, 9.0], radius: 1.5}
  - id: 3
    name: flower bed
    forbidden: true
    polygon: [[19.6, 8.0], [22.0, 8.0], [22.0, 12.0], [19.6, 12.0]]
  obstacles:
  - id: 0
    circle: {center: [15.0, 9.0], radius: 1.0}
  - id: 1
    polygon: [[25.0, 3.0], [27.0, 3.0], [27.0, 5.0], [25.0, 5.0]]
