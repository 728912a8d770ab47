id: A08_door_shelves_triangle
category: A
description: The two robots nearest the door (region 0) go and check the two shelves, regions 1 and 2,
  one shelf each; the remaining robot goes to the door and waits there. When both shelves have been
  checked, all three form an equilateral triangle with 1 m sides, centred on the workbench (region 3).
limits:
  max_time: 60
world:
  arena: {xmin: 0, xmax: 9, ymin: 0, ymax: 7}
  dt: 0.05
  robots:
  - {id: 0, position: [6.5, 1.0]}
  - {id: 1, position: [2.0, 5.5]}
  - {id: 2, position: [1.5, 2.0]}
  regions:
  - id: 0
    name: door
    polygon: [[0.2, 3.0], [0.8, 3.0], [0.8, 4.0], [0.2, 4.0]]
  - id: 1
    name: shelf A
    circle: {center: [4.5, 6.0], radius: 0.5}
  - id: 2
    name: shelf B
    circle: {center: [8.0, 4.0], radius: 0.5}
  - id: 3
    name: workbench
    circle: {center: [4.5, 3.0], radius: 0.6}
  obstacles:
  - id: 0
    polygon: [[2.6, 2.2], [3.2, 2.2], [3.2, 3.0], [2.6, 3.0]]
  - id: 1
    circle: {center: [6.2, 4.8], radius: 0.4}
