# A 30 m x 16 m hall with a mezzanine: a 0.2 m slab at 3.0 m over its north-west corner
# (x 0-12, y 8-16), reached by a 15 m ramp (11.3 deg) along the north wall, so the same x, y
# exists on two levels. Under the mezzanine a storage room (walls up to the slab); on it an
# office on the same footprint, its east wall shorter; a 1 m railing on the open edges with a
# 1.6 m gap on the south edge where the ground robot passes under. The follower maps under the
# mezzanine, drives up the ramp and maps the mezzanine above the same area; the leader tours the
# south of the hall. Format: sim/worlds/README.md.
name: mezzanine

materials:
  - {name: concrete, color: [0.55, 0.55, 0.53], texture: checker, texture_scale_m: 1.0,
     reflectivity: 0.4}
  - {name: mezzanine_deck, color: [0.6, 0.45, 0.3], texture: stripes, texture_scale_m: 0.15,
     reflectivity: 0.35}
  - {name: wall_white, color: [0.85, 0.85, 0.8], texture: plain, reflectivity: 0.7}
  - {name: ramp_orange, color: [0.95, 0.45, 0.05], texture: stripes, texture_scale_m: 0.3,
     reflectivity: 0.8}
  - {name: railing_yellow, color: [0.9, 0.8, 0.1], texture: plain, reflectivity: 0.75}
  - {name: crate_blue, color: [0.15, 0.3, 0.75], texture: noise, texture_scale_m: 0.2,
     reflectivity: 0.5}
  - {name: pillar_red, color: [0.7, 0.12, 0.1], texture: plain, reflectivity: 0.6}

levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [30, 0], [30, 16], [0, 16]], material: concrete}
  - id: 1                       # the mezzanine: its underside is at 2.8 m
    height_m: 3.0
    thickness_m: 0.2
    outline: [[0, 8], [12, 8], [12, 16], [0, 16]]
    material: mezzanine_deck

ramps:
  - {name: long_ramp, from_level: 0, to_level: 1, start: [27, 15], end: [12, 15], width_m: 1.6,
     material: ramp_orange}

walls:
  - level: 0                    # outer walls, 3 m above the mezzanine
    height_m: 6.0
    points: [[0, 0], [30, 0], [30, 16], [0, 16], [0, 0]]
    material: wall_white
  # South side wall of the ramp, 1 m above the mezzanine, joining the railing's east end.
  - {level: 0, height_m: 4.0, points: [[11.9, 14.15], [27, 14.15]], material: wall_white}
  # Storage room under the mezzanine (x 0-6, y 11-16), up to the slab, 1.2 m door at x 2.0-3.2.
  - {level: 0, height_m: 2.8, points: [[0, 11], [2.0, 11]], material: wall_white}
  - {level: 0, height_m: 2.8, points: [[3.2, 11], [6, 11], [6, 16]], material: wall_white}
  # Office on the mezzanine, the same door, its east wall open north of y = 14.
  - {level: 1, points: [[0, 11], [2.0, 11]], material: wall_white}
  - {level: 1, points: [[3.2, 11], [6, 11], [6, 14]], material: wall_white}
  # Railing inside the open edges, with the gap at x 8.4-10.0 on the south edge.
  - {level: 1, height_m: 1.0, thickness_m: 0.05, points: [[0, 8.1], [8.4, 8.1]],
     material: railing_yellow}
  - {level: 1, height_m: 1.0, thickness_m: 0.05, points: [[10.0, 8.1], [11.9, 8.1], [11.9, 14.15]],
     material: railing_yellow}

boxes:
  - {level: 0, center: [16, 3], size: [1.0, 1.0, 0.8], material: crate_blue}
  - {level: 0, center: [22, 11], size: [1.2, 0.8, 0.7], yaw_rad: 0.3, material: crate_blue}
  - {level: 1, center: [7.0, 13.0], size: [0.6, 0.6, 0.5], material: crate_blue}

pillars:
  - {level: 0, center: [6, 8.5], radius_m: 0.2, height_m: 2.8, material: pillar_red}
  - {level: 0, center: [11.5, 8.5], radius_m: 0.2, height_m: 2.8, material: pillar_red}
  - {level: 0, center: [20, 8.5], radius_m: 0.3, height_m: 6.0, sides: 16,
     material: pillar_red}

robots:
  - name: follower
    kind: follower
    start: [9.2, 2.0, 1.5708]
    route:
      - [9.2, 9.6]      # through the railing gap, under the mezzanine
      - [2.6, 9.6]
      - [2.6, 14.8]     # through the door into the storage room
      - [4.9, 14.8]
      - [4.9, 12.0]
      - [2.6, 12.0]
      - [2.6, 9.6]      # out again
      - [8.0, 9.6]      # the east part under the mezzanine
      - [8.0, 14.6]
      - [10.4, 14.6]
      - [10.4, 10.4]
      - [9.2, 10.4]
      - [9.2, 6.5]      # out through the gap
      - [28.8, 6.5]
      - [28.8, 15.0]    # lined up with the ramp
      - [9.0, 15.0]     # up the ramp onto the mezzanine
      - [9.0, 9.6]      # the same area, above
      - [2.6, 9.6]
      - [2.6, 14.8]     # into the office
      - [4.9, 14.8]
      - [4.9, 12.0]
      - [2.6, 12.0]
  - name: leader
    kind: leader
    # As in the paper, the leader explores the ramp (long before the follower climbs it): its
    # 2.5D map's ramps are where the base station lets robots change level.
    start: [14.0, 5.5, 0.0]
    route:
      - [28.8, 5.5]
      - [28.8, 15.0]
      - [9.0, 15.0]     # up long_ramp onto the mezzanine
      - [9.0, 9.6]
      - [2.6, 9.6]
      - [2.6, 14.8]
