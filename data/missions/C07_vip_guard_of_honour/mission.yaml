id: C07_vip_guard_of_honour
category: C
description: A dozen robots welcome the VIP (object 0) as it walks down the hall to the exit (region
  3). Robots 0 to 7 form a guard of honour across its path, two rows of four facing each other, the
  rows 4 m apart with 2 m between neighbours, centred on (11, 5), and hold it until the VIP has walked
  past them; then they close ranks behind it in a single line across the hall at x = 13, one metre
  apart and centred on the hall's axis (y = 5). The four robots by the entrance escort the VIP,
  staying close around it all the way. The mission is over as soon as the VIP reaches the exit,
  whatever the robots are doing at that moment.
limits:
  max_time: 60
world:
  arena: {xmin: 0, xmax: 24, ymin: 0, ymax: 10}
  dt: 0.05
  robots:
  - {id: 0, position: [6.0, 0.8]}
  - {id: 1, position: [7.0, 0.8]}
  - {id: 2, position: [8.0, 0.8]}
  - {id: 3, position: [9.0, 0.8]}
  - {id: 4, position: [10.0, 0.8]}
  - {id: 5, position: [11.0, 0.8]}
  - {id: 6, position: [12.0, 0.8]}
  - {id: 7, position: [13.0, 0.8]}
  - {id: 8, position: [0.8, 3.5]}
  - {id: 9, position: [0.8, 4.5]}
  - {id: 10, position: [0.8, 5.5]}
  - {id: 11, position: [0.8, 6.5]}
  objects:
  - id: 0
    kind: target
    color: gold
    position: [3.0, 5.0]
    motion:
      path: [[3.0, 5.0], [21.5, 5.0]]
      speed: 0.6
      loop: false
  regions:
  - id: 0
    name: entrance
    polygon: [[0.0, 3.0], [2.0, 3.0], [2.0, 7.0], [0.0, 7.0]]
  - id: 1
    name: stage
    polygon: [[9.0, 8.5], [13.0, 8.5], [13.0, 10.0], [9.0, 10.0]]
  - id: 3
    name: exit
    circle: {center: [21.8, 5.0], radius: 1.0}
  obstacles:
  - id: 0
    circle: {center: [4.0, 8.5], radius: 0.5}
  - id: 1
    circle: {center: [18.0, 8.5], radius: 0.5}
  - id: 2
    circle: {center: [4.0, 1.5], radius: 0.5}
  - id: 3
    circle: {center: [18.0, 1.5], radius: 0.5}
