id: B09_heart_beat
category: B
description: 'Twelve robots draw a beating heart. The outline is the curve x = 16 sin^3 t, y = 13 cos
  t - 5 cos 2t - 2 cos 3t - cos 4t, in units of 0.15 m, with the curve''s origin at (8, 8): one robot
  at each of t = 0, 30, 60, ..., 330 degrees. Nobody walks through the flowerbed. Once the heart is complete
  it beats twice: all twelve move straight out to 1.25 times the size (same origin) and back again, twice,
  never faster than 0.4 m/s. End with the heart at its normal size.'
limits:
  max_time: 60
world:
  arena:
    xmin: 0
    xmax: 16
    ymin: 0
    ymax: 14
  dt: 0.05
  robots:
  - id: 0
    position:
    - 2.5
    - 1.0
  - id: 1
    position:
    - 3.5
    - 1.0
  - id: 2
    position:
    - 4.5
    - 1.0
  - id: 3
    position:
    - 5.5
    - 1.0
  - id: 4
    position:
    - 6.5
    - 1.0
  - id: 5
    position:
    - 7.5
    - 1.0
  - id: 6
    position:
    - 8.5
    - 1.0
  - id: 7
    position:
    - 9.5
    - 1.0
  - id: 8
    position:
    - 10.5
    - 1.0
  - id: 9
    position:
    - 11.5
    - 1.0
  - id: 10
    position:
    - 12.5
    - 1.0
  - id: 11
    position:
    - 13.5
    - 1.0
  regions:
  - id: 0
    name: flowerbed
    forbidden: true
    circle:
      center:
      - 8.0
      - 3.4
      radius: 0.9
