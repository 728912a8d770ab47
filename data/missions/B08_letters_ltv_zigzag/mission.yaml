id: B08_letters_ltv_zigzag
category: B
description: 'Sixteen robots wait in two rows along the south wall. The five furthest west form the letter
  L, the next five the letter T and the next five a V, each letter 2 m wide and 2 m tall with its bottom-left
  corner at (5, 8), (11, 8) and (17, 8) respectively, one robot every metre along the strokes: the L is
  a 2 m upright with a 2 m foot along the bottom, the T a 2 m top bar with a stem down its middle, the
  V two straight arms from its top corners down to the bottom middle with one robot halfway along each
  arm. When all three letters stand, the robot furthest east underlines the word with a zigzag from x
  = 17 back to x = 7: corners every half metre, alternately 0.4 m above and below the line y = 6.5, starting
  with an upper corner, drawn at no more than 0.7 m/s and going round the boulder. The letters stay where
  they are while it draws.'
limits:
  max_time: 80
world:
  arena:
    xmin: 0
    xmax: 24
    ymin: 0
    ymax: 14
  dt: 0.05
  robots:
  - id: 0
    position:
    - 9.25
    - 2.2
  - id: 1
    position:
    - 6.75
    - 2.2
  - id: 2
    position:
    - 14.25
    - 2.2
  - id: 3
    position:
    - 11.75
    - 2.2
  - id: 4
    position:
    - 15.5
    - 1.0
  - id: 5
    position:
    - 19.25
    - 2.2
  - id: 6
    position:
    - 16.75
    - 2.2
  - id: 7
    position:
    - 21.75
    - 2.2
  - id: 8
    position:
    - 8.0
    - 1.0
  - id: 9
    position:
    - 13.0
    - 1.0
  - id: 10
    position:
    - 5.5
    - 1.0
  - id: 11
    position:
    - 20.5
    - 1.0
  - id: 12
    position:
    - 4.25
    - 2.2
  - id: 13
    position:
    - 18.0
    - 1.0
  - id: 14
    position:
    - 3.0
    - 1.0
  - id: 15
    position:
    - 10.5
    - 1.0
  obstacles:
  - id: 0
    circle:
      center:
      - 19.4
      - 4.6
      radius: 0.5
