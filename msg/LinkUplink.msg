# What a robot puts on its link once per frame (and the simulator's relay hands on to the base
# station): the packets due now, and the robot's counters so far.
std_msgs/Header header          # stamp: the frame (scan) after which the robot sent these
string robot_id
LinkPacket[] packets
uint32 queued                   # packets still waiting for an acknowledgement after these
uint64 bytes_sent               # wire bytes of every packet sent so far, resends included
uint64 packets_resent           # sends of a packet already sent once
uint64 raw_sensor_bytes         # what sending every raw scan it consumed would have cost
