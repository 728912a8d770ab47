id: A02_charging_pads_return
category: A
description: robots 0 and 1 - go top up at the two charging pads, one pad each (split them however is
  shorter), then both come back to exactly where you started.
limits:
  max_time: 60
world:
  arena: {xmin: 0, xmax: 8, ymin: 0, ymax: 6}
  dt: 0.05
  robots:
  - {id: 0, position: [1.0, 2.0]}
  - {id: 1, position: [1.0, 4.0]}
  regions:
  - id: 0
    name: charging pad A
    circle: {center: [6.8, 4.9], radius: 0.4}
  - id: 1
    name: charging pad B
    circle: {center: [6.8, 1.1], radius: 0.4}
  obstacles:
  - id: 0
    circle: {center: [3.8, 1.8], radius: 0.6}
  - id: 1
    polygon: [[4.6, 3.9], [5.2, 3.9], [5.2, 5.3], [4.6, 5.3]]
