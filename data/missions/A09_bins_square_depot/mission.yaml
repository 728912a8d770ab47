id: A09_bins_square_depot
category: A
description: Sixteen robots. The four robots on the left visit the four bins (regions 0 to 3), one bin
  each, while the other twelve form a square 4 m on a side around the well (region 4), spread evenly
  along it with one robot on every corner. When both are done, everyone gathers at the depot (region 5).
limits:
  max_time: 90
world:
  arena: {xmin: 0, xmax: 20, ymin: 0, ymax: 14}
  dt: 0.05
  robots:
  - {id: 0, position: [2.0, 8.0]}
  - {id: 1, position: [3.0, 8.0]}
  - {id: 2, position: [4.0, 8.0]}
  - {id: 3, position: [5.0, 8.0]}
  - {id: 4, position: [2.0, 7.0]}
  - {id: 5, position: [3.0, 7.0]}
  - {id: 6, position: [4.0, 7.0]}
  - {id: 7, position: [5.0, 7.0]}
  - {id: 8, position: [2.0, 6.0]}
  - {id: 9, position: [3.0, 6.0]}
  - {id: 10, position: [4.0, 6.0]}
  - {id: 11, position: [5.0, 6.0]}
  - {id: 12, position: [2.0, 5.0]}
  - {id: 13, position: [3.0, 5.0]}
  - {id: 14, position: [4.0, 5.0]}
  - {id: 15, position: [5.0, 5.0]}
  regions:
  - id: 0
    name: bin 0
    circle: {center: [1.5, 12.5], radius: 0.4}
  - id: 1
    name: bin 1
    circle: {center: [6.0, 12.5], radius: 0.4}
  - id: 2
    name: bin 2
    circle: {center: [1.5, 1.5], radius: 0.4}
  - id: 3
    name: bin 3
    circle: {center: [6.0, 1.5], radius: 0.4}
  - id: 4
    name: well
    circle: {center: [13.0, 7.0], radius: 0.8}
  - id: 5
    name: depot
    circle: {center: [10.0, 2.0], radius: 1.6}
  obstacles:
  - id: 0
    polygon: [[8.5, 4.0], [9.0, 4.0], [9.0, 10.0], [8.5, 10.0]]
  - id: 1
    circle: {center: [11.0, 11.5], radius: 0.6}
