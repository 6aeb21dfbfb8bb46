# base_station_node: private parameters (loaded into ~). Unknown keys are an error.
robots: [follower]            # robot namespaces to listen to from the start ([]: discovery only)
leaders: []                   # those in the paper's leader role (ramp goals, paper_tables)
linked_robots: []             # those whose grids and poses come over the store-and-forward link
link_via_relay: true          # link topics ~link/<robot>/{uplink,ack} (sim_node's relay); false:
                              # /<robot>/link/{uplink,downlink}, straight from the robot
map_frame: map
# output_dir: output/run      # set by the launch file
# world: ""                   # world name for report.json; default: from /sim/status
# seed: -1                    # seed for report.json; default: from /sim/status
merge_period_s: 2.0           # wall time between merged-map publications [s]
finish_on_sim_done: true      # export the run when /sim/status reports done
exit_when_done: false         # shut down after that export (the demo sets true)
final_data_timeout_s: 15.0    # wall time to wait for the robots' last grids after done [s]
discovery:                    # robots that announce themselves on /team/members join the team
  enabled: true
  localize: true              # localize each discovered robot (false: only localization/robots)
  wait_for_robots: 0          # lockstep: acknowledge the first frame once this many are known
ramp_goals:                   # the leaders' new ramps, each sent to one follower
  same_ramp_radius_m: 2.0     # entrances this close in the merged map are one ramp [m]
  max_ramp_length_m: 20.0     # or its two ends, facing each other this far apart at most [m]
  min_ramp_slope_deg: 3.0     # ... and at least this steep between them [deg]
checkpoint:                   # resume after a crash (base_station.launch respawns the node)
  # dir: ""                   # set by the launch file (<output_dir>/checkpoint); "": none
  period_s: 10.0              # sim time between checkpoints (at the next merge) [s]
  resume: true                # resume from the checkpoint in dir when one is there,
  max_age_s: 120.0            # at most this old (wall time) [s]; else it is moved aside
merger:
  resolution_m: 0.05          # merged grid cell size [m]
  level_tolerance_m: 0.3      # floors closer in height are one level [m]
  ate_max_dt_s: 0.02          # estimate/ground-truth association window [s]
  log_odds:
    clamp_min: -2.0
    clamp_max: 3.5
  max_merged_cells: 200000000 # a level larger than this keeps its previous merge, with a warning
  align_unknown_starts: true  # place robots without a start pose by aligning their map
  verify_known_starts: false  # also align robots with a start pose and report the error (eval)
  align_retry_period_s: 10.0  # sim time between tries of a robot not yet aligned [s]
  alignment:                  # alignMaps (Hough spectrum + wall correlation + ICP)
    min_acceptance: 0.9       # merged only at acceptance index w >= this
    min_wall_agreement: 0.8   # and when this share of walls lies on the other map's walls
    max_wall_share: 0.3       # and when at most this share of the overlap is walls (true: 4-11 %)
localization:                 # Monte Carlo localization of the robots in the merged map
  enabled: true
  robots: [follower]          # robots localized from their 2D <robot>/scan
  # level_layout_file: ""     # world file with levels and ramps; set by the launch file
  # ramps_robot: ""           # or: robot whose 2.5D map's ramps bound level changes (the demo: leader)
  max_range_m: 30.0           # scan returns farther than this are not used [m]
  max_tilt_deg: 1.0           # tilted more than this (on a ramp): odometry only [deg]
  publish_tf: false           # tf map -> <robot>/odom (our robots publish <robot>/map -> odom)
  global_without_start_pose: true  # no initial_pose: localize globally once a map exists
  max_height_mismatch_m: 0.3  # a robot's own height this far off its estimate's: odometry only
  height_mismatch_give_up_s: 60.0  # ... for at most this long (then: it has no usable height) [s]
  traversed_ramps:            # where a robot drove from one floor to another, its particles may
    enabled: true             # change level too, until a leader's map holds that ramp (no world file)
    on_level_tolerance_m: 0.03  # a robot's height this near a merged level's floor, driven
    landing_m: 1.0            # this far: on that level (passing a floor's height on a ramp is not) [m]
    width_m: 1.0              # the driven ramp's rectangle across the track [m]
    min_slope_deg: 3.0        # a climb between two floors this steep at least,
    max_slope_deg: 30.0       # at most,
    max_length_m: 30.0        # this long at most [m],
    min_straightness: 0.9     # and this straight (run over path driven) is a ramp
  localizer:
    scan_matched_hypotheses: true  # seed and inject particles where the scan fits the map
    relocalize_period_s: 1.0  # at most one whole-map scan match per this sim time [s]
    mcl:
      # Odometry noise as amcl's odom_alpha1-4, a few times the simulator's own
      # (0.002 / 0.0002 / 0.002 / 0.0002).
      alpha1: 0.01
      alpha2: 0.001
      alpha3: 0.01
      alpha4: 0.001
      update_min_d_m: 0.05    # filter update after this much travel [m]
      update_min_a_rad: 0.1   # or this much turning [rad]
      # 60 beams are not independent: weights are p^0.1, or one particle takes all.
      likelihood_exponent: 0.1
      injection_ratio: 0.5    # inject when the fit drops below half its long-term mean
      likelihood_field:
        sigma_hit_m: 0.03     # the merged grids are accurate to a cell or two [m]
        max_range_m: 30.0     # the scanner's range: density of random returns [m]
