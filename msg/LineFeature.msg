# One line feature of the leader's F_L:A, in the frame of the EdgeFeatures header (the
# gravity-aligned frame at the LiDAR: x along the heading, z up).
float32 start_x      # end at the smaller bearing [m]
float32 start_y
float32 end_x        # end at the larger bearing [m]
float32 end_y
float32 orientation  # direction start -> end [rad], in (-pi, pi]
int32 points         # edge points it was fitted to
float32 rms_m        # RMS distance of those points from the line [m]
int32 segment        # segment (points split where Eq. 1 exceeds D_thd) it belongs to
