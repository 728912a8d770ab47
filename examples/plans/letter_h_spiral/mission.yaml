id: letter_h_spiral
category: B
description: >
  All seven robots form the letter H, 1.2 m per grid step, centred at (7, 5). Then robot 0 leaves
  the formation and flies an outward spiral of three turns around (2.5, 5), growing to 1.5 m.
limits: {max_time: 120}
world:
  arena: {xmin: 0, xmax: 11, ymin: 0, ymax: 10}
  dt: 0.05
  robots:
    - {id: 0, position: [1.0, 1.0]}
    - {id: 1, position: [2.0, 1.0]}
    - {id: 2, position: [3.0, 1.0]}
    - {id: 3, position: [4.0, 1.0]}
    - {id: 4, position: [5.0, 1.0]}
    - {id: 5, position: [6.0, 1.0]}
    - {id: 6, position: [7.0, 1.0]}
