# A team in a larger building: four_ramps' 40 m x 24 m hall (platforms A 0.8 m, C 2.0 m and
# B 1.2 m joined by four 10 degree ramps, pillars, boxes) with an east wing of two rooms, 56 m x
# 24 m in all. One leader tours the ramps; three followers map the platforms, the east wing and
# the hall's ground. eight_robots.yaml is the same building with two leaders and six followers.
# Format: sim/worlds/README.md.
name: four_robots

materials:
  - {name: concrete, color: [0.55, 0.55, 0.53], texture: checker, texture_scale_m: 1.0,
     reflectivity: 0.4}
  - {name: platform_deck, color: [0.45, 0.5, 0.6], texture: noise, texture_scale_m: 0.5,
     reflectivity: 0.45}
  - {name: wall_white, color: [0.85, 0.85, 0.8], texture: plain, reflectivity: 0.7}
  - {name: ramp_orange, color: [0.95, 0.45, 0.05], texture: stripes, texture_scale_m: 0.3,
     reflectivity: 0.8}
  - {name: guard_yellow, color: [0.9, 0.8, 0.1], texture: plain, reflectivity: 0.75}
  - {name: crate_blue, color: [0.15, 0.3, 0.75], texture: noise, texture_scale_m: 0.2,
     reflectivity: 0.5}
  - {name: pillar_red, color: [0.7, 0.12, 0.1], texture: plain, reflectivity: 0.6}

levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [56, 0], [56, 24], [0, 24]], material: concrete}
  - id: 1                       # platform A, solid
    height_m: 0.8
    thickness_m: 0.8
    outline: [[4, 14], [16, 14], [16, 22], [4, 22]]
    material: platform_deck
  - id: 2                       # platform B, solid
    height_m: 1.2
    thickness_m: 1.2
    outline: [[24, 14], [36, 14], [36, 22], [24, 22]]
    material: platform_deck
  - id: 3                       # platform C, solid, between A and B
    height_m: 2.0
    thickness_m: 2.0
    outline: [[16, 14], [24, 14], [24, 22], [16, 22]]
    material: platform_deck

# Runs are rise / tan(10 deg): 0.8 m over 4.5370 m, 1.2 m over 6.8055 m. The ramps between
# platforms stand on the lower platform.
ramps:
  - {name: ground_to_a, from_level: 0, to_level: 1, start: [6, 9.462975], end: [6, 14],
     width_m: 1.6, material: ramp_orange}
  - {name: ground_to_b, from_level: 0, to_level: 2, start: [34, 7.194462], end: [34, 14],
     width_m: 1.6, material: ramp_orange}
  - {name: a_to_c, from_level: 1, to_level: 3, start: [9.194462, 18], end: [16, 18],
     width_m: 1.6, material: ramp_orange}
  - {name: b_to_c, from_level: 2, to_level: 3, start: [28.537025, 18], end: [24, 18],
     width_m: 1.6, material: ramp_orange}

walls:
  - level: 0                    # outer walls, above the top platform's guard walls
    height_m: 4.0
    points: [[0, 0], [56, 0], [56, 24], [0, 24], [0, 0]]
    material: wall_white
  # The east wing (x 40-56): the hall's east wall with a 2.4 m doorway into each of its two
  # rooms, SE (y 0-12) and NE (y 12-24), joined by a 2.4 m doorway at x 47-49.4.
  - {level: 0, height_m: 4.0, points: [[40, 0], [40, 3]], material: wall_white}
  - {level: 0, height_m: 4.0, points: [[40, 5.4], [40, 16]], material: wall_white}
  - {level: 0, height_m: 4.0, points: [[40, 18.4], [40, 24]], material: wall_white}
  - {level: 0, height_m: 4.0, points: [[40, 12], [47, 12]], material: wall_white}
  - {level: 0, height_m: 4.0, points: [[49.4, 12], [56, 12]], material: wall_white}
  # 1 m guard walls on the platform edges, open (1.6 m) where a ramp arrives; where a platform
  # meets a higher one, the higher one's side is the wall.
  - {level: 1, height_m: 1.0, points: [[5.2, 14], [4, 14], [4, 22], [16, 22]],
     material: guard_yellow}
  - {level: 1, height_m: 1.0, points: [[6.8, 14], [16, 14]], material: guard_yellow}
  - {level: 2, height_m: 1.0, points: [[33.2, 14], [24, 14]], material: guard_yellow}
  - {level: 2, height_m: 1.0, points: [[34.8, 14], [36, 14], [36, 22], [24, 22]],
     material: guard_yellow}
  - {level: 3, height_m: 1.0, points: [[16, 17.2], [16, 14], [24, 14], [24, 17.2]],
     material: guard_yellow}
  - {level: 3, height_m: 1.0, points: [[16, 18.8], [16, 22], [24, 22], [24, 18.8]],
     material: guard_yellow}

boxes:
  - {level: 0, center: [3.5, 9.5], size: [1.0, 1.0, 0.8], material: crate_blue}
  - {level: 0, center: [30, 10], size: [1.2, 0.8, 0.6], yaw_rad: 0.4, material: crate_blue}
  - {level: 0, center: [16, 4.8], size: [0.8, 0.8, 1.0], material: crate_blue}
  - {level: 1, center: [12, 20], size: [0.8, 0.8, 0.5], material: crate_blue}
  - {level: 2, center: [31, 20.5], size: [0.6, 0.6, 0.5], material: crate_blue}
  - {level: 3, center: [20, 20.5], size: [0.6, 0.6, 0.6], yaw_rad: 0.3, material: crate_blue}
  - {level: 0, center: [44, 8], size: [1.0, 1.0, 0.8], material: crate_blue}
  - {level: 0, center: [51, 6], size: [1.0, 1.0, 0.6], yaw_rad: 0.5, material: crate_blue}
  - {level: 0, center: [45.5, 14.5], size: [0.8, 0.8, 1.0], material: crate_blue}
  - {level: 0, center: [52, 19.5], size: [1.0, 0.8, 0.7], material: crate_blue}

pillars:
  - {level: 0, center: [14, 7.5], radius_m: 0.3, height_m: 4.0, material: pillar_red}
  - {level: 0, center: [24, 7.5], radius_m: 0.3, height_m: 4.0, material: pillar_red}
  - {level: 0, center: [28, 7.5], radius_m: 0.3, height_m: 4.0, material: pillar_red}
  - {level: 0, center: [37, 10], radius_m: 0.3, height_m: 4.0, material: pillar_red}
  - {level: 0, center: [48, 6], radius_m: 0.3, height_m: 4.0, material: pillar_red}

robots:
  - name: follower_1
    kind: follower
    start: [2.0, 2.0, 0.0]
    route:              # ground -> A -> C -> B -> ground, as four_ramps' follower
      - [6.0, 2.0]
      - [6.0, 18.0]     # up ground_to_a onto A
      - [20.0, 18.0]    # up a_to_c onto C
      - [34.0, 18.0]    # down b_to_c onto B
      - [34.0, 4.0]     # down ground_to_b to the ground
      - [20.0, 4.0]     # ground tour between the pillars
      - [20.0, 11.0]
      - [10.0, 11.0]
      - [10.0, 6.0]
      - [2.0, 6.0]
  - name: follower_2
    kind: follower
    start: [38.0, 2.0, 1.5708]
    route:              # the east wing: SE room, NE room, back into the hall
      - [38.0, 4.2]
      - [43.0, 4.2]     # through the SE doorway
      - [43.0, 2.0]
      - [54.0, 2.0]
      - [54.0, 10.0]
      - [48.2, 10.0]
      - [48.2, 14.0]    # through the doorway between the rooms
      - [54.0, 14.0]
      - [54.0, 22.0]
      - [42.0, 22.0]
      - [42.0, 17.2]
      - [38.0, 17.2]    # through the NE doorway into the hall
      - [38.0, 10.0]
  - name: follower_3
    kind: follower
    start: [38.0, 22.5, -1.5708]
    route:              # the hall's east end, then west between the platforms and the pillars
      - [38.0, 6.0]
      - [26.0, 6.0]
      - [26.0, 12.0]
      - [8.0, 12.0]     # ends between ground_to_a and the platforms' south edge
  - name: leader_1
    kind: leader
    # As in the paper, the leader explores the ramps first: its 2.5D map's ramps are where the
    # base station lets robots change level, and each new one goes to a follower as a goal.
    start: [6.0, 6.0, 1.5708]
    route:
      - [6.0, 18.0]     # up ground_to_a onto A
      - [20.0, 18.0]    # up a_to_c onto C
      - [34.0, 18.0]    # down b_to_c onto B
      - [34.0, 4.0]     # down ground_to_b to the ground
      - [10.0, 2.0]     # along the south wall
