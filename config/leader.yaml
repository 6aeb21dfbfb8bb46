# leader_node: private parameters (loaded into ~). Unknown keys are an error.
# robot_id: leader            # default: the node's namespace
# map_frame: leader/map       # default: <robot_id>/map; odom_frame, base_frame likewise
publish_period_s: 1.0         # time between LevelGrid publications [s, ROS time]
ramps_period_s: 5.0           # time between SurfaceRamps publications (levels re-derived) [s]
export_dir: ""                # the 2.5D map goes here at the end of a run (launch arg export_dir)
max_cloud_points: 300000      # larger clouds are cut to this, with a warning (10x a VLP-16 turn)
mapper: {}
ramp_detector:                # the camera's ramp detector (models/ramp_detector.md)
  model: ""                   # ONNX file; leader.launch sets models/ramp_detector.onnx; "": off
  score_threshold: 0.6        # detections below this centre score are dropped (chosen on validation)
  nms_iou: 0.45               # of two boxes overlapping more, the lower-scored goes
  max_detections: 8           # per image
  mirror_test: true           # also run the mirrored image and average both (twice the time)
ramp_match_m: 1.5             # a detection within this of a known ramp's entrance is that ramp [m]
ramp_confirmations: 3         # detections that make a ramp new: its entrance goes out on ramp_goal
link:                         # store-and-forward of grids and poses to the base station
  enabled: false              # true: also send them on link/uplink (the base station's linked_robots)
  queue_dir: ""               # on-disk queue, resumed after a restart ("": memory only)
  resend_after_s: 2.0         # resend what is not acknowledged after this [s]
  max_resend_after_s: 30.0    # each further resend waits twice as long, up to this [s]
  max_queue_mb: 64            # bound on the queue; the oldest poses go first above it [MiB]
  snapshot_above_kb: 512      # a grid goes whole once this much of its level waits [KiB]
  wait_for_downlink: false    # wait for each frame's acknowledgements (sim_node's relay, lockstep)
  downlink_wait_s: 2.0        # wall time to wait for them [s]
checkpoint:                   # resume after a crash (leader.launch respawns the node)
  # dir: ""                   # set by the launch file (checkpoint_dir); "": none
  period_s: 10.0              # sim time between checkpoints (after a turn) [s]
  resume: true                # resume from the checkpoint in dir when one is there,
  max_age_s: 120.0            # at most this old (wall time) [s]; else it is moved aside
