# mlm_replay_log: the offline graph SLAM of recorded 2D laser logs (the default mode; --mapper
# runs FollowerMapper with config/follower.yaml instead). Tuned on the Intel lab log: 180 beams
# at 1 deg (SICK LMS), scans ~0.67 m / 0.4 rad apart, raw odometry. Unknown keys are an error.
# These are the built-in defaults of ScanGraphConfig / GridMappingConfig.
scan_graph:
  scan_points:                # returns -> points with normals (the laser mount comes from the log)
    max_range_m: 40.0         # returns beyond this are not matched [m]
    normal_radius_m: 0.5      # neighbours along the scan that fit a return's normal [m]
    normal_half_window: 3     # beams searched on each side for them
    max_line_thickness: 0.15  # sqrt(minor / major eigenvalue) above this: no normal
    voxel_size_m: 0.05        # one matching point per voxel (0: every return) [m]
  # Chaining: each scan registered to the ones before it, from the odometry increment.
  target_scans: 10            # the last this many scans are the next one's target
  chain_correlative: true     # correlative search before ICP (false: ICP from the odometry alone)
  chain_max_runner_up: 0.9    # runner-up above this fraction of the score: ambiguous, ICP from
                              # the odometry instead (1: not checked)
  window:                     # half-widths of the chained correlative search around the odometry
    x_m: 0.5                  # [m]
    y_m: 0.5                  # [m]
    yaw_rad: 0.4              # [rad]
  correlative:                # the correlative matcher (chained and loop searches)
    resolution_m: 0.05        # likelihood grid cell = translation step [m]
    likelihood_sigma_m: 0.05  # Gaussian around each target point [m]
    pyramid_levels: 5         # branch-and-bound grids; the coarsest max-pools 2^(levels-1) cells
    min_score: 0.5            # best mean likelihood below this: no match (loops: loop_min_score)
    min_points: 10            # fewer source points: no match
    max_step_range_m: 30.0    # range that sets the angular step [m]
    runner_up_exclusion_m: 0.3     # the runner-up of both checks lies this far from the match [m]
    runner_up_exclusion_rad: 0.1   # runner-up searched this far in yaw from the match too [rad]
  icp:                        # extended ICP refining each correlative pose (chained and loops)
    max_iterations: 30        # Gauss-Newton iterations per stage
    coarse_correspondence_m: 0.5   # stage 1: pairs at most this far apart [m]
    coarse_cauchy_scale_m: 0.2     # stage 1: Cauchy kernel width [m]
    fine_correspondence_m: 0.2     # stage 2 [m]
    cauchy_scale_m: 0.05           # stage 2 [m]
    point_sigma_m: 0.015           # std-dev of one point-to-line residual [m]
    max_normal_angle_deg: 45.0     # scan and target normals further apart do not pair [deg]
    point_to_line: true            # false: point-to-point
    coarse_point_to_point: true    # stage 1 also pairs with target points without a normal
    min_correspondences: 20        # fewer: the match fails
    convergence_step_m: 0.0001     # stop when a step is below this [m] ...
    convergence_step_rad: 0.00001  # ... and this [rad]
    degeneracy_min_constraints: 15.0  # weaker translation directions: degenerate (loops refused)
  contour_max_gap_m: 0.5      # returns this close join into a line in the correlative target [m]
  contour_spacing_m: 0.025    # ... every this [m]
  target_min_spacing_m: 0.03  # a return this close to one in the ICP target is left out [m]
  target_voxel_m: 0.25        # bucket size of the ICP target's neighbour search [m]
  icp_prior_sigma_m: 1.0      # ICP prior around its start pose: weak, the scans decide [m]
  icp_prior_sigma_rad: 1.0    # [rad]
  chain_sigma_m: 0.02         # std-dev of a chained edge in the pose graph, x and y [m]
  chain_sigma_rad: 0.005      # ... yaw [rad]
  # Loop closures: older scans estimated nearby, matched in a wider window.
  loop_every: 3               # loops are searched every this many scans (0: never)
  loop_min_gap: 80            # scans between the two ends of a loop, at least
  loop_radius_m: 2.0          # older scans estimated within this are candidates [m]
  loop_candidates: 3          # per search, nearest first, ...
  loop_candidate_spacing: 20  # ... at least this many scans apart from each other
  loop_target_half: 5         # a candidate's target: it and this many scans on each side
  loop_window:                # half-widths of the loop search around the current estimate
    x_m: 1.0                  # [m]
    y_m: 1.0                  # [m]
    yaw_rad: 0.6              # [rad]
  loop_min_score: 0.6         # correlative score a loop match needs, in [0, 1]
  loop_max_runner_up: 0.9     # runner-up above this fraction of the score: refused (1: off)
  loop_sigma_m: 0.05          # std-dev of a loop edge in the pose graph, x and y [m]
  loop_sigma_rad: 0.01        # ... yaw [rad]
  pose_graph:                 # Ceres solve after each search that added loops
    max_iterations: 50        # Levenberg-Marquardt iterations per solve
    loop_loss: cauchy         # robust loss on loop edges: none, huber or cauchy
    loop_loss_scale: 3.4      # where it stops being quadratic [sigmas]
    loop_gate_chi2: 11.345    # a loop whose chi-square exceeds this is left out (99 %, 3 dof)
    max_solves: 3             # solves per optimisation, each gated but the last
    recheck_rejected_loops: false  # loops left out once may come back
    num_threads: 1            # Ceres threads
map:                          # the occupancy grid: every scan ray cast at its optimised pose
  resolution_m: 0.05          # cell size [m]
  max_hit_range_m: 20.0       # returns beyond this only clear space up to it [m]
  no_return_clear_range_m: 0.0  # free space along beams without a return (0: none) [m]
  log_odds:                   # inverse sensor model (OctoMap's defaults)
    hit: 0.85
    miss: -0.41
    clamp_min: -2.0
    clamp_max: 3.5
