id: B07_sine_wave_lanes
category: B
description: 'Wave show with the five robots huddled in the south-west corner. First line them up on the
  west side, one on each of the start points (3, 4), (3, 7), (3, 10), (3, 13) and (3, 16), any robot on
  any point. Once all five are in place they set off together eastwards, each surfing a sine wave along
  its own lane: y = y_start + 1 m * sin(2 pi (x - 3) / 6 m), so one metre of amplitude and a six-metre
  wavelength, heading upwards first, until x = 27 where they stop. On the waves nobody goes faster than
  0.8 m/s.'
limits:
  max_time: 90
world:
  arena:
    xmin: 0
    xmax: 30
    ymin: 0
    ymax: 20
  dt: 0.05
  robots:
  - id: 0
    position:
    - 1.5
    - 1.5
  - id: 1
    position:
    - 2.5
    - 1.5
  - id: 2
    position:
    - 3.5
    - 1.5
  - id: 3
    position:
    - 1.5
    - 2.5
  - id: 4
    position:
    - 2.5
    - 2.5
