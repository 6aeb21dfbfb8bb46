# The leader's 2D edge features F_L:A of one 3D LiDAR turn.
std_msgs/Header header   # stamp: the turn; frame_id: gravity-aligned frame at the LiDAR
int32 segments           # segments the edge points were split into
LineFeature[] lines
