id: C04_shadow_cart_and_ball
category: C
description: Robots 0 and 1 shadow the red cart (object 0) and robot 2 shadows the blue ball (object
  1). Once a team has caught up with its target, each of its robots must stay within a metre of it,
  and they keep this up for twenty seconds. After both teams are done, the three robots park in the
  garage (region 0), about 0.6 m apart.
limits:
  max_time: 75
world:
  arena: {xmin: 0, xmax: 12, ymin: 0, ymax: 8}
  dt: 0.05
  robots:
  - {id: 0, position: [0.8, 0.8]}
  - {id: 1, position: [0.8, 2.0]}
  - {id: 2, position: [0.8, 3.2]}
  objects:
  - id: 0
    kind: target
    color: red
    position: [2.5, 1.5]
    motion:
      path: [[2.5, 1.5], [9.5, 1.5], [9.5, 6.5], [2.5, 6.5]]
      speed: 0.4
      loop: true
  - id: 1
    kind: target
    color: blue
    position: [7.0, 4.8]
    motion:
      velocity: [-0.3, 0.22]
  regions:
  - id: 0
    name: garage
    circle: {center: [11.0, 7.0], radius: 0.8}
  obstacles:
  - id: 0
    polygon: [[5.0, 3.5], [7.0, 3.5], [7.0, 4.5], [5.0, 4.5]]
