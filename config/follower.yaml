# follower_node: private parameters (loaded into ~). Unknown keys are an error.
# robot_id: follower          # default: the node's namespace
# map_frame: follower/map     # default: <robot_id>/map; odom_frame, base_frame likewise
publish_period_s: 1.0         # time between LevelGrid publications [s, ROS time]
mapper:
  resolution_m: 0.05          # grid cell size [m]
  max_tilt_deg: 1.0           # |roll| or |pitch| above this: on a ramp, scans not mapped [deg]
  level_settle_scans: 5       # level scans after a ramp before mapping resumes
  level_tolerance_m: 0.3      # a floor this close in height to a known level is that level [m]
  max_hit_range_m: 20.0       # returns beyond this only clear space up to it [m]
  no_return_clear_range_m: 5.0  # free space along beams without a return (0: none) [m]
  scan_matching: true         # extended ICP against the level's point map (false: dead reckoning)
  merge_distance_m: 0.05      # d_th: a return with no map point this close joins the point map [m]
  max_fused_observations: 20  # returns within d_th refine that point as a running mean (0: never)
  map_voxel_m: 0.25           # bucket size of the point map's neighbour search [m]
  min_map_points: 50          # a level's point map smaller than this is not matched against
  max_ramp_attitude_change_deg: 0.5  # on a ramp, scans are matched while the slope is steady [deg]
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
    point_sigma_m: 0.03            # std-dev of one point-to-line residual [m]
    max_normal_angle_deg: 45.0     # scan and map normals further apart do not pair [deg]
    point_to_line: true            # false: the paper's point-to-point metric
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
  log_odds:                   # inverse sensor model (OctoMap's defaults)
    hit: 0.85
    miss: -0.41
    clamp_min: -2.0
    clamp_max: 3.5
