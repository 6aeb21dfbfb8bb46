# The default world: a 20 m x 15 m ground floor with three rooms along its south side and a
# hall to the north, and a solid 6 m x 5 m platform 1 m up in the hall, reached by a 10 degree
# ramp. The follower tours the three rooms, crosses the hall, drives up the ramp and tours the
# platform. Format: sim/worlds/README.md.
name: two_level_ramp

materials:
  - {name: concrete, color: [0.55, 0.55, 0.53], texture: checker, texture_scale_m: 1.0,
     reflectivity: 0.4}
  - {name: platform_deck, color: [0.45, 0.5, 0.6], texture: noise, texture_scale_m: 0.5,
     reflectivity: 0.45}
  - {name: default, color: [0.85, 0.85, 0.8], texture: plain, reflectivity: 0.7}  # the walls
  - {name: ramp_orange, color: [0.95, 0.45, 0.05], texture: stripes, texture_scale_m: 0.3,
     reflectivity: 0.8}
  - {name: guard_yellow, color: [0.9, 0.8, 0.1], texture: plain, reflectivity: 0.75}
  - {name: crate_blue, color: [0.15, 0.3, 0.75], texture: noise, texture_scale_m: 0.2,
     reflectivity: 0.5}

levels:
  - id: 0
    height_m: 0.0
    outline: [[0, 0], [20, 0], [20, 15], [0, 15]]
    thickness_m: 0.2
    material: concrete
  - id: 1                       # solid raised platform, standing on the ground floor
    height_m: 1.0
    outline: [[13, 9], [19, 9], [19, 14], [13, 14]]
    thickness_m: 1.0
    material: platform_deck

ramps:
  - name: main_ramp             # rise 1.0 m over 1 / tan(10 deg) = 5.6713 m
    from_level: 0
    to_level: 1
    start: [7.3287, 11.5]
    end: [13.0, 11.5]
    width_m: 1.6
    material: ramp_orange

walls:
  # Outer walls.
  - level: 0
    points: [[0, 0], [20, 0], [20, 15], [0, 15], [0, 0]]
  # Rooms A (x 0-7), B (x 7-14) and C (x 14-20) south of y = 7, each with a 1.2 m (C: 1.4 m)
  # doorway to the hall, and 1.2 m doorways between A-B and B-C at y 3.0-4.2.
  - {level: 0, points: [[0, 7], [2.5, 7]]}
  - {level: 0, points: [[3.7, 7], [10.0, 7]]}
  - {level: 0, points: [[11.2, 7], [16.0, 7]]}
  - {level: 0, points: [[17.4, 7], [20, 7]]}
  - {level: 0, points: [[7, 0], [7, 3.0]]}
  - {level: 0, points: [[7, 4.2], [7, 7]]}
  - {level: 0, points: [[14, 0], [14, 3.0]]}
  - {level: 0, points: [[14, 4.2], [14, 7]]}
  # Side walls of the ramp, up to 2 m (1 m above the platform).
  - {level: 0, height_m: 2.0, points: [[7.3287, 10.65], [13.0, 10.65]]}
  - {level: 0, height_m: 2.0, points: [[7.3287, 12.35], [13.0, 12.35]]}
  # 1 m guard wall around the platform, open where the ramp arrives (y 10.65-12.35 at x = 13).
  - level: 1
    height_m: 1.0
    points: [[13, 12.35], [13, 14], [19, 14], [19, 9], [13, 9], [13, 10.65]]
    material: guard_yellow

boxes:
  # Rooms A, B, C, the hall and the platform.
  - {level: 0, center: [3.5, 3.0], size: [0.8, 0.6, 0.8], material: crate_blue}
  - {level: 0, center: [10.5, 5.0], size: [1.0, 1.0, 0.6], yaw_rad: 0.3, material: crate_blue}
  - {level: 0, center: [17.2, 4.0], size: [0.6, 1.2, 1.0], material: crate_blue}
  - {level: 0, center: [3.8, 10.5], size: [0.8, 0.8, 0.7], material: crate_blue}
  - {level: 1, center: [16.5, 12.4], size: [0.6, 0.6, 0.5], material: crate_blue}

robots:
  - name: follower
    kind: follower
    start_level: 0
    start: [1.5, 1.5, 1.5708]
    speed_mps: 0.4
    turn_rate_radps: 0.6
    # A well-calibrated differential drive (1 sigma, at the 10 Hz step of config/sim.yaml):
    # 1.4 mm along track and 0.03 deg of heading per metre driven, 0.08 deg per quarter turn.
    # Dead reckoning alone then maps the ground floor within 0.15 m; worlds that exercise
    # scan matching use noisier odometry.
    odometry_noise: {alpha1: 0.00002, alpha2: 0.000002, alpha3: 0.00005, alpha4: 0.000005}
    route:
      - [1.5, 5.8]      # room A
      - [5.5, 5.8]
      - [5.5, 3.6]
      - [8.5, 3.6]      # through the A-B doorway into room B
      - [8.5, 1.5]
      - [12.5, 1.5]
      - [12.5, 3.6]
      - [15.5, 3.6]     # through the B-C doorway into room C
      - [15.5, 1.5]
      - [18.5, 1.5]
      - [18.5, 5.5]
      - [16.7, 5.5]
      - [16.7, 8.0]     # through the C doorway into the hall
      - [2.0, 8.0]      # west along the hall, south of the platform
      - [2.0, 13.8]
      - [5.5, 13.8]
      - [5.5, 11.5]     # lined up with the ramp
      - [14.5, 11.5]    # up the ramp onto the platform
      - [18.0, 11.5]    # platform tour
      - [18.0, 9.8]
      - [14.2, 9.8]
      - [14.2, 13.2]
      - [18.0, 13.2]

# The radio link to a base station in the hall's north-west corner, used when the demo runs
# with link:=true: an indoor 2.4 GHz link (path loss exponent 3), 6 dB per wall, 2 % of the
# packets lost on a good link and more in the far rooms, 20-170 ms one way (packets overtake
# each other). tests/link_outage_test.sh adds a 60 s outage to it.
link:
  base_station: [1.0, 14.0, 1.5]
  tx_power_dbm: 20
  sensitivity_dbm: -82
  path_loss_1m_db: 40
  path_loss_exponent: 3.0
  wall_loss_db: 6
  floor_loss_db: 15
  drop_probability: 0.02
  fade_margin_db: 8
  latency_s: 0.02
  latency_jitter_s: 0.15
