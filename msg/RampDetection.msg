# One ramp seen by the leader's camera and measured by its 3D LiDAR. Geometry in the
# RampDetections header's frame (the leader's map).
float32 x_min                   # box in the image [px], continuous: pixel u spans [u, u + 1)
float32 y_min
float32 x_max
float32 y_max
float32 score                   # the detector's centre score, (0, 1)
bool accepted                   # the LiDAR points in the box hold an inclined walkable plane
string rejection                # why not, when not accepted
int32 ramp_id                   # the leader's id of this ramp, -1 when not accepted
bool new_ramp                   # the first detection of this ramp
float32 slope_deg
float32 width_m                 # across the slope, of the points seen
geometry_msgs/Point foot        # centre of the foot edge
geometry_msgs/Point top         # centre of the highest edge the LiDAR saw
geometry_msgs/Pose entrance     # the foot, heading uphill: where a robot drives onto the ramp
int32 from_level                # the leader's level at the foot, -1 when its map has none there
int32 to_level                  # the level at the top edge seen, -1 likewise
