id: C11_depot_night_watch
category: C
description: |-
  Night watch at the depot, two hundred robots in four teams of fifty:
  - the north-west team parks in the car park (region 0): 5 rows of 10, 1 m apart, centred on it;
  - the north-east team lines up along the loading dock (region 1): two rows of 25, 1 m apart,
    centred on the dock;
  - the south-west team stands along the west fence, on x = 1 from y = 8 to y = 32.5, half a metre
    apart;
  - the south-east team waits in the barracks (region 2). When the intruder (object 0) gets into the
    storehouse yard (region 3), they leave the barracks and surround the yard, evenly spaced one
    metre outside its fence.
  The watch is over when every team is in place and the yard is surrounded.
limits:
  max_time: 100
world:
  arena: {xmin: 0, xmax: 60, ymin: 0, ymax: 40}
  dt: 0.05
  robots:
  - {id: 0, position: [2.0, 34.0]}
  - {id: 1, position: [3.0, 34.0]}
  - {id: 2, position: [4.0, 34.0]}
  - {id: 3, position: [5.0, 34.0]}
  - {id: 4, position: [6.0, 34.0]}
  - {id: 5, position: [7.0, 34.0]}
  - {id: 6, position: [8.0, 34.0]}
  - {id: 7, position: [9.0, 34.0]}
  - {id: 8, position: [10.0, 34.0]}
  - {id: 9, position: [11.0, 34.0]}
  - {id: 10, position: [2.0, 35.0]}
  - {id: 11, position: [3.0, 35.0]}
  - {id: 12, position: [4.0, 35.0]}
  - {id: 13, position: [5.0, 35.0]}
  - {id: 14, position: [6.0, 35.0]}
  - {id: 15, position: [7.0, 35.0]}
  - {id: 16, position: [8.0, 35.0]}
  - {id: 17, position: [9.0, 35.0]}
  - {id: 18, position: [10.0, 35.0]}
  - {id: 19, position: [11.0, 35.0]}
  - {id: 20, position: [2.0, 36.0]}
  - {id: 21, position: [3.0, 36.0]}
  - {id: 22, position: [4.0, 36.0]}
  - {id: 23, position: [5.0, 36.0]}
  - {id: 24, position: [6.0, 36.0]}
  - {id: 25, position: [7.0, 36.0]}
  - {id: 26, position: [8.0, 36.0]}
  - {id: 27, position: [9.0, 36.0]}
  - {id: 28, position: [10.0, 36.0]}
  - {id: 29, position: [11.0, 36.0]}
  - {id: 30, position: [2.0, 37.0]}
  - {id: 31, position: [3.0, 37.0]}
  - {id: 32, position: [4.0, 37.0]}
  - {id: 33, position: [5.0, 37.0]}
  - {id: 34, position: [6.0, 37.0]}
  - {id: 35, position: [7.0, 37.0]}
  - {id: 36, position: [8.0, 37.0]}
  - {id: 37, position: [9.0, 37.0]}
  - {id: 38, position: [10.0, 37.0]}
  - {id: 39, position: [11.0, 37.0]}
  - {id: 40, position: [2.0, 38.0]}
  - {id: 41, position: [3.0, 38.0]}
  - {id: 42, position: [4.0, 38.0]}
  - {id: 43, position: [5.0, 38.0]}
  - {id: 44, position: [6.0, 38.0]}
  - {id: 45, position: [7.0, 38.0]}
  - {id: 46, position: [8.0, 38.0]}
  - {id: 47, position: [9.0, 38.0]}
  - {id: 48, position: [10.0, 38.0]}
  - {id: 49, position: [11.0, 38.0]}
  - {id: 50, position: [48.0, 34.0]}
  - {id: 51, position: [49.0, 34.0]}
  - {id: 52, position: [50.0, 34.0]}
  - {id: 53, position: [51.0, 34.0]}
  - {id: 54, position: [52.0, 34.0]}
  - {id: 55, position: [53.0, 34.0]}
  - {id: 56, position: [54.0, 34.0]}
  - {id: 57, position: [55.0, 34.0]}
  - {id: 58, position: [56.0, 34.0]}
  - {id: 59, position: [57.0, 34.0]}
  - {id: 60, position: [48.0, 35.0]}
  - {id: 61, position: [49.0, 35.0]}
  - {id: 62, position: [50.0, 35.0]}
  - {id: 63, position: [51.0, 35.0]}
  - {id: 64, position: [52.0, 35.0]}
  - {id: 65, position: [53.0, 35.0]}
  - {id: 66, position: [54.0, 35.0]}
  - {id: 67, position: [55.0, 35.0]}
  - {id: 68, position: [56.0, 35.0]}
  - {id: 69, position: [57.0, 35.0]}
  - {id: 70, position: [48.0, 36.0]}
  - {id: 71, position: [49.0, 36.0]}
  - {id: 72, position: [50.0, 36.0]}
  - {id: 73, position: [51.0, 36.0]}
  - {id: 74, position: [52.0, 36.0]}
  - {id: 75, position: [53.0, 36.0]}
  - {id: 76, position: [54.0, 36.0]}
  - {id: 77, position: [55.0, 36.0]}
  - {id: 78, position: [56.0, 36.0]}
  - {id: 79, position: [57.0, 36.0]}
  - {id: 80, position: [48.0, 37.0]}
  - {id: 81, position: [49.0, 37.0]}
  - {id: 82, position: [50.0, 37.0]}
  - {id: 83, position: [51.0, 37.0]}
  - {id: 84, position: [52.0, 37.0]}
  - {id: 85, position: [53.0, 37.0]}
  - {id: 86, position: [54.0, 37.0]}
  - {id: 87, position: [55.0, 37.0]}
  - {id: 88, position: [56.0, 37.0]}
  - {id: 89, position: [57.0, 37.0]}
  - {id: 90, position: [48.0, 38.0]}
  - {id: 91, position: [49.0, 38.0]}
  - {id: 92, position: [50.0, 38.0]}
  - {id: 93, position: [51.0, 38.0]}
  - {id: 94, position: [52.0, 38.0]}
  - {id: 95, position: [53.0, 38.0]}
  - {id: 96, position: [54.0, 38.0]}
  - {id: 97, position: [55.0, 38.0]}
  - {id: 98, position: [56.0, 38.0]}
  - {id: 99, position: [57.0, 38.0]}
  - {id: 100, position: [2.0, 2.0]}
  - {id: 101, position: [3.0, 2.0]}
  - {id: 102, position: [4.0, 2.0]}
  - {id: 103, position: [5.0, 2.0]}
  - {id: 104, position: [6.0, 2.0]}
  - {id: 105, position: [7.0, 2.0]}
  - {id: 106, position: [8.0, 2.0]}
  - {id: 107, position: [9.0, 2.0]}
  - {id: 108, position: [10.0, 2.0]}
  - {id: 109, position: [11.0, 2.0]}
  - {id: 110, position: [2.0, 3.0]}
  - {id: 111, position: [3.0, 3.0]}
  - {id: 112, position: [4.0, 3.0]}
  - {id: 113, position: [5.0, 3.0]}
  - {id: 114, position: [6.0, 3.0]}
  - {id: 115, position: [7.0, 3.0]}
  - {id: 116, position: [8.0, 3.0]}
  - {id: 117, position: [9.0, 3.0]}
  - {id: 118, position: [10.0, 3.0]}
  - {id: 119, position: [11.0, 3.0]}
  - {id: 120, position: [2.0, 4.0]}
  - {id: 121, position: [3.0, 4.0]}
  - {id: 122, position: [4.0, 4.0]}
  - {id: 123, position: [5.0, 4.0]}
  - {id: 124, position: [6.0, 4.0]}
  - {id: 125, position: [7.0, 4.0]}
  - {id: 126, position: [8.0, 4.0]}
  - {id: 127, position: [9.0, 4.0]}
  - {id: 128, position: [10.0, 4.0]}
  - {id: 129, position: [11.0, 4.0]}
  - {id: 130, position: [2.0, 5.0]}
  - {id: 131, position: [3.0, 5.0]}
  - {id: 132, position: [4.0, 5.0]}
  - {id: 133, position: [5.0, 5.0]}
  - {id: 134, position: [6.0, 5.0]}
  - {id: 135, position: [7.0, 5.0]}
  - {id: 136, position: [8.0, 5.0]}
  - {id: 137, position: [9.0, 5.0]}
  - {id: 138, position: [10.0, 5.0]}
  - {id: 139, position: [11.0, 5.0]}
  - {id: 140, position: [2.0, 6.0]}
  - {id: 141, position: [3.0, 6.0]}
  - {id: 142, position: [4.0, 6.0]}
  - {id: 143, position: [5.0, 6.0]}
  - {id: 144, position: [6.0, 6.0]}
  - {id: 145, position: [7.0, 6.0]}
  - {id: 146, position: [8.0, 6.0]}
  - {id: 147, position: [9.0, 6.0]}
  - {id: 148, position: [10.0, 6.0]}
  - {id: 149, position: [11.0, 6.0]}
  - {id: 150, position: [48.0, 2.0]}
  - {id: 151, position: [49.0, 2.0]}
  - {id: 152, position: [50.0, 2.0]}
  - {id: 153, position: [51.0, 2.0]}
  - {id: 154, position: [52.0, 2.0]}
  - {id: 155, position: [53.0, 2.0]}
  - {id: 156, position: [54.0, 2.0]}
  - {id: 157, position: [55.0, 2.0]}
  - {id: 158, position: [56.0, 2.0]}
  - {id: 159, position: [57.0, 2.0]}
  - {id: 160, position: [48.0, 3.0]}
  - {id: 161, position: [49.0, 3.0]}
  - {id: 162, position: [50.0, 3.0]}
  - {id: 163, position: [51.0, 3.0]}
  - {id: 164, position: [52.0, 3.0]}
  - {id: 165, position: [53.0, 3.0]}
  - {id: 166, position: [54.0, 3.0]}
  - {id: 167, position: [55.0, 3.0]}
  - {id: 168, position: [56.0, 3.0]}
  - {id: 169, position: [57.0, 3.0]}
  - {id: 170, position: [48.0, 4.0]}
  - {id: 171, position: [49.0, 4.0]}
  - {id: 172, position: [50.0, 4.0]}
  - {id: 173, position: [51.0, 4.0]}
  - {id: 174, position: [52.0, 4.0]}
  - {id: 175, position: [53.0, 4.0]}
  - {id: 176, position: [54.0, 4.0]}
  - {id: 177, position: [55.0, 4.0]}
  - {id: 178, position: [56.0, 4.0]}
  - {id: 179, position: [57.0, 4.0]}
  - {id: 180, position: [48.0, 5.0]}
  - {id: 181, position: [49.0, 5.0]}
  - {id: 182, position: [50.0, 5.0]}
  - {id: 183, position: [51.0, 5.0]}
  - {id: 184, position: [52.0, 5.0]}
  - {id: 185, position: [53.0, 5.0]}
  - {id: 186, position: [54.0, 5.0]}
  - {id: 187, position: [55.0, 5.0]}
  - {id: 188, position: [56.0, 5.0]}
  - {id: 189, position: [57.0, 5.0]}
  - {id: 190, position: [48.0, 6.0]}
  - {id: 191, position: [49.0, 6.0]}
  - {id: 192, position: [50.0, 6.0]}
  - {id: 193, position: [51.0, 6.0]}
  - {id: 194, position: [52.0, 6.0]}
  - {id: 195, position: [53.0, 6.0]}
  - {id: 196, position: [54.0, 6.0]}
  - {id: 197, position: [55.0, 6.0]}
  - {id: 198, position: [56.0, 6.0]}
  - {id: 199, position: [57.0, 6.0]}
  objects:
  - id: 0
    kind: target
    color: black
    position: [59.5, 20.0]
    motion:
      path: [[59.5, 20.0], [48.0, 19.0], [40.0, 18.0]]
      speed: 0.4
      loop: false
      at_end: stop
  regions:
  - id: 0
    name: car park
    polygon: [[14.0, 14.0], [26.0, 14.0], [26.0, 26.0], [14.0, 26.0]]
  - id: 1
    name: loading dock
    polygon: [[25.0, 30.0], [50.0, 30.0], [50.0, 34.0], [25.0, 34.0]]
  - id: 2
    name: barracks
    polygon: [[47.0, 1.0], [58.0, 1.0], [58.0, 7.0], [47.0, 7.0]]
  - id: 3
    name: storehouse yard
    polygon: [[36.0, 14.0], [44.0, 14.0], [44.0, 22.0], [36.0, 22.0]]
