# The base station's acknowledgement of what it received from one robot.
std_msgs/Header header          # stamp: the frame it answers (the relay's delivery stamp)
string robot_id
uint64 through                  # every seq <= through was received
uint64[] also                   # and these above it
