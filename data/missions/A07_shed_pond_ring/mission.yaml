id: A07_shed_pond_ring
category: A
description: The five robots first get together at the shed (region 0). Once all of them are there,
  they spread out evenly around the pond (region 1), about 0.4 m outside its shore, and stay put. The
  pond itself is off-limits the whole time.
limits:
  max_time: 70
world:
  arena: {xmin: 0, xmax: 12, ymin: 0, ymax: 8}
  dt: 0.05
  robots:
  - {id: 0, position: [1.0, 1.0]}
  - {id: 1, position: [3.0, 1.0]}
  - {id: 2, position: [5.0, 1.0]}
  - {id: 3, position: [7.0, 1.0]}
  - {id: 4, position: [9.5, 1.2]}
  regions:
  - id: 0
    name: shed
    circle: {center: [2.0, 6.3], radius: 0.9}
  - id: 1
    name: pond
    forbidden: true
    polygon: [[5.0, 3.0], [8.5, 2.5], [9.5, 5.0], [7.0, 6.5], [5.2, 5.5]]
  obstacles:
  - id: 0
    circle: {center: [4.0, 4.0], radius: 0.5}
  - id: 1
    polygon: [[10.6, 6.0], [11.4, 6.0], [11.4, 7.2], [10.6, 7.2]]
