# sim_node: private parameters (loaded into ~). Unknown keys are an error.
# world_file: ...             # required; set by the launch file
seed: 1                       # seed of every noise draw
lockstep: true                # advance only after every robot's pipeline acknowledged the frame
# lockstep_acks: [/follower/frame_done]   # default: /<robot>/frame_done for every robot;
                              # robots whose topic gets no publisher are not waited for
wait_for_topics: []           # sim topics that need a subscriber before the first frame
wait_for_nodes: []            # nodes (a rosbag recorder) that must be connected to every sim
                              # topic they subscribe to before the first frame
lockstep_timeout_s: 10.0      # wall time to wait for an acknowledgement before going on [s]
wait_for_subscribers_s: 30.0  # wall time to wait for the robots' consumers before starting [s]
realtime_factor: 0.0          # without lockstep: sim seconds per wall second (0: flat out)
progress_period_s: 2.0        # wall time between progress lines [s]
max_sim_time_s: 0.0           # end the run at this sim time (0: at the world's max_sim_time_s, if
                              # it sets one, else when every waypoint route is done)
link_robots: []               # robots whose link to the base station the sim relays through the
                              # world's link model (their link/enabled, the base station's
                              # linked_robots); lockstep waits for both directions
sim:
  dt_s: 0.1                   # simulation step = scan period [s]
  lidar2d:                    # 2D LiDAR (like a Hokuyo UTM-30LX)
    angle_min_rad: -3.141592653589793
    angle_increment_rad: 0.008726646259971648   # 0.5 deg
    beams: 720
    range_min_m: 0.1
    range_max_m: 30.0
    range_noise_sigma_m: 0.01
    dropout_probability: 0.0
    mount_height_m: 0.3       # above base_link, level with the robot
  lidar3d:                    # 3D LiDAR (like a Velodyne VLP-16), on robots with lidar3d
    rings: 16
    vertical_min_deg: -15.0
    vertical_max_deg: 15.0
    azimuth_increment_deg: 0.2  # 1800 columns: 28,800 beams a turn
    range_min_m: 0.4
    range_max_m: 100.0
    range_noise_sigma_m: 0.02
    dropout_probability: 0.01
    mount_height_m: 0.6
  camera:                     # RGB camera (like a Kinect's), on robots with camera
    width: 320                # 640x480 works too
    height: 240
    horizontal_fov_deg: 57.0
    mount_height_m: 0.8
    mount_pitch_deg: 0.0      # down positive
    max_range_m: 20.0
    noise_sigma: 0.01         # per channel, in [0, 1]
    light_direction: [-0.3, -0.2, -1.0]
    ambient: 0.35
    exposure: 1.0
    rate_hz: 5.0              # frames per second (rendered every round(1 / (rate_hz dt_s)) steps)
  imu:
    orientation_sigma_rad: 0.003   # roll and pitch
    yaw_sigma_rad: 0.01
    gyro_sigma_radps: 0.002
    accel_sigma_mps2: 0.02
