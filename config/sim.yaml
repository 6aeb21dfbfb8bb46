# sim_node: private parameters (loaded into ~). Unknown keys are an error.
# world_file: ...             # required; set by the launch file
seed: 1                       # seed of every noise draw
lockstep: true                # advance only after every robot's pipeline acknowledged the frame
# lockstep_acks: [/follower/frame_done]   # default: /<robot>/frame_done for every robot;
                              # robots whose topic gets no publisher are not waited for
wait_for_topics: []           # sim topics that need a subscriber before the first frame
lockstep_timeout_s: 10.0      # wall time to wait for an acknowledgement before going on [s]
wait_for_subscribers_s: 30.0  # wall time to wait for the robots' consumers before starting [s]
realtime_factor: 0.0          # without lockstep: sim seconds per wall second (0: flat out)
progress_period_s: 2.0        # wall time between progress lines [s]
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
  imu:
    orientation_sigma_rad: 0.003   # roll and pitch
    yaw_sigma_rad: 0.01
    gyro_sigma_radps: 0.002
    accel_sigma_mps2: 0.02
