# The ramps of a robot's 2.5D map: where a robot can change level (leader ~surface_ramps).
# Only ramps whose rectangle could be fitted; the whole list each time (it replaces the last).
std_msgs/Header header       # stamp: newest scan in the map; frame_id: the robot's map frame
string robot_id
SurfaceRamp[] ramps
