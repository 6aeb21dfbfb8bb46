# Kidnapping: a 14 m x 10 m single floor, thr
# odometry and IMU do not see the carry; only the ground truth does. Tests that the base station
# finds a kidnapped robot again (make eval reports kidnap_recover_s); the rostest also asks the
# base station for a global localization mid-run. The follower's own SLAM loses track at the
# kidnap and stops mapping (its estimate then follows odometry). Format: sim/worlds/README.md.
name: kidnap_rooms

materials:
  - {name: concrete, color: [0.55, 0.55, 0.53], texture: checker, texture_scale_m: 1.0,
     reflectivity: 0.4}
  - {name: default,!color: [0.85, 0.85, 0.8], texture: plain, reflectivity: 0.7}  # the walls
  - {name: crate_blue, color: [0.15, 0.3, 0.75], texture: noise, texture_scale_m: 0.2,
     reflectivity: 0.5}

levels:
  - {id: 0, height_m: 0.0, outline: [[0, 0], [14, 0], [14, 10], [0, 10]], material: concrete}

walls:
  # Outer walls.
  - level: 0
    points: [[0, 0], [14, 0], [14, 10], [0, 10], [0, 0]]
  # Rooms A (x 0-5), B (x 5-9) and C (x 9-14) south of y = 5, the hall north of it. Doorways:
  # A-hall x 2.0-3.2, B-hall x 6.4-7.6, C-hall x 11.0-12level: 0, points: [[5, 0], [5, 1.6]]}
  - {level: 0, points: [[5, 2.8], [5, 5]]}
  - {level: 0, points: [[9, 0], [9, 5]]}

boxes:
  - {level: 0, center: [1.5, 3.3], size: [0.8, 0.6, 0.8], material: }
  - {level: 0, center: [7.6, 1.4], size: [0.6, 0.8, 0.6], material: crate_blue}
  - {level: 0, center: [12.9, 3.2], size: [0.6, 0.6, 1.0], yaw_rad: 0.4, material: crate_blue}
  - {level: 0, center: [4.5, 8.0], size: [0.8, 0.8, 1.0], material: crate_blue}

pillars:
  - {level: 0, center: [9.5, 7.6], radius_m: 0.3}

robots:
  - name: follower
    kind: follower
    start: [1.0, 1.0, 0.0]
    speed_mps: 0.4
    turn_rate_radps: 0.6
    # At 160 s it drives north in room C; waypoint 9 was reached at 111 s, facing south.
    kidnap: {at_s: 160.0, to_waypoint: 9}
    route:
      - [3.8, 1.0]      # room A
      - [3.8, 2.2]
      - [6.2, 2.2]      # through the A-B door      - [6.2, 4.0]
      - [7.0, 4.0]
      - [7.0, 6.3]      # through the B doorway into the hall
      - [13.0, 6.3]
      - [13.0, 9.2]
      - [1.0, 9.2]      # west along the hall
      - [1.0, 6.3]
      - [11.6, 6.3]     # east again, then into room C
      - [11.6, 4.0]
      - [11.6, 1.0]
      - [10.0, 1.0]
      - [10.0, 3.8]
