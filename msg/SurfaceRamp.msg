# One ramp of a robot's 2.5D map, as the rectangle a localizer lets robots change level through.
# In the frame of the enclosing SurfaceRamps' header.
int32 lower_level            # the robot's id of the level at the foot edge
int32 upper_level            # the robot's id of the level at the top edge
geometry_msgs/Point start    # centre of the foot edge; z: the lower level's floor height [m]
geometry_msgs/Point end      # centre of the top edge; z: the upper level's floor height [m]
float64 width_m              # across the ramp [m]
float64 slope_rad            # median slope of its surface patches [rad]
uint32 cells                 # surface patches on it
