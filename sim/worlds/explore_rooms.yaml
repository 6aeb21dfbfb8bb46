# Exploration without a route: a 12 m x 8 m single floor, two rooms along the south side and a
# hall to the north, joined by three 1.2 m doorways (A-B, A-hall, B-hall, so there is a loop),
# with three boxes and two pillars. The follower has no route: its own navigator drives it by
# cmd_vel (follower_node drive: true), exploring the frontiers of the floor until none is
# left. The run ends at max_sim_time_s. Format: sim/worlds/README.md.
name: explore_rooms
max_sim_time_s: 240.0

materials:
  - {name: concrete, color: [0.55, 0.55, 0.53], texture: checker, texture_scale_m: 1.0,
     reflectivity: 0.4}
  - {name: default, color: [0.85, 0.85, 0.8], texture: plain, reflectivity: 0.7}  # the walls
  - {name: crate_blue, color: [0.15, 0.3, 0.75], texture: noise, texture_scale_m: 0.2,
     reflectivity: 0.5}

levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [12, 0], [12, 8], [0, 8]], material: concrete}

walls:
  # Outer walls.
  - level: 0
    points: [[0, 0], [12, 0], [12, 8], [0, 8], [0, 0]]
  # Room A (x 0-5) and room B (x 5-12) south of y = 4.5, the hall north of it. Doorways:
  # A-B at y 1.5-2.7, A-hall at x 3.0-4.2, B-hall at x 9.5-10.7.
  - {level: 0, points: [[0, 4.5], [3.0, 4.5]]}
  - {level: 0, points: [[4.2, 4.5], [9.5, 4.5]]}
  - {level: 0, points: [[10.7, 4.5], [12, 4.5]]}
  - {level: 0, points: [[5, 0], [5, 1.5]]}
  - {level: 0, points: [[5, 2.7], [5, 4.5]]}

# All taller than the 2D LiDAR's 0.3 m mount, and at least 0.9 m from the walls, so that the
# robot can drive around each of them.
boxes:
  - {level: 0, center: [2.2, 2.6], size: [0.8, 0.6, 0.8], material: crate_blue}
  - {level: 0, center: [8.2, 2.0], size: [1.0, 0.8, 0.6], yaw_rad: 0.4, material: crate_blue}
  - {level: 0, center: [2.0, 6.6], size: [0.6, 0.6, 1.0], material: crate_blue}

pillars:
  - {level: 0, center: [10.6, 2.4], radius_m: 0.25}
  - {level: 0, center: [7.0, 6.25], radius_m: 0.3}

robots:
  - name: follower
    kind: follower
    start: [1.0, 1.0, 0.0]
    route: cmd_vel
    max_speed_mps: 0.5
    max_turn_rate_radps: 1.0
