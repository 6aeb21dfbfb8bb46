# The occupancy grid of one level as one robot (or the base station) sees it.
std_msgs/Header header          # stamp: time of the newest scan in the grid; frame_id: grid frame
string robot_id                 # robot that built it ("" for the base station's merged map)
int32 level_id                  # LevelId: 0 is the level the first robot started on
float64 level_height_m          # nominal floor height of the level in header.frame_id [m]
nav_msgs/OccupancyGrid grid     # map_server conventions; grid.info.origin carries the yaw
