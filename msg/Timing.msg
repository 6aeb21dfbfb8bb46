# Processing times that a node measured since its last Timing message.
std_msgs/Header header
string robot_id
string module                   # e.g. "follower_scan"
float32[] samples_ms            # one entry per processed input [ms]
