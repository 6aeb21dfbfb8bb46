# follower_node: private parameters (loaded into ~). Unknown keys are an error.
# robot_id: follower          # default: the node's namespace
# map_frame: follower/map     # default: <robot_id>/map; odom_frame, base_frame likewise
publish_period_s: 1.0         # time between LevelGrid publications [s, ROS time]
drive: false                  # publish the navigator's cmd_vel (the built-in worlds drive waypoint
                              # routes; true for robots with route: cmd_vel or a real base)
ramp_goal_drive_through_m: 7.0  # past a ramp_goal, this far on along its heading, map ignored
                              # (up the ramp onto the level above; 0: stop at the goal) [m]
mapper:
  resolution_m: 0.05          # grid cell size [m]
  max_tilt_deg: 1.0           # |roll| or |pitch| above this: on a ramp, scans not mapped [deg]
  level_settle_scans: 5       # level scans after a ramp before mapping resumes
  level_tolerance_m: 0.3      # a floor this close in height to a known level is that level [m]
  max_hit_range_m: 20.0       # returns beyond this only clear space up to it [m]
  no_return_clear_range_m: 5.0  # free space along beams without a return (0: none) [m]
  scan_matching: true         # extended ICP against the level's point map (false: dead reckoning)
  merge_distance_m: 0.05      # d_th: a return with no map point this close joins the point map [m]
  max_fused_observations: 100 # a map point is the mean of its first this many returns (0: the first)
  map_voxel_m: 0.25           # bucket size of the point map's neighbour search [m]
  min_map_points: 50          # a level's point map smaller than this is not matched against
  max_ramp_attitude_change_deg: 0.5  # on a ramp, scans are matched while the slope is steady [deg]
  use_gyro_yaw: true          # heading changes from the IMU's gyro, not the wheels, when it has one
  bridge_ramp_ends: true      # at a ramp's ends, match against the last map (no adding to it)
  bridge_max_tilt_difference_deg: 3.0  # ... while this close to that map's tilt [deg]
  max_match_rms_m: 0.025      # a match with larger residual RMS is not used [m]
  lost_correspondence_ratio: 0.1  # a failed match below this share of the last good one's correspondences: lost, map nothing until a match (0: off)
  filter_scans: true          # Delaunay filter (scan_filter) before matching and mapping
  scan_filter:                # Delaunay filter; lengths scale with the beam spacing max(r * dtheta, min_spacing_m)
    min_spacing_m: 0.01       # floor of the expected spacing [m]
    link_spacing_factor: 3.0  # a Delaunay edge shorter than this times the spacing (+ link_noise_m) links
    link_noise_m: 0.05        # range-noise allowance of links and mixed pixels [m]
    max_link_beams: 2         # only returns at most this many beams apart link
    min_cluster_points: 8     # linked groups this large are surfaces
    min_object_size_m: 0.3    # smaller smooth groups count as objects this wide [m]
    line_tolerance_m: 0.05    # a return on the line through two others, within this [m] ...
    line_run_beams: 4         # ... along this many beams is kept (grazing walls)
    mixed_pixel_jump_factor: 4.0  # range jumps beyond this times the spacing: mixed pixel
    thin_spacing_m: 0.0       # even out density to this spacing (0: off) [m]
  scan_points:
    max_range_m: 20.0         # returns beyond this are not matched [m]
    normal_radius_m: 0.25     # neighbours along the scan that fit a return's normal [m]
    normal_half_window: 6     # beams searched on each side for them
    max_line_thickness: 0.15  # sqrt(minor / major eigenvalue) above this: no normal
    voxel_size_m: 0.1         # one matching point per voxel (0: every return) [m]
  matcher:
    max_iterations: 30        # Gauss-Newton iterations per stage
    coarse_correspondence_m: 0.5   # stage 1: pairs at most this far apart [m]
    coarse_cauchy_scale_m: 0.2     # stage 1: Cauchy kernel width [m]
    fine_correspondence_m: 0.2     # stage 2 [m]
    cauchy_scale_m: 0.05           # stage 2 [m]
    point_sigma_m: 0.015           # std-dev of one point-to-line residual [m]
    max_normal_angle_deg: 45.0     # scan and map normals further apart do not pair [deg]
    point_to_line: true            # false: the paper's point-to-point metric
    coarse_point_to_point: true    # stage 1 also pairs with map points without a normal
    min_correspondences: 20        # fewer: the match fails and odometry is kept
    convergence_step_m: 0.0001     # stop when a step is below this [m] ...
    convergence_step_rad: 0.00001  # ... and this [rad]
    degeneracy_min_constraints: 15.0  # weaker translation directions keep the odometry
  odometry_noise:             # std-devs of one odometry increment, the prior of the match
    translation_ratio: 0.05   # [m per m]
    rotation_ratio: 0.05      # [rad per rad]
    rotation_per_m: 0.015     # [rad per m]
    min_translation_m: 0.002  # [m]
    min_rotation_rad: 0.001   # [rad]
    gyro_rotation_sigma_rad: 0.0005  # of a heading change from the gyro [rad]
  log_odds:                   # inverse sensor model (OctoMap's defaults)
    hit: 0.85
    miss: -0.41
    clamp_min: -2.0
    clamp_max: 3.5
navigation:                   # frontier exploration, A* to goals, pure pursuit (when drive)
  replan_period_s: 1.0        # the path to the frontier or goal is planned again this often [s]
  progress_timeout_s: 15.0    # a target is given up (a frontier blacklisted) after this long ... [s]
  progress_distance_m: 0.2    # ... without moving this far [m]
  cost_map:
    robot_radius_m: 0.25      # cells this close to an occupied one are lethal [m]
    clearance_m: 0.3          # beyond the radius the soft cost falls to 0 over this [m]
    clearance_weight: 2.0     # soft cost at the radius: a step costs (1 + this) x its length
    unknown_traversable: false  # plan through unknown cells
    occupied_thresh: 0.65     # cell probability above this: occupied (map_server's rule)
    free_thresh: 0.196        # below this: free
  planner:
    escape_start: true        # a start inside the inflation climbs out of it
    shortcut: true            # line-of-sight shortcuts straighten the paths
  frontiers:
    min_length_m: 0.3         # shorter frontier clusters are ignored [m]
    size_gain: 1.0            # cost = path cost - size_gain x frontier length [m/m]
    blacklist_radius_m: 0.5   # goals this close to a failed one are not chosen again [m]
  path_follower:              # pure pursuit
    lookahead_m: 0.4          # along the path to the pursued point [m]
    max_linear_mps: 0.4       # [m/s]
    min_linear_mps: 0.05      # floor of the slow-down near the goal [m/s]
    max_angular_radps: 1.0    # [rad/s]
    max_lateral_accel_mps2: 0.5  # in turns v <= sqrt(this / curvature) [m/s^2]
    slow_down_distance_m: 0.5  # speed ramps down over this last part of the path [m]
    rotate_in_place_rad: 0.8  # heading error above which it turns on the spot [rad]
    heading_gain: 1.5         # angular speed per heading error on the spot [1/s]
    goal_tolerance_m: 0.1     # reached within this of the path's end [m]
    yaw_tolerance_rad: 0.1    # and within this of a goal's heading [rad]
    blocked_check_m: 1.5      # path length ahead checked against the cost map [m]
link:                         # store-and-forward of grids and poses to the base station
  enabled: false              # true: also send them on link/uplink (the base station's linked_robots)
  queue_dir: ""               # on-disk queue, resumed after a restart ("": memory only)
  resend_after_s: 2.0         # resend what is not acknowledged after this [s]
  max_resend_after_s: 30.0    # each further resend waits twice as long, up to this [s]
  max_queue_mb: 64            # bound on the queue; the oldest poses go first above it [MiB]
  snapshot_above_kb: 512      # a grid goes whole once this much of its level waits [KiB]
  wait_for_downlink: false    # wait for each frame's acknowledgements (sim_node's relay, lockstep)
  downlink_wait_s: 2.0        # wall time to wait for them [s]
checkpoint:                   # resume after a crash (follower.launch respawns the node)
  # dir: ""                   # set by the launch file (checkpoint_dir); "": none
  period_s: 10.0              # sim time between checkpoints (after a scan) [s]
  resume: true                # resume from the checkpoint in dir when one is there,
  max_age_s: 120.0            # at most this old (wall time) [s]; else it is moved aside
