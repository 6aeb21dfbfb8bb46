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
  log_odds:                   # inverse sensor model (OctoMap's defaults)
    hit: 0.85
    miss: -0.41
    clamp_min: -2.0
    clamp_max: 3.5
