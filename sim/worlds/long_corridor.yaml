# A degenerate geometry for scan matching: a loop of 2 m wide corridors around a 40 m x 6 m
# block. The south corridor runs 40 m straight between plain walls with nothing in it, so a
# scan there fixes the robot across the corridor but not along it; the parallel return corridor
# to the north has three small boxes along its walls. The follower drives the loop once and
# ends where it started. Format: sim/worlds/README.md.
name: long_corridor

materials:
  - {name: linoleum, color: [0.5, 0.52, 0.5], texture: plain, reflectivity: 0.4}
  - {name: wall_plain, color: [0.8, 0.8, 0.78], texture: plain, reflectivity: 0.7}
  - {name: crate_blue, color: [0.15, 0.3, 0.75], texture: noise, texture_scale_m: 0.2,
     reflectivity: 0.5}

levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [44.2, 0], [44.2, 10.2], [0, 10.2]],
     material: linoleum}

# Wall centre lines 2.1 m apart leave 2.0 m between the 0.1 m walls.
walls:
  - level: 0
    points: [[0, 0], [44.2, 0], [44.2, 10.2], [0, 10.2], [0, 0]]
    material: wall_plain
  - level: 0                    # the block the corridors run around
    points: [[2.1, 2.1], [42.1, 2.1], [42.1, 8.1], [2.1, 8.1], [2.1, 2.1]]
    material: wall_plain

boxes:
  - {level: 0, center: [15, 9.85], size: [0.6, 0.5, 0.8], material: crate_blue}
  - {level: 0, center: [30, 8.4], size: [0.8, 0.4, 0.6], material: crate_blue}
  - {level: 0, center: [36, 9.9], size: [0.4, 0.4, 1.0], material: crate_blue}

robots:
  - name: follower
    kind: follower
    start: [1.05, 1.05, 0.0]
    route:
      - [43.15, 1.05]   # east along the featureless corridor
      - [43.15, 9.15]
      - [1.05, 9.15]    # west along the return corridor
      - [1.05, 1.05]    # back to the start
