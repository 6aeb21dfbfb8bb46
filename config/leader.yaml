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
  score_threshold: 0.55       # detections below this centre score are dropped (chosen on validation)
  nms_iou: 0.45               # of two boxes overlapping more, the lower-scored goes
  max_detections: 8           # per image
ramp_match_m: 1.5             # a detection within this of a known ramp's entrance is that ramp [m]
ramp_confirmations: 3         # detections that make a ramp new: its entrance goes out on ramp_goal
