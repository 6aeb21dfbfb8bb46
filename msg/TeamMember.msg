# A robot of the team, announced by its own mapping node (leader_node, follower_node) on the
# latched /team/members, one publisher per robot: a base station started before or after it,
# or restarted, hears every robot that is up and, with discovery/enabled, takes it in.
string LEADER=leader
string FOLLOWER=follower
string robot    # its namespace without the leading slash: the prefix of its topics and frames
string role     # LEADER (3D lidar and camera: reports ramps) or FOLLOWER (2D lidar)
bool linked     # its grids and poses come over the store-and-forward link (<robot>/link/uplink)
string node     # the announcing node, for messages
