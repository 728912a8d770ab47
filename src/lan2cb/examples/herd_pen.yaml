# The scripted demo scene: four robots herd ten sheep-like objects into the pen (region 0).
arena: {xmin: 0, xmax: 14, ymin: 0, ymax: 10}
dt: 0.05
seed: 7
robots:
  - {id: 0, position: [1.0, 2.0], max_speed: 1.2}
  - {id: 1, position: [1.0, 4.0], max_speed: 1.2}
  - {id: 2, position: [1.0, 6.0], max_speed: 1.2}
  - {id: 3, position: [1.0, 8.0], max_speed: 1.2}
objects:
  - {id: 0, kind: herdable, position: [4.6, 4.2]}
  - {id: 1, kind: herdable, position: [5.1, 5.3]}
  - {id: 2, kind: herdable, position: [4.3, 5.9]}
  - {id: 3, kind: herdable, position: [5.6, 4.7]}
  - {id: 4, kind: herdable, position: [4.9, 6.4]}
  - {id: 5, kind: herdable, position: [5.8, 5.9]}
  - {id: 6, kind: herdable, position: [4.0, 4.9]}
  - {id: 7, kind: herdable, position: [6.2, 5.1]}
  - {id: 8, kind: herdable, position: [5.3, 3.6]}
  - {id: 9, kind: herdable, position: [3.9, 3.8]}
regions:
  - {id: 0, name: pen, circle: {center: [11.5, 5.0], radius: 1.5}}
  - {id: 1, name: pond, forbidden: true, polygon: [[7.5, 8.0], [9.5, 8.0], [9.5, 9.5], [7.5, 9.5]]}
obstacles:
  - {id: 0, circle: {center: [8.0, 1.5], radius: 0.7}}
