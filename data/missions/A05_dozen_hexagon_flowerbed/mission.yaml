id: A05_dozen_hexagon_flowerbed
category: A
description: |-
  A dozen robots, two steps. Nobody may step on the flower bed (region 1) at any time.
  1. Make a regular hexagon around the plaza (region 0): 2.5 m from its centre to each corner, one corner pointing due east, the twelve robots spread evenly along the edges with one on every corner.
  2. Then fold it into a single straight north-south line through the plaza's centre, 0.6 m between neighbours, centred on the plaza.
limits:
  max_time: 80
world:
  arena: {xmin: 0, xmax: 16, ymin: 0, ymax: 12}
  dt: 0.05
  robots:
  - {id: 0, position: [1.0, 2.5]}
  - {id: 1, position: [2.0, 2.5]}
  - {id: 2, position: [1.0, 3.8]}
  - {id: 3, position: [2.0, 3.8]}
  - {id: 4, position: [1.0, 5.1]}
  - {id: 5, position: [2.0, 5.1]}
  - {id: 6, position: [1.0, 6.4]}
  - {id: 7, position: [2.0, 6.4]}
  - {id: 8, position: [1.0, 7.7]}
  - {id: 9, position: [2.0, 7.7]}
  - {id: 10, position: [1.0, 9.0]}
  - {id: 11, position: [2.0, 9.0]}
  regions:
  - id: 0
    name: plaza
    circle: {center: [10.0, 6.0], radius: 0.8}
  - id: 1
    name: flower bed
    forbidden: true
    polygon: [[4.0, 4.0], [5.6, 3.6], [5.8, 8.2], [4.2, 8.6]]
  obstacles:
  - id: 0
    circle: {center: [13.8, 9.5], radius: 0.7}
